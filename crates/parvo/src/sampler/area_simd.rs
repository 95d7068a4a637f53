//! The `area` filter's node positions in AVX2, eight nodes at a time
//! (`area_rep`): the chord at each node's height, its ends' texels,
//! fractions and periods, and the lines blended, for sides and line counts
//! that are powers of two. The same operations in the same order as
//! [`ends_scalar`](super::area_rep::ends_scalar), no fused multiply-adds:
//! bit-identical (`area_simd_positions_agree_bit_for_bit`).

use super::area_nodes::{Ends, Geometry, Nodes, CHUNK};
use super::simd::floor_frac8 as floor_frac;
use glam::Vec4;
use std::arch::x86_64::*;

/// The positions of the nodes of `nodes` into `out`, eight at a time (and
/// so of the entries after the last node up to a multiple of eight, from
/// what the arrays hold there: never read); returns how many of the nodes
/// (all, or none where the level's sides are not powers of two).
///
/// It also prefetches, for the values pass, the cells of `cells` that each
/// node reads on its second line (the line a blend's first line was the
/// second of, one node before, is already in cache).
///
/// # Safety
///
/// AVX2 must be available.
pub(super) unsafe fn ends_avx2(
    g: &Geometry,
    nodes: &Nodes,
    out: &mut Ends,
    cells: &[[u32; 4]],
) -> usize {
    let pow2 = |n: i32| n > 0 && n & (n - 1) == 0;
    if !pow2(g.n) || !pow2(g.count) {
        return 0;
    }
    let done = nodes.len.div_ceil(8) * 8;
    debug_assert!(done <= CHUNK);
    // SAFETY: AVX2 is there (the caller's promise); `done` is at most the
    // arrays' length.
    unsafe { ends(g, nodes, done, out, cells.as_ptr()) };
    nodes.len
}

#[target_feature(enable = "avx2")]
unsafe fn ends(g: &Geometry, nodes: &Nodes, done: usize, out: &mut Ends, cells: *const [u32; 4]) {
    let ps = _mm256_set1_ps;
    let (lo_x, lo_y) = (ps(g.lo_x), ps(g.lo_y));
    let (ha, hb, ra, rb, xa, xb) = (ps(g.ha), ps(g.hb), ps(g.ra), ps(g.rb), ps(g.xa), ps(g.xb));
    let half = ps(0.5);
    let zero = _mm256_setzero_si256();
    let one = _mm256_set1_epi32(1);
    let n_mask = _mm256_set1_epi32(g.n - 1);
    let shift = _mm_cvtsi32_si128(g.n.trailing_zeros() as i32);
    let count_mask = _mm256_set1_epi32(g.count - 1);
    let row = _mm256_set1_epi32(g.n + 1);
    let ld = |a: &[f32], i: usize| _mm256_loadu_ps(a.as_ptr().add(i));
    let ldi = |a: &[i32], i: usize| _mm256_loadu_si256(a.as_ptr().add(i) as *const __m256i);
    for i in (0..done).step_by(8) {
        let yr = ld(&nodes.yr, i);
        // The lines: the node's own line, or floor_frac(lo_y + yr).
        let on = _mm256_cmpgt_epi32(ldi(&nodes.on, i), zero);
        let (jf, ff) = floor_frac(_mm256_add_ps(lo_y, yr));
        let j = _mm256_blendv_epi8(jf, ldi(&nodes.line, i), on);
        let f = _mm256_andnot_ps(_mm256_castsi256_ps(on), ff);
        // The chord (Geometry::chord).
        let below_a = _mm256_cmp_ps::<_CMP_LT_OQ>(yr, ha);
        let below_b = _mm256_cmp_ps::<_CMP_LT_OQ>(yr, hb);
        let x1 = _mm256_blendv_ps(
            _mm256_add_ps(xa, _mm256_mul_ps(_mm256_sub_ps(yr, ha), rb)),
            _mm256_mul_ps(yr, ra),
            below_a,
        );
        let x2 = _mm256_blendv_ps(
            _mm256_add_ps(xb, _mm256_mul_ps(_mm256_sub_ps(yr, hb), ra)),
            _mm256_mul_ps(yr, rb),
            below_b,
        );
        let swap = _mm256_cmp_ps::<_CMP_LT_OQ>(x2, x1);
        let x0 = _mm256_add_ps(lo_x, _mm256_blendv_ps(x1, x2, swap));
        let x1 = _mm256_add_ps(lo_x, _mm256_blendv_ps(x2, x1, swap));
        // The ends (End::new).
        let end = |x: __m256| {
            let (t, f) = floor_frac(x);
            let k = _mm256_sra_epi32(t, shift);
            let a = _mm256_and_si256(t, n_mask);
            let b = _mm256_and_si256(_mm256_add_epi32(a, one), n_mask);
            (k, a, b, f, _mm256_mul_ps(_mm256_mul_ps(half, f), f))
        };
        let (k0, a0, b0, f0, g0) = end(x0);
        let (k1, a1, b1, f1, g1) = end(x1);
        let la = _mm256_mullo_epi32(_mm256_and_si256(j, count_mask), row);
        let lb = _mm256_mullo_epi32(_mm256_and_si256(_mm256_add_epi32(j, one), count_mask), row);
        let periods2 = _mm256_slli_epi32::<1>(_mm256_sub_epi32(k1, k0));
        let st = |a: &mut [f32], v: __m256| _mm256_storeu_ps(a.as_mut_ptr().add(i), v);
        let sti = |a: &mut [u32], v: __m256i| {
            _mm256_storeu_si256(a.as_mut_ptr().add(i) as *mut __m256i, v)
        };
        sti(&mut out.la, la);
        sti(&mut out.lb, lb);
        st(&mut out.bf, f);
        st(&mut out.len, _mm256_sub_ps(x1, x0));
        sti(&mut out.a0, a0);
        sti(&mut out.b0, b0);
        st(&mut out.f0, f0);
        st(&mut out.g0, g0);
        sti(&mut out.a1, a1);
        sti(&mut out.b1, b1);
        st(&mut out.f1, f1);
        st(&mut out.g1, g1);
        _mm256_storeu_si256(out.periods2.as_mut_ptr().add(i) as *mut __m256i, periods2);
        // Prefetch hints only (wrapping addresses, never dereferenced):
        // the cells are in the table for every node, padding included, as
        // lines and texels are wrapped into range.
        let mut at = [0u32; 16];
        _mm256_storeu_si256(at.as_mut_ptr() as *mut __m256i, _mm256_add_epi32(lb, a0));
        _mm256_storeu_si256(
            at.as_mut_ptr().add(8) as *mut __m256i,
            _mm256_add_epi32(lb, a1),
        );
        for k in at {
            _mm_prefetch::<_MM_HINT_T0>(cells.wrapping_add(k as usize) as *const i8);
        }
    }
}

/// The values of the first `len` nodes (`area_rep::value`): a node that
/// blends two lines reads both in one 256-bit register, line a's cells in
/// the low half, b's in the high; a node on a line reads its two ends in
/// one, the first end's cells in the low half. The same operations per
/// channel as `value`: bit-identical.
///
/// # Safety
///
/// AVX2 must be available, and `e`'s first `len` entries must index lines
/// of `row` cells of `cells` (as `value` requires).
#[target_feature(enable = "avx2")]
pub(super) unsafe fn values_avx2(
    cells: &[[u32; 4]],
    row: usize,
    e: &Ends,
    len: usize,
    out: &mut [Vec4; CHUNK],
) {
    let base = cells.as_ptr();
    let half = _mm256_set1_ps(0.5);
    for (i, o) in out[..len].iter_mut().enumerate() {
        let f = e.bf[i];
        // Not a blend (as `value`'s test f > 0).
        if f <= 0.0 || f.is_nan() {
            *o = one_line(base, row, e, i);
            continue;
        }
        let (la, lb) = (base.add(e.la[i] as usize), base.add(e.lb[i] as usize));
        let load = |k: usize| {
            _mm256_loadu2_m128i(lb.add(k) as *const __m128i, la.add(k) as *const __m128i)
        };
        let end = |a: u32, b: u32, f: f32, g: f32| {
            let (a, b) = (a as usize, b as usize);
            // Three distinct cells but at the line's last texel (b = 0).
            let (pa, pa1) = (load(a), load(a + 1));
            let pb = if b == a + 1 { pa1 } else { load(b) };
            let pb1 = load(b + 1);
            let ta = _mm256_cvtepi32_ps(_mm256_sub_epi32(pa1, pa));
            let tb = _mm256_cvtepi32_ps(_mm256_sub_epi32(pb1, pb));
            let r = _mm256_add_ps(
                _mm256_mul_ps(ta, _mm256_set1_ps(f)),
                _mm256_mul_ps(_mm256_sub_ps(tb, ta), _mm256_set1_ps(g)),
            );
            (_mm256_add_epi32(pa, pa1), r)
        };
        let (i0, r0) = end(e.a0[i], e.b0[i], e.f0[i], e.g0[i]);
        let (i1, r1) = end(e.a1[i], e.b1[i], e.f1[i], e.g1[i]);
        // The line's total where the chord spans periods (as `value`,
        // where it counts 0 times elsewhere: left out).
        let p2 = e.periods2[i];
        let whole = if p2 == 0 {
            _mm256_sub_epi32(i1, i0)
        } else {
            _mm256_add_epi32(
                _mm256_sub_epi32(i1, i0),
                _mm256_mullo_epi32(load(row - 1), _mm256_set1_epi32(p2)),
            )
        };
        let v = _mm256_add_ps(
            _mm256_mul_ps(_mm256_cvtepi32_ps(whole), half),
            _mm256_sub_ps(r1, r0),
        );
        let va = Vec4::from(_mm256_castps256_ps128(v));
        let vb = Vec4::from(_mm256_extractf128_ps::<1>(v));
        *o = va + (vb - va) * f;
    }
}

/// `area_rep::value` of node i, which reads line `la` alone (f = 0): the
/// chord's two ends side by side in one 256-bit register.
#[inline(always)]
unsafe fn one_line(base: *const [u32; 4], row: usize, e: &Ends, i: usize) -> Vec4 {
    let line = base.add(e.la[i] as usize);
    let load = |k0: u32, k1: u32| {
        _mm256_loadu2_m128i(
            line.add(k1 as usize) as *const __m128i,
            line.add(k0 as usize) as *const __m128i,
        )
    };
    let (pa, pa1) = (load(e.a0[i], e.a1[i]), load(e.a0[i] + 1, e.a1[i] + 1));
    // (P_b is P_a+1 but at the line's last texel.)
    let pb = if e.b0[i] == e.a0[i] + 1 && e.b1[i] == e.a1[i] + 1 {
        pa1
    } else {
        load(e.b0[i], e.b1[i])
    };
    let pb1 = load(e.b0[i] + 1, e.b1[i] + 1);
    let ta = _mm256_cvtepi32_ps(_mm256_sub_epi32(pa1, pa));
    let tb = _mm256_cvtepi32_ps(_mm256_sub_epi32(pb1, pb));
    let pair = |lo: f32, hi: f32| _mm256_setr_m128(_mm_set1_ps(lo), _mm_set1_ps(hi));
    let r = _mm256_add_ps(
        _mm256_mul_ps(ta, pair(e.f0[i], e.f1[i])),
        _mm256_mul_ps(_mm256_sub_ps(tb, ta), pair(e.g0[i], e.g1[i])),
    );
    let ends = _mm256_add_epi32(pa, pa1);
    let (i0, i1) = (
        _mm256_castsi256_si128(ends),
        _mm256_extracti128_si256::<1>(ends),
    );
    let (r0, r1) = (_mm256_castps256_ps128(r), _mm256_extractf128_ps::<1>(r));
    let p2 = e.periods2[i];
    let whole = if p2 == 0 {
        _mm_sub_epi32(i1, i0)
    } else {
        let total = _mm_loadu_si128(line.add(row - 1) as *const __m128i);
        _mm_add_epi32(
            _mm_sub_epi32(i1, i0),
            _mm_mullo_epi32(total, _mm_set1_epi32(p2)),
        )
    };
    let v = _mm_add_ps(
        _mm_mul_ps(_mm_cvtepi32_ps(whole), _mm_set1_ps(0.5)),
        _mm_sub_ps(r1, r0),
    );
    Vec4::from(v)
}
