//! Level of detail: the footprint in level-0 texels, the level a lookup
//! reads, and the settings that bound it (bias, range, anisotropy cap).

use crate::sampling::{Sampler, TexCoord2D};

/// Where a lookup landed in the pyramid, for visual debugging and tests.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LookupInfo {
    /// The level of detail used (0 for nearest and bilinear and on magnification).
    pub lod: f32,
    /// Number of probes (fpa), or the footprint's capped axis ratio (ewa); 1 otherwise.
    pub probes: f32,
}

/// The Jacobian of (u, v) in texels of level 0: a = d/dx, b = d/dy.
#[derive(Clone, Copy, Debug)]
pub(super) struct Footprint {
    pub(super) ax: f32,
    pub(super) ay: f32,
    pub(super) bx: f32,
    pub(super) by: f32,
}

impl Footprint {
    #[inline]
    pub(super) fn new(w: f32, h: f32, tc: &TexCoord2D) -> Footprint {
        let clean = |d: f32| if d.is_finite() { d } else { 0.0 };
        Footprint {
            ax: clean(tc.dudx) * w,
            ay: clean(tc.dvdx) * h,
            bx: clean(tc.dudy) * w,
            by: clean(tc.dvdy) * h,
        }
    }

    /// GL's rho^2: the squared length of the longer of the footprint's two
    /// edge vectors, max(|a|^2, |b|^2) (not a bounding square of the footprint).
    #[inline]
    pub(super) fn rho2(&self) -> f32 {
        let la = self.ax * self.ax + self.ay * self.ay;
        let lb = self.bx * self.bx + self.by * self.by;
        la.max(lb)
    }

    /// The trilinear level: lambda = log2(rho) = log2(rho^2) / 2, plus the
    /// bias, clamped to the sampler's range (not to the pyramid's levels).
    #[inline(always)]
    pub(super) fn square_lod(&self, s: &Sampler) -> f32 {
        s.clamp_lod(0.5 * fast_log2(self.rho2()))
    }
}

impl Sampler {
    /// `max_aniso` clamped to [1, MAX_ANISO_LIMIT] (NaN counts as 1).
    #[inline]
    pub(super) fn aniso_cap(&self) -> f32 {
        if self.max_aniso >= 1.0 {
            self.max_aniso.min(MAX_ANISO_LIMIT)
        } else {
            1.0
        }
    }

    /// The sampler with NaN level-of-detail settings replaced by their
    /// defaults, so that the hot paths can clamp with plain comparisons.
    pub(super) fn sanitized(&self) -> Sampler {
        let d = Sampler::default();
        let or = |x: f32, def: f32| if x.is_nan() { def } else { x };
        Sampler {
            lod_bias: or(self.lod_bias, d.lod_bias),
            min_lod: or(self.min_lod, d.min_lod),
            max_lod: or(self.max_lod, d.max_lod),
            ..*self
        }
    }

    /// lod + bias clamped to [min_lod, max_lod]; never NaN on a sanitized
    /// sampler (a NaN lod falls to min_lod).
    #[inline(always)]
    pub(super) fn clamp_lod(&self, lod: f32) -> f32 {
        let l = lod + self.lod_bias;
        let l = if l > self.min_lod { l } else { self.min_lod };
        if l < self.max_lod {
            l
        } else {
            self.max_lod
        }
    }
}

/// Largest anisotropy honoured, whatever the sampler asks for: bounds the
/// work of one lookup.
pub const MAX_ANISO_LIMIT: f32 = 64.0;

/// log2(x) for x > 0 from the exponent bits and a polynomial in the mantissa
/// (max error 2.2e-5, exact at powers of two, monotonic); -inf for 0,
/// NaN for NaN. Avoids a libm call per lookup.
#[inline(always)]
pub(super) fn fast_log2(x: f32) -> f32 {
    if x.is_nan() || x <= 0.0 || x == f32::INFINITY {
        return if x == 0.0 {
            f32::NEG_INFINITY
        } else {
            x.log2()
        };
    }
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    if e == -127 {
        return x.log2(); // subnormal
    }
    // m in [1, 2); log2(m) = log2(1 + t) by a least-squares quintic with
    // p(0) = 0 and p(1) = 1.
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let t = m - 1.0;
    let p = t
        * (1.441_740_3
            + t * (-0.707_770_2 + t * (0.412_344_2 + t * (-0.190_319_03 + t * 0.044_004_69))));
    e as f32 + p
}

/// The unit major eigenvector of [[sxx, sxy], [sxy, syy]] for an
/// eigenvalue l_major of it: the principal axis of a footprint (fpa, ewa
/// and the inspector's trace take it from here).
#[inline(always)]
pub(super) fn major_direction(sxx: f32, sxy: f32, syy: f32, l_major: f32) -> (f32, f32) {
    let tr = sxx + syy;
    if sxy.abs() > 1e-20 * tr.max(1e-30) {
        let (x, y) = (l_major - syy, sxy);
        let len = (x * x + y * y).sqrt();
        (x / len, y / len)
    } else if sxx >= syy {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    }
}
