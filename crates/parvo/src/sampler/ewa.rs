//! Elliptical weighted average (Heckbert 1989): a Gaussian over the
//! footprint's ellipse, on the two levels around the one where its minor
//! standard deviation is one texel.

use super::formats::Format;
use super::lod::{fast_log2, Footprint, LookupInfo};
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
        let (ex, ey) = if sxy.abs() > 1e-20 * tr.max(1e-30) {
            let (x, y) = (l_major - syy, sxy);
            let len = (x * x + y * y).sqrt();
            (x / len, y / len)
        } else if sxx >= syy {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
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
        if l_major.is_nan() || l_major <= EWA_MAGNIFY_VAR {
            // The whole footprint is smaller than a texel (sigma < 1/2):
            // magnification, where GL's bilinear is the reference.
            return (self.bilinear::<REP>(0, s, border, tc.u, tc.v), info);
        }
        let top = (self.n - 1) as f32;
        let lod = lod.clamp(0.0, top);
        let d0 = lod.floor();
        let t = lod - d0;
        let d0 = d0 as usize;
        let cov = [l_major, l_minor, ex, ey];
        let c0 = self.ewa_level::<REP>(d0, cov, s, border, tc);
        if t == 0.0 || d0 + 1 >= self.n {
            return (c0, info);
        }
        let c1 = self.ewa_level::<REP>(d0 + 1, cov, s, border, tc);
        (c0 + (c1 - c0) * t, info)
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
        // Scale from level-0 texels to level-d texels, per axis.
        let kx = l.fw / base.fw;
        let ky = l.fh / base.fh;
        let [lmaj, lmin, ex, ey] = cov;
        // The target covariance, in level-d texels, less what the level's own
        // box prefilter already did (1/12 texel^2 per axis), kept wide enough
        // to be resolved by the texel grid.
        let min_var = EWA_MIN_VAR;
        // A level-d texel averages 2^d x 2^d texels of level 0: variance
        // (4^d - 1)/12 level-0 texel^2, (1 - 4^-d)/12 of its own.
        let mip_var = MIP_VAR * (1.0 - kx * ky);
        let r2 = EWA_R2;
        let s00 = ((lmaj * ex * ex + lmin * ey * ey) * kx * kx - mip_var).max(min_var);
        let s01 = (lmaj - lmin) * ex * ey * kx * ky;
        let s11 = ((lmaj * ey * ey + lmin * ex * ex) * ky * ky - mip_var).max(min_var);
        let mut det = s00 * s11 - s01 * s01;
        if det.is_nan() || det <= 0.0 {
            return self.bilinear::<REP>(d, s, border, tc.u, tc.v);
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
        let qa = s11 / det;
        let qb = -2.0 * s01 / det;
        let qc = s00 / det;
        let cx = tc.u * l.fw - 0.5;
        let cy = tc.v * l.fh - 0.5;
        let hy = (r2 * s11).sqrt();
        let y0 = (cy - hy).ceil() as i32;
        let y1 = (cy + hy).floor() as i32;
        // Weights fall smoothly to zero at the cut-off.
        let tail = gauss(r2);
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0f32;
        for j in y0..=y1 {
            let dy = j as f32 - cy;
            // Solve qa dx^2 + qb dy dx + qc dy^2 <= r2 for dx.
            let bq = qb * dy;
            let cq = qc * dy * dy - r2;
            let disc = bq * bq - 4.0 * qa * cq;
            if disc < 0.0 {
                continue;
            }
            let sq = disc.sqrt();
            let xa = cx + (-bq - sq) / (2.0 * qa);
            let xb = cx + (-bq + sq) / (2.0 * qa);
            let i0 = xa.ceil() as i32;
            let i1 = xb.floor() as i32;
            for i in i0..=i1 {
                let dx = i as f32 - cx;
                let q = qa * dx * dx + qb * dx * dy + qc * dy * dy;
                let w = gauss(q) - tail;
                sum += self.texel(l, s, border, i, j) * w;
                wsum += w;
            }
        }
        if wsum > 0.0 {
            sum / wsum
        } else {
            self.bilinear::<REP>(d, s, border, tc.u, tc.v)
        }
    }
}

/// Variance of GL's bilinear reconstruction filter (a tent), texel^2 per axis.
const RECON_VAR: f32 = 1.0 / 6.0;
/// Variance of a box over many texels, in units of its width^2.
const MIP_VAR: f32 = 1.0 / 12.0;
/// EWA picks the level where the footprint's minor standard deviation is this many texels.
const EWA_MINOR_SIGMA: f32 = 1.0;
/// Below this major variance (level-0 texel^2), EWA is magnification: bilinear.
const EWA_MAGNIFY_VAR: f32 = 0.25;
/// EWA truncates its Gaussian at Q = r^2 = this (3 standard deviations).
const EWA_R2: f32 = 9.0;
/// Smallest Gaussian variance EWA applies on a level (texel^2).
const EWA_MIN_VAR: f32 = 0.25;

/// Most texels one EWA level may visit (see `ewa_level`).
const EWA_MAX_TEXELS: f32 = 4096.0;

/// exp(-q/2), for q in [0, 4] (and beyond), accurate to about 1e-6 relative.
#[inline(always)]
fn gauss(q: f32) -> f32 {
    (-0.5 * q).exp()
}
