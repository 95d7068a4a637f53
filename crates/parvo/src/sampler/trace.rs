//! Tracing one lookup for the inspector: the footprint, the level(s) read
//! and the probes with their weights, without touching the filters' hot
//! loops. The level and probe count come from the filter itself
//! ([`Sampler::sample_with_info`]); the probe positions follow the filter's
//! geometry, and a test rebuilds each traced lookup from its probes.

use super::area::area_extent;
use super::ewa::{EwaForm, EwaPlan};
use super::lod::{major_direction, Footprint};
use crate::mipmap::MipPyramid;
use crate::sampling::{Filter, Sampler, TexCoord2D};
use std::collections::BTreeMap;

/// One bilinear probe of a traced lookup: where, on which level, how much.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceProbe {
    /// Centre of the probe in texture coordinates.
    pub u: f32,
    /// Centre of the probe in texture coordinates.
    pub v: f32,
    /// The pyramid level the probe reads.
    pub level: usize,
    /// Its weight in the result (the weights of a lookup sum to 1).
    pub weight: f32,
}

/// What one lookup did: see [`Sampler::trace`].
#[derive(Clone, Debug, PartialEq)]
pub struct LookupTrace {
    /// The filter traced.
    pub filter: Filter,
    /// The footprint's edge vectors in level-0 texels: a = (du/dx, dv/dx)
    /// and b = (du/dy, dv/dy), times the base level's size.
    pub a: [f32; 2],
    /// See `a`.
    pub b: [f32; 2],
    /// The footprint ellipse's major semi-axis (singular vector of the
    /// Jacobian times its singular value), level-0 texels.
    pub major: [f32; 2],
    /// The minor semi-axis, level-0 texels.
    pub minor: [f32; 2],
    /// The ratio of the axes (1 for a round footprint; uncapped).
    pub anisotropy: f32,
    /// The level of detail the filter reports ([`LookupInfo::lod`](super::LookupInfo)).
    pub lod: f32,
    /// The probe count (fpa) or capped axis ratio (ewa) the filter reports.
    pub filter_probes: f32,
    /// The probes with their weights: nearest one texel, bilinear one probe
    /// on level 0, trilinear one probe on two levels, fpa N probes on two
    /// levels; ewa and area the texels of the one level they read, each
    /// with its weight (see `texels`).
    pub probes: Vec<TraceProbe>,
    /// The probes are texels (u, v their centres, read as they are) rather
    /// than bilinear probes: ewa's Gaussian weights over the ellipse, and
    /// area's weights (the integral, over the footprint, of each texel's
    /// share of the bilinear reconstruction, over the footprint's area).
    /// True for ewa, and for area where the footprint has an area (else it
    /// is footprint assembly's probes); where ewa falls back to a bilinear
    /// lookup (magnification, a degenerate form) the one probe is that.
    pub texels: bool,
}

impl Sampler {
    /// Traces the lookup `tc` on `texture`: the footprint, its axes, the
    /// level(s) and the probes with their weights. Costs a lookup and a
    /// little more; not for hot loops.
    pub fn trace(&self, texture: &MipPyramid, tc: TexCoord2D) -> LookupTrace {
        let (_, info) = self.sample_with_info(texture, tc);
        let base = texture.base();
        let fp = Footprint::new(base.width() as f32, base.height() as f32, &tc);
        let (major, minor, anisotropy) = axes(&fp);
        let top = texture.level_count().saturating_sub(1);
        let s = self.sanitized();
        let (u, v) = (tc.u, tc.v);
        // Footprint assembly's N probes on two levels (fpa, and area where
        // the footprint has no area).
        let fpa = || {
            let n = info.probes.max(1.0) as usize;
            if n <= 1 {
                two_levels(info.lod, top, &[(u, v, 1.0)])
            } else {
                let line = fpa_line(&fp, n, base.width(), base.height(), tc);
                two_levels(info.lod, top, &line)
            }
        };
        let integrable = area_extent(&fp).is_some();
        let probes = match s.filter {
            Filter::Nearest | Filter::Bilinear => vec![TraceProbe {
                u,
                v,
                level: 0,
                weight: 1.0,
            }],
            Filter::Trilinear => two_levels(info.lod, top, &[(u, v, 1.0)]),
            Filter::Fpa => fpa(),
            Filter::Ewa => ewa_texels(&fp, &s, texture, tc),
            Filter::Area if integrable => area_texels(&fp, info.lod as usize, texture, tc),
            Filter::Area => fpa(),
        };
        let texels = s.filter == Filter::Ewa || (s.filter == Filter::Area && integrable);
        LookupTrace {
            filter: s.filter,
            a: [fp.ax, fp.ay],
            b: [fp.bx, fp.by],
            major,
            minor,
            anisotropy,
            lod: info.lod,
            filter_probes: info.probes,
            probes,
            texels,
        }
    }
}

/// The semi-axes of the footprint ellipse (the Jacobian's singular vectors
/// times its singular values) and their ratio.
fn axes(fp: &Footprint) -> ([f32; 2], [f32; 2], f32) {
    let sxx = fp.ax * fp.ax + fp.bx * fp.bx;
    let sxy = fp.ax * fp.ay + fp.bx * fp.by;
    let syy = fp.ay * fp.ay + fp.by * fp.by;
    let tr = sxx + syy;
    let disc = ((sxx - syy) * (sxx - syy) * 0.25 + sxy * sxy).sqrt();
    let l_major = (0.5 * tr + disc).max(0.0);
    let l_minor = (0.5 * tr - disc).max(0.0);
    let (ex, ey) = major_direction(sxx, sxy, syy, l_major);
    let (m, n) = (l_major.sqrt(), l_minor.sqrt());
    let ratio = if n > 0.0 {
        m / n
    } else if m > 0.0 {
        f32::INFINITY
    } else {
        1.0
    };
    ([ex * m, ey * m], [-ey * n, ex * n], ratio)
}

/// Footprint assembly's `n` probes along the major axis, with their
/// weights (a trapezoid over the extent, flat for a rectangle), in (u, v).
fn fpa_line(fp: &Footprint, n: usize, w: u32, h: u32, tc: TexCoord2D) -> Vec<(f32, f32, f32)> {
    let sxx = fp.ax * fp.ax + fp.bx * fp.bx;
    let sxy = fp.ax * fp.ay + fp.bx * fp.by;
    let syy = fp.ay * fp.ay + fp.by * fp.by;
    let tr = sxx + syy;
    let disc = ((sxx - syy) * (sxx - syy) * 0.25 + sxy * sxy).sqrt();
    let (ex, ey) = major_direction(sxx, sxy, syy, 0.5 * tr + disc);
    let pa = (fp.ax * ex + fp.ay * ey).abs();
    let pb = (fp.bx * ex + fp.by * ey).abs();
    let major = pa + pb;
    let major = if major.is_finite() { major } else { 0.0 };
    let shape = if major > 0.0 { pa.min(pb) / major } else { 0.0 };
    let (mu, mv) = (ex * major / w as f32, ey * major / h as f32);
    let inv = 1.0 / n as f32;
    let ts: Vec<f32> = (0..n).map(|i| (i as f32 + 0.5) * inv - 0.5).collect();
    let ws: Vec<f32> = if shape > 0.0 {
        ts.iter().map(|t| shape.min(0.5 - t.abs())).collect()
    } else {
        vec![1.0; n]
    };
    let wsum: f32 = ws.iter().sum();
    ts.iter()
        .zip(&ws)
        .map(|(t, wt)| (tc.u + mu * t, tc.v + mv * t, wt / wsum))
        .collect()
}

/// EWA's texels with their normalised weights (ewa.rs's plan and form, each
/// texel's weight from the same table), or its bilinear fallbacks.
fn ewa_texels(
    fp: &Footprint,
    s: &Sampler,
    texture: &MipPyramid,
    tc: TexCoord2D,
) -> Vec<TraceProbe> {
    let one = |level: usize| {
        vec![TraceProbe {
            u: tc.u,
            v: tc.v,
            level,
            weight: 1.0,
        }]
    };
    let plan = EwaPlan::new(fp, s, texture.level_count());
    let Some(d) = plan.level else {
        return one(0);
    };
    let base = texture.base();
    let l = &texture.levels()[d];
    let (lw, lh) = (l.width() as f32, l.height() as f32);
    let bsize = [base.width() as f32, base.height() as f32];
    let Some(f) = EwaForm::new(plan.cov, bsize, [lw, lh], &tc) else {
        return one(d);
    };
    // The ellipse's bounding box: |x| <= sqrt(r2 s00), |y| <= sqrt(r2 s11).
    let (hx, hy) = ((f.r2 * f.s00).sqrt(), (f.r2 * f.s11).sqrt());
    let mut out = Vec::new();
    for y in (f.cy - hy).ceil() as i32..=(f.cy + hy).floor() as i32 {
        for x in (f.cx - hx).ceil() as i32..=(f.cx + hx).floor() as i32 {
            let w = f.weight_at(x, y);
            if w > 0.0 {
                out.push(texel_probe(x, y, d, lw, lh, w as f64));
            }
        }
    }
    normalise(out).unwrap_or_else(|| one(d))
}

/// Most quadrature points per footprint edge in `area_texels`.
const AREA_TRACE_MAX_STEPS: usize = 512;

/// The `area` filter's texel weights on level `d`: the integral over the
/// footprint of each texel's bilinear weight, by the midpoint rule with
/// about 16 points per texel along each edge (an independent check of the
/// filter's line sums, not its method).
fn area_texels(fp: &Footprint, d: usize, texture: &MipPyramid, tc: TexCoord2D) -> Vec<TraceProbe> {
    let base = texture.base();
    let l = &texture.levels()[d.min(texture.level_count() - 1)];
    let (lw, lh) = (l.width() as f64, l.height() as f64);
    let (kx, ky) = (lw / base.width() as f64, lh / base.height() as f64);
    let a = [fp.ax as f64 * kx, fp.ay as f64 * ky];
    let b = [fp.bx as f64 * kx, fp.by as f64 * ky];
    let steps =
        |e: [f64; 2]| ((e[0].hypot(e[1]) * 16.0).ceil() as usize).clamp(8, AREA_TRACE_MAX_STEPS);
    let (na, nb) = (steps(a), steps(b));
    let (cx, cy) = (tc.u as f64 * lw - 0.5, tc.v as f64 * lh - 0.5);
    let mut acc: BTreeMap<(i32, i32), f64> = BTreeMap::new();
    let w = 1.0 / (na * nb) as f64;
    for j in 0..nb {
        let t = (j as f64 + 0.5) / nb as f64 - 0.5;
        for i in 0..na {
            let s = (i as f64 + 0.5) / na as f64 - 0.5;
            let x = cx + a[0] * s + b[0] * t;
            let y = cy + a[1] * s + b[1] * t;
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (x0, y0) = (x0 as i32, y0 as i32);
            for (dx, dy, k) in [
                (0, 0, (1.0 - fx) * (1.0 - fy)),
                (1, 0, fx * (1.0 - fy)),
                (0, 1, (1.0 - fx) * fy),
                (1, 1, fx * fy),
            ] {
                if k > 0.0 {
                    *acc.entry((x0 + dx, y0 + dy)).or_insert(0.0) += k * w;
                }
            }
        }
    }
    let (lw, lh) = (lw as f32, lh as f32);
    let out = acc
        .into_iter()
        .map(|((x, y), k)| texel_probe(x, y, d, lw, lh, k))
        .collect();
    normalise(out).unwrap_or_else(|| {
        vec![TraceProbe {
            u: tc.u,
            v: tc.v,
            level: d,
            weight: 1.0,
        }]
    })
}

/// Texel (x, y) of a level of `lw` x `lh` texels as a probe at its centre
/// (outside [0, 1] where the footprint crosses an edge: the sampler's wrap
/// mode says which texel that is).
fn texel_probe(x: i32, y: i32, level: usize, lw: f32, lh: f32, weight: f64) -> TraceProbe {
    TraceProbe {
        u: (x as f32 + 0.5) / lw,
        v: (y as f32 + 0.5) / lh,
        level,
        weight: weight as f32,
    }
}

/// The probes with weights summing to 1 (`None` if they sum to nothing).
fn normalise(mut probes: Vec<TraceProbe>) -> Option<Vec<TraceProbe>> {
    let sum: f64 = probes.iter().map(|p| p.weight as f64).sum();
    if sum.is_nan() || sum <= 0.0 {
        return None;
    }
    for p in &mut probes {
        p.weight = (p.weight as f64 / sum) as f32;
    }
    Some(probes)
}

/// The probes on the two levels around `lod` (one level at the ends or on
/// an integer level), weighted by the fraction.
fn two_levels(lod: f32, top: usize, probes: &[(f32, f32, f32)]) -> Vec<TraceProbe> {
    let on = |level: usize, k: f32| {
        probes.iter().map(move |&(u, v, w)| TraceProbe {
            u,
            v,
            level,
            weight: w * k,
        })
    };
    if lod <= 0.0 {
        return on(0, 1.0).collect();
    }
    if lod >= top as f32 {
        return on(top, 1.0).collect();
    }
    let d0 = lod.floor() as usize;
    let t = lod - d0 as f32;
    if t == 0.0 {
        return on(d0, 1.0).collect();
    }
    on(d0, 1.0 - t).chain(on(d0 + 1, t)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ColorSpace;
    use crate::image::{Image, TexelData};
    use crate::mipmap::MipOptions;
    use glam::Vec4;

    /// A 64x32 linear RGBA texture with detail on every level.
    fn pyramid() -> MipPyramid {
        let (w, h) = (64u32, 32u32);
        let data: Vec<f32> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = (i % w, i / w);
                let c = ((x * 7 + y * 13) % 17) as f32 / 16.0;
                [c, ((x ^ y) & 7) as f32 / 7.0, (x % 5) as f32 / 4.0, 1.0]
            })
            .collect();
        let img = Image::new(w, h, 4, ColorSpace::Linear, TexelData::F32(data)).unwrap();
        MipPyramid::build(img, &MipOptions::default()).unwrap()
    }

    /// The lookup rebuilt from its traced probes: each probe a bilinear tap
    /// on its level (a one-level pyramid of that level).
    fn rebuild(p: &MipPyramid, s: &Sampler, t: &LookupTrace) -> Vec4 {
        let tap = Sampler {
            filter: if s.filter == Filter::Nearest {
                Filter::Nearest
            } else {
                Filter::Bilinear
            },
            ..*s
        };
        t.probes
            .iter()
            .map(|pr| {
                let one = MipPyramid::single(p.levels()[pr.level].clone());
                tap.sample(&one, TexCoord2D::point(pr.u, pr.v)) * pr.weight
            })
            .sum()
    }

    #[test]
    fn traced_probes_rebuild_the_lookup() {
        let p = pyramid();
        let mut checked = 0;
        for filter in [
            Filter::Nearest,
            Filter::Bilinear,
            Filter::Trilinear,
            Filter::Fpa,
            Filter::Ewa,
            Filter::Area,
        ] {
            // The area filter's quadrature across lines is exact but where
            // a chord's end crosses a texel centre (area.rs); on this
            // texture of texel-to-texel jumps up to 1 that leaves up to
            // 2.1e-3 against the trace's midpoint rule, which converges
            // (16 or 32 points a texel agree to 2e-4). The others rebuild
            // to rounding.
            let tol = if filter == Filter::Area { 3e-3 } else { 2e-4 };
            for k in 0..40 {
                let f = k as f32;
                let tc = TexCoord2D {
                    u: 0.31 + 0.013 * f,
                    v: 0.47 - 0.007 * f,
                    dudx: 0.002 * (1.0 + (f * 0.7).sin() * 8.0),
                    dvdx: 0.001 * (f * 0.3).cos() * 6.0,
                    dudy: -0.0015 * (f * 1.1).sin() * 3.0,
                    dvdy: 0.004 * (1.0 + (f * 0.5).cos() * 5.0),
                };
                let s = Sampler::new(filter);
                let t = s.trace(&p, tc);
                let wsum: f32 = t.probes.iter().map(|p| p.weight).sum();
                assert!(
                    (wsum - 1.0).abs() < 1e-5,
                    "{filter:?} weights sum to {wsum}"
                );
                let want = s.sample(&p, tc);
                let got = rebuild(&p, &s, &t);
                assert!(
                    (want - got).abs().max_element() < tol,
                    "{filter:?} #{k}: sample {want} but the probes give {got}"
                );
                if filter != Filter::Trilinear && t.probes.len() > 2 {
                    checked += 1;
                }
            }
        }
        assert!(checked > 60, "too few multi-probe cases: {checked}");
    }

    #[test]
    fn axes_of_a_stretched_footprint() {
        let p = pyramid();
        // 8 texels along u per pixel in x, 1 texel along v in y.
        let tc = TexCoord2D {
            u: 0.5,
            v: 0.5,
            dudx: 8.0 / 64.0,
            dvdx: 0.0,
            dudy: 0.0,
            dvdy: 1.0 / 32.0,
        };
        let t = Sampler::new(Filter::Fpa).trace(&p, tc);
        assert!((t.anisotropy - 8.0).abs() < 1e-4);
        assert!((t.major[0].abs() - 8.0).abs() < 1e-4 && t.major[1].abs() < 1e-4);
        assert!((t.minor[1].abs() - 1.0).abs() < 1e-4);
        assert_eq!(t.probes.len(), 8);
        assert!(t.probes.iter().all(|p| p.level == 0));
        let ewa = Sampler::new(Filter::Ewa).trace(&p, tc);
        assert!(ewa.texels && ewa.filter_probes > 1.0);
        // The Gaussian is longer along u than along v.
        let spread = |f: fn(&TraceProbe) -> f32| {
            ewa.probes
                .iter()
                .map(|p| p.weight * (f(p) - 0.5).powi(2))
                .sum::<f32>()
        };
        let (vu, vv) = (spread(|p| p.u * 64.0), spread(|p| p.v * 32.0));
        assert!(vu > 4.0 * vv, "ewa variance along u {vu}, along v {vv}");
    }
}
