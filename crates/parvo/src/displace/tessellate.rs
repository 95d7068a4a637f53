//! Tessellation to a target edge length, crack-free (see the module docs of
//! `displace`): edge points shared by neighbours, an inner grid and a ring
//! of strips per triangle, new points on the Phong-tessellation surface,
//! and each vertex's lookup footprint.

use super::edges::edge_table;
use super::measure::{Measure, View};
use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::material::{LengthSpace, Tessellation};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// A tessellated mesh with, per vertex, the lookup footprint in uv (`duv`)
/// and in world space (`dp`): a disc of the target edge length.
pub(crate) struct Tessellated {
    pub(crate) mesh: Mesh,
    pub(crate) duv: Vec<[Vec2; 2]>,
    pub(crate) dp: Vec<[Vec3; 2]>,
}

/// Triangles and interior vertices generated for edge factors `f`.
pub(super) fn counts(f: [u32; 3]) -> (u64, u64) {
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

    // Edges: canonical (lo, hi), segment count.
    let (edges, tri_edges) = edge_table(mesh, &measure, target, cap);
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
