//! Mesh primitives: attributes checked against POSITION, indices, triangle
//! strips and fans unrolled, flat normals where the file has none, placed
//! by the node's world transform.

use super::loader::Loader;
use crate::assets::asset::AssetPart;
use crate::assets::place::transform_mesh;
use crate::error::Result;
use crate::geometry::{face_normal, MeshData};
use ::gltf as gl;
use glam::{DMat4, DVec2, DVec3, Vec4};

impl Loader<'_> {
    fn attribute(
        &self,
        prim: &gl::Primitive,
        semantic: gl::Semantic,
        dims: usize,
        count: Option<usize>,
        loc: &str,
    ) -> Result<Option<Vec<f64>>> {
        let name = semantic.to_string();
        let Some(acc) = prim.get(&semantic) else {
            return Ok(None);
        };
        let loc = format!("{loc}.attributes.{name}");
        let (v, d) = self.read_accessor(&acc, &loc)?;
        if d != dims {
            return Err(self.err(&loc, format!("expected {dims} components, found {d}")));
        }
        if let Some(n) = count {
            if v.len() / dims != n {
                return Err(self.err(
                    &loc,
                    format!("{} elements, but POSITION has {n}", v.len() / dims),
                ));
            }
        }
        Ok(Some(v))
    }

    pub(super) fn primitive(
        &mut self,
        prim: &gl::Primitive,
        world: &DMat4,
        name: String,
        loc: &str,
    ) -> Result<Option<AssetPart>> {
        use gl::mesh::Mode;
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            self.warn(format!(
                "{}: {loc}: {mode:?} primitives are skipped (only triangles are rendered)",
                self.path.display()
            ));
            return Ok(None);
        }
        let Some(pos) = self.attribute(prim, gl::Semantic::Positions, 3, None, loc)? else {
            return Err(self.err(loc, "no POSITION attribute"));
        };
        let n = pos.len() / 3;
        let normals = self.attribute(prim, gl::Semantic::Normals, 3, Some(n), loc)?;
        let uvs = self.attribute(prim, gl::Semantic::TexCoords(0), 2, Some(n), loc)?;
        let tangents = self.attribute(prim, gl::Semantic::Tangents, 4, Some(n), loc)?;
        if prim.get(&gl::Semantic::Colors(0)).is_some() {
            self.warn(format!(
                "{}: {loc}: vertex colours (COLOR_0) are ignored",
                self.path.display()
            ));
        }
        let list: Vec<u32> = match prim.indices() {
            Some(acc) => {
                let iloc = format!("{loc}.indices");
                let (v, d) = self.read_accessor(&acc, &iloc)?;
                if d != 1 {
                    return Err(self.err(&iloc, "expected scalar indices"));
                }
                let mut out = Vec::with_capacity(v.len());
                for (k, x) in v.into_iter().enumerate() {
                    if x < 0.0 || x >= n as f64 || x.fract() != 0.0 {
                        return Err(self.err(
                            &iloc,
                            format!("index {k} is {x}, but there are {n} vertices"),
                        ));
                    }
                    out.push(x as u32);
                }
                out
            }
            None => (0..n as u32).collect(),
        };
        let what = match prim.indices() {
            Some(_) => "indices",
            None => "vertices",
        };
        if mode == Mode::Triangles && !list.len().is_multiple_of(3) {
            self.warn(format!(
                "{}: {loc}: TRIANGLES with {} {what}, not a multiple of 3: the last {} are skipped",
                self.path.display(),
                list.len(),
                list.len() % 3
            ));
        }
        if matches!(mode, Mode::TriangleStrip | Mode::TriangleFan) && list.len() < 3 {
            self.warn(format!(
                "{}: {loc}: {mode:?} with {} {what} makes no triangle: skipped",
                self.path.display(),
                list.len()
            ));
        }
        let mut tris: Vec<[u32; 3]> = Vec::new();
        match mode {
            Mode::Triangles => {
                tris.extend(list.chunks_exact(3).map(|t| [t[0], t[1], t[2]]));
            }
            Mode::TriangleStrip => {
                for i in 0..list.len().saturating_sub(2) {
                    // glTF: p_i = (v_i, v_{i+(1+i%2)}, v_{i+(2−i%2)}).
                    let (a, b) = if i % 2 == 0 { (1, 2) } else { (2, 1) };
                    tris.push([list[i], list[i + a], list[i + b]]);
                }
            }
            Mode::TriangleFan => {
                for i in 1..list.len().saturating_sub(1) {
                    tris.push([list[i], list[i + 1], list[0]]);
                }
            }
            _ => unreachable!("lines and points returned above"),
        }
        self.triangles += tris.len();
        self.options.check_triangles(self.path, self.triangles)?;
        let p3 = |k: usize| DVec3::new(pos[3 * k], pos[3 * k + 1], pos[3 * k + 2]);
        let uv = |k: usize| {
            uvs.as_ref()
                .map_or(DVec2::ZERO, |u| DVec2::new(u[2 * k], u[2 * k + 1]))
        };
        let tan = |k: usize| {
            tangents.as_ref().map(|t| {
                let w = if t[4 * k + 3] < 0.0 { -1.0 } else { 1.0 };
                Vec4::new(t[4 * k] as f32, t[4 * k + 1] as f32, t[4 * k + 2] as f32, w)
            })
        };
        let mut mesh = MeshData::default();
        let mut tvec = Vec::new();
        match &normals {
            Some(nr) => {
                mesh.positions = (0..n).map(p3).collect();
                mesh.normals = (0..n)
                    .map(|k| {
                        DVec3::new(nr[3 * k], nr[3 * k + 1], nr[3 * k + 2]).normalize_or_zero()
                    })
                    .collect();
                mesh.uvs = (0..n).map(uv).collect();
                if tangents.is_some() {
                    tvec = (0..n).filter_map(tan).collect();
                }
                mesh.indices = tris;
            }
            None => {
                // glTF: without normals, flat normals.
                for t in &tris {
                    let f = face_normal(p3(t[0] as usize), p3(t[1] as usize), p3(t[2] as usize))
                        .normalize_or_zero();
                    let base = mesh.positions.len() as u32;
                    for &i in t {
                        mesh.positions.push(p3(i as usize));
                        mesh.normals.push(f);
                        mesh.uvs.push(uv(i as usize));
                        if let Some(t) = tan(i as usize) {
                            tvec.push(t);
                        }
                    }
                    mesh.indices.push([base, base + 1, base + 2]);
                }
            }
        }
        transform_mesh(&mut mesh, &mut tvec, world);
        let material = self.material(prim.material())?;
        Ok(Some(AssetPart {
            name,
            mesh,
            tangents: tvec,
            material,
        }))
    }
}
