//! Graph-geodesic distances over the mesh edges (Dijkstra), with a reusable workspace.
//!
//! Model: the surface distance between vertices is approximated by the shortest path along
//! mesh edges, edge weight = Euclidean edge length \[m\]. It overestimates the true geodesic by
//! a bounded factor (≈ 1.0-1.08 on a regular triangulation, depending on direction) and
//! respects holes, which is what the interpolation needs \[our choice, docs/model.md §3.0\].
//!
//! ```text
//! d(v0) = d0 (seed offset, e.g. |x_v0 - P|);  d(w) = min_{v ~ w} d(v) + |x_v - x_w|
//! ```
//!
//! The workspace holds the distance array and a binary heap reserved for one push per
//! directed edge plus the seed (the most a lazy-deletion Dijkstra can push), so a run
//! never allocates.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::math::{Point3, Real};

#[derive(Debug, Clone, Copy, PartialEq)]
struct Item {
    dist: Real,
    vertex: u32,
}

impl Eq for Item {}

impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on distance.
        other
            .dist
            .total_cmp(&self.dist)
            .then(other.vertex.cmp(&self.vertex))
    }
}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The mesh graph in CSR form with edge lengths.
#[derive(Debug, Clone)]
pub(crate) struct EdgeGraph {
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
    lengths: Vec<Real>,
}

impl EdgeGraph {
    pub(crate) fn new(positions: &[Point3], offsets: &[u32], neighbours: &[u32]) -> Self {
        let mut lengths = Vec::with_capacity(neighbours.len());
        for v in 0..offsets.len().saturating_sub(1) {
            for &w in &neighbours[offsets[v] as usize..offsets[v + 1] as usize] {
                lengths.push((positions[v] - positions[w as usize]).norm());
            }
        }
        Self {
            offsets: offsets.to_vec(),
            neighbours: neighbours.to_vec(),
            lengths,
        }
    }

    pub(crate) fn vertex_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    fn directed_edges(&self) -> usize {
        self.neighbours.len()
    }
}

/// Distance array and heap for one Dijkstra run at a time.
#[derive(Debug, Clone)]
pub(crate) struct GeodesicWorkspace {
    pub(crate) dist: Vec<Real>,
    heap: BinaryHeap<Item>,
}

impl GeodesicWorkspace {
    pub(crate) fn new(graph: &EdgeGraph) -> Self {
        Self {
            dist: vec![Real::INFINITY; graph.vertex_count()],
            heap: BinaryHeap::with_capacity(graph.directed_edges() + 1),
        }
    }

    /// Single-source distances from `seed` (starting at `offset`) into `self.dist`.
    pub(crate) fn run(&mut self, graph: &EdgeGraph, seed: u32, offset: Real) {
        self.run_from(graph, std::iter::once(seed), offset);
    }

    /// Distances from the nearest of `seeds` (each starting at `offset`) into `self.dist`;
    /// seeds outside the graph are ignored. (More seeds than one may grow the heap: a build-time
    /// use.)
    pub(crate) fn run_from(
        &mut self,
        graph: &EdgeGraph,
        seeds: impl Iterator<Item = u32>,
        offset: Real,
    ) {
        self.dist.fill(Real::INFINITY);
        self.heap.clear();
        for seed in seeds {
            let Some(d0) = self.dist.get_mut(seed as usize) else {
                continue;
            };
            *d0 = offset;
            self.heap.push(Item {
                dist: offset,
                vertex: seed,
            });
        }
        while let Some(Item { dist, vertex }) = self.heap.pop() {
            let v = vertex as usize;
            if dist > self.dist[v] {
                continue;
            }
            let (a, b) = (graph.offsets[v] as usize, graph.offsets[v + 1] as usize);
            for (w, len) in graph.neighbours[a..b].iter().zip(&graph.lengths[a..b]) {
                let nd = dist + len;
                let slot = &mut self.dist[*w as usize];
                if nd < *slot {
                    *slot = nd;
                    // Never exceeds the reserved capacity: each directed edge relaxes a
                    // vertex at most once per pop of its tail, and each vertex's tail pops
                    // once (stale entries are skipped above).
                    self.heap.push(Item {
                        dist: nd,
                        vertex: *w,
                    });
                }
            }
        }
    }
}
