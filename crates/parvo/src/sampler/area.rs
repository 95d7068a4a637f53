//! The `area` filter: the box-weighted integral of the bilinearly
//! reconstructed texture over the pixel's footprint parallelogram, computed
//! line by line from prefix sums.
//!
//! # The integral
//!
//! The footprint P = { c + s a + t b : |s|, |t| <= 1/2 } is the pixel's
//! square mapped by the Jacobian (a, b) (`Footprint`). The filter returns
//! (1 / |P|) ∫_P f, where f is GL's bilinear reconstruction of one level.
//! Along a line of texels (a row, or a column) f is piecewise linear, with
//! a knot at every texel centre, so its integral between any two positions
//! is exact from the antiderivative at the centres,
//! Q_i = ∫ from centre 0 to centre i = sum_{k < i} (t_k + t_{k+1}) / 2,
//! plus the partial texels at both ends. The tables keep the line's running
//! sums P_i of texels instead (`Cell`, `Tables`): 2 Q_i = P_i + P_{i+1} - P_1
//! and t_i = P_{i+1} - P_i, so a chord's end reads three neighbouring cells
//! of one table and no texel of the level.
//!
//! Across the lines, f blends two neighbouring lines linearly. Let G(y) be
//! the exact integral, over the parallelogram's chord at height y, of that
//! blend. The integral across is Simpson's rule on G between breaks: every
//! line (where the blend has a kink) and the two middle vertices (where the
//! chord's ends turn). Between breaks G is a cubic in y (a blend linear in
//! y of integrals quadratic in y), which Simpson integrates exactly, but
//! where a chord's end crosses a texel centre (a kink of the line's
//! reconstruction): the error is there, second order in the span and in
//! the contrast of the texels the end crosses. A chord on a line reads that
//! line alone, so a span costs three line integrals. The result is divided
//! by the same rule's integral of the chord lengths, not by |P|, so that a
//! constant texture returns its constant exactly.
//!
//! Lines run along whichever texture axis the footprint is longer in
//! (rows for a footprint wider than tall, else columns), so the number of
//! nodes is the footprint's shorter extent, in texels of the level read.
//!
//! Exact cells with repeat in both directions (the common case) take
//! `area_rep`: the same sum, its chords from exact integer differences, in
//! passes over chunks of nodes (AVX2 in `area_simd`, bit-identical).
//!
//! # The level
//!
//! Level 0 is exact up to the quadrature across lines. It costs one node
//! per texel of extent, too many for long footprints, so the filter reads
//! the finest level on which the footprint's thickness (its area over its
//! longer side: the smallest width of a parallelogram) spans less than
//! 2 [`AREA_TEXELS`] texels: from AREA_TEXELS to twice that, but on
//! level 0 and the top level. A level-d texel is the box average of
//! 2^d x 2^d texels of level 0, so reading level d blurs P's edges by
//! about 2^d texels of level 0: an error of order 1 / AREA_TEXELS of the
//! contrast at the footprint's edges, against the thickness. One level,
//! not two blended like trilinear: the blend's coarser level carries that
//! error doubled (on plane_grazing with AREA_TEXELS = 2 the single finer
//! level scored 51.5 dB against the blend's 48.2, at about 2/3 of its
//! cost). AREA_TEXELS trades that error for speed: 2 (the choice) scores
//! 51.5 dB on plane_grazing, 1.5 48.5 and 1.25 46.4 at about 0.8 and 0.7 of
//! the cost (docs/filters.md). The result
//! jumps where the level changes, by the difference of two integrals that
//! are both within that error of the exact one. The thickness is at
//! least the longer side over `max_aniso`, which bounds the nodes of one
//! lookup by about 2 (2 max_aniso + 1) AREA_TEXELS (a node per line and
//! two per span).

use super::area_rep::{self, MAX_SPANS};
use super::formats::Format;
use super::level::Level;
use super::lod::{fast_log2, Footprint, LookupInfo};
use super::prefix::{AreaTables, Cell, Tables, EXACT_MAX_SIDE};
use super::taps::floor_frac;
use super::view::Pyramid;
use crate::sampling::{Sampler, TexCoord2D, Wrap};
use glam::{DVec4, Vec4};
use rayon::prelude::*;

/// The footprint's thickness, in texels of the level the filter reads (at
/// least this, less than twice this).
pub(super) const AREA_TEXELS: f32 = 2.0;

impl crate::mipmap::MipPyramid {
    /// Bytes the `area` filter's tables of this pyramid take (made or not):
    /// two prefix sums (along rows and along columns) per texel of every
    /// level, plus a zero at the start of every line, 16 bytes each for
    /// 8-bit colour textures up to 32768 texels a side, 32 bytes each
    /// otherwise.
    pub fn area_tables_byte_size(&self) -> u64 {
        let cells: u64 = self
            .levels()
            .iter()
            .map(|l| {
                let (w, h) = (l.width() as u64, l.height() as u64);
                (w + 1) * h + (h + 1) * w
            })
            .sum();
        let exact = self.linear16().is_some()
            && self
                .levels()
                .iter()
                .all(|l| l.width() as i32 <= EXACT_MAX_SIDE && l.height() as i32 <= EXACT_MAX_SIDE);
        cells * if exact { 16 } else { 32 }
    }

    /// Bytes of the `area` tables made so far (0 until the filter is first used).
    pub fn area_tables_made_byte_size(&self) -> u64 {
        self.area_tables_made()
            .and_then(|t| t.downcast_ref::<AreaTables>())
            .map_or(0, |t| t.byte_size() as u64)
    }

    /// Makes the `area` filter's tables now (they are otherwise made by its
    /// first lookup).
    pub fn prepare_area_sampling(&self) {
        super::dispatch(self, true, None, |_| {});
    }
}

/// The footprint's longer side and its area |a x b| (level-0 texels), or
/// `None` when it has no area to integrate over (a point, a line, or not
/// finite): there the `area` filter is footprint assembly.
pub(super) fn area_extent(fp: &Footprint) -> Option<(f32, f32)> {
    let la = (fp.ax * fp.ax + fp.ay * fp.ay).sqrt();
    let lb = (fp.bx * fp.bx + fp.by * fp.by).sqrt();
    let longest = la.max(lb);
    let cross = (fp.ax * fp.by - fp.ay * fp.bx).abs();
    (cross > 0.0 && longest.is_finite()).then_some((longest, cross))
}

/// A level's lines in one direction.
struct Lines<'t, S, C> {
    level: Level<'t, S>,
    /// n + 1 cells a line.
    cells: &'t [C],
    /// Texels along a line.
    n: i32,
    /// Number of lines.
    count: i32,
    /// Step in `data` along a line, and from one line to the next.
    along: usize,
    stride: usize,
    wrap_along: Wrap,
    wrap_across: Wrap,
}

impl<'a, F: Format + Sync> Pyramid<'a, F> {
    /// The tables of this view's levels.
    pub(super) fn build_area_tables(&self) -> AreaTables {
        let exact = self.fmt.linear16().is_some()
            && self.levels[..self.n]
                .iter()
                .all(|l| l.w <= EXACT_MAX_SIDE && l.h <= EXACT_MAX_SIDE);
        if exact {
            AreaTables::Exact(self.tables())
        } else {
            AreaTables::Float(self.tables())
        }
    }

    fn tables<C: Cell>(&self) -> Tables<C> {
        let levels = &self.levels[..self.n];
        let starts = |cells: &dyn Fn(usize, usize) -> usize| {
            let mut offsets = Vec::with_capacity(levels.len());
            let mut total = 0usize;
            for l in levels {
                offsets.push(total);
                total += cells(l.w as usize, l.h as usize);
            }
            (offsets, total)
        };
        let (row_offsets, row_total) = starts(&|w, h| (w + 1) * h);
        let (col_offsets, col_total) = starts(&|w, h| (h + 1) * w);
        let mut rows = vec![C::ZERO; row_total];
        let mut cols = vec![C::ZERO; col_total];
        for (d, l) in levels.iter().enumerate() {
            let (w, h) = (l.w as usize, l.h as usize);
            let fetch = |i: usize| self.fmt.fetch(l, i);
            // P_0 = 0 (the cells start zeroed), P_{k+1} = P_k + t_k.
            let line = |out: &mut [C], first: usize, step: usize| {
                let mut acc = C::ZERO;
                for (k, o) in out.iter_mut().enumerate().skip(1) {
                    acc = acc.plus(fetch(first + (k - 1) * step));
                    *o = acc;
                }
            };
            let at = row_offsets[d];
            rows[at..at + (w + 1) * h]
                .par_chunks_mut(w + 1)
                .enumerate()
                .for_each(|(j, out)| line(out, j * w, 1));
            let at = col_offsets[d];
            cols[at..at + (h + 1) * w]
                .par_chunks_mut(h + 1)
                .enumerate()
                .for_each(|(i, out)| line(out, i, w));
        }
        Tables {
            row_offsets,
            col_offsets,
            rows,
            cols,
        }
    }
}

impl<'a, F: Format> Pyramid<'a, F> {
    /// The `area` filter; footprint assembly when the pyramid has no tables
    /// or the footprint no area. `scratch`: working memory, and whether the
    /// AVX2 passes may run (their results are the same bit for bit).
    pub(super) fn area<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        scratch: &mut area_rep::Scratch,
    ) -> (Vec4, LookupInfo) {
        match self.area {
            Some(AreaTables::Exact(t)) => self.area_with::<REP, _>(t, fp, s, border, tc, scratch),
            Some(AreaTables::Float(t)) => self.area_with::<REP, _>(t, fp, s, border, tc, scratch),
            None => self.fpa::<REP>(fp, s, border, tc),
        }
    }

    fn area_with<const REP: bool, C: Cell>(
        &self,
        t: &Tables<C>,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        scratch: &mut area_rep::Scratch,
    ) -> (Vec4, LookupInfo) {
        let Some((longest, cross)) = area_extent(fp) else {
            // A point or a line: no area to integrate over.
            return self.fpa::<REP>(fp, s, border, tc);
        };
        let thick = (cross / longest).max(longest / s.aniso_cap());
        // The finest level on which the thickness spans at most
        // 2 AREA_TEXELS texels (at least AREA_TEXELS unless level 0 or the
        // top): one level, not two blended (see the module's docs).
        let lod = s.clamp_lod(fast_log2(thick * (1.0 / AREA_TEXELS)));
        let top = self.n - 1;
        let d = if lod <= 0.0 {
            0
        } else {
            (lod as usize).min(top)
        };
        let (c, nodes) = self.area_level::<REP, C>(t, d, fp, s, border, tc, scratch);
        let info = LookupInfo {
            lod: d as f32,
            probes: nodes as f32,
        };
        (c, info)
    }

    /// The integral on level `d`, and the number of nodes it took.
    #[allow(clippy::too_many_arguments)]
    fn area_level<const REP: bool, C: Cell>(
        &self,
        t: &Tables<C>,
        d: usize,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
        scratch: &mut area_rep::Scratch,
    ) -> (Vec4, usize) {
        let l = &self.levels[d];
        let base = &self.levels[0];
        let kx = l.fw / base.fw;
        let ky = l.fh / base.fh;
        let a = [fp.ax * kx, fp.ay * ky];
        let b = [fp.bx * kx, fp.by * ky];
        let c = [tc.u * l.fw - 0.5, tc.v * l.fh - 0.5];
        let (w, h) = (l.w as usize, l.h as usize);
        let ext_x = a[0].abs() + b[0].abs();
        let ext_y = a[1].abs() + b[1].abs();
        if ext_y <= ext_x {
            let rows = Lines {
                level: *l,
                cells: &t.rows[t.row_offsets[d]..t.row_offsets[d] + (w + 1) * h],
                n: l.w,
                count: l.h,
                along: 1,
                stride: l.w as usize,
                wrap_along: s.wrap_u,
                wrap_across: s.wrap_v,
            };
            self.chords::<REP, C>(&rows, c, a, b, border, scratch)
        } else {
            let cols = Lines {
                level: *l,
                cells: &t.cols[t.col_offsets[d]..t.col_offsets[d] + (h + 1) * w],
                n: l.h,
                count: l.w,
                along: l.w as usize,
                stride: 1,
                wrap_along: s.wrap_v,
                wrap_across: s.wrap_u,
            };
            let swap = |p: [f32; 2]| [p[1], p[0]];
            self.chords::<REP, C>(&cols, swap(c), swap(a), swap(b), border, scratch)
        }
    }

    /// The mean over the parallelogram (c, a, b) of the lines' blend, with
    /// `x` along the lines and `y` across them, and the number of chords.
    fn chords<const REP: bool, C: Cell>(
        &self,
        ln: &Lines<'_, F::S, C>,
        c: [f32; 2],
        a: [f32; 2],
        b: [f32; 2],
        border: Vec4,
        scratch: &mut area_rep::Scratch,
    ) -> (Vec4, usize) {
        // The lowest vertex, and the two chains of edges from it to the
        // highest: a then b on one side, b then a on the other.
        let sa = if a[1] < 0.0 { -1.0 } else { 1.0 };
        let sb = if b[1] < 0.0 { -1.0 } else { 1.0 };
        let (ha, hb) = (a[1].abs(), b[1].abs());
        let ext = ha + hb;
        let lo_x = c[0] - 0.5 * (sa * a[0] + sb * b[0]);
        let lo_y = c[1] - 0.5 * ext;
        let ra = if ha > 0.0 { a[0] / a[1] } else { 0.0 };
        let rb = if hb > 0.0 { b[0] / b[1] } else { 0.0 };
        let (xa, xb) = (sa * a[0], sb * b[0]);
        // The chord at height yr above the lowest vertex.
        // (Strict comparisons: a horizontal edge, ha or hb = 0, is the
        // whole chord at the end it lies on.)
        let chord = |yr: f32| {
            let x1 = if yr < ha {
                yr * ra
            } else {
                xa + (yr - ha) * rb
            };
            let x2 = if yr < hb {
                yr * rb
            } else {
                xb + (yr - hb) * ra
            };
            (lo_x + x1.min(x2), lo_x + x1.max(x2))
        };
        // Exact cells with repeat, chords shorter than area_rep::LONG: the
        // same sum in `area_rep`.
        if let (true, Some(cells)) = (REP, C::exact(ln.cells)) {
            if xa.abs() + xb.abs() < area_rep::LONG {
                let g = area_rep::Geometry {
                    lo_x,
                    lo_y,
                    ha,
                    hb,
                    ra,
                    rb,
                    xa,
                    xb,
                    n: ln.n,
                    count: ln.count,
                };
                return match area_rep::chords(cells, &g, scratch) {
                    Some(r) => r,
                    None => (self.line_point::<REP, C>(ln, c, border), 1),
                };
            }
        }
        // ∫ over the chord at yr of the blend of lines j and j + 1 by f.
        let blend = |yr: f32, j: i32, f: f32| {
            let (x0, x1) = chord(yr);
            if REP {
                return (self.line_pair_repeat::<C>(ln, j, f, x0, x1), x1 - x0);
            }
            let mut v = self.line::<REP, C>(ln, j, x0, x1, border);
            if f > 0.0 {
                let next = self.line::<REP, C>(ln, j.wrapping_add(1), x0, x1, border);
                v += (next - v) * f;
            }
            (v, x1 - x0)
        };
        // ... of the lines around yr.
        let at = |yr: f32| {
            let (j, f) = floor_frac(lo_y + yr);
            blend(yr, j, f)
        };
        // Simpson's rule between consecutive breaks: the lines (where the
        // blend has its kinks) and the two middle vertices (where the
        // chord's ends turn). Between breaks the integrand is a cubic in y
        // but where a chord's end crosses a texel centre.
        let (m0, m1) = (ha.min(hb), ha.max(hb));
        let mut y = 0.0f32;
        let mut g = at(0.0);
        let mut sum = Vec4::ZERO;
        let mut len = 0.0f32;
        let mut chords = 1;
        // The next line above the lowest vertex, relative to it; a break at
        // every line, or every `step` lines where a pyramid cut short
        // (max_lod) leaves more than MAX_SPANS of them.
        let step = (ext * (1.0 / MAX_SPANS)).ceil().max(1.0);
        let mut line = (lo_y.floor() + 1.0) - lo_y;
        // Its index: a chord on a line reads that line alone.
        let mut line_j = (lo_y.floor() as i32).wrapping_add(1);
        while y < ext {
            let mut next = ext.min(line);
            if y < m0 && m0 < next {
                next = m0;
            }
            if y < m1 && m1 < next {
                next = m1;
            }
            let on_line = next == line;
            let j = line_j;
            if on_line {
                line += step;
                line_j = line_j.wrapping_add(step as i32);
            }
            let h = next - y;
            if h > 0.0 {
                let mid = at(y + 0.5 * h);
                let end = if on_line {
                    blend(next, j, 0.0)
                } else {
                    at(next)
                };
                sum += (g.0 + mid.0 * 4.0 + end.0) * (h * (1.0 / 6.0));
                len += (g.1 + mid.1 * 4.0 + end.1) * (h * (1.0 / 6.0));
                g = end;
                chords += 2;
            }
            y = next;
        }
        if len > 0.0 {
            (sum / len, chords)
        } else {
            (self.line_point::<REP, C>(ln, c, border), chords)
        }
    }

    /// The bilinear value at c (a footprint too thin for its chords).
    fn line_point<const REP: bool, C: Cell>(
        &self,
        ln: &Lines<'_, F::S, C>,
        c: [f32; 2],
        border: Vec4,
    ) -> Vec4 {
        let (x0, x1) = (c[0] - 0.5, c[0] + 0.5);
        let (j, f) = floor_frac(c[1]);
        let p = self.line::<REP, C>(ln, j, x0, x1, border);
        let q = self.line::<REP, C>(ln, j.wrapping_add(1), x0, x1, border);
        p + (q - p) * f
    }

    /// Repeat in both directions: ∫ from x0 to x1 of the blend of lines j
    /// and j + 1 by f, the same as two `line` calls blended (the positions'
    /// arithmetic done once for both lines).
    #[inline(always)]
    fn line_pair_repeat<C: Cell>(
        &self,
        ln: &Lines<'_, F::S, C>,
        j: i32,
        f: f32,
        x0: f32,
        x1: f32,
    ) -> Vec4 {
        let n = ln.n;
        let la = wrap_repeat(j, ln.count);
        let lb = wrap_repeat(j.wrapping_add(1), ln.count);
        let (i0, f0) = floor_frac(x0);
        let (i1, f1) = floor_frac(x1);
        let split = |xi: i32| {
            if n & (n - 1) == 0 {
                (xi >> n.trailing_zeros(), xi & (n - 1))
            } else {
                (xi.div_euclid(n), xi.rem_euclid(n))
            }
        };
        let (k0, a0) = split(i0);
        let next = |i: i32| if i + 1 == n { 0 } else { i + 1 };
        let b0 = next(a0);
        if i0 == i1 {
            let m = 0.5 * (f0 + f1);
            let one = |line: usize| {
                let p = line_cells(ln, line);
                let (t0, t1) = (texel(p, a0 as usize), texel(p, b0 as usize));
                t0 + (t1 - t0) * m
            };
            let mut v = one(la);
            if f > 0.0 {
                v += (one(lb) - v) * f;
            }
            return v * (x1 - x0);
        }
        let (k1, a1) = split(i1);
        let b1 = next(a1);
        // The texel after x0 is b0, in the next period where a0 is the last.
        let kb = if b0 == 0 { k0.wrapping_add(1) } else { k0 };
        let ends = ChordEnds {
            a0,
            b0,
            f0,
            a1,
            b1,
            f1,
            periods: k1.wrapping_sub(kb),
        };
        let mut v = self.repeat_chord::<C>(ln, la, &ends);
        if f > 0.0 {
            v += (self.repeat_chord::<C>(ln, lb, &ends) - v) * f;
        }
        v
    }

    /// ∫ over one line of a chord that spans texel centres (repeat).
    #[inline(always)]
    fn repeat_chord<C: Cell>(&self, ln: &Lines<'_, F::S, C>, line: usize, e: &ChordEnds) -> Vec4 {
        let p = line_cells(ln, line);
        let (a0, b0, a1, b1) = (e.a0 as usize, e.b0 as usize, e.a1 as usize, e.b1 as usize);
        // Three neighbouring cells at each end.
        let (s0, s1) = (texel(p, a0), texel(p, b0));
        let (u0, u1) = (texel(p, a1), texel(p, b1));
        let (f0, f1) = (e.f0, e.f1);
        // From x0 to the next centre, the centres between, the last centre
        // to x1: no difference of two large antiderivatives. Between the
        // centres, 2 Q_a1 - 2 Q_b0 = (P_a1 - P_b0) + (P_a1+1 - P_b0+1), and
        // a whole period is P_n.
        let r0 = (s0 + (s1 - s0) * (0.5 * (1.0 + f0))) * (1.0 - f0);
        let e1 = u0 * f1 + (u1 - u0) * (0.5 * f1 * f1);
        // SAFETY: a1 and b0 are texels of the line (< n), and p has n + 1
        // cells.
        let between = unsafe {
            C::span(
                *p.get_unchecked(b0),
                *p.get_unchecked(b0 + 1),
                *p.get_unchecked(a1),
                *p.get_unchecked(a1 + 1),
                *p.get_unchecked(ln.n as usize),
                e.periods,
            )
        };
        r0 + between * 0.5 + e1
    }

    /// ∫ from x0 to x1 of line j's reconstruction (x0 <= x1).
    #[inline(always)]
    fn line<const REP: bool, C: Cell>(
        &self,
        ln: &Lines<'_, F::S, C>,
        j: i32,
        x0: f32,
        x1: f32,
        border: Vec4,
    ) -> Vec4 {
        if REP {
            self.line_pair_repeat::<C>(ln, j, 0.0, x0, x1)
        } else {
            let Some(line) = ln.wrap_across.texel_index(j, ln.count) else {
                return border * (x1 - x0);
            };
            let line = line as usize;
            let f1 = self.general_at(ln, line, x1 as f64, border);
            let f0 = self.general_at(ln, line, x0 as f64, border);
            (f1 - f0).as_vec4()
        }
    }

    #[inline(always)]
    fn texel_of<C>(&self, ln: &Lines<'_, F::S, C>, line: usize, i: i32) -> Vec4 {
        self.fmt
            .fetch(&ln.level, line * ln.stride + i as usize * ln.along)
    }

    /// The antiderivative of line `line` at x (0 at texel centre 0), any wrap
    /// mode along, in f64.
    fn general_at<C: Cell>(
        &self,
        ln: &Lines<'_, F::S, C>,
        line: usize,
        x: f64,
        border: Vec4,
    ) -> DVec4 {
        let n = ln.n;
        let nf = n as f64;
        let t = |i: i32| self.texel_of(ln, line, i).as_dvec4();
        let p = line_cells(ln, line);
        let p1 = p[1].get();
        // Q_i = (P_i + P_i+1 - P_1) / 2.
        let q = |i: i32| (p[i as usize].get() + p[i as usize + 1].get() - p1) * 0.5;
        // Between the centres of texels 0 and n - 1.
        let interior = |x: f64| {
            if n == 1 {
                return DVec4::ZERO;
            }
            let i = (x.floor() as i32).clamp(0, n - 2);
            let f = x - i as f64;
            let (a, b) = (t(i), t(i + 1));
            q(i) + a * f + (b - a) * (0.5 * f * f)
        };
        // ∫ from 0 to f of the ramp from a to b over one texel.
        let ramp = |a: DVec4, b: DVec4, f: f64| a * f + (b - a) * (0.5 * f * f);
        let (first, last, q_last) = (t(0), t(n - 1), q(n - 1));
        match ln.wrap_along {
            Wrap::Repeat => {
                let k = (x / nf).floor();
                let xr = x - k * nf;
                let period = q_last + (last + first) * 0.5;
                let v = if xr <= nf - 1.0 {
                    interior(xr)
                } else {
                    q_last + ramp(last, first, xr - (nf - 1.0))
                };
                v + period * k
            }
            Wrap::MirroredRepeat => {
                let k = (x / (2.0 * nf)).floor();
                let xr = x - k * 2.0 * nf;
                let period = q_last * 2.0 + last + first;
                let v = if xr <= nf - 1.0 {
                    interior(xr)
                } else if xr <= nf {
                    q_last + last * (xr - (nf - 1.0))
                } else if xr <= 2.0 * nf - 1.0 {
                    q_last + last + (q_last - interior(2.0 * nf - 1.0 - xr))
                } else {
                    q_last * 2.0 + last + first * (xr - (2.0 * nf - 1.0))
                };
                v + period * k
            }
            Wrap::ClampToEdge | Wrap::ClampToBorder => {
                let (l, r) = if ln.wrap_along == Wrap::ClampToEdge {
                    (first, last)
                } else {
                    (border.as_dvec4(), border.as_dvec4())
                };
                if x <= -1.0 {
                    -(l + first) * 0.5 + l * (x + 1.0)
                } else if x < 0.0 {
                    let s = x + 1.0;
                    -(l * (1.0 - s) + (first - l) * (0.5 * (1.0 - s * s)))
                } else if x <= nf - 1.0 {
                    interior(x)
                } else if x < nf {
                    q_last + ramp(last, r, x - (nf - 1.0))
                } else {
                    q_last + (last + r) * 0.5 + r * (x - nf)
                }
            }
        }
    }
}

/// A chord's ends on a line (repeat): texels a and b = a + 1 (wrapped)
/// around each end at fractions f, and the whole periods between the texel
/// after the first end (b0) and the last end's a1.
struct ChordEnds {
    a0: i32,
    b0: i32,
    f0: f32,
    a1: i32,
    b1: i32,
    f1: f32,
    periods: i32,
}

/// Texel i (< n) of a line from its n + 1 cells.
#[inline(always)]
fn texel<C: Cell>(p: &[C], i: usize) -> Vec4 {
    debug_assert!(i + 1 < p.len());
    // SAFETY: i is a texel of the line (the callers wrap it into 0..n) and
    // the line has n + 1 cells.
    unsafe { C::diff(*p.get_unchecked(i), *p.get_unchecked(i + 1)) }
}

/// The n + 1 cells of line `line`.
#[inline(always)]
fn line_cells<'t, S, C>(ln: &Lines<'t, S, C>, line: usize) -> &'t [C] {
    let row = ln.n as usize + 1;
    debug_assert!((line + 1) * row <= ln.cells.len());
    // SAFETY: the callers wrap `line` into 0..count, and the level's cells
    // are count lines of n + 1.
    unsafe { ln.cells.get_unchecked(line * row..line * row + row) }
}

/// i wrapped into 0..n (repeat).
#[inline(always)]
fn wrap_repeat(i: i32, n: i32) -> usize {
    if n & (n - 1) == 0 {
        (i & (n - 1)) as usize
    } else {
        i.rem_euclid(n) as usize
    }
}
