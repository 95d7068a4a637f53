//! Tracing one lookup for the inspector: the footprint, the level(s) read
//! and the probes with their weights, without touching the filters' hot
//! loops. The level and probe count come from the filter itself
//! ([`Sampler::sample_with_info`]); the probe positions follow the filter's
//! geometry, and a test rebuilds each traced lookup from its probes.

use super::lod::{major_direction, Footprint};
use crate::mipmap::MipPyramid;
use crate::sampling::{Filter, Sampler, TexCoord2D};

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
    /// levels. Empty for ewa and area, whose weights are a continuous
    /// function over the footprint (a Gaussian over the ellipse, the box
    /// over the parallelogram) on the one level `lod`.
    pub probes: Vec<TraceProbe>,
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
        let probes = match s.filter {
            Filter::Nearest | Filter::Bilinear => vec![TraceProbe {
                u,
                v,
                level: 0,
                weight: 1.0,
            }],
            Filter::Trilinear => two_levels(info.lod, top, &[(u, v, 1.0)]),
            Filter::Fpa => {
                let n = info.probes.max(1.0) as usize;
                if n <= 1 {
                    two_levels(info.lod, top, &[(u, v, 1.0)])
                } else {
                    two_levels(
                        info.lod,
                        top,
                        &fpa_line(&fp, n, base.width(), base.height(), tc),
                    )
                }
            }
            Filter::Ewa | Filter::Area => Vec::new(),
        };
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
        ] {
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
                    (want - got).abs().max_element() < 2e-4,
                    "{filter:?} #{k}: sample {want} but the probes give {got}"
                );
                if filter == Filter::Fpa && t.probes.len() > 2 {
                    checked += 1;
                }
            }
        }
        assert!(checked > 5, "too few anisotropic fpa cases: {checked}");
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
        assert!(ewa.probes.is_empty() && ewa.filter_probes > 1.0);
    }
}
