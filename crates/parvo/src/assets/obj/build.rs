//! The meshes of the parts: faces triangulated, normals taken from the
//! file or computed (faces join where they share a smoothing group, or,
//! in a file without `s`, where they meet at less than
//! [`AssetOptions::smooth_angle_deg`]), and corners welded into vertices
//! per part.

use super::parse::{ObjFile, NONE};
use super::triangulate::{newell, triangulate};
use crate::assets::asset::AssetOptions;
use crate::error::Result;
use crate::geometry::MeshData;
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::path::Path;

/// Vertices are welded on (position index, uv index, normal bits).
type WeldKey = (u32, u32, [u64; 3]);

/// The mesh of each part of `obj` (read from `path`), in part order.
pub(super) fn build_meshes(
    path: &Path,
    obj: &ObjFile,
    options: &AssetOptions,
) -> Result<Vec<MeshData>> {
    let (positions, uvs, normals) = (&obj.positions[..], &obj.uvs[..], &obj.normals[..]);
    let (faces, any_smoothing) = (&obj.faces[..], obj.any_smoothing);
    let face_normals: Vec<DVec3> = faces
        .iter()
        .map(|f| newell(obj.face_corners(f), positions))
        .collect();
    // Missing normals, and zero ones (`vn 0 0 0`), are computed.
    let needs_normals = faces.iter().any(|f| {
        obj.face_corners(f)
            .iter()
            .any(|c| c.vn == NONE || normals[c.vn as usize].normalize_or_zero() == DVec3::ZERO)
    });
    let mut faces_at: Vec<Vec<u32>> = Vec::new();
    if needs_normals {
        faces_at = vec![Vec::new(); positions.len()];
        for (k, f) in faces.iter().enumerate() {
            for c in obj.face_corners(f) {
                let list = &mut faces_at[c.v as usize];
                if list.last() != Some(&(k as u32)) {
                    list.push(k as u32);
                }
            }
        }
    }
    let cos_limit = options.smooth_angle_deg.to_radians().cos();
    let computed_normal = |k: usize, v: u32| -> DVec3 {
        let f = &faces[k];
        let own = face_normals[k].normalize_or_zero();
        let mut sum = DVec3::ZERO;
        for &g in &faces_at[v as usize] {
            let g = g as usize;
            let other = face_normals[g];
            let joins = if g == k {
                true
            } else if any_smoothing {
                f.smoothing != 0 && faces[g].smoothing == f.smoothing
            } else {
                other.normalize_or_zero().dot(own) >= cos_limit
            };
            if joins {
                sum += other;
            }
        }
        let n = sum.normalize_or_zero();
        if n == DVec3::ZERO {
            own
        } else {
            n
        }
    };

    let mut meshes: Vec<MeshData> = vec![MeshData::default(); obj.parts.len()];
    let mut welds: Vec<HashMap<WeldKey, u32>> = vec![HashMap::new(); obj.parts.len()];
    let mut triangles = 0usize;
    let mut scratch = Vec::new();
    for (k, f) in faces.iter().enumerate() {
        let cs = obj.face_corners(f);
        triangulate(cs, positions, face_normals[k], &mut scratch);
        triangles += scratch.len();
        options.check_triangles(path, triangles)?;
        let mesh = &mut meshes[f.part];
        let weld = &mut welds[f.part];
        let mut ids = [0u32; 3];
        for tri in &scratch {
            for (slot, &ci) in ids.iter_mut().zip(tri) {
                let c = cs[ci];
                let mut n = if c.vn != NONE {
                    normals[c.vn as usize].normalize_or_zero()
                } else {
                    DVec3::ZERO
                };
                if n == DVec3::ZERO {
                    n = computed_normal(k, c.v);
                }
                let key = (c.v, c.vt, n.to_array().map(f64::to_bits));
                *slot = *weld.entry(key).or_insert_with(|| {
                    mesh.positions.push(positions[c.v as usize]);
                    mesh.normals.push(n);
                    mesh.uvs.push(if c.vt == NONE {
                        DVec2::ZERO
                    } else {
                        uvs[c.vt as usize]
                    });
                    (mesh.positions.len() - 1) as u32
                });
            }
            mesh.indices.push(ids);
        }
    }
    Ok(meshes)
}
