//! Shading: a batch of up to [`SPAN`] samples of one material at a time —
//! perspective-correct interpolation (see [`super::interp`]), the texture
//! lookups of the material plan, normal perturbation, coverage, and the
//! extended Blinn-Phong total per shading mode: per sample (Phong), or from
//! the light sums interpolated from the vertices (Gouraud) or the face
//! (flat).

use super::bump::perturb_normals;
use super::debug::{footprint_color, normal_color, uv_color, DebugView};
use super::frame::{plane_vec, Frame, A_N, A_P, A_U, A_V, L_AMB, L_DIFF, L_SPEC};
use super::interp;
use super::layers::{
    color_product, layer_color, layer_scalar, lookup_layer, modulated, total, whole_uv,
};
use super::plan::MaterialPlan;
use super::planes::TriCache;
use super::projector::projector_tint;
use super::scratch::{run_end, Batch, Scratch};
use crate::sampler::TexCoord2D;
use crate::shading::{light_sums_span, ShadingMode, SpanLighting, SPAN};
use crate::texture::TextureEvalContext;
use glam::{DVec2, Vec3, Vec4};

/// `[0, 1, .., SPAN - 1]` as floats of type `$t` (a conversion from `usize`
/// does not vectorise; a table read does).
macro_rules! lane_table {
    ($t:ty) => {{
        let mut t = [0.0; SPAN];
        let mut k = 0;
        while k < SPAN {
            t[k] = k as $t;
            k += 1;
        }
        t
    }};
}

/// `k as f64` for every lane `k`.
const LANE_F64: [f64; SPAN] = lane_table!(f64);
/// `k as f32` for every lane `k`.
const LANE_F32: [f32; SPAN] = lane_table!(f32);

/// Where [`shade_run`] puts its colours.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum RunDest {
    /// Written to `s.accum` (the first sample position, without fragments).
    Write,
    /// Added to `s.accum` (later sample positions, without fragments).
    Add,
    /// Written to `s.color` (to be composited with fragments).
    Color,
}

/// Shades a run of `len` consecutive opaque samples on one row that share a
/// material (their triangles are `s.ids[at..at + len]`), starting at film
/// position (`x0`, `y`), into `s.accum[at..]` or `s.color[at..]` (`dest`).
#[allow(clippy::too_many_arguments)]
pub(super) fn shade_run(
    frame: &Frame,
    material: u32,
    at: usize,
    x0: f64,
    y: f64,
    len: usize,
    dest: RunDest,
    s: &mut Scratch,
) {
    let len = len.min(SPAN);
    let b = &mut *s.batch;
    b.len = len;
    b.row = true;
    b.ids[..len].copy_from_slice(&s.ids[at..at + len]);
    // `k as f64` from a table: the conversion from usize does not vectorise.
    for k in 0..len {
        b.x[k] = x0 + LANE_F64[k];
    }
    b.y[..len].fill(y);
    shade_batch(frame, material, s);
    let out = &s.batch.out[..len];
    match dest {
        RunDest::Write => {
            for (a, o) in s.accum[at..at + len].iter_mut().zip(out) {
                *a = o.truncate();
            }
        }
        RunDest::Add => {
            for (a, o) in s.accum[at..at + len].iter_mut().zip(out) {
                *a += o.truncate();
            }
        }
        RunDest::Color => {
            for (c, o) in s.color[at..at + len].iter_mut().zip(out) {
                *c = o.truncate();
            }
        }
    }
}

/// Shades the samples of `s.batch` (one material), writing `s.batch.out`.
///
/// On x86-64 CPUs with AVX2 the same code is compiled a second time with
/// AVX2 enabled and chosen at run time; Rust never contracts `a * b + c`
/// into a fused multiply-add, so both give the same bits.
#[inline(never)]
pub(super) fn shade_batch(frame: &Frame, material: u32, s: &mut Scratch) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::avx2() {
            // SAFETY: the CPU supports AVX2 (checked by `cpu::avx2`).
            unsafe { shade_batch_avx2(frame, material, s) };
            return;
        }
    }
    shade_batch_impl(frame, material, s);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn shade_batch_avx2(frame: &Frame, material: u32, s: &mut Scratch) {
    shade_batch_impl(frame, material, s);
}

#[inline(always)]
fn shade_batch_impl(frame: &Frame, material: u32, s: &mut Scratch) {
    let plan = &frame.plans[material as usize];
    let m = &plan.m;
    let fp = frame.footprint;
    let debug = frame.debug;
    let textures = &frame.scene.textures;
    let Scratch {
        batch,
        coords,
        uv_base,
        ctxs,
        tex,
        w: ws,
        light: sl,
        cursors,
        tris,
        ..
    } = s;
    let b = &mut **batch;
    let len = b.len.min(SPAN);

    // Interpolation: 1/w, uv and its derivatives, per sub-run of one triangle
    let needs_uv = plan.needs_uv(debug);
    let mut k0 = 0;
    while k0 < len {
        let id = b.ids[k0];
        let k1 = run_end(&b.ids[..len], k0 + 1, id);
        let tri = tris.get(id);
        let planes = interp::UvPlanes {
            q: &tri.q,
            uv: needs_uv.then_some((&tri.attr[A_U], &tri.attr[A_V])),
            base: tri.uv_base,
        };
        let r = k0..k1;
        interp::interpolate(
            planes,
            fp,
            &b.x[r.clone()],
            &b.y[r.clone()],
            &mut ws[r.clone()],
            &mut coords[r.clone()],
            &mut uv_base[r],
        );
        k0 = k1;
    }
    if plan.needs_context {
        fill_contexts(tris, b, len, fp, ws, coords, uv_base, ctxs);
    }

    // Texture lookups, one batch per layer
    for &li in &plan.sampled {
        let layer = &m.layers[li];
        lookup_layer(
            &textures[layer.texture],
            layer,
            &coords[..len],
            &uv_base[..len],
            &ctxs[..len],
            &mut tex[li][..len],
            cursors,
        );
    }

    let phong = frame.scene.shading == ShadingMode::Phong;
    let lit = !m.unlit && plan.replace.is_none();
    let clamp = frame.clamp_light;

    // Position and normal for per-pixel lighting: per triangle sub-run, a
    // value at its first sample (f64) and an f32 step.
    if phong && (lit || debug == DebugView::Normals) {
        let mut k0 = 0;
        while k0 < len {
            let id = b.ids[k0];
            let k1 = if b.row {
                run_end(&b.ids[..len], k0 + 1, id)
            } else {
                let mut k1 = k0 + 1;
                while k1 < len
                    && b.ids[k1] == id
                    && b.y[k1] == b.y[k0]
                    && b.x[k1] == b.x[k1 - 1] + 1.0
                {
                    k1 += 1;
                }
                k1
            };
            let tri = tris.get(id);
            let (xk, y) = (b.x[k0], b.y[k0]);
            for c in 0..3 {
                let (pp, pn) = (&tri.attr[A_P + c], &tri.attr[A_N + c]);
                let (p0, pa) = (pp.at(xk, y) as f32, pp.a as f32);
                let (n0, na) = (pn.at(xk, y) as f32, pn.a as f32);
                // `(k - k0) as f32` from a table (the conversion does not
                // vectorise).
                let j = &LANE_F32[..k1 - k0];
                let (lp, ln) = (&mut sl.p[c][k0..k1], &mut sl.n[c][k0..k1]);
                for ((o, &w), &j) in lp.iter_mut().zip(&ws[k0..k1]).zip(j) {
                    *o = (p0 + pa * j) * w;
                }
                for (o, &j) in ln.iter_mut().zip(j) {
                    *o = n0 + na * j;
                }
            }
            k0 = k1;
        }
        if !plan.perturb.is_empty() {
            perturb_normals(
                frame, tris, plan, b, len, ws, coords, uv_base, ctxs, tex, sl, cursors,
            );
        }
    }

    // Coverage
    let mut alpha = [1.0f32; SPAN];
    if plan.transparent {
        for k in 0..len {
            let mut a = m.opacity;
            for &li in &plan.alpha {
                a *= layer_scalar(plan, tex, li, k);
            }
            alpha[k] = match plan.cutoff {
                Some(c) => (a >= c) as u32 as f32,
                None => a,
            };
        }
    }

    // The maps' products are plain functions, inlined: as closures they were
    // called out of line per sample and returned through memory.
    let only_diffuse =
        plan.specular.is_empty() && plan.emission.is_empty() && plan.occlusion.is_empty();

    let out = &mut b.out;
    if let Some(r) = plan.replace {
        // Replace: lighting is not evaluated at all.
        if plan.modulate.is_empty() && plan.plain[r] {
            // The texel's colour as it is (`layer_color` of a plain layer).
            for (o, (t, &a)) in out[..len].iter_mut().zip(tex[r][..len].iter().zip(&alpha)) {
                *o = t.truncate().extend(a);
            }
        } else if plan.modulate.is_empty() {
            for k in 0..len {
                out[k] = layer_color(plan, tex, r, k).extend(alpha[k]);
            }
        } else {
            for k in 0..len {
                out[k] = modulated(plan, tex, k, layer_color(plan, tex, r, k)).extend(alpha[k]);
            }
        }
    } else if m.unlit {
        for k in 0..len {
            let td = color_product(plan, tex, &plan.diffuse, k);
            out[k] = modulated(plan, tex, k, m.m_diff * td).extend(alpha[k]);
        }
    } else if phong {
        // Shininess maps and projector lights, then the lights.
        let per_lane_shi = !plan.shininess_maps.is_empty();
        if per_lane_shi {
            for k in 0..len {
                let mut e = m.m_shi;
                for &li in &plan.shininess_maps {
                    e *= layer_scalar(plan, tex, li, k);
                }
                sl.shi[k] = e.max(0.0);
            }
        }
        for (li, l) in frame.lights.iter().enumerate() {
            if let Some(pr) = &l.projector {
                for k in 0..len {
                    let c = &ctxs[k];
                    let t = projector_tint(textures, pr, c.p, c.dpdx, c.dpdy);
                    for ch in 0..3 {
                        sl.tint[li][ch][k] = t[ch];
                    }
                }
            }
        }
        for (li, map) in frame.shadows.iter().enumerate() {
            let (Some(map), Some(l)) = (map, frame.lights.get(li)) else {
                continue;
            };
            for k in 0..len {
                let p = Vec3::new(sl.p[0][k], sl.p[1][k], sl.p[2][k]);
                let n = Vec3::new(sl.n[0][k], sl.n[1][k], sl.n[2][k]).normalize_or_zero();
                let to_light = if l.positional {
                    (l.position - p).normalize_or_zero()
                } else {
                    l.to_light
                };
                sl.vis[li][k] = map.visibility(p, n, to_light);
            }
        }
        light_sums_span(
            &frame.lights,
            frame.a_glob,
            frame.eye,
            (!per_lane_shi).then_some(plan.shininess),
            sl,
            len,
        );
        if only_diffuse && plan.modulate.is_empty() {
            diffuse_total_lanes(plan, tex, sl, &alpha, clamp, len, out);
        } else {
            for k in 0..len {
                let amb = Vec3::new(sl.amb[0][k], sl.amb[1][k], sl.amb[2][k]);
                let diff = Vec3::new(sl.diff[0][k], sl.diff[1][k], sl.diff[2][k]);
                let spec = Vec3::new(sl.spec[0][k], sl.spec[1][k], sl.spec[2][k]);
                let c = clamp_lit(total(plan, tex, k, only_diffuse, amb, diff, spec), clamp);
                out[k] = modulated(plan, tex, k, c).extend(alpha[k]);
            }
        }
    } else {
        // Flat and Gouraud: the light sums interpolated from the vertices.
        let separate = frame.scene.shading != ShadingMode::Gouraud;
        for k in 0..len {
            let lp = tris.lit(b.ids[k]);
            let (x, y, w) = (b.x[k], b.y[k], ws[k]);
            let amb = plane_vec(lp, L_AMB, x, y, w);
            let diff = plane_vec(lp, L_DIFF, x, y, w);
            let spec = plane_vec(lp, L_SPEC, x, y, w);
            let c = if separate {
                total(plan, tex, k, only_diffuse, amb, diff, spec)
            } else {
                m.m_emi + m.m_amb * amb + m.m_diff * diff + m.m_spec * spec
            };
            out[k] = modulated(plan, tex, k, clamp_lit(c, clamp)).extend(alpha[k]);
        }
    }

    if debug != DebugView::Off {
        let debug_layer = plan.debug_layer.map(|li| &m.layers[li]);
        for k in 0..len {
            let c = match debug {
                DebugView::Off => unreachable!("handled above"),
                DebugView::Uv => uv_color(coords[k]),
                DebugView::Normals => normal_color(if phong {
                    Vec3::new(sl.n[0][k], sl.n[1][k], sl.n[2][k])
                } else {
                    let tri = tris.get(b.ids[k]);
                    plane_vec(&tri.attr, A_N, b.x[k], b.y[k], ws[k])
                }),
                DebugView::MipLevel | DebugView::Anisotropy => {
                    footprint_color(textures, debug_layer, debug, coords[k])
                }
            };
            out[k] = c.extend(out[k].w);
        }
    }
}

/// [`total`] with only the diffuse maps and no `modulate` layer, clamped
/// (`clamp_lit`), for every lane at once: the same products and sums in the
/// same order, a colour channel at a time so that they vectorise.
#[inline(always)]
fn diffuse_total_lanes(
    plan: &MaterialPlan,
    tex: &[Vec<Vec4>],
    sl: &SpanLighting,
    alpha: &[f32; SPAN],
    clamp: bool,
    len: usize,
    out: &mut [Vec4],
) {
    let len = len.min(SPAN).min(out.len());
    let m = &plan.m;
    let mut td = [[1.0f32; SPAN]; 3];
    for &li in &plan.diffuse {
        if plan.plain[li] {
            for (k, t) in tex[li][..len].iter().enumerate() {
                for c in 0..3 {
                    td[c][k] *= t[c];
                }
            }
        } else {
            for k in 0..len {
                let t = layer_color(plan, tex, li, k);
                for c in 0..3 {
                    td[c][k] *= t[c];
                }
            }
        }
    }
    let mut rgb = [[0.0f32; SPAN]; 3];
    for c in 0..3 {
        let (emi, amb, diff, spec) = (m.m_emi[c], m.m_amb[c], m.m_diff[c], m.m_spec[c]);
        let (td, a, d, s) = (
            &td[c][..len],
            &sl.amb[c][..len],
            &sl.diff[c][..len],
            &sl.spec[c][..len],
        );
        for (k, o) in rgb[c][..len].iter_mut().enumerate() {
            let v = emi + (amb * td[k]) * a[k] + (diff * td[k]) * d[k] + spec * s[k];
            // `Vec3::clamp` as glam writes it (NaN and -0 to +0).
            *o = if clamp {
                let v = if v > 0.0 { v } else { 0.0 };
                if v < 1.0 {
                    v
                } else {
                    1.0
                }
            } else {
                v
            };
        }
    }
    for (k, o) in out[..len].iter_mut().enumerate() {
        *o = Vec4::new(rgb[0][k], rgb[1][k], rgb[2][k], alpha[k]);
    }
}

/// The lit colour `i_tot` clamped to [0, 1] (NaN to 0) when `clamp`: the
/// lecture's model (SCENES.md: `colour = clamp(i_tot, 0, 1)`) clamps each
/// sample's light, before `modulate` scales it, before transparency
/// composites it and before the box filter averages the samples.
#[inline(always)]
fn clamp_lit(c: Vec3, clamp: bool) -> Vec3 {
    if clamp {
        c.clamp(Vec3::ZERO, Vec3::ONE)
    } else {
        c
    }
}

/// Full evaluation contexts (world position, its derivatives, normal, the
/// whole uv) for procedural textures and projectors, from the same plane
/// equations.
#[allow(clippy::too_many_arguments)]
fn fill_contexts(
    tris: &TriCache,
    b: &Batch,
    len: usize,
    fp: f32,
    ws: &[f32],
    coords: &[TexCoord2D],
    uv_base: &[DVec2],
    ctxs: &mut [TextureEvalContext],
) {
    for k in 0..len {
        let tri = tris.get(b.ids[k]);
        let (x, y) = (b.x[k], b.y[k]);
        let (qa, qb) = (tri.q.a as f32, tri.q.b as f32);
        let w = ws[k];
        let mut p = Vec3::ZERO;
        let mut dpdx = Vec3::ZERO;
        let mut dpdy = Vec3::ZERO;
        let mut n = Vec3::ZERO;
        for c in 0..3 {
            let pl = &tri.attr[A_P + c];
            let v = pl.at(x, y) as f32 * w;
            p[c] = v;
            dpdx[c] = (pl.a as f32 - v * qa) * w * fp;
            dpdy[c] = (pl.b as f32 - v * qb) * w * fp;
            n[c] = tri.attr[A_N + c].at(x, y) as f32;
        }
        ctxs[k] = TextureEvalContext {
            p,
            dpdx,
            dpdy,
            n: n.normalize_or_zero(),
            uv: whole_uv(coords[k], uv_base[k]),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::super::plan::{test_material, test_textures};
    use super::*;
    use crate::material::TextureMode::Diffuse;
    use crate::math::xorshift::XorShift;

    /// The lanes' diffuse-only total against `total` and `clamp_lit` lane
    /// by lane, bit for bit: a plain layer, a straightened one blended by
    /// its factor, both, and none; light sums and texels with negative,
    /// large, -0, NaN and infinite values; clamped or not; a full batch and
    /// a short one.
    #[test]
    fn diffuse_total_lanes_is_total_per_lane() {
        let mut rng = XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move || {
            let h = rng.next_u64();
            let r = (h >> 40) as f32 / (1u64 << 24) as f32;
            match h % 23 {
                0 => f32::NAN,
                1 => -0.0,
                2 => f32::INFINITY,
                3 => -1.5,
                _ => r * 2.5 - 0.25,
            }
        };
        let layer_sets: [&[(usize, crate::material::TextureMode)]; 4] = [
            &[(0, Diffuse)],
            &[(1, Diffuse)],
            &[(0, Diffuse), (1, Diffuse)],
            &[],
        ];
        for (set, layers) in layer_sets.iter().enumerate() {
            let mut m = test_material(layers);
            if set == 1 {
                m.layers[0].factor = 0.5;
            }
            (m.m_amb, m.m_diff, m.m_spec) = (Vec3::new(0.9, 1.0, 0.5), Vec3::splat(0.8), Vec3::ONE);
            m.m_emi = Vec3::new(0.25, -0.0, 0.5);
            let plan = MaterialPlan::new(&m, &test_textures(), false);
            assert!(plan.specular.is_empty() && plan.modulate.is_empty());
            let tex: Vec<Vec<Vec4>> = (0..layers.len())
                .map(|_| {
                    (0..SPAN)
                        .map(|_| Vec4::new(rnd(), rnd(), rnd(), rnd().abs()))
                        .collect()
                })
                .collect();
            let mut sl = SpanLighting::default();
            for c in 0..3 {
                for k in 0..SPAN {
                    (sl.amb[c][k], sl.diff[c][k], sl.spec[c][k]) = (rnd(), rnd(), rnd());
                }
                // A total of -0 (with m_emi's -0): clamped to +0.
                (sl.amb[c][5], sl.diff[c][5], sl.spec[c][5]) = (-0.0, -0.0, -0.0);
            }
            let alpha = [0; SPAN].map(|_| rnd());
            for (clamp, len) in [(true, SPAN), (false, SPAN), (true, 37)] {
                let mut out = [Vec4::splat(7.0); SPAN];
                diffuse_total_lanes(&plan, &tex, &sl, &alpha, clamp, len, &mut out);
                for k in 0..SPAN {
                    let expect = if k < len {
                        let v = |a: &[[f32; SPAN]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
                        let t = total(&plan, &tex, k, true, v(&sl.amb), v(&sl.diff), v(&sl.spec));
                        modulated(&plan, &tex, k, clamp_lit(t, clamp)).extend(alpha[k])
                    } else {
                        Vec4::splat(7.0)
                    };
                    let bits = |v: Vec4| v.to_array().map(f32::to_bits);
                    assert_eq!(
                        bits(out[k]),
                        bits(expect),
                        "set {set} lane {k} clamp {clamp}"
                    );
                }
            }
        }
    }
}
