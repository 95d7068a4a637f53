//! Footprint assembly (Schilling et al. 1996): square trilinear probes
//! spaced evenly along the footprint's major axis.

use super::formats::Format;
use super::lod::{fast_log2, Footprint, LookupInfo};
use super::taps::floor_frac;
use super::view::Pyramid;
use crate::sampling::{Sampler, TexCoord2D};
use glam::Vec4;

impl<F: Format> Pyramid<'_, F> {
    /// Footprint assembly of the lookup `tc` with footprint `fp`.
    pub(super) fn fpa<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        let la2 = fp.ax * fp.ax + fp.ay * fp.ay;
        let lb2 = fp.bx * fp.bx + fp.by * fp.by;
        // Major axis in (u, v) units and in texels.
        let (major2, mu, mv) = if la2 >= lb2 {
            (la2, tc.dudx, tc.dvdx)
        } else {
            (lb2, tc.dudy, tc.dvdy)
        };
        let major = major2.sqrt();
        let area = (fp.ax * fp.by - fp.ay * fp.bx).abs();
        let minor = if major > 0.0 { area / major } else { 0.0 };
        let max_aniso = s.aniso_cap();
        let ratio = if minor > 0.0 {
            major / minor
        } else {
            f32::INFINITY
        };
        // A hair of tolerance so that rounding does not turn a square into two probes.
        let n = (ratio * (1.0 - 1e-5)).ceil().clamp(1.0, max_aniso.floor());
        let probe = (major / n).max(minor);
        let lod = s.clamp_lod(fast_log2(probe));
        let info = LookupInfo {
            lod: lod.max(0.0),
            probes: n,
        };
        if n <= 1.0 {
            return (self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v), info);
        }
        let count = n as usize;
        if lod <= 0.0 {
            return (
                self.probe_line::<REP>(0, count, mu, mv, s, border, tc),
                info,
            );
        }
        let top = self.n - 1;
        if lod >= top as f32 {
            return (
                self.probe_line::<REP>(top, count, mu, mv, s, border, tc),
                info,
            );
        }
        let (d0, t) = floor_frac(lod);
        let d0 = d0 as usize;
        let c0 = self.probe_line::<REP>(d0, count, mu, mv, s, border, tc);
        if t == 0.0 {
            return (c0, info);
        }
        // The next level's texels are twice as large: half the probes keep
        // the same spacing in its texels.
        let c1 = self.probe_line::<REP>(d0 + 1, count.div_ceil(2), mu, mv, s, border, tc);
        (c0 + (c1 - c0) * t, info)
    }

    /// Mean of `count` bilinear probes on level `d`, evenly spaced along the
    /// axis (mu, mv) through the lookup's centre.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn probe_line<const REP: bool>(
        &self,
        d: usize,
        count: usize,
        mu: f32,
        mv: f32,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> Vec4 {
        let inv = 1.0 / count as f32;
        let l = &self.levels[d];
        let mut sum = Vec4::ZERO;
        for i in 0..count {
            let t = (i as f32 + 0.5) * inv - 0.5;
            sum += self.bilinear_on::<REP>(l, s, border, tc.u + mu * t, tc.v + mv * t);
        }
        sum * inv
    }
}
