//! Elliptical weighted average (Heckbert 1989): a Gaussian over the
//! footprint's ellipse, on the level nearest the one where its minor
//! standard deviation is 0.6 texel, truncated at two standard deviations
//! (widened so that the truncated weights keep the target's second
//! moment), weights from a table, the walk along the ellipse's longer
//! image axis, texel t into partial sum t mod 8 (the order of the AVX2
//! path, `ewa_simd`).

use super::formats::Format;
use super::level::Level;
use super::lod::{fast_log2, major_direction, Footprint, LookupInfo};
use super::view::Pyramid;
use crate::sampling::{Sampler, TexCoord2D};
use glam::Vec4;

impl<F: Format> Pyramid<'_, F> {
    /// EWA of the lookup `tc` with footprint `fp` (the portable path).
    pub(super) fn ewa<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        self.ewa_in::<REP>(fp, s, border, tc, None)
    }

    /// EWA of the lookup `tc` with footprint `fp`; with `fast` (the AVX2
    /// sums of `ewa_simd`, bit-identical), the texel sums of a 16-bit
    /// copy's power-of-two levels take it.
    #[inline(always)]
    pub(super) fn ewa_in<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        fast: Option<FastSums<F::S>>,
    ) -> (Vec4, LookupInfo) {
        let plan = EwaPlan::new(fp, s, self.n);
        let info = plan.info;
        match plan.level {
            // The whole footprint is smaller than a texel (sigma < 1/2):
            // magnification, where GL's bilinear is the reference.
            None => (self.bilinear::<REP>(0, s, border, tc.u, tc.v), info),
            Some(d) => (
                self.ewa_level::<REP>(d, plan.cov, s, border, tc, fast),
                info,
            ),
        }
    }

    /// Gaussian-weighted sum over the texels of level `d`; `cov` holds the
    /// footprint's eigenvalues (level-0 texels^2) and major direction.
    #[inline(always)]
    fn ewa_level<const REP: bool>(
        &self,
        d: usize,
        cov: [f32; 4],
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        fast: Option<FastSums<F::S>>,
    ) -> Vec4 {
        let l = &self.levels[d];
        let base = &self.levels[0];
        let Some(f) = EwaForm::new(cov, [base.fw, base.fh], [l.fw, l.fh], tc) else {
            return self.bilinear::<REP>(d, s, border, tc.u, tc.v);
        };
        self.ewa_form::<REP>(d, &f, s, border, tc, fast)
    }

    /// EWA's Gaussian `f` on level `d` (see [`EwaForm`]).
    #[inline(always)]
    pub(super) fn ewa_form<const REP: bool>(
        &self,
        d: usize,
        f: &EwaForm,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        fast: Option<FastSums<F::S>>,
    ) -> Vec4 {
        let l = &self.levels[d];
        // Walk the ellipse along its longer image axis (rows if it is
        // wider than tall, else columns), so that the spans are long and
        // the per-span set-up is paid rarely.
        let tr = f.s11 > f.s00;
        let sp = if tr {
            Spans::new([f.qc, f.qb, f.qa, f.r2, f.s00], f.cy, f.cx)
        } else {
            Spans::new([f.qa, f.qb, f.qc, f.r2, f.s11], f.cx, f.cy)
        };
        let sums = self.ewa_sums_fast::<REP>(l, &sp, tr, fast);
        let (sum, wsum) = match sums {
            Some(sums) => sums,
            None if tr => self.ewa_spans::<REP, true>(l, s, border, &sp),
            None => self.ewa_spans::<REP, false>(l, s, border, &sp),
        };
        if wsum > 0.0 {
            sum / wsum
        } else {
            self.bilinear::<REP>(d, s, border, tc.u, tc.v)
        }
    }

    /// The sums of `fast` (the AVX2 ones), where they apply: repeat on
    /// both axes, a 16-bit copy, a level of power-of-two sides.
    #[inline(always)]
    fn ewa_sums_fast<const REP: bool>(
        &self,
        l: &Level<'_, F::S>,
        sp: &Spans,
        tr: bool,
        fast: Option<FastSums<F::S>>,
    ) -> Option<(Vec4, f32)> {
        let fast = fast?;
        if !(REP && l.mask_w >= 0 && l.mask_h >= 0) {
            return None;
        }
        let l16 = self.fmt.linear16()?;
        Some(fast(l16.level(l.d as usize), l, sp, tr))
    }

    /// The weighted sum and the sum of weights over the texels of `l`
    /// inside the ellipse of `sp`. x runs along each span; it is the texel
    /// column when `TR` is false, the row when true. Texel t (in the order
    /// of the walk) goes to partial sum t mod 8, as in the AVX2 path.
    #[inline(always)]
    fn ewa_spans<const REP: bool, const TR: bool>(
        &self,
        l: &Level<'_, F::S>,
        s: &Sampler,
        border: Vec4,
        sp: &Spans,
    ) -> (Vec4, f32) {
        let table = &*WEIGHTS;
        let lw = l.w as usize;
        let mut acc = Partials::default();
        let mut t = 0usize;
        for j in sp.y0..=sp.y1 {
            let Some(r) = sp.row(j) else {
                continue;
            };
            if REP {
                // Every texel wraps without a border: index the level directly.
                let (ow, on, om, iw, inn, im) = if TR {
                    (1, l.w, l.mask_w, lw, l.h, l.mask_h)
                } else {
                    (lw, l.h, l.mask_h, 1, l.w, l.mask_w)
                };
                let base = repeat_idx(j, on, om) * ow;
                for i in r.i0..=r.i1 {
                    let w = weight(table, sp.q(i, &r));
                    let texel = self.fmt.fetch(l, base + repeat_idx(i, inn, im) * iw);
                    acc.add(t & 7, texel, w);
                    t += 1;
                }
            } else {
                for i in r.i0..=r.i1 {
                    let w = weight(table, sp.q(i, &r));
                    let texel = if TR {
                        self.texel(l, s, border, j, i)
                    } else {
                        self.texel(l, s, border, i, j)
                    };
                    acc.add(t & 7, texel, w);
                    t += 1;
                }
            }
        }
        acc.total()
    }
}

/// EWA's texel sums by another path (the AVX2 one, `ewa_simd::sums`): the
/// 16-bit copy's texels of level `l`, the walk, whether its spans are
/// columns; the same results as `Pyramid::ewa_spans`.
pub(super) type FastSums<S> = fn(&[u64], &Level<'_, S>, &Spans, bool) -> (Vec4, f32);

/// EWA's walk over one level: the rows (spans) of the ellipse Q = qa x^2 +
/// qb x y + qc y^2 <= r2 around (cx, cy), x along the spans, and Q in
/// weight-table steps, (ka x + kb y) x + kc y y.
pub(super) struct Spans {
    pub(super) qa: f32,
    pub(super) qb: f32,
    pub(super) qc: f32,
    pub(super) r2: f32,
    pub(super) inv2a: f32,
    pub(super) ka: f32,
    pub(super) kb: f32,
    pub(super) kc: f32,
    pub(super) cx: f32,
    pub(super) cy: f32,
    /// The first and last row.
    pub(super) y0: i32,
    pub(super) y1: i32,
}

/// One row of [`Spans`]: texels i0..=i1, and the row's terms of Q in table
/// steps (kb y, kc y y).
pub(super) struct Row {
    pub(super) i0: i32,
    pub(super) i1: i32,
    pub(super) bq: f32,
    pub(super) cq: f32,
}

impl Spans {
    /// The walk over Q = qa x^2 + qb x y + qc y^2 <= r2 around (cx, cy);
    /// `hspan` is the variance along y.
    #[inline(always)]
    pub(super) fn new([qa, qb, qc, r2, hspan]: [f32; 5], cx: f32, cy: f32) -> Spans {
        let hy = (r2 * hspan).sqrt();
        // Q in table steps: the weights fall smoothly to zero at the
        // cut-off, a table of exp(-Q/2) - exp(-R2/2) over [0, R2].
        let qscale = WEIGHT_STEPS as f32 / r2;
        Spans {
            qa,
            qb,
            qc,
            r2,
            inv2a: 0.5 / qa,
            ka: qa * qscale,
            kb: qb * qscale,
            kc: qc * qscale,
            cx,
            cy,
            y0: ceil_i32(cy - hy),
            y1: floor_i32(cy + hy),
        }
    }

    /// Row `j`'s span, if it holds a texel.
    #[inline(always)]
    pub(super) fn row(&self, j: i32) -> Option<Row> {
        let (qa, qb, qc, r2) = (self.qa, self.qb, self.qc, self.r2);
        let dy = j as f32 - self.cy;
        // Solve qa dx^2 + qb dy dx + qc dy^2 <= r2 for dx.
        let bq = qb * dy;
        let cq = qc * dy * dy - r2;
        let disc = bq * bq - 4.0 * qa * cq;
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        let i0 = ceil_i32(self.cx + (-bq - sq) * self.inv2a);
        let i1 = floor_i32(self.cx + (-bq + sq) * self.inv2a);
        if i1 < i0 {
            return None;
        }
        Some(Row {
            i0,
            i1,
            bq: self.kb * dy,
            cq: self.kc * dy * dy,
        })
    }

    /// Q in table steps at texel `i` of row `r`.
    #[inline(always)]
    pub(super) fn q(&self, i: i32, r: &Row) -> f32 {
        let dx = i as f32 - self.cx;
        (self.ka * dx + r.bq) * dx + r.cq
    }
}

/// EWA's eight partial sums (texel t of a lookup into sum t mod 8) and
/// their fixed reduction, shared by the portable and the AVX2 path.
#[derive(Default)]
pub(super) struct Partials {
    pub(super) sum: [Vec4; 8],
    pub(super) w: [f32; 8],
}

impl Partials {
    #[inline(always)]
    fn add(&mut self, k: usize, texel: Vec4, w: f32) {
        self.sum[k] += texel * w;
        self.w[k] += w;
    }

    /// The weighted sum and the sum of weights: ((0 + 1) + (2 + 3)) + ((4
    /// + 5) + (6 + 7)).
    #[inline(always)]
    pub(super) fn total(&self) -> (Vec4, f32) {
        let (p, w) = (&self.sum, &self.w);
        (
            ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7])),
            ((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7])),
        )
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
        // The filter's own Q (`Spans::q`), along the axis it walks.
        let (sp, i, j) = if self.s11 > self.s00 {
            let sp = Spans::new(
                [self.qc, self.qb, self.qa, self.r2, self.s00],
                self.cy,
                self.cx,
            );
            (sp, y, x)
        } else {
            let sp = Spans::new(
                [self.qa, self.qb, self.qc, self.r2, self.s11],
                self.cx,
                self.cy,
            );
            (sp, x, y)
        };
        let dy = j as f32 - sp.cy;
        let r = Row {
            i0: i,
            i1: i,
            bq: sp.kb * dy,
            cq: sp.kc * dy * dy,
        };
        let q = sp.q(i, &r);
        if q > WEIGHT_STEPS as f32 {
            return 0.0;
        }
        weight(&WEIGHTS, q)
    }
}

/// Variance of the pixel's box filter, pixel^2 per axis.
pub(super) const PIXEL_VAR: f32 = 1.0 / 12.0;
/// Variance of GL's bilinear reconstruction filter (a tent), texel^2 per axis.
pub(super) const RECON_VAR: f32 = 1.0 / 6.0;
/// Variance of a box over many texels, in units of its width^2.
pub(super) const MIP_VAR: f32 = 1.0 / 12.0;
/// Below this major variance (level-0 texel^2), EWA is magnification: bilinear.
pub(super) const EWA_MAGNIFY_VAR: f32 = 0.25;
/// EWA picks the level nearest the one where the footprint's minor
/// standard deviation is this many texels.
pub(super) const EWA_MINOR_SIGMA: f32 = 0.6;
/// EWA truncates its Gaussian at Q = r^2 = this (2 standard deviations).
pub(super) const EWA_R2: f32 = 4.0;
/// Second moment of exp(-r^2/2) - exp(-R2/2) on r^2 <= R2 over that of
/// exp(-r^2/2), per axis (R2 = 4; numerically integrated).
pub(super) const EWA_MOMENT: f32 = 0.544_321_2;
/// Smallest Gaussian variance EWA applies on a level (texel^2).
pub(super) const EWA_MIN_VAR: f32 = 0.25;

/// Most texels one EWA level may visit (see `ewa_level`).
pub(super) const EWA_MAX_TEXELS: f32 = 4096.0;

/// Steps of the weight table over [0, R2].
pub(super) const WEIGHT_STEPS: usize = 1024;

/// exp(-Q/2) - exp(-R2/2) at Q = k R2 / WEIGHT_STEPS, k = 0..=WEIGHT_STEPS,
/// and one more 0 so that interpolation at the end needs no test.
pub(super) static WEIGHTS: std::sync::LazyLock<[f32; WEIGHT_STEPS + 2]> =
    std::sync::LazyLock::new(|| {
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
