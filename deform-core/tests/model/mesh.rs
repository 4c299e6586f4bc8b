//! Mesh, generator, geometry-query and file tests.
//!
//! Reference values: Table I triangle counts (Cui, Xiao & Song; docs/model.md §6); analytic
//! volumes and curvatures of the generating surfaces (sphere `H = 1/R`; torus
//! `H = (R + 2 r cos v) / (2 r (R + r cos v))`; ellipsoid of revolution at its pole
//! `H = c / a^2`; cylinder wall `H = 1/(2r)`), all classical differential geometry.

use std::f64::consts::PI;
use std::sync::OnceLock;

use crate::common::rel;

use deform_core::math::{Point3, Real, UnitVec3, Vec3};
use deform_core::mesh::generators::{
    self, EllipsoidParameters, GenerateError, HalfShellParameters, HoledCylinderParameters,
    RingParameters,
};
use deform_core::mesh::io::{self, MeshLoadError};
use deform_core::mesh::{ElasticObject, MeshBuildError, SurfaceKind, TriMesh};

fn cached(
    cell: &'static OnceLock<ElasticObject>,
    make: fn() -> ElasticObject,
) -> &'static ElasticObject {
    cell.get_or_init(make)
}
fn shell() -> &'static ElasticObject {
    static C: OnceLock<ElasticObject> = OnceLock::new();
    cached(&C, || {
        generators::half_ellipse_shell(&HalfShellParameters::default()).unwrap()
    })
}
fn ring() -> &'static ElasticObject {
    static C: OnceLock<ElasticObject> = OnceLock::new();
    cached(&C, || generators::ring(&RingParameters::default()).unwrap())
}
fn cylinder() -> &'static ElasticObject {
    static C: OnceLock<ElasticObject> = OnceLock::new();
    cached(&C, || {
        generators::holed_cylinder(&HoledCylinderParameters::default()).unwrap()
    })
}
fn ellipsoid() -> &'static ElasticObject {
    static C: OnceLock<ElasticObject> = OnceLock::new();
    cached(&C, || {
        generators::ellipsoid(&EllipsoidParameters::default()).unwrap()
    })
}
fn sphere(radius: Real, lon: u32, lat: u32) -> ElasticObject {
    generators::ellipsoid(&EllipsoidParameters {
        semi_axis_x: radius,
        semi_axis_y: radius,
        semi_axis_z: radius,
        longitude_segments: lon,
        latitude_segments: lat,
        support_height: 0.0,
    })
    .unwrap()
}

fn tetrahedron() -> (Vec<Point3>, Vec<[u32; 3]>) {
    (
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

#[test]
fn generators_match_table_one_triangle_counts() {
    assert_eq!(shell().mesh().triangle_count(), 5428);
    assert_eq!(ring().mesh().triangle_count(), 2304);
    assert_eq!(cylinder().mesh().triangle_count(), 3024);
    let e = ellipsoid().mesh().triangle_count();
    assert!((2000..=6000).contains(&e), "ellipsoid has {e} triangles");
}

#[test]
fn generated_meshes_are_closed_with_the_right_topology() {
    // TriMesh::new already rejects open, non-manifold and inconsistently wound meshes; the
    // Euler characteristic checks the genus: sphere-like 2, torus-like 0.
    assert_eq!(shell().mesh().euler_characteristic(), 2);
    assert_eq!(ellipsoid().mesh().euler_characteristic(), 2);
    assert_eq!(ring().mesh().euler_characteristic(), 0);
    assert_eq!(cylinder().mesh().euler_characteristic(), 0);
    for o in [shell(), ring(), cylinder(), ellipsoid()] {
        let m = o.mesh();
        assert_eq!(2 * m.edges().len(), 3 * m.triangle_count(), "{}", o.name());
    }
}

#[test]
fn signed_volumes_are_positive_and_match_the_analytic_volumes() {
    // Inscribed polyhedra undershoot by O((2π/n)^2); tolerances are a few times that.
    let s = HalfShellParameters::default();
    let (a, c, t) = (s.outer_semi_axis_xy, s.outer_semi_axis_z, s.wall);
    let v_shell = 2.0 / 3.0 * PI * (a * a * c - (a - t) * (a - t) * (c - t));
    let r = RingParameters::default();
    let v_ring = 2.0 * PI * PI * r.major_radius * r.tube_radius * r.tube_radius;
    let h = HoledCylinderParameters::default();
    let v_cyl = PI * (h.outer_radius.powi(2) - h.inner_radius.powi(2)) * h.height;
    let e = EllipsoidParameters::default();
    let v_ell = 4.0 / 3.0 * PI * e.semi_axis_x * e.semi_axis_y * e.semi_axis_z;
    for (o, v, tol) in [
        (shell(), v_shell, 0.01),
        (ring(), v_ring, 0.02),
        (cylinder(), v_cyl, 0.01),
        (ellipsoid(), v_ell, 0.01),
    ] {
        let got = o.mesh().signed_volume();
        assert!(got > 0.0);
        assert!(rel(got, v) < tol, "{}: {got} vs {v}", o.name());
    }
}

#[test]
fn hole_tags_lie_on_the_hole_surface() {
    let c = cylinder();
    for (p, k) in c.positions().iter().zip(c.surface()) {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        match k {
            SurfaceKind::Hole => assert!((rho - 0.030).abs() < 1e-12),
            SurfaceKind::Outer => assert!((rho - 0.040).abs() < 1e-12),
        }
    }
    // Torus (axis y, centre at z = R + r): hole vertices are nearer the axis than the tube
    // centre line, outer vertices not.
    let r = ring();
    let mut holes = 0;
    for (p, k) in r.positions().iter().zip(r.surface()) {
        let rho = (p.x * p.x + (p.z - 0.070).powi(2)).sqrt();
        match k {
            SurfaceKind::Hole => {
                holes += 1;
                assert!(rho < 0.060 - 1e-9);
            }
            SurfaceKind::Outer => assert!(rho >= 0.060 - 1e-9),
        }
    }
    assert!(holes > 0 && holes < r.vertex_count());
    // Shell: hole vertices on the inner ellipsoid (120 x 120 x 90 mm).
    let s = shell();
    for (p, k) in s.positions().iter().zip(s.surface()) {
        let (a, c) = if *k == SurfaceKind::Hole {
            (0.120, 0.090)
        } else {
            (0.130, 0.100)
        };
        let f = (p.x * p.x + p.y * p.y) / (a * a) + p.z * p.z / (c * c);
        assert!((f - 1.0).abs() < 1e-9);
    }
    assert!(!ellipsoid().has_hole());
    assert!(s.has_hole() && r.has_hole() && c.has_hole());
}

#[test]
fn support_vertices_sit_at_the_bottom() {
    for o in [shell(), ring(), cylinder(), ellipsoid()] {
        let n = o.support().iter().filter(|s| **s).count();
        assert!(n > 0 && n < o.vertex_count(), "{}: {n} support", o.name());
        for (p, s) in o.positions().iter().zip(o.support()) {
            if *s {
                assert!(p.z <= 0.002 + 1e-12, "{}: support at z = {}", o.name(), p.z);
            }
        }
        // The lowest vertex is support.
        let lowest = o
            .positions()
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.z.total_cmp(&b.1.z))
            .unwrap()
            .0;
        assert!(o.support()[lowest], "{}", o.name());
    }
}

#[test]
fn generators_reject_bad_parameters() {
    let bad = generators::ring(&RingParameters {
        tube_radius: 0.07,
        ..Default::default()
    });
    assert!(matches!(
        bad,
        Err(GenerateError::InvalidParameter {
            name: "tube_radius",
            ..
        })
    ));
    let bad = generators::holed_cylinder(&HoledCylinderParameters {
        angular_segments: 2,
        ..Default::default()
    });
    assert!(matches!(bad, Err(GenerateError::InvalidParameter { .. })));
    let bad = generators::ellipsoid(&EllipsoidParameters {
        semi_axis_x: Real::NAN,
        ..Default::default()
    });
    assert!(matches!(bad, Err(GenerateError::InvalidParameter { .. })));
    let bad = generators::ellipsoid(&EllipsoidParameters {
        support_height: 1.0,
        ..Default::default()
    });
    assert!(matches!(bad, Err(GenerateError::Object(_))));
}

#[test]
fn valid_tetrahedron_is_accepted() {
    let (p, t) = tetrahedron();
    let m = TriMesh::new(p, t).unwrap();
    assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
    assert_eq!(m.euler_characteristic(), 2);
}

#[test]
fn bad_meshes_give_their_typed_errors() {
    let (p, t) = tetrahedron();
    assert_eq!(
        TriMesh::new(p.clone(), vec![]).unwrap_err(),
        MeshBuildError::Empty
    );

    let mut nan = p.clone();
    nan[2].y = Real::NAN;
    assert_eq!(
        TriMesh::new(nan, t.clone()).unwrap_err(),
        MeshBuildError::NonFinitePosition { vertex: 2 }
    );

    let mut oob = t.clone();
    oob[3] = [1, 2, 7];
    assert_eq!(
        TriMesh::new(p.clone(), oob).unwrap_err(),
        MeshBuildError::IndexOutOfRange {
            triangle: 3,
            index: 7,
            vertex_count: 4
        }
    );

    let mut repeated = t.clone();
    repeated[1] = [0, 1, 1];
    assert_eq!(
        TriMesh::new(p.clone(), repeated).unwrap_err(),
        MeshBuildError::DegenerateTriangle { triangle: 1 }
    );

    // Zero area with distinct indices: vertex 3 moved onto the edge (0, 1).
    let mut flat = p.clone();
    flat[3] = Point3::new(0.5, 0.0, 0.0);
    assert!(matches!(
        TriMesh::new(flat, t.clone()).unwrap_err(),
        MeshBuildError::DegenerateTriangle { triangle: 1 }
    ));

    let mut dup = t.clone();
    dup.push([2, 3, 1]); // same vertex set as triangle 3
    assert_eq!(
        TriMesh::new(p.clone(), dup).unwrap_err(),
        MeshBuildError::DuplicateTriangle {
            first: 3,
            second: 4
        }
    );

    let open = t[..3].to_vec();
    assert!(matches!(
        TriMesh::new(p.clone(), open).unwrap_err(),
        MeshBuildError::OpenBoundary { .. }
    ));

    let mut flipped = t.clone();
    flipped[3] = [1, 3, 2];
    assert!(matches!(
        TriMesh::new(p.clone(), flipped).unwrap_err(),
        MeshBuildError::InconsistentWinding { .. }
    ));

    let inside_out: Vec<[u32; 3]> = t.iter().map(|[a, b, c]| [*a, *c, *b]).collect();
    assert!(matches!(
        TriMesh::new(p.clone(), inside_out).unwrap_err(),
        MeshBuildError::InsideOut { signed_volume } if signed_volume < 0.0
    ));

    let mut extra = p.clone();
    extra.push(Point3::new(5.0, 5.0, 5.0));
    assert_eq!(
        TriMesh::new(extra, t.clone()).unwrap_err(),
        MeshBuildError::UnreferencedVertex { vertex: 4 }
    );

    // Non-manifold edge: two tetrahedra glued along the edge (0, 1) only.
    let mut p2 = p.clone();
    p2.push(Point3::new(0.0, -1.0, 0.0));
    p2.push(Point3::new(0.0, 0.0, -1.0));
    let mut t2 = t.clone();
    // Second tetrahedron 0, 1, 4, 5 (outward), sharing edge (0, 1) with the first.
    t2.extend([[0, 1, 4], [0, 5, 1], [0, 4, 5], [1, 5, 4]]);
    assert!(matches!(
        TriMesh::new(p2, t2).unwrap_err(),
        MeshBuildError::NonManifoldEdge {
            a: 0,
            b: 1,
            triangle_count: 4
        }
    ));
}

#[test]
fn vertex_areas_sum_to_the_surface_area_and_normals_point_out() {
    for o in [shell(), ring(), cylinder(), ellipsoid()] {
        let total: Real = o.vertex_areas().iter().sum();
        assert!(rel(total, o.mesh().surface_area()) < 1e-12);
        // Each vertex normal agrees with the (outward, positive-volume) faces around it.
        for tri in o.mesh().triangles() {
            let p = o.positions();
            let f = (p[tri[1] as usize] - p[tri[0] as usize])
                .cross(&(p[tri[2] as usize] - p[tri[0] as usize]));
            for &v in tri {
                assert!(
                    o.normals()[v as usize].dot(&f) > 0.0,
                    "{} vertex {v}",
                    o.name()
                );
            }
        }
    }
    // Smooth closed surfaces: Σ A_i n_i · x_i ≈ 3 V (divergence theorem).
    for o in [ring(), ellipsoid()] {
        let flux: Real = o
            .positions()
            .iter()
            .zip(o.normals())
            .zip(o.vertex_areas())
            .map(|((p, n), a)| a * n.dot(&p.coords))
            .sum();
        assert!(
            rel(flux, 3.0 * o.mesh().signed_volume()) < 0.01,
            "{}",
            o.name()
        );
    }
}

#[test]
fn mean_curvature_of_a_sphere_is_one_over_the_radius() {
    let r = 0.05;
    let s = sphere(r, 64, 32);
    // Away from the poles (fans) the lat-long cotangent estimate is within a few percent.
    for (p, h) in s.positions().iter().zip(s.mean_curvature()) {
        let polar = ((p.z - r) / r).clamp(-1.0, 1.0).acos();
        if polar > 0.3 && polar < PI - 0.3 {
            assert!(rel(*h, 1.0 / r) < 0.03, "H = {h} at polar {polar}");
        }
    }
}

#[test]
fn mean_curvature_of_an_ellipsoid_pole_is_c_over_a_squared() {
    let (a, c) = (0.06, 0.04);
    let e = generators::ellipsoid(&EllipsoidParameters {
        semi_axis_x: a,
        semi_axis_y: a,
        semi_axis_z: c,
        longitude_segments: 48,
        latitude_segments: 64,
        support_height: 0.0,
    })
    .unwrap();
    let h_top = e.mean_curvature()[0];
    assert!(
        rel(h_top, c / (a * a)) < 0.05,
        "H = {h_top}, expected {}",
        c / (a * a)
    );
}

#[test]
fn mean_curvature_of_a_torus_matches_the_analytic_formula() {
    let p = RingParameters {
        major_segments: 96,
        tube_segments: 48,
        ..Default::default()
    };
    let t = generators::ring(&p).unwrap();
    let (rr, r) = (p.major_radius, p.tube_radius);
    for (x, h) in t.positions().iter().zip(t.mean_curvature()) {
        let rho = (x.x * x.x + (x.z - (rr + r)).powi(2)).sqrt();
        let cos_v = ((rho - rr) / r).clamp(-1.0, 1.0);
        let expected = (rr + 2.0 * r * cos_v) / (2.0 * r * (rr + r * cos_v));
        assert!(
            (h - expected).abs() < 0.03 * expected.abs(),
            "{h} vs {expected}"
        );
    }
    // Outer equator is more curved than the inner one: 0.0571 vs 0.0400 per mm.
}

#[test]
fn cylinder_wall_curvature_has_the_documented_signs() {
    let c = generators::holed_cylinder(&HoledCylinderParameters {
        angular_segments: 72,
        axial_segments: 40,
        ..Default::default()
    })
    .unwrap();
    for (p, h) in c.positions().iter().zip(c.mean_curvature()) {
        if p.z < 0.02 || p.z > 0.08 {
            continue; // skip the cap corners
        }
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let expected = if rho > 0.035 {
            1.0 / (2.0 * 0.040)
        } else {
            -1.0 / (2.0 * 0.030)
        };
        assert!(rel(*h, expected) < 0.02, "{h} vs {expected}");
    }
}

#[test]
fn minimum_wall_thickness_matches_the_paper_objects() {
    let r = ring().min_wall_thickness();
    assert!((r - 0.020).abs() < 0.0005, "ring {r}");
    let c = cylinder().min_wall_thickness();
    assert!((c - 0.010).abs() < 0.0005, "cylinder {c}");
    let s = shell().min_wall_thickness();
    assert!((s - 0.010).abs() < 0.001, "shell {s}");
    // No hole: the thinnest chord along a normal, here the vertical 2c = 80 mm.
    let e = ellipsoid().min_wall_thickness();
    assert!((e - 0.080).abs() < 0.002, "ellipsoid {e}");
}

#[test]
fn closest_point_and_signed_distance() {
    let c = cylinder();
    let outside = c.closest_point(&Point3::new(0.050, 0.0, 0.05));
    assert!((outside.signed_distance - 0.010).abs() < 1e-3);
    assert!(outside.normal.x > 0.9);
    assert!((outside.point.x - 0.040).abs() < 1e-3);
    // In the wall, 2 mm from the hole: negative.
    let inside = c.closest_point(&Point3::new(0.0, 0.032, 0.05));
    assert!(
        (inside.signed_distance + 0.002).abs() < 2e-4,
        "{}",
        inside.signed_distance
    );
    assert!(inside.normal.y < -0.9, "hole normal points to the axis");
    // In the hole: outside the solid.
    let hole = c.closest_point(&Point3::new(0.0, 0.0, 0.05));
    assert!((hole.signed_distance - 0.030).abs() < 1e-3);
    // The reported vertex is one of the face's vertices.
    let f = c.mesh().triangles()[outside.face as usize];
    assert!(f.contains(&outside.vertex));
}

#[test]
fn contains_and_segment_inside() {
    let c = cylinder();
    assert!(c.contains(&Point3::new(0.035, 0.0, 0.05)));
    assert!(!c.contains(&Point3::new(0.0, 0.0, 0.05)));
    assert!(!c.contains(&Point3::new(0.1, 0.0, 0.05)));
    // Two outer surface points: the chord across the hole leaves the solid.
    let a = Point3::new(0.040, 0.0, 0.05);
    assert!(!c.segment_inside(&a, &Point3::new(-0.040, 0.0, 0.05)));
    // A short chord of the wall stays inside the wall (sagitta 40(1-cos 20°) = 2.4 mm < 10).
    let b = Point3::new(
        0.040 * (40f64.to_radians()).cos(),
        0.040 * 40f64.to_radians().sin(),
        0.05,
    );
    assert!(c.segment_inside(&a, &b));
    // Convex ellipsoid: every chord between two surface points is inside.
    let e = ellipsoid();
    let p = e.positions();
    for (i, j) in [(0usize, 500usize), (10, 900), (300, 1000)] {
        assert!(e.segment_inside(&p[i], &p[j]), "{i} {j}");
    }
    // Ring: the segment from the top to the bottom of the ring crosses the hole.
    let r = ring();
    assert!(!r.segment_inside(&Point3::new(0.0, 0.0, 0.140), &Point3::new(0.0, 0.0, 0.0)));
    assert!(r.segment_inside(&Point3::new(0.0, 0.0, 0.140), &Point3::new(0.0, 0.0, 0.120)));
}

#[test]
fn cylinder_section_has_outer_and_hole_circles() {
    let c = generators::holed_cylinder(&HoledCylinderParameters {
        angular_segments: 72,
        ..Default::default()
    })
    .unwrap();
    let mut ws = c.section_workspace();
    let z = UnitVec3::new_normalize(Vec3::new(0.0, 0.0, 1.0));
    let sec = c.section(&Point3::new(0.0, 0.0, 0.0512), &z, &mut ws);
    assert_eq!(sec.loops().len(), 2);
    let outer = sec.outer().unwrap();
    let hole = sec.hole().unwrap();
    for (pts, r) in [(outer, 0.040), (hole, 0.030)] {
        // Two crossings per quad: one on the vertical edge, one on the diagonal.
        assert_eq!(pts.len(), 144);
        for p in pts {
            assert!((p.z - 0.0512).abs() < 1e-12);
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            assert!(rho <= r + 1e-12 && rho > r * (1.0 - 0.01));
        }
        // Ordered: consecutive points are at most one chord apart.
        for k in 0..pts.len() {
            let d = (pts[(k + 1) % pts.len()] - pts[k]).norm();
            assert!(d < 2.0 * PI * r / 72.0 * 1.01);
        }
        let q = Point3::new(r, 0.001, 0.0512);
        let kappa = c.section_curvature_at(pts, &q, 0.01).unwrap();
        assert!(rel(kappa, 1.0 / r) < 0.01, "κ = {kappa} vs {}", 1.0 / r);
    }
    // A plane that misses the object.
    let none = c.section(&Point3::new(0.0, 0.0, 0.5), &z, &mut ws);
    assert!(none.loops().is_empty() && none.outer().is_none());
}

#[test]
fn ring_section_in_its_plane_has_the_two_equator_circles() {
    let r = ring();
    let mut ws = r.section_workspace();
    let y = UnitVec3::new_normalize(Vec3::new(0.0, 1.0, 0.0));
    // Slightly off the vertex row so no vertex is on the plane.
    let sec = r.section(&Point3::new(0.0, 1e-4, 0.0), &y, &mut ws);
    assert_eq!(sec.loops().len(), 2);
    let centre = Point3::new(0.0, 0.0, 0.070);
    let outer = sec.outer().unwrap();
    let hole = sec.hole().unwrap();
    let mean_r =
        |pts: &[Point3]| pts.iter().map(|p| (p - centre).norm()).sum::<Real>() / pts.len() as Real;
    assert!((mean_r(outer) - 0.070).abs() < 0.0005);
    assert!((mean_r(hole) - 0.050).abs() < 0.0005);
    let top = Point3::new(0.0, 0.0, 0.140);
    let kappa = r.section_curvature_at(outer, &top, 0.015).unwrap();
    assert!(rel(kappa, 1.0 / 0.070) < 0.02, "κ = {kappa}");
    let kappa_hole = r
        .section_curvature_at(hole, &Point3::new(0.0, 0.0, 0.120), 0.015)
        .unwrap();
    assert!(rel(kappa_hole, 1.0 / 0.050) < 0.02, "κ = {kappa_hole}");
}

#[test]
fn section_workspace_of_another_mesh_gives_an_empty_section() {
    let r = ring();
    let c = cylinder();
    let mut ws = c.section_workspace();
    let y = UnitVec3::new_normalize(Vec3::new(0.0, 1.0, 0.0));
    assert!(r.section(&Point3::origin(), &y, &mut ws).loops().is_empty());
}

#[test]
fn obj_and_stl_round_trips_preserve_the_mesh() {
    let c = cylinder();
    let obj = io::to_obj_string(c.mesh());
    let back = io::load_obj_bytes(obj.as_bytes(), "cyl.obj").unwrap();
    // tobj renumbers vertices in order of first use: compare the triangles' corners.
    assert_eq!(back.triangle_count(), c.mesh().triangle_count());
    assert_eq!(back.vertex_count(), c.vertex_count());
    for (ta, tb) in back.triangles().iter().zip(c.mesh().triangles()) {
        for k in 0..3 {
            let a = back.positions()[ta[k] as usize];
            let b = c.positions()[tb[k] as usize];
            assert!((a - b).norm() < 1e-7, "tobj stores f32");
        }
    }
    let stl = io::to_stl_bytes(c.mesh());
    let back = io::load_stl_bytes(&stl, "cyl.stl").unwrap();
    assert_eq!(back.triangle_count(), c.mesh().triangle_count());
    assert_eq!(back.vertex_count(), c.vertex_count());
    assert!(rel(back.signed_volume(), c.mesh().signed_volume()) < 1e-5);

    // From a path.
    let dir = std::env::temp_dir().join(format!("deform-core-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj_path = dir.join("ring.obj");
    let stl_path = dir.join("ring.stl");
    let r = ring();
    std::fs::write(&obj_path, io::to_obj_string(r.mesh())).unwrap();
    std::fs::write(&stl_path, io::to_stl_bytes(r.mesh())).unwrap();
    assert_eq!(io::load_obj(&obj_path).unwrap().triangle_count(), 2304);
    assert_eq!(io::load_stl(&stl_path).unwrap().triangle_count(), 2304);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_files_give_errors_naming_the_file() {
    let e = io::load_obj_bytes(b"v 0 0 zero\nf 1 2 3\n", "broken.obj").unwrap_err();
    assert!(
        matches!(e, MeshLoadError::Parse { format: "OBJ", .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("broken.obj"));

    let e = io::load_stl_bytes(
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n",
        "broken.stl",
    )
    .unwrap_err();
    assert!(
        matches!(e, MeshLoadError::Parse { format: "STL", .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("broken.stl"));

    // Parses, but one open triangle.
    let e = io::load_obj_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "open.obj").unwrap_err();
    assert!(matches!(
        e,
        MeshLoadError::Invalid {
            source: MeshBuildError::OpenBoundary { .. },
            ..
        }
    ));
    assert!(e.to_string().starts_with("open.obj"));

    let e = io::load_obj_bytes(b"v 0 0 0\n", "points.obj").unwrap_err();
    assert!(matches!(e, MeshLoadError::NoTriangles { .. }));

    let e = io::load_stl("/nonexistent/dir/x.stl").unwrap_err();
    assert!(matches!(e, MeshLoadError::Read { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/x.stl"));
}

#[test]
fn a_plane_through_vertices_still_gives_closed_loops() {
    // z = 0.05 is exactly the 10th vertex ring of the default cylinder.
    let c = cylinder();
    let mut ws = c.section_workspace();
    let z = UnitVec3::new_normalize(Vec3::new(0.0, 0.0, 1.0));
    let sec = c.section(&Point3::new(0.0, 0.0, 0.05), &z, &mut ws);
    assert_eq!(sec.loops().len(), 2);
    for (pts, r) in [(sec.outer().unwrap(), 0.040), (sec.hole().unwrap(), 0.030)] {
        let kappa = c
            .section_curvature_at(pts, &Point3::new(0.0, r, 0.05), 0.012)
            .unwrap();
        assert!(rel(kappa, 1.0 / r) < 0.03, "κ = {kappa} vs {}", 1.0 / r);
    }
}

#[test]
fn shell_section_through_the_axis_is_one_loop_over_both_domes() {
    let s = shell();
    let mut ws = s.section_workspace();
    let y = UnitVec3::new_normalize(Vec3::new(0.0, 1.0, 0.0));
    let sec = s.section(&Point3::new(0.0, 1e-4, 0.0), &y, &mut ws);
    assert_eq!(sec.loops().len(), 1);
    let pts = sec.points(&sec.loops()[0]);
    let (mut on_outer, mut on_inner) = (0, 0);
    for p in pts {
        let r2 = p.x * p.x + p.y * p.y;
        let fo = r2 / 0.130f64.powi(2) + p.z * p.z / 0.100f64.powi(2);
        let fi = r2 / 0.120f64.powi(2) + p.z * p.z / 0.090f64.powi(2);
        if (fo - 1.0).abs() < 0.01 {
            on_outer += 1;
        } else if (fi - 1.0).abs() < 0.01 {
            on_inner += 1;
        } else {
            assert!(p.z.abs() < 1e-9, "off both domes and the rim: {p:?}");
        }
    }
    assert!(on_outer > 40 && on_inner > 40, "{on_outer} {on_inner}");
    // Curvature at the outer apex of the 130 x 100 ellipse: c / a^2 = 0.1 / 0.0169.
    let k = s
        .section_curvature_at(pts, &Point3::new(0.0, 0.0, 0.100), 0.02)
        .unwrap();
    assert!(rel(k, 0.100 / 0.130f64.powi(2)) < 0.05, "κ = {k}");
}

#[test]
fn queries_survive_non_finite_points() {
    let c = cylinder();
    let nan = Point3::new(Real::NAN, 0.0, 0.0);
    let inf = Point3::new(0.0, Real::INFINITY, 0.0);
    for p in [nan, inf] {
        let sp = c.closest_point(&p);
        assert_eq!(sp.signed_distance, Real::INFINITY);
        assert!(!c.contains(&p));
        assert!(!c.segment_inside(&p, &Point3::new(0.035, 0.0, 0.05)));
        assert!(!c.segment_inside(&Point3::new(0.035, 0.0, 0.05), &p));
    }
}
