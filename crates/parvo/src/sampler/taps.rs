//! Texel taps: one texel after wrapping, `nearest`, and GL's bilinear tap
//! (GL_LINEAR) on one level, with the grid arithmetic they share.

use super::formats::Format;
use super::level::Level;
use super::view::Pyramid;
use crate::sampling::Sampler;
use glam::Vec4;

impl<'a, F: Format> Pyramid<'a, F> {
    /// One texel of `lvl` after wrapping, premultiplied.
    #[inline(always)]
    pub(super) fn texel(
        &self,
        lvl: &Level<'a, F::S>,
        s: &Sampler,
        border: Vec4,
        i: i32,
        j: i32,
    ) -> Vec4 {
        match (
            s.wrap_u.texel_index(i, lvl.w),
            s.wrap_v.texel_index(j, lvl.h),
        ) {
            (Some(x), Some(y)) => self
                .fmt
                .fetch(lvl, y as usize * lvl.w as usize + x as usize),
            _ => border,
        }
    }

    #[inline(always)]
    pub(super) fn nearest(&self, s: &Sampler, border: Vec4, u: f32, v: f32) -> Vec4 {
        let l = &self.levels[0];
        let i = floor_frac(u * l.fw).0;
        let j = floor_frac(v * l.fh).0;
        self.texel(l, s, border, i, j)
    }

    /// GL_LINEAR on level `d`.
    #[inline(always)]
    pub(super) fn bilinear<const REP: bool>(
        &self,
        d: usize,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        self.bilinear_on::<REP>(&self.levels[d], s, border, u, v)
    }

    /// GL_LINEAR on level `l`.
    #[inline(always)]
    pub(super) fn bilinear_on<const REP: bool>(
        &self,
        l: &Level<'a, F::S>,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        let x = u * l.fw - 0.5;
        let y = v * l.fh - 0.5;
        let (x0, fx) = floor_frac(x);
        let (y0, fy) = floor_frac(y);
        let (t00, t10, t01, t11);
        if REP {
            // Fast path: all four indices wrap without a border.
            let xa = repeat(x0, l.w, l.mask_w);
            let xb = repeat(x0.wrapping_add(1), l.w, l.mask_w);
            let ya = repeat(y0, l.h, l.mask_h);
            let yb = repeat(y0.wrapping_add(1), l.h, l.mask_h);
            [t00, t10, t01, t11] = self.fmt.fetch_quad(l, xa, xb, ya, yb);
        } else {
            t00 = self.texel(l, s, border, x0, y0);
            t10 = self.texel(l, s, border, x0.wrapping_add(1), y0);
            t01 = self.texel(l, s, border, x0, y0.wrapping_add(1));
            t11 = self.texel(l, s, border, x0.wrapping_add(1), y0.wrapping_add(1));
        }
        let a = t00 + (t10 - t00) * fx;
        let b = t01 + (t11 - t01) * fx;
        a + (b - a) * fy
    }
}

/// `Wrap::Repeat` on an axis of `n` texels with its `pow2_mask`.
#[inline(always)]
fn repeat(i: i32, n: i32, mask: i32) -> usize {
    if mask >= 0 {
        (i & mask) as usize
    } else {
        i.rem_euclid(n) as usize
    }
}

/// floor(x) as an integer and the fraction x - floor(x), without a libm call
/// (baseline x86-64 has no rounding instruction). Saturates beyond i32.
#[inline(always)]
pub(super) fn floor_frac(x: f32) -> (i32, f32) {
    let i = trunc_i32(x);
    let i = i.wrapping_sub(((i as f32) > x) as i32);
    (i, x - i as f32)
}

/// x truncated toward zero; out of range or NaN gives i32::MIN (x86's
/// "integer indefinite") or saturates elsewhere. Either is safe: indices
/// are wrapped or clamped afterwards.
#[inline(always)]
fn trunc_i32(x: f32) -> i32 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE is part of the x86-64 baseline; cvttss2si is defined
        // for every input.
        unsafe { std::arch::x86_64::_mm_cvttss_si32(std::arch::x86_64::_mm_set_ss(x)) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x as i32
    }
}
