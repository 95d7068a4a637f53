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
//! triangle ([`PHONG_ALPHA`]), not on the flat facet: a smooth-shaded mesh
//! stands for a curved surface, and displacing its flat facets would bring
//! the facets back once normals are recomputed. Where the vertex normals
//! are the face normal (flat shading, planes) it is the flat triangle.

use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::material::{LengthSpace, Material, Tessellation, TextureLayer, TextureMode};
use crate::sampler::TexCoord2D;
use crate::texture::{Texture, TextureEvalContext};
use glam::{DMat4, DVec3, DVec4, Vec2, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// The view, for screen-space edge lengths.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// `clip_from_world`.
    pub clip_from_world: DMat4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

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

/// A tessellated mesh with, per vertex, the lookup footprint in uv (`duv`)
/// and in world space (`dp`): a disc of the target edge length.
pub(crate) struct Tessellated {
    pub(crate) mesh: Mesh,
    pub(crate) duv: Vec<[Vec2; 2]>,
    pub(crate) dp: Vec<[Vec3; 2]>,
}

/// Edge lengths in the tessellation's unit (pixels or world units).
struct Measure {
    space: LengthSpace,
    clip_from_world: DMat4,
    half_size: [f64; 2],
    /// Pixels per world unit at unit distance (perspective); 0 for an
    /// orthographic view.
    focal: f64,
    /// The centre of projection, if the view is a perspective one.
    eye: Option<DVec3>,
}

impl Measure {
    fn new(tess: &Tessellation, view: &View) -> Result<Measure> {
        let m = view.clip_from_world;
        if tess.space == LengthSpace::Screen {
            if view.width == 0 || view.height == 0 {
                return Err(Error::Parameter(format!(
                    "displacement in screen space needs an image size, got {}x{}",
                    view.width, view.height
                )));
            }
            if !m.is_finite() || m.determinant() == 0.0 {
                return Err(Error::Parameter(
                    "displacement in screen space needs an invertible, finite clip_from_world"
                        .into(),
                ));
            }
        }
        let half_size = [view.width as f64 / 2.0, view.height as f64 / 2.0];
        let row = |r: usize| m.row(r).truncate().length();
        let focal = if row(3) > 0.0 {
            (row(0) * half_size[0]).max(row(1) * half_size[1]) / row(3)
        } else {
            0.0
        };
        // The eye is the point with clip (0, 0, *, 0).
        let h = m.inverse() * DVec4::Z;
        let eye = (focal > 0.0 && h.w.abs() > 1e-300)
            .then(|| h.truncate() / h.w)
            .filter(|e| e.is_finite());
        Ok(Measure {
            space: tess.space,
            clip_from_world: m,
            half_size,
            focal,
            eye,
        })
    }

    /// Tessellation units (pixels or 1) per world unit at `p`, for the
    /// footprint: in screen space the view's scale at `p`'s depth
    /// (`focal / depth`), or at its distance from the eye when it is
    /// behind.
    fn px_per_unit(&self, p: Vec3) -> f64 {
        if self.space == LengthSpace::World {
            return 1.0;
        }
        let p = p.as_dvec3();
        let m = self.clip_from_world;
        let c = m * p.extend(1.0);
        let row = |r: usize| m.row(r).truncate().length();
        let numer = (row(0) * self.half_size[0]).max(row(1) * self.half_size[1]);
        if c.w > 0.0 {
            numer / c.w
        } else {
            match self.eye {
                Some(eye) => self.focal / (p - eye).length(),
                None => f64::INFINITY,
            }
        }
    }

    /// The length of edge `a`-`b`. In screen space: in pixels, when both
    /// ends are in front of the eye, the largest rate of the projected
    /// point along the edge (the length on screen if the whole edge were
    /// as stretched as its nearest end), at most twice the
    /// bound `focal · |b − a| / max(d, |b − a|)` (d = the eye's distance to
    /// the edge), and that bound alone when an end is behind the eye, so
    /// edges near or behind the eye stay finite.
    fn length(&self, a: Vec3, b: Vec3) -> f64 {
        let (a, b) = (a.as_dvec3(), b.as_dvec3());
        let world = (b - a).length();
        if self.space == LengthSpace::World {
            return world;
        }
        let ca = self.clip_from_world * a.extend(1.0);
        let cb = self.clip_from_world * b.extend(1.0);
        let bound = self.eye.map(|eye| {
            let d = b - a;
            let t = if world > 0.0 {
                ((eye - a).dot(d) / d.dot(d)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist = (a + t * d - eye).length();
            self.focal * world / dist.max(world).max(f64::MIN_POSITIVE)
        });
        if ca.w > 0.0 && cb.w > 0.0 {
            // Perspective stretches the segments unevenly: count them by the
            // largest rate |d px / dt| along the edge, which is at an end.
            let dc = self.clip_from_world * (b - a).extend(0.0);
            let rate = |c: DVec4| {
                let d =
                    (dc.truncate().truncate() * c.w - c.truncate().truncate() * dc.w) / (c.w * c.w);
                (d * glam::DVec2::from(self.half_size)).length()
            };
            let projected = rate(ca).max(rate(cb));
            match bound {
                Some(b) => projected.min(2.0 * b),
                None => projected,
            }
        } else {
            bound.unwrap_or(0.0)
        }
    }
}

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

/// Triangles and interior vertices generated for edge factors `f`.
fn counts(f: [u32; 3]) -> (u64, u64) {
    let n = f.iter().copied().max().unwrap_or(1) as u64;
    let sum: u64 = f.iter().map(|&x| x as u64).sum();
    match n {
        0 | 1 => (1, 0),
        2 => (sum, 1),
        _ => {
            let m = n - 3;
            (m * m + sum + 3 * m, (m + 1) * (m + 2) / 2)
        }
    }
}

/// Splits every triangle of `mesh` so that no edge is longer than
/// `tess.edge_length` (in pixels of `view` or world units), crack-free
/// (see the module docs).
pub(crate) fn tessellate(mesh: &Mesh, tess: &Tessellation, view: &View) -> Result<Tessellated> {
    let nv = mesh.positions.len();
    if !(tess.edge_length.is_finite() && tess.edge_length > 0.0) {
        return Err(Error::Parameter(format!(
            "tessellation.edge_length = {}: expected a positive length",
            tess.edge_length
        )));
    }
    if mesh.normals.len() != nv || (!mesh.uvs.is_empty() && mesh.uvs.len() != nv) {
        return Err(Error::Parameter(format!(
            "mesh with {nv} positions, {} normals and {} uvs: expected one of each per vertex",
            mesh.normals.len(),
            mesh.uvs.len()
        )));
    }
    if let Some((t, _)) = mesh
        .indices
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= nv))
    {
        return Err(Error::Parameter(format!(
            "mesh triangle {t} uses a vertex beyond the {nv} vertices"
        )));
    }
    if !mesh.positions.iter().all(|p| p.is_finite())
        || !mesh.normals.iter().all(|p| p.is_finite())
        || !mesh.uvs.iter().all(|p| p.is_finite())
    {
        return Err(Error::Parameter(
            "mesh holds NaN or infinite numbers".into(),
        ));
    }
    let uv = |i: u32| mesh.uvs.get(i as usize).copied().unwrap_or(Vec2::ZERO);
    let measure = Measure::new(tess, view)?;
    let target = tess.edge_length as f64;
    let cap = tess.max_triangles as u64;
    let unit = match tess.space {
        LengthSpace::Screen => "px",
        LengthSpace::World => "world units",
    };
    let too_many = |count: String| {
        Error::Limits(format!(
            "displacement tessellation to edge_length = {} {unit} would generate {count} triangles, \
             over tessellation.max_triangles = {}: raise tessellation.edge_length or \
             tessellation.max_triangles",
            tess.edge_length, tess.max_triangles
        ))
    };

    // Edges: canonical (lo, hi), segment count, first vertex.
    let mut edge_ids: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edges: Vec<(u32, u32, u32)> = Vec::new();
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
    if edges.iter().any(|e| e.2 == u32::MAX) {
        return Err(too_many(format!("more than {cap}")));
    }

    // Count first: triangles, edge and interior vertices.
    let mut total_tris: u64 = 0;
    let mut tri_base = Vec::with_capacity(mesh.indices.len());
    let mut edge_base = Vec::with_capacity(edges.len());
    let mut next = nv as u64;
    for &(_, _, n) in &edges {
        edge_base.push(next);
        next += n as u64 - 1;
    }
    for ids in &tri_edges {
        let f = ids.map(|e| edges[e as usize].2);
        let (tris, verts) = counts(f);
        total_tris = total_tris.saturating_add(tris);
        tri_base.push(next);
        next = next.saturating_add(verts);
        if total_tris > cap {
            return Err(too_many(format!("more than {cap}")));
        }
    }
    if next > u32::MAX as u64 {
        return Err(too_many(format!("{total_tris}")));
    }
    let total_verts = next as usize;

    // Vertices: the originals, then edge points, then interior points.
    let mut positions = Vec::with_capacity(total_verts);
    let mut normals = Vec::with_capacity(total_verts);
    let mut uvs = Vec::with_capacity(total_verts);
    // Texture units per world unit, an attribute interpolated like the
    // others: sqrt(Σ uv area / Σ area) over the vertex's triangles.
    let mut density = Vec::with_capacity(total_verts);
    positions.extend_from_slice(&mesh.positions);
    normals.extend_from_slice(&mesh.normals);
    uvs.extend((0..nv as u32).map(uv));
    let mut areas = vec![(0.0f64, 0.0f64); nv];
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
        let [ua, ub, uc] = t.map(|i| uv(i).as_dvec2());
        let area = (b - a).cross(c - a).length();
        let uv_area = (ub - ua).perp_dot(uc - ua).abs();
        for &i in t {
            areas[i as usize].0 += uv_area;
            areas[i as usize].1 += area;
        }
    }
    density.extend(areas.iter().map(|&(uv_area, area)| {
        let d = (uv_area / area).sqrt();
        if d.is_finite() {
            d as f32
        } else {
            0.0
        }
    }));
    for &(lo, hi, n) in &edges {
        let (l, h) = (lo as usize, hi as usize);
        let (pl, ph) = (mesh.positions[l], mesh.positions[h]);
        let (nl, nh) = (mesh.normals[l], mesh.normals[h]);
        let (ul, uh) = (uv(lo), uv(hi));
        let (dl, dh) = (density[l], density[h]);
        for s in 1..n {
            let t = s as f32 / n as f32;
            positions.push(phong(&[(pl, nl, 1.0 - t), (ph, nh, t)]));
            uvs.push(ul + (uh - ul) * t);
            let nn = (nl + (nh - nl) * t).normalize_or(nl);
            normals.push(nn);
            density.push(dl + (dh - dl) * t);
        }
    }

    let mut indices: Vec<[u32; 3]> = Vec::with_capacity(total_tris as usize);
    for (ti, t) in mesh.indices.iter().enumerate() {
        let f = tri_edges[ti].map(|e| edges[e as usize].2);
        let big_n = f.iter().copied().max().unwrap_or(1);
        if big_n == 1 {
            indices.push(*t);
            continue;
        }
        let corner_p = t.map(|i| mesh.positions[i as usize]);
        let corner_n = t.map(|i| mesh.normals[i as usize]);
        let corner_uv = t.map(uv);
        let corner_d = t.map(|i| density[i as usize]);
        let interp = |w: [f32; 3]| {
            (
                phong(&[
                    (corner_p[0], corner_n[0], w[0]),
                    (corner_p[1], corner_n[1], w[1]),
                    (corner_p[2], corner_n[2], w[2]),
                ]),
                (corner_n[0] * w[0] + corner_n[1] * w[1] + corner_n[2] * w[2])
                    .normalize_or(corner_n[0]),
                corner_uv[0] * w[0] + corner_uv[1] * w[1] + corner_uv[2] * w[2],
                corner_d[0] * w[0] + corner_d[1] * w[1] + corner_d[2] * w[2],
            )
        };
        let inv = 1.0 / big_n as f32;
        // Interior points.
        let base = tri_base[ti] as u32;
        let m = big_n.saturating_sub(3);
        let mut push = |w: [f32; 3]| {
            let (p, n, u, d) = interp(w);
            positions.push(p);
            normals.push(n);
            uvs.push(u);
            density.push(d);
        };
        if big_n == 2 {
            push([1.0 / 3.0; 3]);
        } else {
            for k in 0..=m {
                for j in 0..=(m - k) {
                    let i = m - j - k;
                    push([
                        (1 + i) as f32 * inv,
                        (1 + j) as f32 * inv,
                        (1 + k) as f32 * inv,
                    ]);
                }
            }
        }
        // Inner grid point (j, k) of level m, i = m - j - k.
        let inner = |j: u32, k: u32| base + grid_index(m, j, k);
        for k in 0..m {
            for j in 0..(m - k) {
                indices.push([inner(j, k), inner(j + 1, k), inner(j, k + 1)]);
                if j + 1 < m - k {
                    indices.push([inner(j + 1, k), inner(j + 1, k + 1), inner(j, k + 1)]);
                }
            }
        }
        // The ring: zip each outer edge to its inner edge.
        for e in 0..3usize {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let eid = tri_edges[ti][e] as usize;
            let (lo, _, n) = edges[eid];
            let outer = |s: u32| -> u32 {
                if s == 0 {
                    a
                } else if s == n {
                    b
                } else {
                    let k = if a == lo { s - 1 } else { n - s - 1 };
                    (edge_base[eid] + k as u64) as u32
                }
            };
            // Inner edge r = 0..=mi, from the corner near a to the one near b.
            let mi = if big_n == 2 { 0 } else { m };
            let inner_e = |r: u32| -> u32 {
                if big_n == 2 {
                    return base;
                }
                let (j, k) = match e {
                    0 => (r, 0),     // (m - r, r, 0)
                    1 => (m - r, r), // (0, m - r, r)
                    _ => (0, m - r), // (r, 0, m - r)
                };
                inner(j, k)
            };
            // Inner points' positions projected on the outer edge, as a
            // fraction of it: w_b + w_c c, with c the projection of the
            // third corner.
            let c = {
                let (pa, pb) = (corner_p[e].as_dvec3(), corner_p[(e + 1) % 3].as_dvec3());
                let pc = corner_p[(e + 2) % 3].as_dvec3();
                let ab = pb - pa;
                let c = (pc - pa).dot(ab) / ab.dot(ab);
                if c.is_finite() {
                    c
                } else {
                    0.5
                }
            };
            let tau = |r: u32| -> f64 {
                if big_n == 2 {
                    (1.0 + c) / 3.0
                } else {
                    ((1 + r) as f64 + c) / big_n as f64
                }
            };
            let (mut s, mut r) = (0u32, 0u32);
            while s < n || r < mi {
                let advance_outer = if r == mi {
                    true
                } else if s == n {
                    false
                } else {
                    // The smaller next midpoint along the edge goes first.
                    let o = (s as f64 + 0.5) / n as f64;
                    let i = (tau(r) + tau(r + 1)) / 2.0;
                    o <= i
                };
                if advance_outer {
                    indices.push([outer(s), outer(s + 1), inner_e(r)]);
                    s += 1;
                } else {
                    indices.push([outer(s), inner_e(r + 1), inner_e(r)]);
                    r += 1;
                }
            }
        }
    }
    debug_assert_eq!(indices.len() as u64, total_tris);
    debug_assert_eq!(positions.len(), total_verts);
    debug_assert_eq!(density.len(), total_verts);

    // Footprints: an isotropic disc of the target length, a function of
    // the position (and of the interpolated uv density) only, so that
    // lookups are filtered alike on both sides of every original edge.
    let (duv, dp): (Vec<[Vec2; 2]>, Vec<[Vec3; 2]>) = (0..total_verts)
        .into_par_iter()
        .map(|v| {
            let r_p = (target / measure.px_per_unit(positions[v])) as f32;
            let r_p = if r_p.is_finite() { r_p } else { 0.0 };
            let r_uv = density[v] * r_p;
            let (t, b) = tangent_pair(normals[v]);
            (
                [Vec2::new(r_uv, 0.0), Vec2::new(0.0, r_uv)],
                [t * r_p, b * r_p],
            )
        })
        .unzip();
    Ok(Tessellated {
        mesh: Mesh {
            positions,
            normals,
            uvs,
            indices,
            tangents: Vec::new(),
        },
        duv,
        dp,
    })
}

/// Shape factor of Phong tessellation (Boubekeur and Alexa's 3/4).
pub const PHONG_ALPHA: f32 = 0.75;

/// Phong tessellation (Boubekeur and Alexa 2008) of the point with
/// barycentric weights `w_i` on the corners `(p_i, n_i, w_i)`: with the
/// linear point `p = Σ w_i p_i` and its projections
/// `π_i(p) = p − ((p − p_i) · n_i) n_i` on the corners' tangent planes,
/// `p* = (1 − α) p + α Σ w_i π_i(p)`. Where the normals are the face's
/// normal it is the flat triangle; on an edge it depends on the edge's
/// two ends only (the third weight is 0), so it is crack-free too.
fn phong(corners: &[(Vec3, Vec3, f32)]) -> Vec3 {
    let p: Vec3 = corners.iter().map(|&(q, _, w)| q * w).sum();
    let projected: Vec3 = corners
        .iter()
        .map(|&(q, n, w)| (p - (p - q).dot(n) * n) * w)
        .sum();
    p + PHONG_ALPHA * (projected - p)
}

/// Index of grid point `(j, k)` (with `i = m − j − k`) in rows of
/// decreasing length: row `k` holds `m − k + 1` points.
fn grid_index(m: u32, j: u32, k: u32) -> u32 {
    // Σ_{q<k} (m − q + 1) = k (m + 1) − k (k − 1) / 2.
    k * (m + 1) - k * (k.max(1) - 1) / 2 + j
}

/// An orthonormal pair around the unit normal `n` (Duff et al. 2017).
fn tangent_pair(n: Vec3) -> (Vec3, Vec3) {
    let n = n.normalize_or(Vec3::Z);
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Smooth normals of the displaced mesh: the area-weighted face normals
/// summed per vertex, where vertices that had the same position and
/// (nearly) the same normal before displacement count as one (uv seams
/// stay smooth, hard edges stay hard). A vertex whose sum is zero keeps its
/// interpolated normal.
fn recompute_normals(mesh: &Mesh, base_positions: &[Vec3]) -> Vec<Vec3> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ColorSpace;
    use crate::geometry::{icosphere, plane};
    use crate::image::{Image, SampleFormat};
    use crate::material::{Channel, TextureLayer};
    use crate::math::{look_at, perspective, Transform};
    use crate::mipmap::{MipOptions, MipPyramid};
    use crate::procedural::Procedural;
    use crate::sampler::Sampler;
    use glam::{DVec2, DVec3};
    use std::collections::HashMap;
    use std::sync::Arc;

    /// A 1x1 image texture of value `v` (red channel).
    fn constant(v: f32) -> Texture {
        let img = Image::from_fn(1, 1, 1, SampleFormat::F32, ColorSpace::Linear, |_, _| {
            [v; 4]
        })
        .unwrap();
        Texture::Image {
            pyramid: Arc::new(MipPyramid::build(img, &MipOptions::default()).unwrap()),
            sampler: Sampler::default(),
        }
    }

    fn material(factor: f32, midlevel: f32, tess: Tessellation) -> Material {
        let mut layer = TextureLayer::new(0, TextureMode::Displacement);
        layer.factor = factor;
        layer.midlevel = midlevel;
        layer.channel = Channel::R;
        Material {
            layers: vec![layer],
            tessellation: tess,
            ..Material::default()
        }
    }

    fn world(edge_length: f32) -> Tessellation {
        Tessellation {
            edge_length,
            space: LengthSpace::World,
            max_triangles: 1_000_000,
        }
    }

    fn no_view() -> View {
        View {
            clip_from_world: DMat4::IDENTITY,
            width: 0,
            height: 0,
        }
    }

    fn camera_view(eye: DVec3, target: DVec3, w: u32, h: u32) -> View {
        View {
            clip_from_world: perspective(45.0, w as f64 / h as f64, 0.1, 100.0)
                * look_at(eye, target, DVec3::Y),
            width: w,
            height: h,
        }
    }

    /// Undirected edge -> number of triangles using it, and whether every
    /// edge is used once in each direction.
    fn edge_use(m: &Mesh) -> (HashMap<(u32, u32), u32>, bool) {
        let mut count = HashMap::new();
        let mut directed = HashMap::new();
        for t in &m.indices {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                *directed.entry((a, b)).or_insert(0u32) += 1;
            }
        }
        let oriented = directed
            .iter()
            .all(|(&(a, b), &c)| c == 1 && directed.get(&(b, a)) == Some(&1));
        (count, oriented)
    }

    #[test]
    fn counts_match_the_generated_triangles() {
        // One triangle, every combination of edge factors up to 6.
        let m = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            indices: vec![[0, 1, 2]],
            tangents: vec![],
        };
        assert_eq!(counts([1, 1, 1]), (1, 0));
        assert_eq!(counts([4, 4, 4]), (16, 3));
        assert_eq!(counts([2, 1, 1]), (4, 1));
        // Vary the edge lengths so that the factors differ, and check the
        // triangle count, the area and the orientation.
        for sx in 1..=6 {
            for sy in 1..=6 {
                let mut m = m.clone();
                m.positions = vec![Vec3::ZERO, Vec3::X * sx as f32, Vec3::Y * sy as f32];
                let t = tessellate(&m, &world(1.0), &no_view()).unwrap();
                let hyp = ((sx * sx + sy * sy) as f32).sqrt().ceil() as u32;
                assert_eq!(
                    t.mesh.indices.len() as u64,
                    counts([sx, hyp, sy]).0,
                    "{sx} x {sy}"
                );
                let mut area = 0.0;
                for tri in &t.mesh.indices {
                    let [a, b, c] = tri.map(|i| t.mesh.positions[i as usize]);
                    let z = (b - a).cross(c - a).z;
                    assert!(z > 0.0, "{sx} x {sy}: triangle {tri:?} inverted or flat");
                    area += z as f64 / 2.0;
                }
                let expected = (sx * sy) as f64 / 2.0;
                assert!(
                    (area - expected).abs() < 1e-4 * expected,
                    "{sx} x {sy}: area {area}"
                );
                // The boundary: each outer edge has exactly its factor of segments.
                let (use_, _) = edge_use(&t.mesh);
                let boundary = use_.values().filter(|&&c| c == 1).count() as u32;
                assert_eq!(boundary, sx + sy + hyp);
                assert!(use_.values().all(|&c| c <= 2));
            }
        }
    }

    #[test]
    fn constant_height_moves_a_plane_by_h_along_n() {
        // h = factor (t - midlevel) = 2 (0.75 - 0.25) = 1.
        let tex = [constant(0.75)];
        let mat = material(2.0, 0.25, world(0.3));
        let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
        let out = displace(&flat, &mat, &tex, &no_view()).unwrap();
        assert!(out.triangle_count() > 50, "{}", out.triangle_count());
        for (p, n) in out.positions.iter().zip(&out.normals) {
            assert!((p.y - 1.0).abs() < 1e-6, "{p:?}");
            assert!(p.x.abs() <= 1.0 && p.z.abs() <= 1.0);
            assert!((*n - Vec3::Y).length() < 1e-6, "{n:?}");
        }
        // A tilted plane: every vertex is at distance h from the original plane.
        let t = Transform {
            rotate_deg: DVec3::new(30.0, 10.0, 50.0),
            translate: DVec3::new(1.0, 2.0, 3.0),
            ..Transform::default()
        };
        let tilted = plane(DVec2::splat(2.0), DVec2::ONE).place(&t);
        let n0 = tilted.normals[0];
        let p0 = tilted.positions[0];
        let out = displace(&tilted, &mat, &tex, &no_view()).unwrap();
        for (p, n) in out.positions.iter().zip(&out.normals) {
            assert!(((*p - p0).dot(n0) - 1.0).abs() < 1e-5, "{p:?}");
            assert!(n.dot(n0) > 1.0 - 1e-5);
        }
    }

    #[test]
    fn zero_displacement_stays_on_the_original_surface() {
        // Flat faces (each face its own vertices, normals = face normals):
        // Phong tessellation is the flat triangle, so an octahedron
        // tessellated 100-fold and displaced by 0.5 - 0.5 = 0 stays on
        // |x| + |y| + |z| = 1.
        let mut flat = Mesh::default();
        for sx in [-1.0f32, 1.0] {
            for sy in [-1.0f32, 1.0] {
                for sz in [-1.0f32, 1.0] {
                    let (a, b, c) = (Vec3::X * sx, Vec3::Y * sy, Vec3::Z * sz);
                    let n = Vec3::new(sx, sy, sz).normalize();
                    let base = flat.positions.len() as u32;
                    let ccw = (b - a).cross(c - a).dot(n) > 0.0;
                    flat.positions.extend([a, b, c]);
                    flat.normals.extend([n; 3]);
                    flat.uvs.extend([Vec2::ZERO; 3]);
                    flat.indices.push(if ccw {
                        [base, base + 1, base + 2]
                    } else {
                        [base, base + 2, base + 1]
                    });
                }
            }
        }
        let zero = material(3.0, 0.5, world(0.1));
        let out = displace(&flat, &zero, &[constant(0.5)], &no_view()).unwrap();
        assert!(out.triangle_count() > 8 * 100);
        for p in &out.positions {
            assert!((p.abs().element_sum() - 1.0).abs() < 1e-6, "{p:?}");
        }
        // Smooth normals (shared vertices): the Phong surface through the
        // vertices, much closer to the sphere the normals describe than the
        // flat facets, and still closed.
        let sphere = icosphere(DVec3::ZERO, 1.0, 1).place(&Transform::default());
        let flat_dev = sphere
            .indices
            .iter()
            .map(|t| {
                1.0 - (t.map(|i| sphere.positions[i as usize]).iter().sum::<Vec3>() / 3.0).length()
            })
            .fold(0.0f32, f32::max);
        let out = displace(&sphere, &zero, &[constant(0.5)], &no_view()).unwrap();
        assert_eq!(
            &out.positions[..sphere.positions.len()],
            &sphere.positions[..]
        );
        let dev = out
            .positions
            .iter()
            .map(|p| (p.length() - 1.0).abs())
            .fold(0.0f32, f32::max);
        assert!(
            flat_dev > 0.05 && dev < 0.5 * flat_dev,
            "Phong {dev}, flat {flat_dev}"
        );
        let (use_, oriented) = edge_use(&out);
        assert!(oriented && use_.values().all(|&c| c == 2));
    }

    #[test]
    fn a_displaced_closed_sphere_stays_watertight() {
        let sphere = icosphere(DVec3::ZERO, 1.0, 2).place(&Transform::default());
        for t in &sphere.indices {
            let [a, b, c] = t.map(|i| sphere.positions[i as usize]);
            assert!(
                (b - a).cross(c - a).dot(a + b + c) > 0.0,
                "icosphere faces outwards"
            );
        }
        let (use_, oriented) = edge_use(&sphere);
        assert!(oriented && use_.values().all(|&c| c == 2));
        // Solid noise: a height that depends on the position only.
        let noise =
            Procedural::from_settings("noise", &[("space", "solid"), ("scale", "3")]).unwrap();
        let mut mat = material(
            0.3,
            0.5,
            Tessellation {
                edge_length: 6.0,
                space: LengthSpace::Screen,
                max_triangles: 2_000_000,
            },
        );
        mat.layers[0].channel = Channel::Luminance;
        // Seen from close by: the front edges get many more segments than
        // the back ones, so neighbouring triangles are split differently.
        let view = camera_view(DVec3::new(0.3, 0.4, 2.2), DVec3::ZERO, 320, 240);
        let t = tessellate(&sphere, &mat.tessellation, &view).unwrap();
        let sizes: std::collections::BTreeSet<usize> = {
            let measure = Measure::new(&mat.tessellation, &view).unwrap();
            sphere
                .indices
                .iter()
                .flat_map(|t| (0..3).map(move |e| (t[e], t[(e + 1) % 3])))
                .map(|(a, b)| {
                    let l =
                        measure.length(sphere.positions[a as usize], sphere.positions[b as usize]);
                    (l / 6.0).ceil() as usize
                })
                .collect()
        };
        assert!(sizes.len() > 5, "edge factors vary: {sizes:?}");
        assert!(t.mesh.triangle_count() > 20 * sphere.triangle_count());
        let out = displace(&sphere, &mat, &[Texture::Procedural(noise)], &view).unwrap();
        let (use_, oriented) = edge_use(&out);
        assert!(
            use_.values().all(|&c| c == 2),
            "{} edges not shared by two triangles",
            use_.values().filter(|&&c| c != 2).count()
        );
        assert!(oriented, "consistently oriented");
        // Displaced indeed: radii vary by a good fraction of the factor.
        let radii: Vec<f32> = out.positions.iter().map(|p| p.length()).collect();
        let (lo, hi) = radii
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &r| (a.min(r), b.max(r)));
        assert!(hi - lo > 0.05, "radii {lo}..{hi}");
        assert!(out.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
        // The recomputed normals point outwards overall.
        let outward = out
            .positions
            .iter()
            .zip(&out.normals)
            .filter(|(p, n)| p.dot(**n) > 0.0)
            .count();
        assert!(outward as f64 > 0.95 * out.positions.len() as f64);
    }

    #[test]
    fn recomputed_normals_follow_the_displaced_surface() {
        // A plane displaced by a ramp h = u (0..1 over x in -1..1): the
        // surface y = (x + 1)/2 has normal (-1/2, 1, 0)/|.|.
        let ramp = Image::from_fn(256, 1, 1, SampleFormat::F32, ColorSpace::Linear, |x, _| {
            [(x as f32 + 0.5) / 256.0; 4]
        })
        .unwrap();
        let tex = Texture::Image {
            pyramid: Arc::new(MipPyramid::build(ramp, &MipOptions::default()).unwrap()),
            sampler: Sampler::new(crate::sampler::Filter::Bilinear)
                .with_wrap(crate::sampler::Wrap::ClampToEdge),
        };
        let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
        let out = displace(&flat, &material(1.0, 0.0, world(0.25)), &[tex], &no_view()).unwrap();
        let expected = Vec3::new(-0.5, 1.0, 0.0).normalize();
        let mut checked = 0;
        for (p, n) in out.positions.iter().zip(&out.normals) {
            // Away from the clamped texels at the ends.
            if p.x.abs() < 0.9 {
                assert!((p.y - (p.x + 1.0) / 2.0).abs() < 1e-3, "{p:?}");
                assert!(n.dot(expected) > 0.9999, "{n:?}");
                checked += 1;
            }
        }
        assert!(checked > 30);
    }

    #[test]
    fn screen_space_edges_are_no_longer_than_the_target() {
        let flat = plane(DVec2::splat(4.0), DVec2::ONE).place(&Transform::default());
        // Looking down at the plane, slightly tilted.
        let view = camera_view(DVec3::new(0.0, 5.0, 1.5), DVec3::ZERO, 400, 300);
        let tess = Tessellation {
            edge_length: 8.0,
            space: LengthSpace::Screen,
            max_triangles: 1_000_000,
        };
        let t = tessellate(&flat, &tess, &view).unwrap();
        // Pixel distance of the two projected ends (independent of Measure).
        let projected = |a: Vec3, b: Vec3| {
            let px = |p: Vec3| {
                let c = view.clip_from_world * p.as_dvec3().extend(1.0);
                assert!(c.w > 0.0);
                glam::DVec2::new(c.x / c.w * 200.0, c.y / c.w * 150.0)
            };
            (px(b) - px(a)).length()
        };
        let before = projected(flat.positions[0], flat.positions[2]);
        assert!(before > 20.0 * 8.0, "{before}");
        let mut max_outer: f64 = 0.0;
        let mut longest: f64 = 0.0;
        let mut sum = 0.0;
        let mut n = 0;
        for tri in &t.mesh.indices {
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                let (pa, pb) = (t.mesh.positions[a as usize], t.mesh.positions[b as usize]);
                let l = projected(pa, pb);
                longest = longest.max(l);
                // On the plane's border (|x| or |z| = 2 at both ends).
                let on =
                    |f: fn(Vec3) -> f32| f(pa).abs() == 2.0 && f(pb).abs() == 2.0 && f(pa) == f(pb);
                if on(|p| p.x) || on(|p| p.z) {
                    max_outer = max_outer.max(l);
                }
                sum += l;
                n += 1;
            }
        }
        // Outer segments are within the target by construction; grid and
        // ring edges a little longer: the diagonal from an acute corner to
        // the inner triangle's corner is |e1 + e2| / N, up to ~1.6 x the
        // target on this plane's halves (45° corners).
        assert!(
            max_outer <= 8.0 + 1e-6,
            "longest boundary segment {max_outer} px"
        );
        assert!(longest <= 1.6 * 8.0, "longest edge {longest} px");
        assert!(
            sum / n as f64 > 3.0,
            "not over-tessellated: mean {}",
            sum / n as f64
        );
    }

    #[test]
    fn edges_behind_the_camera_stay_bounded() {
        // A big plane under the eye, half of it behind the camera.
        let flat = plane(DVec2::splat(40.0), DVec2::ONE).place(&Transform {
            translate: DVec3::new(0.0, -1.0, 0.0),
            ..Transform::default()
        });
        let view = camera_view(
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, -0.2, -1.0),
            320,
            240,
        );
        let tess = Tessellation {
            edge_length: 4.0,
            space: LengthSpace::Screen,
            max_triangles: 4_000_000,
        };
        let t = tessellate(&flat, &tess, &view).unwrap();
        assert!(t.mesh.triangle_count() > 100);
        assert!(t.mesh.positions.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn the_triangle_cap_says_what_to_change() {
        let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
        let mut tess = world(0.01); // 200 segments per side: ~80 000 triangles.
        tess.max_triangles = 10_000;
        let err = displace(
            &flat,
            &material(1.0, 0.0, tess),
            &[constant(0.0)],
            &no_view(),
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Limits(_)), "{msg}");
        assert!(
            msg.contains("edge_length") && msg.contains("max_triangles"),
            "{msg}"
        );
        // An absurd length: refused, not allocated.
        let tess = world(1e-30);
        let err = displace(
            &flat,
            &material(1.0, 0.0, tess),
            &[constant(0.0)],
            &no_view(),
        )
        .unwrap_err();
        assert!(matches!(err, Error::Limits(_)), "{err}");
        // Invalid settings.
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let err = displace(
                &flat,
                &material(1.0, 0.0, world(bad)),
                &[constant(0.0)],
                &no_view(),
            )
            .unwrap_err();
            assert!(matches!(err, Error::Parameter(_)), "{bad}: {err}");
        }
        let err = displace(&flat, &material(1.0, 0.0, world(0.5)), &[], &no_view()).unwrap_err();
        assert!(err.to_string().contains("texture 0"), "{err}");
        let screen = Tessellation::default();
        let err = displace(
            &flat,
            &material(1.0, 0.0, screen),
            &[constant(0.0)],
            &no_view(),
        )
        .unwrap_err();
        assert!(matches!(err, Error::Parameter(_)), "{err}");
    }

    #[test]
    fn without_displacement_layers_the_mesh_is_unchanged() {
        let flat = plane(DVec2::splat(2.0), DVec2::ONE).place(&Transform::default());
        let out = displace(&flat, &Material::default(), &[], &no_view()).unwrap();
        assert_eq!(out, flat);
    }

    #[test]
    fn output_is_deterministic() {
        let sphere = icosphere(DVec3::ZERO, 1.0, 1).place(&Transform::default());
        let noise = Procedural::from_settings("noise", &[("space", "solid")]).unwrap();
        let tex = [Texture::Procedural(noise)];
        let mat = material(0.2, 0.5, world(0.1));
        let a = displace(&sphere, &mat, &tex, &no_view()).unwrap();
        let b = displace(&sphere, &mat, &tex, &no_view()).unwrap();
        assert_eq!(a, b);
    }
}
