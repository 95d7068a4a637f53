//! Displacement mapping (the lecture's "Höhenfelder und Offsetflächen"):
//! tessellation to a target edge length, then `f'(u,v) = f(u,v) + g(u,v)
//! n(u,v)`, then normals from the displaced surface. `docs/displacement.md`
//! describes the scheme.
//!
//! # Tessellation
//!
//! Every edge gets its own segment count `n_e = ceil(length / edge_length)`
//! (at least 1), a function of its two endpoints only, so the two
//! triangles that share an edge cut it at the same points. The points are
//! computed once per edge, from its endpoints in a canonical order, and
//! shared by both triangles (same vertex index, same position, uv and
//! normal bit for bit). Inside a triangle with edge factors `(a, b, c)` and
//! `N = max(a, b, c)`:
//!
//! - `N = 1`: the triangle as it is.
//! - `N = 2`: a fan from the centroid to the `a + b + c` boundary points.
//! - `N ≥ 3`: a regular grid of level `m = N − 3` on the inner triangle
//!   with barycentric corners `(N−2, 1, 1)/N, (1, N−2, 1)/N, (1, 1, N−2)/N`
//!   (`m²` triangles; `m = 0` is the centroid), and a ring of three strips
//!   that zip each outer edge (`n_e` segments) to the parallel inner edge
//!   (`m` segments): `m² + a + b + c + 3m` triangles, `N²` when all factors
//!   are equal.
//!
//! As the ring's inner edges are parallel to the outer ones, no strip
//! triangle is ever inverted.
//!
//! New points are placed on the Phong-tessellation surface of the
//! triangle ([`PHONG_ALPHA`](tessellate::PHONG_ALPHA)), not on the flat
//! facet: a smooth-shaded mesh stands for a curved surface, and displacing
//! its flat facets would bring the facets back once normals are recomputed.
//! Where the vertex normals are the face normal (flat shading, planes) it is
//! the flat triangle.
//!
//! The stages, one file each: `measure` (the view, edge lengths in pixels or
//! world units), `edges` (each edge once, with its segment count),
//! `tessellate` (edge points, inner grid, ring, footprints), the
//! displacement itself here, and `normals` (of the displaced surface).

mod edges;
mod measure;
mod normals;
mod tessellate;
#[cfg(test)]
mod tests;

pub use measure::View;

use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::material::{Material, TextureLayer, TextureMode};
use crate::sampler::TexCoord2D;
use crate::texture::{Texture, TextureEvalContext};
use normals::recompute_normals;
use rayon::prelude::*;
use tessellate::tessellate;

/// Tessellates `mesh` (world space) and displaces it by `material`'s
/// displacement layers: every vertex `p` of the tessellated mesh moves to
/// `p + g n` with
/// `g = Σ factor · (channel(texture(uv, footprint)) − midlevel)` over the
/// [`TextureMode::Displacement`] layers, the lookup filtered over a disc
/// of the target edge length (the tessellation's sampling rate), a
/// function of the position only. Normals are then recomputed from the displaced
/// surface (area-weighted, smooth per vertex, also across uv seams where
/// the mesh duplicates a vertex with the same position and normal).
/// Output tangents are empty (to be generated on the displaced surface).
///
/// A material without displacement layers returns the mesh unchanged.
/// Errors: [`Error::Parameter`] for an invalid tessellation, view, layer or
/// mesh; [`Error::Limits`] when the tessellation would exceed
/// `material.tessellation.max_triangles` (counted before anything is
/// allocated).
pub fn displace(
    mesh: &Mesh,
    material: &Material,
    textures: &[Texture],
    view: &View,
) -> Result<Mesh> {
    let layers: Vec<&TextureLayer> = material
        .layers
        .iter()
        .filter(|l| l.mode == TextureMode::Displacement)
        .collect();
    if layers.is_empty() {
        return Ok(mesh.clone());
    }
    for (k, l) in layers.iter().enumerate() {
        if l.texture >= textures.len() {
            return Err(Error::Parameter(format!(
                "displacement layer {k} uses texture {}, but there are {} textures",
                l.texture,
                textures.len()
            )));
        }
        if !l.factor.is_finite() || !l.midlevel.is_finite() {
            return Err(Error::Parameter(format!(
                "displacement layer {k}: factor {} and midlevel {} must be finite",
                l.factor, l.midlevel
            )));
        }
    }
    let t = tessellate(mesh, &material.tessellation, view)?;

    // Displace: f' = f + g n.
    let offsets: Vec<f32> = (0..t.mesh.positions.len())
        .into_par_iter()
        .map(|v| {
            let (d1, d2) = (t.duv[v][0], t.duv[v][1]);
            let uv = t.mesh.uvs[v];
            let coord = TexCoord2D {
                u: uv.x,
                v: uv.y,
                dudx: d1.x,
                dvdx: d1.y,
                dudy: d2.x,
                dvdy: d2.y,
            };
            layers
                .iter()
                .map(|l| {
                    let tex = &textures[l.texture];
                    let ctx = TextureEvalContext {
                        p: t.mesh.positions[v],
                        dpdx: t.dp[v][0],
                        dpdy: t.dp[v][1],
                        n: t.mesh.normals[v],
                        uv: l.uv.apply(coord),
                    };
                    let value = tex.eval(l.sampler.as_ref(), &ctx);
                    let c = l.channel.resolve(l.mode, tex.has_alpha());
                    l.factor * (c.pick(value) - l.midlevel)
                })
                .sum()
        })
        .collect();
    let mut out = t.mesh;
    let base_positions = out.positions.clone();
    for ((p, n), g) in out.positions.iter_mut().zip(&out.normals).zip(&offsets) {
        // A NaN from a texture would poison the mesh: treat it as 0.
        let g = if g.is_finite() { *g } else { 0.0 };
        *p += g * *n;
    }
    out.normals = recompute_normals(&out, &base_positions);
    Ok(out)
}
