//! Normals of the displaced surface.

use crate::geometry::Mesh;
use glam::{DVec3, Vec3};

/// Smooth normals of the displaced mesh: the area-weighted face normals
/// summed per vertex, where vertices that had the same position and
/// (nearly) the same normal before displacement count as one (uv seams
/// stay smooth, hard edges stay hard). A vertex whose sum is zero keeps its
/// interpolated normal.
pub(super) fn recompute_normals(mesh: &Mesh, base_positions: &[Vec3]) -> Vec<Vec3> {
    let nv = mesh.positions.len();
    // Group vertices by the bits of their undisplaced position (+0 for −0).
    let key = |i: usize| {
        let p = base_positions[i] + Vec3::ZERO;
        [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
    };
    let mut order: Vec<u32> = (0..nv as u32).collect();
    order.sort_unstable_by_key(|&i| (key(i as usize), i));
    let mut group = vec![0u32; nv];
    let mut reps: Vec<u32> = Vec::new(); // Representative vertex per group.
    let mut run_start = 0usize;
    for idx in 0..order.len() {
        let i = order[idx] as usize;
        if idx > 0 && key(order[idx - 1] as usize) != key(i) {
            run_start = reps.len();
        }
        let n = mesh.normals[i];
        let found =
            (run_start..reps.len()).find(|&g| mesh.normals[reps[g] as usize].dot(n) > 0.9999);
        group[i] = match found {
            Some(g) => g as u32,
            None => {
                reps.push(i as u32);
                (reps.len() - 1) as u32
            }
        };
    }
    let mut sums = vec![DVec3::ZERO; reps.len()];
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
        let f = (b - a).cross(c - a);
        for &i in t {
            sums[group[i as usize] as usize] += f;
        }
    }
    (0..nv)
        .map(|i| {
            let s = sums[group[i] as usize].normalize_or_zero();
            if s == DVec3::ZERO || !s.is_finite() {
                mesh.normals[i]
            } else {
                s.as_vec3()
            }
        })
        .collect()
}
