//! The AVX2 path of EWA's texel sums (`ewa.rs`), on a level of a 16-bit
//! linear copy ([`Linear16`](super::formats::Linear16)) with power-of-two
//! sides and repeat on both axes, eight texels at a time.
//!
//! The walk is the portable one's (`Pyramid::ewa_spans`): the same rows, the
//! same span bounds (computed by the same scalar code), texel t of the walk
//! into partial sum t mod 8. The texels are laid out flat, across spans, in
//! a small buffer: Q (in weight-table steps) and the texel's index, eight
//! lanes at a time per span (the lanes past a span's end are overwritten by
//! the next one); then every eight entries of the buffer are weighted
//! together: the table read by two gathers, the texels by two 64-bit
//! gathers, widened to floats in place (two texels a register, the layout
//! of two `Vec4`s), each multiplied by its weight and added to its partial
//! sum. Same operations in the same order as the portable path, no fused
//! multiply-adds: the sums are bit-identical (`ewa_simd_and_scalar_paths_agree_bit_for_bit`).

use super::ewa::{EwaForm, FastSums, Partials, Spans, WEIGHTS, WEIGHT_STEPS};
use super::ewa::{EWA_MAGNIFY_VAR, EWA_MAX_TEXELS, EWA_MINOR_SIGMA, EWA_MIN_VAR, EWA_MOMENT};
use super::ewa::{EWA_R2, MIP_VAR, PIXEL_VAR, RECON_VAR};
use super::level::Level;
use super::simd::{clamp_lod8, enabled, fast_log2_8};
use super::view::Pyramid;
use super::{formats::Format, sanitize};
use crate::sampling::{coords8, Filter, Sampler, TexCoord2D, Wrap};
use glam::Vec4;
use std::arch::x86_64::*;

/// Entries of the buffer before it is weighted (a multiple of 8), plus the
/// eight that one span's step may write past it.
const CAP: usize = 256;

impl<F: Format> Pyramid<'_, F> {
    /// EWA on a batch through the AVX2 sums, if they apply: AVX2, a 16-bit
    /// copy, repeat on both axes (levels of other sizes take the portable
    /// sums lookup by lookup); false, touching nothing, otherwise. The
    /// plans and forms of eight lookups are computed together
    /// ([`forms8`]), the lanes it leaves to it by the scalar code.
    pub(super) fn ewa_batch_simd(
        &self,
        s: &Sampler,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
    ) -> bool {
        let rep = s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat;
        if s.filter != Filter::Ewa
            || !rep
            || self.n == 0
            || self.fmt.linear16().is_none()
            || !enabled()
        {
            return false;
        }
        let border = Self::border(s);
        let fast: Option<FastSums<F::S>> = Some(sums::<F::S>);
        let one = |tc: &TexCoord2D| {
            self.ewa_in::<true>(&self.footprint(tc), s, border, tc, fast)
                .0
        };
        let n = coords.len().min(out.len());
        let (fw, fh) = (self.levels.map(|l| l.fw), self.levels.map(|l| l.fh));
        let (fw, fh) = (&fw[..self.n], &fh[..self.n]);
        let mut k = 0;
        while k + 8 <= n {
            let lanes: [TexCoord2D; 8] = std::array::from_fn(|i| sanitize(&coords[k + i]));
            // SAFETY: `enabled()` checked that the CPU has AVX2.
            let forms = unsafe { forms8(s, fw, fh, &lanes) };
            for (i, tc) in lanes.iter().enumerate() {
                out[k + i] = match &forms[i] {
                    Some((d, f)) => self.ewa_form::<true>(*d, f, s, border, tc, fast),
                    None => one(tc),
                };
            }
            k += 8;
        }
        for (o, tc) in out[k..n].iter_mut().zip(&coords[k..n]) {
            *o = one(&sanitize(tc));
        }
        true
    }
}

/// `EwaPlan::new` and `EwaForm::new` (ewa.rs: the same operations in the
/// same order) for eight lookups on a pyramid whose levels have the sizes
/// `fw`, `fh` (at least one): the level and form of each lane, or None where the lane
/// needs what this leaves to the scalar code (magnification, a degenerate
/// or a bounded form, a non-finite logarithm).
#[target_feature(enable = "avx2")]
fn forms8(
    s: &Sampler,
    fw: &[f32],
    fh: &[f32],
    lanes: &[TexCoord2D; 8],
) -> [Option<(usize, EwaForm)>; 8] {
    let c = |x: f32| _mm256_set1_ps(x);
    let [u, v, dudx, dvdx, dudy, dvdy] = coords8::load(lanes);
    let (mul, add, sub) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps);
    // Footprint::new (the coordinates are sanitized: finite).
    let ax = mul(dudx, c(fw[0]));
    let ay = mul(dvdx, c(fh[0]));
    let bx = mul(dudy, c(fw[0]));
    let by = mul(dvdy, c(fh[0]));
    // EwaPlan::new.
    let pv = c(PIXEL_VAR);
    let sxx = mul(pv, add(mul(ax, ax), mul(bx, bx)));
    let sxy = mul(pv, add(mul(ax, ay), mul(bx, by)));
    let syy = mul(pv, add(mul(ay, ay), mul(by, by)));
    let tr = add(sxx, syy);
    let dxy = sub(sxx, syy);
    let disc = _mm256_sqrt_ps(add(mul(mul(dxy, dxy), c(0.25)), mul(sxy, sxy)));
    let half = mul(c(0.5), tr);
    let l_major = _mm256_max_ps(add(half, disc), _mm256_setzero_ps());
    let l_minor = _mm256_max_ps(sub(half, disc), _mm256_setzero_ps());
    // major_direction (lod.rs).
    let abs = |x| _mm256_andnot_ps(c(-0.0), x);
    let general = _mm256_cmp_ps::<_CMP_GT_OQ>(abs(sxy), mul(c(1e-20), _mm256_max_ps(tr, c(1e-30))));
    let x = sub(l_major, syy);
    let len = _mm256_sqrt_ps(add(mul(x, x), mul(sxy, sxy)));
    let wide = _mm256_cmp_ps::<_CMP_GE_OQ>(sxx, syy);
    let ex = _mm256_blendv_ps(_mm256_and_ps(wide, c(1.0)), _mm256_div_ps(x, len), general);
    let ey = _mm256_blendv_ps(
        _mm256_andnot_ps(wide, c(1.0)),
        _mm256_div_ps(sxy, len),
        general,
    );
    let max_aniso = s.aniso_cap();
    let cap = _mm256_div_ps(l_major, c(max_aniso * max_aniso));
    let l_minor = _mm256_blendv_ps(l_minor, cap, _mm256_cmp_ps::<_CMP_LT_OQ>(l_minor, cap));
    let l_major = add(l_major, c(RECON_VAR));
    let l_minor = add(l_minor, c(RECON_VAR));
    let x = _mm256_div_ps(l_minor, c(EWA_MINOR_SIGMA * EWA_MINOR_SIGMA));
    let lod = clamp_lod8(s, mul(c(0.5), fast_log2_8(x)));
    // Lanes for the scalar code: magnification (or NaN).
    let mut ok = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(l_major, c(EWA_MAGNIFY_VAR)));
    let levels = fw.len();
    let top = (levels - 1) as f32;
    let lod = _mm256_min_ps(_mm256_max_ps(lod, _mm256_setzero_ps()), c(top));
    // floor_i32(lod + 0.5) on [0.5, 16.5), then clamped to the levels.
    let d = _mm256_cvttps_epi32(add(lod, c(0.5)));
    let d = _mm256_min_epi32(d, _mm256_set1_epi32(levels as i32 - 1));
    let mut ds = [0i32; 8];
    // SAFETY: `ds` holds 8 lanes.
    unsafe { _mm256_storeu_si256(ds.as_mut_ptr() as *mut __m256i, d) };
    // EwaForm::new on each lane's level.
    let lw = _mm256_setr_ps(
        fw[ds[0] as usize],
        fw[ds[1] as usize],
        fw[ds[2] as usize],
        fw[ds[3] as usize],
        fw[ds[4] as usize],
        fw[ds[5] as usize],
        fw[ds[6] as usize],
        fw[ds[7] as usize],
    );
    let lh = _mm256_setr_ps(
        fh[ds[0] as usize],
        fh[ds[1] as usize],
        fh[ds[2] as usize],
        fh[ds[3] as usize],
        fh[ds[4] as usize],
        fh[ds[5] as usize],
        fh[ds[6] as usize],
        fh[ds[7] as usize],
    );
    let kx = _mm256_div_ps(lw, c(fw[0]));
    let ky = _mm256_div_ps(lh, c(fh[0]));
    let mip_var = mul(c(MIP_VAR), sub(c(1.0), mul(kx, ky)));
    let vs = c(1.0 / EWA_MOMENT);
    let min_var = c(EWA_MIN_VAR);
    let var = |a: __m256, b: __m256, k: __m256| {
        let v = sub(
            mul(
                mul(add(mul(mul(l_major, a), a), mul(mul(l_minor, b), b)), k),
                k,
            ),
            mip_var,
        );
        mul(_mm256_max_ps(v, min_var), vs)
    };
    let s00 = var(ex, ey, kx);
    let s11 = var(ey, ex, ky);
    let s01 = mul(
        mul(mul(mul(mul(sub(l_major, l_minor), ex), ey), kx), ky),
        vs,
    );
    let det = sub(mul(s00, s11), mul(s01, s01));
    let texels = mul(c(std::f32::consts::PI * EWA_R2), _mm256_sqrt_ps(det));
    // A degenerate form (det <= 0 or NaN) or one bounded by EWA_MAX_TEXELS.
    ok &= _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(det, _mm256_setzero_ps()));
    ok &= _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(texels, c(EWA_MAX_TEXELS)));
    // Non-finite logarithms (huge footprints) too.
    ok &= _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(x, c(f32::INFINITY)));
    let qa = _mm256_div_ps(s11, det);
    let qb = _mm256_div_ps(mul(c(-2.0), s01), det);
    let qc = _mm256_div_ps(s00, det);
    let cx = sub(mul(u, lw), c(0.5));
    let cy = sub(mul(v, lh), c(0.5));
    let lanes8 = |v: __m256| {
        let mut a = [0f32; 8];
        // SAFETY: `a` holds 8 floats.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) };
        a
    };
    let [qa, qb, qc, s00, s11, cx, cy] = [qa, qb, qc, s00, s11, cx, cy].map(lanes8);
    std::array::from_fn(|i| {
        (ok & (1 << i) != 0).then(|| {
            let f = EwaForm {
                qa: qa[i],
                qb: qb[i],
                qc: qc[i],
                r2: EWA_R2,
                s00: s00[i],
                s11: s11[i],
                cx: cx[i],
                cy: cy[i],
            };
            (ds[i] as usize, f)
        })
    })
}

/// The weighted sum and the sum of weights over the texels of `data` (the
/// 16-bit copy's texels of level `l`, power-of-two sides, repeat) inside
/// the ellipse of `sp`, spans along columns if `tr` (see `Pyramid::ewa_spans`).
pub(super) fn sums<S: Copy>(data: &[u64], l: &Level<'_, S>, sp: &Spans, tr: bool) -> (Vec4, f32) {
    assert!(
        enabled() && l.mask_w >= 0 && l.mask_h >= 0 && data.len() == l.w as usize * l.h as usize
    );
    // SAFETY: AVX2 was detected; every index is masked into the level,
    // whose `w * h` texels `data` holds (fewer than 2^31).
    unsafe {
        if tr {
            sums_avx2::<true>(data, l.w, l.mask_w, l.mask_h, sp)
        } else {
            sums_avx2::<false>(data, l.w, l.mask_w, l.mask_h, sp)
        }
    }
}

/// The eight partial sums in registers: `sum[m]` holds partial sums 2m and
/// 2m + 1 (two `Vec4`s), `w` the eight weight sums.
struct Acc {
    sum: [__m256; 4],
    w: __m256,
}

#[target_feature(enable = "avx2")]
fn sums_avx2<const TR: bool>(
    data: &[u64],
    w: i32,
    mask_w: i32,
    mask_h: i32,
    sp: &Spans,
) -> (Vec4, f32) {
    // Only entries written before are read: no need to clear the buffers.
    let mut qs = std::mem::MaybeUninit::<[f32; CAP + 8]>::uninit();
    let mut ix = std::mem::MaybeUninit::<[i32; CAP + 8]>::uninit();
    let (qs, ix) = (qs.as_mut_ptr() as *mut f32, ix.as_mut_ptr() as *mut i32);
    let mut acc = Acc {
        sum: [_mm256_setzero_ps(); 4],
        w: _mm256_setzero_ps(),
    };
    let table = WEIGHTS.as_ptr();
    let texels = data.as_ptr() as *const i64;
    let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let ka = _mm256_set1_ps(sp.ka);
    let cx = _mm256_set1_ps(sp.cx);
    let wshift = w.trailing_zeros();
    let shift = _mm_cvtsi32_si128(wshift as i32);
    // Along a span: the column (x & mask_w) or the row ((y & mask_h) w).
    let along = _mm256_set1_epi32(if TR { mask_h } else { mask_w });
    let mut t = 0usize;
    let rows = (sp.y1 as i64 - sp.y0 as i64 + 1).max(0);
    let mut done = 0i64;
    while done < rows {
        // Eight rows' spans at a time.
        let j0 = sp.y0.wrapping_add(done as i32);
        let n = (rows - done).min(8) as u32;
        done += 8;
        let b = row_bounds(sp, j0);
        let mut live = b.live & ((1u32 << n) - 1);
        while live != 0 {
            let k = live.trailing_zeros() as usize;
            live &= live - 1;
            let j = j0.wrapping_add(k as i32);
            let bq = _mm256_set1_ps(b.bq[k]);
            let cq = _mm256_set1_ps(b.cq[k]);
            // The span's fixed part of the index.
            let fixed = _mm256_set1_epi32(if TR {
                j & mask_w
            } else {
                (j & mask_h) << wshift
            });
            let mut left = (b.i1[k] as i64 - b.i0[k] as i64 + 1) as u64;
            let mut i = b.i0[k];
            loop {
                if t > CAP {
                    // SAFETY: t <= CAP + 8 entries written.
                    t = unsafe { flush(&mut acc, qs, ix, t, texels, table) };
                }
                let iv = _mm256_add_epi32(_mm256_set1_epi32(i), iota);
                let dx = _mm256_sub_ps(_mm256_cvtepi32_ps(iv), cx);
                let q = _mm256_add_ps(
                    _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(ka, dx), bq), dx),
                    cq,
                );
                let a = _mm256_and_si256(iv, along);
                let idx = if TR {
                    _mm256_add_epi32(_mm256_sll_epi32(a, shift), fixed)
                } else {
                    _mm256_add_epi32(fixed, a)
                };
                // SAFETY: t <= CAP, and the buffers hold CAP + 8 entries.
                unsafe {
                    _mm256_storeu_ps(qs.add(t), q);
                    _mm256_storeu_si256(ix.add(t) as *mut __m256i, idx);
                }
                let m = left.min(8);
                t += m as usize;
                left -= m;
                if left == 0 {
                    break;
                }
                i = i.wrapping_add(8);
            }
        }
    }
    if t > CAP {
        // SAFETY: t <= CAP + 8 entries written.
        t = unsafe { flush(&mut acc, qs, ix, t, texels, table) };
    }
    if t > 0 {
        // Pad to a multiple of 8 with weight 0 (Q at the table's end) on
        // texel 0: adding 0 * texel (finite, >= 0) leaves a sum as it is.
        // SAFETY: t <= CAP; t entries written, then the padding.
        unsafe {
            _mm256_storeu_ps(qs.add(t), _mm256_set1_ps(WEIGHT_STEPS as f32));
            _mm256_storeu_si256(ix.add(t) as *mut __m256i, _mm256_setzero_si256());
            weigh(&mut acc, qs, ix, t.div_ceil(8), texels, table);
        }
    }
    // Partial sums 0..8, reduced as the portable path does.
    let mut p = Partials::default();
    for (m, s) in acc.sum.iter().enumerate() {
        let mut two = [0f32; 8];
        // SAFETY: `two` holds 8 floats.
        unsafe { _mm256_storeu_ps(two.as_mut_ptr(), *s) };
        p.sum[2 * m] = Vec4::from_slice(&two[..4]);
        p.sum[2 * m + 1] = Vec4::from_slice(&two[4..]);
    }
    // SAFETY: `p.w` holds 8 floats.
    unsafe { _mm256_storeu_ps(p.w.as_mut_ptr(), acc.w) };
    p.total()
}

/// The spans of eight rows: bit k of `live` set if row k has one, texels
/// `i0[k]..=i1[k]`, and its terms of Q (`Row`).
struct Bounds {
    live: u32,
    i0: [i32; 8],
    i1: [i32; 8],
    bq: [f32; 8],
    cq: [f32; 8],
}

/// `Spans::row` for rows j0..j0 + 8, eight at a time (the same operations);
/// rows whose bounds lie far from the origin (where the scalar conversion
/// saturates) by the scalar code.
#[inline]
#[target_feature(enable = "avx2")]
fn row_bounds(sp: &Spans, j0: i32) -> Bounds {
    let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let jv = _mm256_add_epi32(_mm256_set1_epi32(j0), iota);
    let dy = _mm256_sub_ps(_mm256_cvtepi32_ps(jv), _mm256_set1_ps(sp.cy));
    let bq0 = _mm256_mul_ps(_mm256_set1_ps(sp.qb), dy);
    let cq0 = _mm256_sub_ps(
        _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(sp.qc), dy), dy),
        _mm256_set1_ps(sp.r2),
    );
    let disc = _mm256_sub_ps(
        _mm256_mul_ps(bq0, bq0),
        _mm256_mul_ps(_mm256_set1_ps(4.0 * sp.qa), cq0),
    );
    let ok = _mm256_cmp_ps::<_CMP_GE_OQ>(disc, _mm256_setzero_ps());
    let sq = _mm256_sqrt_ps(disc);
    let nbq = _mm256_xor_ps(bq0, _mm256_set1_ps(-0.0));
    let (cx, inv2a) = (_mm256_set1_ps(sp.cx), _mm256_set1_ps(sp.inv2a));
    let x0 = _mm256_add_ps(cx, _mm256_mul_ps(_mm256_sub_ps(nbq, sq), inv2a));
    let x1 = _mm256_add_ps(cx, _mm256_mul_ps(_mm256_add_ps(nbq, sq), inv2a));
    // Within 2^30 the conversion is exact and never saturates.
    let lim = _mm256_set1_ps((1u32 << 30) as f32);
    let abs = |x| _mm256_andnot_ps(_mm256_set1_ps(-0.0), x);
    let near = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(abs(x0), lim),
        _mm256_cmp_ps::<_CMP_LT_OQ>(abs(x1), lim),
    );
    let mut b = Bounds {
        live: 0,
        i0: [0; 8],
        i1: [0; 8],
        bq: [0.0; 8],
        cq: [0.0; 8],
    };
    if _mm256_movemask_ps(_mm256_andnot_ps(near, ok)) != 0 {
        for k in 0..8 {
            if let Some(r) = sp.row(j0.wrapping_add(k as i32)) {
                b.live |= 1 << k;
                (b.i0[k], b.i1[k], b.bq[k], b.cq[k]) = (r.i0, r.i1, r.bq, r.cq);
            }
        }
        return b;
    }
    // ceil_i32 and floor_i32 (ewa.rs): truncate, then step past x.
    let t0 = _mm256_cvttps_epi32(x0);
    let t1 = _mm256_cvttps_epi32(x1);
    let up = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_cvtepi32_ps(t0), x0));
    let down = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_cvtepi32_ps(t1), x1));
    // A true mask is -1: subtracting it adds 1.
    let i0 = _mm256_sub_epi32(t0, up);
    let i1 = _mm256_add_epi32(t1, down);
    let empty = _mm256_castsi256_ps(_mm256_cmpgt_epi32(i0, i1));
    b.live = _mm256_movemask_ps(_mm256_andnot_ps(empty, ok)) as u32;
    let bq = _mm256_mul_ps(_mm256_set1_ps(sp.kb), dy);
    let cq = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(sp.kc), dy), dy);
    // SAFETY: each array holds 8 lanes.
    unsafe {
        _mm256_storeu_si256(b.i0.as_mut_ptr() as *mut __m256i, i0);
        _mm256_storeu_si256(b.i1.as_mut_ptr() as *mut __m256i, i1);
        _mm256_storeu_ps(b.bq.as_mut_ptr(), bq);
        _mm256_storeu_ps(b.cq.as_mut_ptr(), cq);
    }
    b
}

/// Weighs the buffer's whole groups of 8 of its `t` entries and moves the
/// rest to its start; returns how many that is.
///
/// # Safety
/// `qs` and `ix` hold `t` written entries, `t <= CAP + 8`; see [`weigh`].
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn flush(
    acc: &mut Acc,
    qs: *mut f32,
    ix: *mut i32,
    t: usize,
    texels: *const i64,
    table: *const f32,
) -> usize {
    let whole = t / 8;
    let rest = t - whole * 8;
    // SAFETY: as the caller promised.
    unsafe {
        weigh(acc, qs, ix, whole, texels, table);
        std::ptr::copy(qs.add(whole * 8), qs, rest);
        std::ptr::copy(ix.add(whole * 8), ix, rest);
    }
    rest
}

/// Adds the first `groups` groups of 8 entries of the buffer to `acc`.
///
/// # Safety
/// `qs` and `ix` hold `8 groups` written entries; every index is a texel
/// of `texels`; `table` is [`WEIGHTS`].
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn weigh(
    acc: &mut Acc,
    qs: *const f32,
    ix: *const i32,
    groups: usize,
    texels: *const i64,
    table: *const f32,
) {
    let zero = _mm256_setzero_ps();
    let top = _mm256_set1_ps(WEIGHT_STEPS as f32);
    let spread = [lane_pair(0), lane_pair(2), lane_pair(4), lane_pair(6)];
    for g in 0..groups {
        // SAFETY: g * 8 + 8 <= CAP + 8; the table holds WEIGHT_STEPS + 2
        // entries and k <= WEIGHT_STEPS; every index lies in the level.
        unsafe {
            let q = _mm256_loadu_ps(qs.add(g * 8));
            let idx = _mm256_loadu_si256(ix.add(g * 8) as *const __m256i);
            // `weight`: clamped (NaN gives 0), the table interpolated.
            let q = _mm256_min_ps(_mm256_max_ps(q, zero), top);
            let k = _mm256_cvttps_epi32(q);
            let f = _mm256_sub_ps(q, _mm256_cvtepi32_ps(k));
            // Entries k and k + 1 of each lane by one 64-bit gather lane.
            let pairs_at = table as *const i64;
            let lo = _mm256_castsi256_ps(_mm256_i32gather_epi64::<4>(
                pairs_at,
                _mm256_castsi256_si128(k),
            ));
            let hi = _mm256_castsi256_ps(_mm256_i32gather_epi64::<4>(
                pairs_at,
                _mm256_extracti128_si256::<1>(k),
            ));
            // [a0 a1 a4 a5 | a2 a3 a6 a7], put in order.
            let a = _mm256_shuffle_ps::<0b10_00_10_00>(lo, hi);
            let b = _mm256_shuffle_ps::<0b11_01_11_01>(lo, hi);
            let a = _mm256_castpd_ps(_mm256_permute4x64_pd::<0b11_01_10_00>(_mm256_castps_pd(a)));
            let b = _mm256_castpd_ps(_mm256_permute4x64_pd::<0b11_01_10_00>(_mm256_castps_pd(b)));
            let wt = _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), f));
            let lo = _mm256_i32gather_epi64::<8>(texels, _mm256_castsi256_si128(idx));
            let hi = _mm256_i32gather_epi64::<8>(texels, _mm256_extracti128_si256::<1>(idx));
            let tx = [
                widen(_mm256_castsi256_si128(lo)),
                widen(_mm256_extracti128_si256::<1>(lo)),
                widen(_mm256_castsi256_si128(hi)),
                widen(_mm256_extracti128_si256::<1>(hi)),
            ];
            for ((sum, t), by) in acc.sum.iter_mut().zip(tx).zip(spread) {
                let wm = _mm256_permutevar8x32_ps(wt, by);
                *sum = _mm256_add_ps(*sum, _mm256_mul_ps(t, wm));
            }
            acc.w = _mm256_add_ps(acc.w, wt);
        }
    }
}

/// The permutation that spreads lanes k and k + 1 over the two halves.
#[inline]
#[target_feature(enable = "avx2")]
fn lane_pair(k: i32) -> __m256i {
    _mm256_setr_epi32(k, k, k, k, k + 1, k + 1, k + 1, k + 1)
}

/// Two 16-bit texels (RGBA each) as two `Vec4`s of floats.
#[inline]
#[target_feature(enable = "avx2")]
fn widen(x: __m128i) -> __m256 {
    _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(x))
}
