//! Trilinear filtering (GL_LINEAR_MIPMAP_LINEAR): bilinear on the two levels
//! around GL's level log2(rho), rho = max(|a|, |b|), blended by the fraction.

use super::formats::Format;
use super::lod::LookupInfo;
use super::taps::floor_frac;
use super::view::Pyramid;
use crate::sampling::{Sampler, TexCoord2D};
use glam::Vec4;

impl<F: Format> Pyramid<'_, F> {
    /// Bilinear on the two levels around `lod` (already clamped), blended.
    #[inline(always)]
    pub(super) fn trilinear_at<const REP: bool>(
        &self,
        lod: f32,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        if lod <= 0.0 {
            return self.bilinear::<REP>(0, s, border, u, v);
        }
        let top = (self.n - 1) as f32;
        if lod >= top {
            return self.bilinear::<REP>(self.n - 1, s, border, u, v);
        }
        let (d0, t) = floor_frac(lod);
        let d0 = d0 as usize;
        // 0 < lod < n - 1 <= MAX_LEVELS - 1, so d0 + 1 < MAX_LEVELS.
        debug_assert!(d0 + 1 < self.n);
        // SAFETY: d0 + 1 < n <= MAX_LEVELS, the array's length.
        let (la, lb) = unsafe {
            (
                self.levels.get_unchecked(d0),
                self.levels.get_unchecked(d0 + 1),
            )
        };
        let c0 = self.bilinear_on::<REP>(la, s, border, u, v);
        if t == 0.0 {
            return c0;
        }
        let c1 = self.bilinear_on::<REP>(lb, s, border, u, v);
        c0 + (c1 - c0) * t
    }

    /// Trilinear at GL's level of the footprint, log2(max(|a|, |b|)).
    #[inline(always)]
    pub(super) fn trilinear<const REP: bool>(
        &self,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        let lod = self.footprint(tc).square_lod(s);
        let info = LookupInfo {
            lod: lod.clamp(0.0, (self.n - 1) as f32),
            probes: 1.0,
        };
        (self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v), info)
    }
}
