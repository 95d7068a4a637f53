//! Tangent frames for bump and normal mapping.
// PLACEHOLDER: replaced by the full implementation (helper B).

use crate::geometry::Mesh;
use glam::{Vec3, Vec4};

/// Per triangle and corner, the surface derivatives `(dP/du, dP/dv)`
/// smoothed per vertex (Blinn's bump mapping needs their lengths).
pub fn uv_derivatives(mesh: &Mesh) -> Vec<[[Vec3; 2]; 3]> {
    vec![[[Vec3::X, Vec3::Z]; 3]; mesh.indices.len()]
}

/// Per triangle and corner, MikkTSpace tangents (xyz unit, w = ±1);
/// `mesh.tangents` when given.
pub fn mikktspace(mesh: &Mesh) -> Vec<[Vec4; 3]> {
    vec![[Vec4::new(1.0, 0.0, 0.0, 1.0); 3]; mesh.indices.len()]
}
