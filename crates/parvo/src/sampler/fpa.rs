//! Footprint assembly (Schilling et al. 1996): square trilinear probes
//! spaced evenly along the footprint's major axis.

use super::formats::Format;
use super::lod::{fast_log2, major_direction, Footprint, LookupInfo};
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
        // The footprint's principal direction e (in level-0 texels): the
        // major axis of J J^T, where J = (a b) is the Jacobian. The probes
        // span the parallelogram's extent along e, |a.e| + |b.e| (|a| for
        // a rectangle, up to |a| + |b| for a sheared one), and the minor
        // width is the area over that extent.
        let sxx = fp.ax * fp.ax + fp.bx * fp.bx;
        let sxy = fp.ax * fp.ay + fp.bx * fp.by;
        let syy = fp.ay * fp.ay + fp.by * fp.by;
        let tr = sxx + syy;
        let disc = ((sxx - syy) * (sxx - syy) * 0.25 + sxy * sxy).sqrt();
        let l_major = 0.5 * tr + disc;
        let l_minor = (0.5 * tr - disc).max(0.0);
        let (ex, ey) = major_direction(sxx, sxy, syy, l_major);
        let (pa, pb) = (
            (fp.ax * ex + fp.ay * ey).abs(),
            (fp.bx * ex + fp.by * ey).abs(),
        );
        let major = pa + pb;
        let major = if major.is_finite() { major } else { 0.0 };
        // The pixel's box maps to a density along e that is the convolution
        // of two boxes, |a.e| and |b.e| wide: a trapezoid whose plateau is
        // `shape` of the extent (0: a box, the probes weigh the same).
        let shape = if major > 0.0 { pa.min(pb) / major } else { 0.0 };
        // The probe axis in (u, v) units.
        let (w0, h0) = (self.levels[0].fw, self.levels[0].fh);
        let (mu, mv) = (ex * major / w0, ey * major / h0);
        let area = (fp.ax * fp.by - fp.ay * fp.bx).abs();
        let minor = if major > 0.0 { area / major } else { 0.0 };
        let max_aniso = s.aniso_cap();
        // The ellipse's axis ratio (of the singular values of J): 1 for
        // any square footprint, rotated or not.
        let ratio = if l_minor > 0.0 {
            (l_major / l_minor).sqrt()
        } else {
            f32::INFINITY
        };
        // A hair of tolerance so that rounding does not turn a square into two probes.
        let n = (ratio * (1.0 - 1e-5)).ceil().clamp(1.0, max_aniso.floor());
        if n <= 1.0 {
            // One probe: trilinear itself.
            let (c, info) = self.trilinear::<REP>(s, border, tc);
            return (
                c,
                LookupInfo {
                    probes: 1.0,
                    ..info
                },
            );
        }
        let probe = (major / n).max(minor);
        let lod = s.clamp_lod(fast_log2(probe));
        let info = LookupInfo {
            lod: lod.max(0.0),
            probes: n,
        };
        let count = n as usize;
        if lod <= 0.0 {
            return (
                self.probe_line::<REP>(0, count, shape, mu, mv, s, border, tc),
                info,
            );
        }
        let top = self.n - 1;
        if lod >= top as f32 {
            return (
                self.probe_line::<REP>(top, count, shape, mu, mv, s, border, tc),
                info,
            );
        }
        let (d0, t) = floor_frac(lod);
        let d0 = d0 as usize;
        let c0 = self.probe_line::<REP>(d0, count, shape, mu, mv, s, border, tc);
        if t == 0.0 {
            return (c0, info);
        }
        // The same probes on the next level (as hardware does): fewer would
        // space them up to two of its texels apart, and the result would
        // jump where the fraction wraps to the next integer level.
        let c1 = self.probe_line::<REP>(d0 + 1, count, shape, mu, mv, s, border, tc);
        (c0 + (c1 - c0) * t, info)
    }

    /// Weighted mean of `count` bilinear probes on level `d`, evenly spaced
    /// along the axis (mu, mv) through the lookup's centre; probe i at
    /// t in (-1/2, 1/2) weighs min(shape, 1/2 - |t|) (all the same for
    /// shape 0).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn probe_line<const REP: bool>(
        &self,
        d: usize,
        count: usize,
        shape: f32,
        mu: f32,
        mv: f32,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> Vec4 {
        let inv = 1.0 / count as f32;
        let l = &self.levels[d];
        let mut sum = Vec4::ZERO;
        if shape > 0.0 {
            let mut wsum = 0.0f32;
            for i in 0..count {
                let t = (i as f32 + 0.5) * inv - 0.5;
                let w = shape.min(0.5 - t.abs());
                sum += self.bilinear_on::<REP>(l, s, border, tc.u + mu * t, tc.v + mv * t) * w;
                wsum += w;
            }
            return sum * (1.0 / wsum);
        }
        for i in 0..count {
            let t = (i as f32 + 0.5) * inv - 0.5;
            sum += self.bilinear_on::<REP>(l, s, border, tc.u + mu * t, tc.v + mv * t);
        }
        sum * inv
    }
}
