//! The mesh's edges, each once, with their segment counts for the target
//! length: a function of the edge's two ends only, so the two triangles that
//! share an edge cut it alike.

use super::measure::Measure;
use crate::geometry::Mesh;
use std::collections::HashMap;

/// Vertex `i` before `j` in the canonical edge order: by position, then by
/// index (so duplicated seam vertices order alike).
fn before(mesh: &Mesh, i: u32, j: u32) -> bool {
    let (p, q) = (mesh.positions[i as usize], mesh.positions[j as usize]);
    p.x.total_cmp(&q.x)
        .then(p.y.total_cmp(&q.y))
        .then(p.z.total_cmp(&q.z))
        .then(i.cmp(&j))
        .is_lt()
}

/// An edge `(lo, hi, n)`: its ends in canonical order and its segment count.
pub(super) type Edge = (u32, u32, u32);

/// The mesh's edges, each once: `(lo, hi, n)` with the ends in canonical
/// order ([`before`]) and `n = ceil(length / target)` segments (at least 1;
/// `u32::MAX` beyond `cap`), and per triangle the ids of its edges
/// `(t[e], t[e + 1])`.
pub(super) fn edge_table(
    mesh: &Mesh,
    measure: &Measure,
    target: f64,
    cap: u64,
) -> (Vec<Edge>, Vec<[u32; 3]>) {
    let mut edge_ids: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edges: Vec<Edge> = Vec::new();
    let mut tri_edges: Vec<[u32; 3]> = Vec::with_capacity(mesh.indices.len());
    for t in &mesh.indices {
        let mut ids = [0u32; 3];
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let key = if before(mesh, a, b) { (a, b) } else { (b, a) };
            ids[e] = *edge_ids.entry(key).or_insert_with(|| {
                let (pa, pb) = (
                    mesh.positions[key.0 as usize],
                    mesh.positions[key.1 as usize],
                );
                let s = (measure.length(pa, pb) / target).ceil();
                // Beyond the cap already (an edge of n segments makes >= n
                // triangles); NaN cannot happen with finite inputs.
                let n = if s.is_nan() || s <= 1.0 {
                    1
                } else if s > cap as f64 {
                    u32::MAX
                } else {
                    s as u32
                };
                edges.push((key.0, key.1, n));
                (edges.len() - 1) as u32
            });
        }
        tri_edges.push(ids);
    }
    (edges, tri_edges)
}
