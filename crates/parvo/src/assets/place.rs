//! Placing an asset in the world: positions by the matrix, normals by its
//! inverse transpose, tangents by the matrix, winding kept front-facing.

use super::asset::{Asset, AssetPart, UpAxis};
use crate::geometry::{Mesh, MeshData};
use glam::{DMat4, Vec4};

impl Asset {
    /// Every part placed in the world by `world_from_asset`.
    pub fn place(&self, world_from_asset: &DMat4) -> Vec<(String, Mesh, usize)> {
        self.parts
            .iter()
            .map(|p| (p.name.clone(), place_part(p, world_from_asset), p.material))
            .collect()
    }
}

/// `y_up_from_z_up`: the exact rotation `(x, y, z) → (x, z, −y)`.
const Y_UP_FROM_Z_UP: DMat4 = DMat4::from_cols(
    glam::DVec4::X,
    glam::DVec4::NEG_Z,
    glam::DVec4::Y,
    glam::DVec4::W,
);

/// Turns the asset loaded with up axis `up` into parvo's Y-up space:
/// parts, lights and cameras.
pub(super) fn make_y_up(asset: &mut Asset, up: UpAxis) {
    if up == UpAxis::Y {
        return;
    }
    let m = Y_UP_FROM_Z_UP;
    for p in &mut asset.parts {
        transform_mesh(&mut p.mesh, &mut p.tangents, &m);
    }
    for l in &mut asset.lights {
        *l = l.transformed(&m);
    }
    for c in &mut asset.cameras {
        c.eye = m.transform_point3(c.eye);
        c.target = m.transform_point3(c.target);
        c.up = m.transform_vector3(c.up);
    }
}

/// A part's mesh in the world: positions by `m`, normals by its inverse
/// transpose, tangents by `m` (their sign flips with a mirroring `m`), and
/// the winding reversed when `m` mirrors, so front faces stay front faces.
fn place_part(p: &AssetPart, m: &DMat4) -> Mesh {
    let mut data = p.mesh.clone();
    let mut tangents = p.tangents.clone();
    transform_mesh(&mut data, &mut tangents, m);
    Mesh {
        positions: data.positions.iter().map(|v| v.as_vec3()).collect(),
        normals: data.normals.iter().map(|v| v.as_vec3()).collect(),
        uvs: if data.uvs.is_empty() {
            vec![glam::Vec2::ZERO; data.positions.len()]
        } else {
            data.uvs.iter().map(|v| v.as_vec2()).collect()
        },
        indices: data.indices,
        tangents,
    }
}

/// Applies `m` to a mesh in place (see [`place_part`]).
pub(super) fn transform_mesh(data: &mut MeshData, tangents: &mut [Vec4], m: &DMat4) {
    if *m == DMat4::IDENTITY {
        return;
    }
    let normal_m = m.inverse().transpose();
    for p in &mut data.positions {
        *p = m.transform_point3(*p);
    }
    for n in &mut data.normals {
        *n = normal_m.transform_vector3(*n).normalize_or_zero();
    }
    let mirror = m.determinant() < 0.0;
    for t in tangents.iter_mut() {
        let v = m
            .transform_vector3(t.truncate().as_dvec3())
            .normalize_or_zero();
        let w = if mirror { -t.w } else { t.w };
        *t = v.as_vec3().extend(w);
    }
    if mirror {
        for t in &mut data.indices {
            t.swap(1, 2);
        }
    }
}
