//! The `area` filter's chord integrals on exact cells (the 16-bit copy of
//! 8-bit colour textures) with repeat in both directions: the common case,
//! and the one the benchmarks measure.
//!
//! A chord from x0 to x1 on a line is A(x1) - A(x0), A the antiderivative
//! of the line's reconstruction. At x = k n + a + f (period k, texel a, f in
//! [0, 1)), with b the texel after a (0 after the last),
//! A(x) = k P_n + Q_a + t_a f + (t_b - t_a) f^2 / 2 and
//! 2 Q_a = P_a + P_{a+1} - P_1, so
//!
//! 2 (A(x1) - A(x0)) = [(P_a1 + P_a1+1) - (P_a0 + P_a0+1) + 2 (k1 - k0) P_n]
//!                     + 2 [r(x1) - r(x0)],  r(x) = t_a f + (t_b - t_a) f^2 / 2.
//!
//! The bracket is a difference of integers, computed exactly in wrapping
//! 32-bit arithmetic (the true value is at most 2 (x1 - x0 + 1) 2^15, within
//! i32 for chords shorter than [`LONG`] texels; longer ones take the general
//! path), then converted once; r is at most a texel. Each end reads four
//! cells (P_a, P_a+1, P_b, P_b+1: three distinct but at the last texel), the
//! same whether the chord lies within one texel or spans periods: no branch
//! on either, and no 64-bit arithmetic. The position arithmetic of the ends
//! is done once for the two lines a blend reads.
//!
//! The Simpson sum is that of `area` (the same breaks, nodes and order of
//! accumulation), in three passes over chunks of [`CHUNK`] nodes: the
//! breaks (scalar), the nodes' positions ([`Ends`]: the chord, its ends,
//! the lines; eight nodes at a time in AVX2 where the CPU has it,
//! `area_simd`, bit-identical to [`ends_scalar`]), then the nodes' values
//! from the cells and their sum.

pub(super) use super::area_nodes::{Ends, Geometry, Nodes, CHUNK};
use super::taps::floor_frac;
use glam::Vec4;

/// Most spans between breaks of one lookup's Simpson sum (see `area`'s
/// `chords`).
pub(super) const MAX_SPANS: f32 = 1024.0;

/// Chords at least this long (texels of the level) take the general path.
pub(super) const LONG: f32 = 16384.0;

/// Four channels of wrapping 32-bit integers.
#[derive(Clone, Copy)]
struct I4(
    #[cfg(target_arch = "x86_64")] std::arch::x86_64::__m128i,
    #[cfg(not(target_arch = "x86_64"))] [u32; 4],
);

#[cfg(target_arch = "x86_64")]
impl I4 {
    #[inline(always)]
    fn load(c: &[u32; 4]) -> I4 {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86-64 baseline; an unaligned load
        // of 16 bytes.
        unsafe { I4(_mm_loadu_si128(c.as_ptr() as *const __m128i)) }
    }
    #[inline(always)]
    fn add(self, o: I4) -> I4 {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { I4(std::arch::x86_64::_mm_add_epi32(self.0, o.0)) }
    }
    #[inline(always)]
    fn sub(self, o: I4) -> I4 {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { I4(std::arch::x86_64::_mm_sub_epi32(self.0, o.0)) }
    }
    /// `self * k`, wrapping (the low halves of SSE2's 32 x 32 -> 64-bit
    /// products, which are the same for signed and unsigned operands).
    #[inline(always)]
    fn mul(self, k: i32) -> I4 {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe {
            let k = _mm_set1_epi32(k);
            let even = _mm_mul_epu32(self.0, k);
            let odd = _mm_mul_epu32(_mm_srli_epi64(self.0, 32), k);
            I4(_mm_unpacklo_epi32(
                _mm_shuffle_epi32(even, 0b10_00_10_00),
                _mm_shuffle_epi32(odd, 0b10_00_10_00),
            ))
        }
    }
    /// The channels as signed integers, converted to f32.
    #[inline(always)]
    fn to_f32(self) -> Vec4 {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { Vec4::from(std::arch::x86_64::_mm_cvtepi32_ps(self.0)) }
    }
}

#[cfg(not(target_arch = "x86_64"))]
impl I4 {
    #[inline(always)]
    fn load(c: &[u32; 4]) -> I4 {
        I4(*c)
    }
    #[inline(always)]
    fn add(self, o: I4) -> I4 {
        I4(std::array::from_fn(|k| self.0[k].wrapping_add(o.0[k])))
    }
    #[inline(always)]
    fn sub(self, o: I4) -> I4 {
        I4(std::array::from_fn(|k| self.0[k].wrapping_sub(o.0[k])))
    }
    #[inline(always)]
    fn mul(self, k: i32) -> I4 {
        I4(std::array::from_fn(|c| self.0[c].wrapping_mul(k as u32)))
    }
    #[inline(always)]
    fn to_f32(self) -> Vec4 {
        let f = |k: usize| self.0[k] as i32 as f32;
        Vec4::new(f(0), f(1), f(2), f(3))
    }
}

/// One end of a chord on a line of n texels (repeat): period k, texel a,
/// the texel b after it, the fraction f past a's centre and f^2 / 2.
#[derive(Clone, Copy, Default)]
struct End {
    k: i32,
    a: usize,
    b: usize,
    f: f32,
    half_f2: f32,
}

impl End {
    #[inline(always)]
    pub(super) fn new(x: f32, n: i32) -> End {
        let (i, f) = floor_frac(x);
        let (k, a) = if n & (n - 1) == 0 {
            (i >> n.trailing_zeros(), i & (n - 1))
        } else {
            (i.div_euclid(n), i.rem_euclid(n))
        };
        let b = if a + 1 == n { 0 } else { a + 1 };
        End {
            k,
            a: a as usize,
            b: b as usize,
            f,
            half_f2: 0.5 * f * f,
        }
    }

    /// P_a + P_a+1 and r (see the module's docs) on the line of cells `p`.
    #[inline(always)]
    fn read(&self, p: &[[u32; 4]]) -> (I4, Vec4) {
        debug_assert!(self.a + 1 < p.len() && self.b + 1 < p.len());
        // SAFETY: a and b are texels of the line (< n) and p has n + 1
        // cells.
        let (pa, pa1, pb, pb1) = unsafe {
            (
                I4::load(p.get_unchecked(self.a)),
                I4::load(p.get_unchecked(self.a + 1)),
                I4::load(p.get_unchecked(self.b)),
                I4::load(p.get_unchecked(self.b + 1)),
            )
        };
        let ta = pa1.sub(pa).to_f32();
        let tb = pb1.sub(pb).to_f32();
        (pa.add(pa1), ta * self.f + (tb - ta) * self.half_f2)
    }
}

/// A lookup's working memory, kept across the lookups of a batch (so that
/// no lookup clears it), and whether the AVX2 passes may run.
pub(super) struct Scratch {
    nodes: Nodes,
    ends: Ends,
    vals: [Vec4; CHUNK],
    simd: bool,
}

impl Scratch {
    /// Working memory; the AVX2 passes run where `simd` is asked for and
    /// the CPU has AVX2 (`cpu::avx2`, which `set_simd` can turn off).
    pub(super) fn new(simd: bool) -> Box<Scratch> {
        let simd = simd && crate::cpu::avx2();
        Box::new(Scratch {
            nodes: Nodes {
                yr: [0.0; CHUNK],
                line: [0; CHUNK],
                on: [0; CHUNK],
                len: 0,
            },
            ends: Ends::new(),
            vals: [Vec4::ZERO; CHUNK],
            simd,
        })
    }
}

/// `f` with this thread's scratch for single lookups (made once per
/// thread, not 5 KB allocated and zeroed per lookup), AVX2 as
/// [`Scratch::new`] says now.
pub(super) fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    thread_local! {
        static SCRATCH: std::cell::RefCell<Option<Box<Scratch>>> =
            const { std::cell::RefCell::new(None) };
    }
    SCRATCH.with(|c| {
        let mut c = c.borrow_mut();
        let s = c.get_or_insert_with(|| Scratch::new(true));
        s.simd = crate::cpu::avx2();
        f(s)
    })
}

/// i wrapped into 0..n (repeat).
#[inline(always)]
fn wrap(i: i32, n: i32) -> i32 {
    if n & (n - 1) == 0 {
        i & (n - 1)
    } else {
        i.rem_euclid(n)
    }
}

/// The positions of nodes `from..nodes.len` into `out` (the portable path).
pub(super) fn ends_scalar(g: &Geometry, nodes: &Nodes, from: usize, out: &mut Ends) {
    let row = g.n as u32 + 1;
    for i in from..nodes.len {
        let yr = nodes.yr[i];
        let (j, f) = if nodes.on[i] != 0 {
            (nodes.line[i], 0.0)
        } else {
            floor_frac(g.lo_y + yr)
        };
        let (x0, x1) = g.chord(yr);
        let (e0, e1) = (End::new(x0, g.n), End::new(x1, g.n));
        out.la[i] = wrap(j, g.count) as u32 * row;
        out.lb[i] = wrap(j.wrapping_add(1), g.count) as u32 * row;
        out.bf[i] = f;
        out.len[i] = x1 - x0;
        out.a0[i] = e0.a as u32;
        out.b0[i] = e0.b as u32;
        out.f0[i] = e0.f;
        out.g0[i] = e0.half_f2;
        out.a1[i] = e1.a as u32;
        out.b1[i] = e1.b as u32;
        out.f1[i] = e1.f;
        out.g1[i] = e1.half_f2;
        out.periods2[i] = e1.k.wrapping_sub(e0.k).wrapping_mul(2);
    }
}

/// ∫ over node i's chord of its blend of lines, on `cells` (lines of
/// `row` cells).
#[inline(always)]
pub(super) fn value(cells: &[[u32; 4]], row: usize, e: &Ends, i: usize) -> Vec4 {
    let end = |line: usize, a: u32, b: u32, f: f32, half_f2: f32| {
        let e = End {
            k: 0,
            a: a as usize,
            b: b as usize,
            f,
            half_f2,
        };
        e.read_at(cells, line, row)
    };
    let (e0, e1) = (
        (e.a0[i], e.b0[i], e.f0[i], e.g0[i]),
        (e.a1[i], e.b1[i], e.f1[i], e.g1[i]),
    );
    let periods2 = e.periods2[i];
    let one = |line: usize| {
        let (i0, r0) = end(line, e0.0, e0.1, e0.2, e0.3);
        let (i1, r1) = end(line, e1.0, e1.1, e1.2, e1.3);
        debug_assert!(line + row <= cells.len());
        // The line's total, its last cell, where the chord spans periods
        // (elsewhere any cell of the line: it counts 0 times; the first
        // end's, already read, saves reading the end of the line).
        let k = if periods2 == 0 {
            e0.0 as usize
        } else {
            row - 1
        };
        // SAFETY: `line` is the first cell of a line of `row` cells of
        // `cells`, and k < row.
        let total = I4::load(unsafe { cells.get_unchecked(line + k) });
        let whole = i1.sub(i0).add(total.mul(periods2));
        whole.to_f32() * 0.5 + (r1 - r0)
    };
    let f = e.bf[i];
    let mut v = one(e.la[i] as usize);
    if f > 0.0 {
        v += (one(e.lb[i] as usize) - v) * f;
    }
    v
}

impl End {
    /// [`End::read`] on the line whose first cell is `line`.
    #[inline(always)]
    fn read_at(&self, cells: &[[u32; 4]], line: usize, row: usize) -> (I4, Vec4) {
        debug_assert!(line + row <= cells.len() && self.a < row - 1 && self.b < row - 1);
        // SAFETY: the line's cells are line..line + row, a and b are below
        // row - 1.
        let p = unsafe { cells.get_unchecked(line..line + row) };
        self.read(p)
    }
}

/// The mean over the parallelogram `g` of the lines' blend and the number
/// of chords, as `area`'s `chords` (the same nodes, sums and order), on
/// exact cells with repeat; `None` where the chords have no length (the
/// caller then takes the bilinear value). The chords must be shorter than
/// [`LONG`]: the caller checks the parallelogram's extent along the lines.
pub(super) fn chords(
    cells: &[[u32; 4]],
    g: &Geometry,
    scratch: &mut Scratch,
) -> Option<(Vec4, usize)> {
    let (ha, hb) = (g.ha, g.hb);
    let ext = ha + hb;
    let lo_y = g.lo_y;
    let row = g.n as usize + 1;
    let (m0, m1) = (ha.min(hb), ha.max(hb));
    let Scratch {
        nodes,
        ends,
        vals,
        simd,
    } = scratch;
    let simd = *simd;
    // The first node, at the lowest vertex; n: the chunk's nodes so far.
    nodes.yr[0] = 0.0;
    nodes.on[0] = 0;
    let mut n = 1usize;
    let mut weights = [0.0f32; CHUNK / 2];
    let mut acc = Acc {
        sum: Vec4::ZERO,
        len: 0.0,
        last: (Vec4::ZERO, 0.0),
        first: true,
    };
    let mut chords = 1;
    // As `area`'s `chords`: a break at every line (every `step` lines
    // beyond MAX_SPANS of them) and at the two middle vertices.
    let mut y = 0.0f32;
    let q = ext * (1.0 / MAX_SPANS);
    let step = if q <= 1.0 { 1.0 } else { q.ceil().max(1.0) };
    let step_j = step as i32;
    let fl = floor(lo_y);
    let mut line = (fl + 1.0) - lo_y;
    let mut line_j = (fl as i32).wrapping_add(1);
    let mut spans = 0usize;
    while y < ext {
        let mut next = ext.min(line);
        next = pick(y < m0 && m0 < next, m0, next);
        next = pick(y < m1 && m1 < next, m1, next);
        let on_line = next == line;
        let j = line_j;
        if on_line {
            line += step;
            line_j = line_j.wrapping_add(step_j);
        }
        let h = next - y;
        if h > 0.0 {
            debug_assert!(n + 2 <= CHUNK && spans < CHUNK / 2);
            // SAFETY: a chunk is flushed before it holds more than
            // CHUNK - 2 nodes (CHUNK / 2 - 1 spans).
            unsafe {
                *nodes.yr.get_unchecked_mut(n) = y + 0.5 * h;
                *nodes.on.get_unchecked_mut(n) = 0;
                *nodes.yr.get_unchecked_mut(n + 1) = next;
                *nodes.line.get_unchecked_mut(n + 1) = j;
                *nodes.on.get_unchecked_mut(n + 1) = on_line as i32;
                *weights.get_unchecked_mut(spans) = h * (1.0 / 6.0);
            }
            n += 2;
            spans += 1;
            chords += 2;
            if n + 2 > CHUNK {
                nodes.len = n;
                flush(
                    g,
                    cells,
                    row,
                    nodes,
                    ends,
                    vals,
                    simd,
                    &weights[..spans],
                    &mut acc,
                );
                n = 0;
                spans = 0;
            }
        }
        y = next;
    }
    // (n >= 1 while no chunk has been summed: the first node is in.)
    if n > 0 {
        nodes.len = n;
        flush(
            g,
            cells,
            row,
            nodes,
            ends,
            vals,
            simd,
            &weights[..spans],
            &mut acc,
        );
    }
    (acc.len > 0.0).then(|| (acc.sum / acc.len, chords))
}

/// The values of a chunk's first `len` nodes.
#[inline(always)]
fn values(
    cells: &[[u32; 4]],
    row: usize,
    e: &Ends,
    len: usize,
    out: &mut [Vec4; CHUNK],
    simd: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if simd {
        // SAFETY: `simd` is set only where AVX2 runs (`cpu::avx2`); the
        // positions index lines of `cells`, as `value` requires.
        return unsafe { super::area_simd::values_avx2(cells, row, e, len, out) };
    }
    let _ = simd;
    for (i, o) in out[..len].iter_mut().enumerate() {
        *o = value(cells, row, e, i);
    }
}

/// The positions of a chunk's nodes.
#[inline(always)]
fn positions(g: &Geometry, nodes: &Nodes, out: &mut Ends, simd: bool, cells: &[[u32; 4]]) {
    #[cfg(target_arch = "x86_64")]
    if simd {
        // SAFETY: `simd` is set only where AVX2 runs (`Scratch::new`).
        let done = unsafe { super::area_simd::ends_avx2(g, nodes, out, cells) };
        return ends_scalar(g, nodes, done, out);
    }
    let _ = (simd, cells);
    ends_scalar(g, nodes, 0, out)
}

/// The running Simpson sum: the sums of values and chord lengths, the last
/// node (value, length), and whether no chunk has been summed yet.
struct Acc {
    sum: Vec4,
    len: f32,
    last: (Vec4, f32),
    first: bool,
}

/// floor(x), as `f32::floor` (bit for bit but the sign of a zero result,
/// which the callers add 1 to), without the library call.
#[inline(always)]
fn floor(x: f32) -> f32 {
    if x.abs() < 8388608.0 {
        floor_frac(x).0 as f32
    } else {
        x
    }
}

/// `c ? a : b` by masks, not a branch (the breaks' tests are taken at two
/// irregular places a lookup).
#[inline(always)]
fn pick(c: bool, a: f32, b: f32) -> f32 {
    let m = (c as u32).wrapping_neg();
    f32::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// The positions, values and Simpson sum of a chunk's nodes. (A free
/// function of nine arguments, called at two places: folding `g`, `cells`,
/// `row` and `simd` into a struct with this as its method measured 5 %
/// slower on plane_grazing's area frame, 225-228 ms against 215-218 in
/// four interleaved rounds; so was a closure over the chunk.)
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn flush(
    g: &Geometry,
    cells: &[[u32; 4]],
    row: usize,
    nodes: &Nodes,
    ends: &mut Ends,
    vals: &mut [Vec4; CHUNK],
    simd: bool,
    weights: &[f32],
    acc: &mut Acc,
) {
    positions(g, nodes, ends, simd, cells);
    values(cells, row, ends, nodes.len, vals, simd);
    let mut k = 0;
    if acc.first {
        acc.last = (vals[0], ends.len[0]);
        k = 1;
        acc.first = false;
    }
    let (v, l) = (&vals[k..nodes.len], &ends.len[k..nodes.len]);
    let mut last = acc.last;
    let (mut sum, mut len) = (acc.sum, acc.len);
    for ((&w, v), l) in weights.iter().zip(v.chunks_exact(2)).zip(l.chunks_exact(2)) {
        let (mid, end) = ((v[0], l[0]), (v[1], l[1]));
        sum += (last.0 + mid.0 * 4.0 + end.0) * w;
        len += (last.1 + mid.1 * 4.0 + end.1) * w;
        last = end;
    }
    acc.last = last;
    acc.sum = sum;
    acc.len = len;
}
