#!/usr/bin/env python3
"""Writes scenes/meshes/rubber-block.obj: a closed box 80 x 60 x 40 mm (x, y, z), centred on the
z axis with its bottom face at z = 0, its faces split into a 5 mm grid of right triangles,
outward (counter-clockwise) winding, shared vertices. The mesh of scenes/rubber-block.toml, the
example of a `kind = "mesh"` scene.

    python3 scripts/make-block-mesh.py
"""
import os

SIZE = (0.080, 0.060, 0.040)  # m
STEP = 0.005  # m

def main():
    n = [round(s / STEP) for s in SIZE]
    lo = (-SIZE[0] / 2, -SIZE[1] / 2, 0.0)
    index = {}
    verts = []

    def vertex(i, j, k):
        key = (i, j, k)
        if key not in index:
            index[key] = len(verts)
            verts.append(tuple(lo[a] + (i, j, k)[a] * STEP for a in range(3)))
        return index[key]

    tris = []
    # each face: the fixed axis, its side (0 or n), and the two running axes in an order whose
    # cross product points outward at side n (flipped at side 0)
    for axis in range(3):
        u, v = [(1, 2), (2, 0), (0, 1)][axis]
        for side in (0, n[axis]):
            for a in range(n[u]):
                for b in range(n[v]):
                    def p(da, db):
                        c = [0, 0, 0]
                        c[axis] = side
                        c[u] = a + da
                        c[v] = b + db
                        return vertex(*c)
                    q = [p(0, 0), p(1, 0), p(1, 1), p(0, 1)]
                    if side == 0:
                        q.reverse()
                    tris.append((q[0], q[1], q[2]))
                    tris.append((q[0], q[2], q[3]))
    root = os.path.join(os.path.dirname(__file__), "..", "scenes", "meshes")
    os.makedirs(root, exist_ok=True)
    with open(os.path.join(root, "rubber-block.obj"), "w") as f:
        f.write("# rubber block 80 x 60 x 40 mm, 5 mm grid (scripts/make-block-mesh.py); metres\n")
        for x in verts:
            f.write("v %.6f %.6f %.6f\n" % x)
        for t in tris:
            f.write("f %d %d %d\n" % tuple(i + 1 for i in t))
    print(f"{len(verts)} vertices, {len(tris)} triangles")

if __name__ == "__main__":
    main()
