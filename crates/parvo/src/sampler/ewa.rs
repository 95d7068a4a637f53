//! Elliptical weighted average (Heckbert 1989): a Gaussian over the
//! footprint's ellipse, on the level nearest the one where its minor
//! standard deviation is 0.6 texel, truncated at two standard deviations
//! (widened so that the truncated weights keep the target's second
//! moment), weights from a table, Q by forward differences along the
//! ellipse's longer image axis.

use super::formats::Format;
use super::level::Level;
use super::lod::{fast_log2, major_direction, Footprint, LookupInfo};
use super::view::Pyramid;
use crate::sampling::{Sampler, TexCoord2D};
use glam::Vec4;

impl<F: Format> Pyramid<'_, F> {
    /// EWA of the lookup `tc` with footprint `fp`.
    pub(super) fn ewa<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        let plan = EwaPlan::new(fp, s, self.n);
        let info = plan.info;
        match plan.level {
            // The whole footprint is smaller than a texel (sigma < 1/2):
            // magnification, where GL's bilinear is the reference.
            None => (self.bilinear::<REP>(0, s, border, tc.u, tc.v), info),
            Some(d) => (self.ewa_level::<REP>(d, plan.cov, s, border, tc), info),
        }
    }

    /// Gaussian-weighted sum over the texels of level `d`; `cov` holds the
    /// footprint's eigenvalues (level-0 texels^2) and major direction.
    fn ewa_level<const REP: bool>(
        &self,
        d: usize,
        cov: [f32; 4],
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> Vec4 {
        let l = &self.levels[d];
        let base = &self.levels[0];
        let Some(f) = EwaForm::new(cov, [base.fw, base.fh], [l.fw, l.fh], tc) else {
            return self.bilinear::<REP>(d, s, border, tc.u, tc.v);
        };
        let EwaForm {
            qa,
            qb,
            qc,
            r2,
            s00,
            s11,
            cx,
            cy,
        } = f;
        // Walk the ellipse along its longer image axis (rows if it is
        // wider than tall, else columns), so that the spans are long and
        // the per-span set-up is paid rarely.
        let (sum, wsum) = if s11 > s00 {
            self.ewa_spans::<REP, true>(l, s, border, [qc, qb, qa, r2, s00], cy, cx)
        } else {
            self.ewa_spans::<REP, false>(l, s, border, [qa, qb, qc, r2, s11], cx, cy)
        };
        if wsum > 0.0 {
            sum / wsum
        } else {
            self.bilinear::<REP>(d, s, border, tc.u, tc.v)
        }
    }

    /// The weighted sum and the sum of weights over the texels of `l`
    /// where Q = qa x^2 + qb x y + qc y^2 <= r2 (x, y from the centre
    /// (cx, cy)); `hspan` is the variance along y. x runs along each span;
    /// it is the texel column when `TR` is false, the row when true.
    #[inline(always)]
    fn ewa_spans<const REP: bool, const TR: bool>(
        &self,
        l: &Level<'_, F::S>,
        s: &Sampler,
        border: Vec4,
        [qa, qb, qc, r2, hspan]: [f32; 5],
        cx: f32,
        cy: f32,
    ) -> (Vec4, f32) {
        let hy = (r2 * hspan).sqrt();
        let y0 = ceil_i32(cy - hy);
        let y1 = floor_i32(cy + hy);
        // Weights fall smoothly to zero at the cut-off: a table of
        // exp(-Q/2) - exp(-R2/2) over [0, R2], linearly interpolated.
        let table = &*WEIGHTS;
        let qscale = WEIGHT_STEPS as f32 / r2;
        let inv2a = 0.5 / qa;
        let ddq = 2.0 * qa * qscale;
        let lw = l.w as usize;
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0f32;
        for j in y0..=y1 {
            let dy = j as f32 - cy;
            // Solve qa dx^2 + qb dy dx + qc dy^2 <= r2 for dx.
            let bq = qb * dy;
            let cq = qc * dy * dy - r2;
            let disc = bq * bq - 4.0 * qa * cq;
            if disc.is_nan() || disc < 0.0 {
                continue;
            }
            let sq = disc.sqrt();
            let i0 = ceil_i32(cx + (-bq - sq) * inv2a);
            let i1 = floor_i32(cx + (-bq + sq) * inv2a);
            if i1 < i0 {
                continue;
            }
            // Q along the span by forward differences, in table steps:
            // Q(dx + 1) - Q(dx) = qa (2 dx + 1) + qb dy, whose step is 2 qa.
            let dx = i0 as f32 - cx;
            let mut q = (qa * dx * dx + bq * dx + qc * dy * dy) * qscale;
            let mut dq = (qa * (2.0 * dx + 1.0) + bq) * qscale;
            let mut row = Vec4::ZERO;
            let mut rw = 0.0f32;
            if REP {
                // Every texel wraps without a border: index the level directly.
                let (ow, on, om, iw, inn, im) = if TR {
                    (1, l.w, l.mask_w, lw, l.h, l.mask_h)
                } else {
                    (lw, l.h, l.mask_h, 1, l.w, l.mask_w)
                };
                let base = repeat_idx(j, on, om) * ow;
                let at = |i: i32| self.fmt.fetch(l, base + repeat_idx(i, inn, im) * iw);
                // Two texels a step, each with its own Q and sums, so that the
                // two dependency chains overlap: Q(dx + 2) - Q(dx) =
                // 2 (Q(dx + 1) - Q(dx)) + 2 qa, whose step is 8 qa.
                let n = (i1 as i64 - i0 as i64 + 1) as u64;
                let mut q1 = q + dq;
                let mut d2 = 2.0 * dq + ddq;
                let mut d2b = d2 + 2.0 * ddq;
                let dd2 = 4.0 * ddq;
                let (mut row1, mut rw1) = (Vec4::ZERO, 0.0f32);
                let mut i = i0;
                for _ in 0..n / 2 {
                    let w0 = weight(table, q);
                    let w1 = weight(table, q1);
                    row += at(i) * w0;
                    row1 += at(i.wrapping_add(1)) * w1;
                    rw += w0;
                    rw1 += w1;
                    q += d2;
                    d2 += dd2;
                    q1 += d2b;
                    d2b += dd2;
                    i = i.wrapping_add(2);
                }
                if n % 2 == 1 {
                    let w = weight(table, q);
                    row += at(i) * w;
                    rw += w;
                }
                row += row1;
                rw += rw1;
            } else {
                for i in i0..=i1 {
                    let w = weight(table, q);
                    let t = if TR {
                        self.texel(l, s, border, j, i)
                    } else {
                        self.texel(l, s, border, i, j)
                    };
                    row += t * w;
                    rw += w;
                    q += dq;
                    dq += ddq;
                }
            }
            sum += row;
            wsum += rw;
        }
        (sum, wsum)
    }
}

/// What EWA does with one lookup: the footprint's covariance (level-0
/// texels^2: the pixel's box and the reconstruction) and the level it reads
/// (`None`: magnification, GL's bilinear on level 0). Shared by the filter
/// and by [`Sampler::trace`](crate::Sampler::trace).
pub(super) struct EwaPlan {
    /// Eigenvalues (major, minor) and the major direction (x, y).
    pub(super) cov: [f32; 4],
    pub(super) level: Option<usize>,
    pub(super) info: LookupInfo,
}

impl EwaPlan {
    /// The plan for footprint `fp` on a pyramid of `levels` levels.
    pub(super) fn new(fp: &Footprint, s: &Sampler, levels: usize) -> EwaPlan {
        // Covariance of the pixel's box filter mapped to level-0 texels:
        // Sigma = J diag(1/12, 1/12) J^T.
        const PIXEL_VAR: f32 = 1.0 / 12.0;
        let sxx = PIXEL_VAR * (fp.ax * fp.ax + fp.bx * fp.bx);
        let sxy = PIXEL_VAR * (fp.ax * fp.ay + fp.bx * fp.by);
        let syy = PIXEL_VAR * (fp.ay * fp.ay + fp.by * fp.by);
        // Eigen-decomposition of the symmetric 2x2 covariance.
        let tr = sxx + syy;
        let disc = ((sxx - syy) * (sxx - syy) * 0.25 + sxy * sxy).sqrt();
        let l_major = (0.5 * tr + disc).max(0.0);
        let mut l_minor = (0.5 * tr - disc).max(0.0);
        let (ex, ey) = major_direction(sxx, sxy, syy, l_major);
        // Cap the axis ratio (of standard deviations) by widening the minor axis.
        let max_aniso = s.aniso_cap();
        let cap = l_major / (max_aniso * max_aniso);
        if l_minor < cap {
            l_minor = cap;
        }
        let ratio = if l_minor > 0.0 {
            (l_major / l_minor).sqrt()
        } else {
            1.0
        };
        // The target filter adds the bilinear reconstruction (1/6 texel^2 per axis).
        let l_major = l_major + RECON_VAR;
        let l_minor = l_minor + RECON_VAR;
        // Level where the minor standard deviation is EWA_MINOR_SIGMA texels.
        let lod = s.clamp_lod(0.5 * fast_log2(l_minor / (EWA_MINOR_SIGMA * EWA_MINOR_SIGMA)));
        let info = LookupInfo {
            lod: lod.max(0.0),
            probes: ratio,
        };
        let cov = [l_major, l_minor, ex, ey];
        if l_major.is_nan() || l_major <= EWA_MAGNIFY_VAR {
            return EwaPlan {
                cov,
                level: None,
                info,
            };
        }
        let top = (levels - 1) as f32;
        let lod = lod.clamp(0.0, top);
        // One level, the nearest: the Gaussian is fitted to each level (less
        // its prefilter), so the filter does not jump where the level does
        // and a second level would only double the work.
        let d = floor_i32(lod + 0.5).clamp(0, levels as i32 - 1) as usize;
        EwaPlan {
            cov,
            level: Some(d),
            info,
        }
    }
}

/// EWA's Gaussian on one level: Q(x) = qa x^2 + qb x y + qc y^2 <= r2 around
/// (cx, cy), level-d texel units (texel centres at integers), and the
/// variances s00 (along x) and s11 (along y).
#[derive(Clone, Copy)]
pub(super) struct EwaForm {
    pub(super) qa: f32,
    pub(super) qb: f32,
    pub(super) qc: f32,
    pub(super) r2: f32,
    pub(super) s00: f32,
    pub(super) s11: f32,
    pub(super) cx: f32,
    pub(super) cy: f32,
}

impl EwaForm {
    /// The form of covariance `cov` ([`EwaPlan::cov`]) on a level of size
    /// `size` of a pyramid whose level 0 is `base` (floats); `None` when it
    /// degenerates (the filter then reads that level bilinearly).
    pub(super) fn new(
        cov: [f32; 4],
        base: [f32; 2],
        size: [f32; 2],
        tc: &TexCoord2D,
    ) -> Option<EwaForm> {
        // Scale from level-0 texels to level-d texels, per axis.
        let kx = size[0] / base[0];
        let ky = size[1] / base[1];
        let [lmaj, lmin, ex, ey] = cov;
        // The target covariance, in level-d texels, less what the level's own
        // box prefilter already did (1/12 texel^2 per axis), kept wide enough
        // to be resolved by the texel grid.
        let min_var = EWA_MIN_VAR;
        // A level-d texel averages 2^d x 2^d texels of level 0: variance
        // (4^d - 1)/12 level-0 texel^2, (1 - 4^-d)/12 of its own.
        let mip_var = MIP_VAR * (1.0 - kx * ky);
        let r2 = EWA_R2;
        // Truncated at Q = R2 less its tail, the Gaussian of covariance
        // Sigma has covariance EWA_MOMENT Sigma: widen it by 1/EWA_MOMENT so
        // that the weights have the target's second moment.
        let vs = 1.0 / EWA_MOMENT;
        let s00 = ((lmaj * ex * ex + lmin * ey * ey) * kx * kx - mip_var).max(min_var) * vs;
        let s01 = (lmaj - lmin) * ex * ey * kx * ky * vs;
        let s11 = ((lmaj * ey * ey + lmin * ex * ex) * ky * ky - mip_var).max(min_var) * vs;
        let mut det = s00 * s11 - s01 * s01;
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        // Bound the work: the truncated ellipse covers pi R2 sqrt(det) texels.
        // Only a pyramid cut short (max_lod, or no levels) gets here with a
        // larger one; shrink it, trading blur for bounded time.
        let (mut s00, mut s01, mut s11) = (s00, s01, s11);
        let texels = std::f32::consts::PI * r2 * det.sqrt();
        if texels > EWA_MAX_TEXELS {
            let k = EWA_MAX_TEXELS / texels;
            s00 *= k;
            s01 *= k;
            s11 *= k;
            det *= k * k;
        }
        // Inverse covariance: the quadratic form Q(x) = x^T Sigma^-1 x.
        Some(EwaForm {
            qa: s11 / det,
            qb: -2.0 * s01 / det,
            qc: s00 / det,
            r2,
            s00,
            s11,
            cx: tc.u * size[0] - 0.5,
            cy: tc.v * size[1] - 0.5,
        })
    }

    /// The weight EWA gives the texel at (x, y) (level-d texel indices),
    /// relative (not normalised): the table at Q, 0 outside the ellipse.
    pub(super) fn weight_at(&self, x: i32, y: i32) -> f32 {
        let (dx, dy) = (x as f32 - self.cx, y as f32 - self.cy);
        let q = self.qa * dx * dx + self.qb * dx * dy + self.qc * dy * dy;
        if q > self.r2 {
            return 0.0;
        }
        weight(&WEIGHTS, q * (WEIGHT_STEPS as f32 / self.r2))
    }
}

/// Variance of GL's bilinear reconstruction filter (a tent), texel^2 per axis.
const RECON_VAR: f32 = 1.0 / 6.0;
/// Variance of a box over many texels, in units of its width^2.
const MIP_VAR: f32 = 1.0 / 12.0;
/// Below this major variance (level-0 texel^2), EWA is magnification: bilinear.
const EWA_MAGNIFY_VAR: f32 = 0.25;
/// EWA picks the level nearest the one where the footprint's minor
/// standard deviation is this many texels.
const EWA_MINOR_SIGMA: f32 = 0.6;
/// EWA truncates its Gaussian at Q = r^2 = this (2 standard deviations).
const EWA_R2: f32 = 4.0;
/// Second moment of exp(-r^2/2) - exp(-R2/2) on r^2 <= R2 over that of
/// exp(-r^2/2), per axis (R2 = 4; numerically integrated).
const EWA_MOMENT: f32 = 0.544_321_2;
/// Smallest Gaussian variance EWA applies on a level (texel^2).
const EWA_MIN_VAR: f32 = 0.25;

/// Most texels one EWA level may visit (see `ewa_level`).
const EWA_MAX_TEXELS: f32 = 4096.0;

/// Steps of the weight table over [0, R2].
const WEIGHT_STEPS: usize = 1024;

/// exp(-Q/2) - exp(-R2/2) at Q = k R2 / WEIGHT_STEPS, k = 0..=WEIGHT_STEPS,
/// and one more 0 so that interpolation at the end needs no test.
static WEIGHTS: std::sync::LazyLock<[f32; WEIGHT_STEPS + 2]> = std::sync::LazyLock::new(|| {
    let mut table = [0.0; WEIGHT_STEPS + 2];
    for (k, t) in table.iter_mut().enumerate().take(WEIGHT_STEPS + 1) {
        *t = exact_weight(k as f64 * EWA_R2 as f64 / WEIGHT_STEPS as f64) as f32;
    }
    table
});

/// The weight at Q, exp(-Q/2) - exp(-R2/2) (0 beyond R2), in f64.
fn exact_weight(q: f64) -> f64 {
    let r2 = EWA_R2 as f64;
    if q >= r2 {
        0.0
    } else {
        (-0.5 * q).exp() - (-0.5 * r2).exp()
    }
}

/// The weight EWA applies at Q: the table, linearly interpolated (tests).
#[cfg(test)]
pub(super) fn ewa_weight(q: f32) -> f32 {
    weight(&WEIGHTS, q * (WEIGHT_STEPS as f32 / EWA_R2))
}

/// The exact weight at Q (tests).
#[cfg(test)]
pub(super) fn ewa_exact_weight(q: f32) -> f32 {
    exact_weight(q as f64) as f32
}

/// The weight at `q` table steps (clamped to the table).
#[inline(always)]
fn weight(table: &[f32; WEIGHT_STEPS + 2], q: f32) -> f32 {
    // max, min: NaN gives 0.
    let q = q.max(0.0).min(WEIGHT_STEPS as f32);
    let k = q as usize;
    let f = q - k as f32;
    let a = table[k];
    let b = table[k + 1];
    a + (b - a) * f
}

#[inline(always)]
fn repeat_idx(i: i32, n: i32, mask: i32) -> usize {
    if mask >= 0 {
        (i & mask) as usize
    } else {
        i.rem_euclid(n) as usize
    }
}

/// ceil(x) as an integer, saturating (NaN gives 0), without a libm call.
#[inline(always)]
fn ceil_i32(x: f32) -> i32 {
    let i = x as i32;
    i.saturating_add(((i as f32) < x) as i32)
}

/// floor(x) as an integer, saturating (NaN gives 0), without a libm call.
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i.saturating_sub(((i as f32) > x) as i32)
}
