//! AVX2 path for 8-bit RGB and RGBA textures (sRGB or linear): trilinear
//! and footprint assembly, eight bilinear taps at a time.
//!
//! Trilinear runs eight lookups per step: the level of detail of each lane,
//! then bilinear on the two levels and the blend. Footprint assembly first
//! computes the probe count and level of eight lookups, then lays out each
//! lookup's probe lines as taps (a tap is a level and a position); the taps
//! of many lookups are evaluated eight at a time, and the lines are combined
//! in the scalar path's order with the same `Vec4` operations. Texels come
//! from gathers, the sRGB decode from gathers on the 256-entry table, and the
//! level parameters of each lane from permutes. Every step performs the
//! scalar path's operations in the same order, without fused multiply-adds,
//! so the results are bit-identical to it
//! (`simd_and_scalar_paths_agree_bit_for_bit` checks it). Bilinear on level 0
//! stays scalar: measured, the vector version was slower.
//!
//! Chosen at run time with `is_x86_feature_detected!("avx2")`; setting the
//! environment variable `PARVO_SIMD=0` turns it off (for A/B measurements).

use super::{fast_log2, floor_frac, Filter, Sampler, TexCoord2D, Wrap};
use crate::color::srgb8_decode_table;
use glam::Vec4;
use std::arch::x86_64::*;
use std::cell::RefCell;
use std::sync::OnceLock;

/// Most levels the path handles (level tables are two 8-lane registers).
const MAX_LEVELS: usize = 16;
/// Largest level side the path handles (keeps the f64 wrap arithmetic exact).
const MAX_SIDE: i32 = 1 << 20;
/// Taps evaluated per flush.
const CAP: usize = 512;

/// Whether the AVX2 path may run on this machine.
pub(super) fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        std::env::var("PARVO_SIMD").map_or(true, |v| v != "0") && is_x86_feature_detected!("avx2")
    })
}

/// One level as the scalar path sees it: texel bytes, width, height.
pub(super) type LevelBytes<'a> = (&'a [u8], i32, i32);

/// Samples `coords` into `out` with the AVX2 path if it handles this case
/// (8-bit, 3 or 4 channels, trilinear or fpa, at most 16 levels of
/// sides up to 2^20); returns false, touching nothing, otherwise.
#[allow(clippy::too_many_arguments)]
pub(super) fn sample_u8(
    channels: usize,
    srgb: bool,
    levels: &[LevelBytes],
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) -> bool {
    let n = levels.len();
    // Bilinear on level 0 stays scalar: measured, the vector path was slower.
    if !matches!(s.filter, Filter::Trilinear | Filter::Fpa)
        || !(channels == 3 || channels == 4)
        || n == 0
        || n > MAX_LEVELS
        || !enabled()
    {
        return false;
    }
    for &(data, w, h) in levels {
        let texels = w as usize * h as usize;
        if !(1..=MAX_SIDE).contains(&w)
            || !(1..=MAX_SIDE).contains(&h)
            || data.len() != texels * channels
            || data.len() > (i32::MAX / 2) as usize
        {
            return false;
        }
    }
    // Levels of fewer than 4 bytes (a 1x1 RGB level) are read from a padded copy,
    // so that every tap can load a whole 32-bit word.
    let mut pad = [[0u8; 4]; MAX_LEVELS];
    let lut = srgb8_decode_table();
    let base = lut.as_ptr() as *const i32;
    let mut t = Tables {
        w: [1; MAX_LEVELS],
        h: [1; MAX_LEVELS],
        last: [0; MAX_LEVELS],
        rel: [0; MAX_LEVELS],
        base,
        lut: lut.as_ptr(),
        n,
    };
    for (d, &(data, w, h)) in levels.iter().enumerate() {
        let ptr = if data.len() < 4 {
            pad[d][..data.len()].copy_from_slice(data);
            pad[d].as_ptr()
        } else {
            data.as_ptr()
        };
        t.w[d] = w;
        t.h[d] = h;
        t.last[d] = data.len().max(4) as i32 - 4;
        t.rel[d] = (ptr as i64).wrapping_sub(base as i64);
    }
    // SAFETY: `enabled()` checked that the CPU has AVX2; the tables describe
    // live slices (or `pad`, alive until the end of this function) of the
    // lengths checked above.
    unsafe {
        match (channels, srgb) {
            (3, true) => run::<3, true>(&t, levels, s, border, coords, out),
            (3, false) => run::<3, false>(&t, levels, s, border, coords, out),
            (4, true) => run::<4, true>(&t, levels, s, border, coords, out),
            _ => run::<4, false>(&t, levels, s, border, coords, out),
        }
    }
    true
}

/// Per-level parameters, indexed by level.
struct Tables {
    w: [i32; MAX_LEVELS],
    h: [i32; MAX_LEVELS],
    /// Byte offset of the last 32-bit word of the level.
    last: [i32; MAX_LEVELS],
    /// Address of the level's bytes relative to `base`.
    rel: [i64; MAX_LEVELS],
    base: *const i32,
    lut: *const f32,
    n: usize,
}

/// One line of taps of a lookup: `len` consecutive taps from `start`.
#[derive(Clone, Copy)]
struct Line {
    start: usize,
    len: usize,
    /// The mean of the taps as `probe_line` forms it (a sum from zero times
    /// 1/len), or else the single tap as it is.
    mean: bool,
}

/// How a lookup combines its lines: `c0`, or `c0 + (c1 - c0) * t`.
#[derive(Clone, Copy)]
struct Plan {
    out: usize,
    l0: Line,
    l1: Option<(Line, f32)>,
}

/// Taps waiting to be evaluated, and their results (structure of arrays).
struct Taps {
    /// Taps' levels; 8 spare entries for the vector stores of `probe_line`.
    d: [i32; CAP + 8],
    u: [f32; CAP + 8],
    v: [f32; CAP + 8],
    r: [[f32; CAP]; 4],
    len: usize,
    plans: Vec<Plan>,
}

impl Taps {
    fn new_boxed() -> Box<Taps> {
        Box::new(Taps {
            d: [0; CAP + 8],
            u: [0.0; CAP + 8],
            v: [0.0; CAP + 8],
            r: [[0.0; CAP]; 4],
            len: 0,
            plans: Vec::with_capacity(CAP),
        })
    }

    #[inline(always)]
    fn push(&mut self, d: usize, u: f32, v: f32) {
        let k = self.len;
        self.d[k] = d as i32;
        self.u[k] = u;
        self.v[k] = v;
        self.len = k + 1;
    }

    /// A line of one tap.
    #[inline(always)]
    fn single(&mut self, d: usize, u: f32, v: f32) -> Line {
        let start = self.len;
        self.push(d, u, v);
        Line {
            start,
            len: 1,
            mean: false,
        }
    }

    /// `probe_line`'s taps: `count` evenly along (mu, mv) through (u, v),
    /// eight at a time (the scalar arithmetic per lane).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn probe_line(&mut self, d: usize, count: usize, mu: f32, mv: f32, tc: &TexCoord2D) -> Line {
        let start = self.len;
        assert!(start + count <= CAP);
        let inv = _mm256_set1_ps(1.0 / count as f32);
        let half = _mm256_set1_ps(0.5);
        let (mu, mv) = (_mm256_set1_ps(mu), _mm256_set1_ps(mv));
        let (u, v) = (_mm256_set1_ps(tc.u), _mm256_set1_ps(tc.v));
        let dd = _mm256_set1_epi32(d as i32);
        let mut i = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let mut k = start;
        while k < start + count {
            let t = _mm256_sub_ps(
                _mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(i), half), inv),
                half,
            );
            // SAFETY: k < start + count <= CAP, and the arrays hold CAP + 8 entries.
            unsafe {
                _mm256_storeu_si256(self.d.as_mut_ptr().add(k) as *mut __m256i, dd);
                _mm256_storeu_ps(
                    self.u.as_mut_ptr().add(k),
                    _mm256_add_ps(u, _mm256_mul_ps(mu, t)),
                );
                _mm256_storeu_ps(
                    self.v.as_mut_ptr().add(k),
                    _mm256_add_ps(v, _mm256_mul_ps(mv, t)),
                );
            }
            i = _mm256_add_epi32(i, _mm256_set1_epi32(8));
            k += 8;
        }
        self.len = start + count;
        Line {
            start,
            len: count,
            mean: true,
        }
    }

    #[inline(always)]
    fn tap(&self, k: usize) -> Vec4 {
        Vec4::new(self.r[0][k], self.r[1][k], self.r[2][k], self.r[3][k])
    }

    #[inline(always)]
    fn line(&self, l: Line) -> Vec4 {
        if !l.mean {
            return self.tap(l.start);
        }
        let inv = 1.0 / l.len as f32;
        let mut sum = Vec4::ZERO;
        for k in l.start..l.start + l.len {
            sum += self.tap(k);
        }
        sum * inv
    }
}

/// `trilinear_at`'s lines for a clamped `lod`.
#[inline(always)]
fn plan_trilinear(
    taps: &mut Taps,
    n: usize,
    lod: f32,
    u: f32,
    v: f32,
) -> (Line, Option<(Line, f32)>) {
    if lod <= 0.0 {
        return (taps.single(0, u, v), None);
    }
    let top = (n - 1) as f32;
    if lod >= top {
        return (taps.single(n - 1, u, v), None);
    }
    let (d0, t) = floor_frac(lod);
    let d0 = d0 as usize;
    let l0 = taps.single(d0, u, v);
    if t == 0.0 {
        return (l0, None);
    }
    (l0, Some((taps.single(d0 + 1, u, v), t)))
}

/// Probe counts, levels and major axes of eight `fpa` lookups.
#[derive(Default)]
struct FpaLanes {
    n: [f32; 8],
    lod: [f32; 8],
    mu: [f32; 8],
    mv: [f32; 8],
}

/// The scalar `fpa`'s probe count, level and major axis (same arithmetic,
/// see `Pyramid::fpa`) for eight lookups.
#[target_feature(enable = "avx2")]
fn fpa_lanes(s: &Sampler, fw: f32, fh: f32, lanes: &[TexCoord2D; 8]) -> FpaLanes {
    let field = |f: fn(&TexCoord2D) -> f32| {
        let a: [f32; 8] = std::array::from_fn(|i| f(&lanes[i]));
        // SAFETY: `a` holds 8 floats.
        unsafe { _mm256_loadu_ps(a.as_ptr()) }
    };
    let (w8, h8) = (_mm256_set1_ps(fw), _mm256_set1_ps(fh));
    let (dudx, dvdx) = (field(|c| c.dudx), field(|c| c.dvdx));
    let (dudy, dvdy) = (field(|c| c.dudy), field(|c| c.dvdy));
    let ax = _mm256_mul_ps(finite_or_zero(dudx), w8);
    let ay = _mm256_mul_ps(finite_or_zero(dvdx), h8);
    let bx = _mm256_mul_ps(finite_or_zero(dudy), w8);
    let by = _mm256_mul_ps(finite_or_zero(dvdy), h8);
    let la2 = _mm256_add_ps(_mm256_mul_ps(ax, ax), _mm256_mul_ps(ay, ay));
    let lb2 = _mm256_add_ps(_mm256_mul_ps(bx, bx), _mm256_mul_ps(by, by));
    let a_major = _mm256_cmp_ps::<_CMP_GE_OQ>(la2, lb2);
    let major2 = _mm256_blendv_ps(lb2, la2, a_major);
    let mu = _mm256_blendv_ps(dudy, dudx, a_major);
    let mv = _mm256_blendv_ps(dvdy, dvdx, a_major);
    let major = _mm256_sqrt_ps(major2);
    let zero = _mm256_setzero_ps();
    let area = _mm256_andnot_ps(
        _mm256_set1_ps(-0.0),
        _mm256_sub_ps(_mm256_mul_ps(ax, by), _mm256_mul_ps(ay, bx)),
    );
    let minor = _mm256_and_ps(
        _mm256_div_ps(area, major),
        _mm256_cmp_ps::<_CMP_GT_OQ>(major, zero),
    );
    let ratio = _mm256_blendv_ps(
        _mm256_set1_ps(f32::INFINITY),
        _mm256_div_ps(major, minor),
        _mm256_cmp_ps::<_CMP_GT_OQ>(minor, zero),
    );
    // f32::clamp(x, 1, cap) on a value that is never NaN.
    let x = _mm256_ceil_ps(_mm256_mul_ps(ratio, _mm256_set1_ps(1.0 - 1e-5)));
    let one = _mm256_set1_ps(1.0);
    let x = _mm256_blendv_ps(x, one, _mm256_cmp_ps::<_CMP_LT_OQ>(x, one));
    let cap = _mm256_set1_ps(s.aniso_cap().floor());
    let n = _mm256_blendv_ps(x, cap, _mm256_cmp_ps::<_CMP_GT_OQ>(x, cap));
    // (major / n).max(minor): the non-NaN one if minor is NaN.
    let probe = _mm256_max_ps(minor, _mm256_div_ps(major, n));
    let lod = fast_log2_8(probe);
    // clamp_lod.
    let l = _mm256_add_ps(lod, _mm256_set1_ps(s.lod_bias));
    let min = _mm256_set1_ps(s.min_lod);
    let max = _mm256_set1_ps(s.max_lod);
    let l = _mm256_blendv_ps(min, l, _mm256_cmp_ps::<_CMP_GT_OQ>(l, min));
    let lod = _mm256_blendv_ps(max, l, _mm256_cmp_ps::<_CMP_LT_OQ>(l, max));
    let mut r = FpaLanes::default();
    // SAFETY: each array holds 8 floats.
    unsafe {
        _mm256_storeu_ps(r.n.as_mut_ptr(), n);
        _mm256_storeu_ps(r.lod.as_mut_ptr(), lod);
        _mm256_storeu_ps(r.mu.as_mut_ptr(), mu);
        _mm256_storeu_ps(r.mv.as_mut_ptr(), mv);
    }
    r
}

/// The scalar `fpa`'s lines for `n` probes at level `lod` along (mu, mv).
#[allow(clippy::too_many_arguments)]
#[inline]
#[target_feature(enable = "avx2")]
fn plan_fpa(
    taps: &mut Taps,
    n_levels: usize,
    n: f32,
    lod: f32,
    mu: f32,
    mv: f32,
    tc: &TexCoord2D,
) -> (Line, Option<(Line, f32)>) {
    if n <= 1.0 {
        return plan_trilinear(taps, n_levels, lod, tc.u, tc.v);
    }
    let count = n as usize;
    if lod <= 0.0 {
        return (taps.probe_line(0, count, mu, mv, tc), None);
    }
    let top = n_levels - 1;
    if lod >= top as f32 {
        return (taps.probe_line(top, count, mu, mv, tc), None);
    }
    let (d0, t) = floor_frac(lod);
    let d0 = d0 as usize;
    let l0 = taps.probe_line(d0, count, mu, mv, tc);
    if t == 0.0 {
        return (l0, None);
    }
    let l1 = taps.probe_line(d0 + 1, count.div_ceil(2), mu, mv, tc);
    (l0, Some((l1, t)))
}

/// Plans, evaluates and combines every lookup of the batch.
///
/// # Safety
/// The CPU must support AVX2, and `t` must describe live level slices.
#[target_feature(enable = "avx2")]
unsafe fn run<const C: usize, const SRGB: bool>(
    t: &Tables,
    levels: &[LevelBytes],
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) {
    if s.filter == Filter::Trilinear {
        trilinear_all::<C, SRGB>(t, levels, s, border, coords, out);
        return;
    }
    TAPS.with(|cell| {
        let mut slot = cell.borrow_mut();
        let taps = slot.get_or_insert_with(Taps::new_boxed);
        plan_and_flush::<C, SRGB>(t, levels, s, border, coords, out, taps);
    });
}

thread_local! {
    /// Each thread's tap buffers, kept between calls (they are 14 KiB).
    static TAPS: RefCell<Option<Box<Taps>>> = const { RefCell::new(None) };
}

/// The body of [`run`], on a thread's tap buffers.
#[target_feature(enable = "avx2")]
fn plan_and_flush<const C: usize, const SRGB: bool>(
    t: &Tables,
    levels: &[LevelBytes],
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
    taps: &mut Taps,
) {
    taps.len = 0;
    taps.plans.clear();
    let cap = s.aniso_cap().floor() as usize;
    let max_taps = cap + cap.div_ceil(2);
    let (fw, fh) = (levels[0].1 as f32, levels[0].2 as f32);
    let n = t.n;
    let len = coords.len().min(out.len());
    let mut fpa = FpaLanes::default();
    for (k, tc) in coords[..len].iter().enumerate() {
        if k % 8 == 0 {
            let mut lanes = [TexCoord2D::default(); 8];
            let m = (len - k).min(8);
            lanes[..m].copy_from_slice(&coords[k..k + m]);
            fpa = fpa_lanes(s, fw, fh, &lanes);
        }
        if taps.len + max_taps > CAP {
            flush::<C, SRGB>(t, s, border, taps, out);
        }
        let tc = super::sanitize(tc);
        let i = k % 8;
        let (l0, l1) = plan_fpa(taps, n, fpa.n[i], fpa.lod[i], fpa.mu[i], fpa.mv[i], &tc);
        taps.plans.push(Plan { out: k, l0, l1 });
    }
    flush::<C, SRGB>(t, s, border, taps, out);
}

/// Evaluates the pending taps and writes the pending lookups.
#[target_feature(enable = "avx2")]
fn flush<const C: usize, const SRGB: bool>(
    t: &Tables,
    s: &Sampler,
    border: Vec4,
    taps: &mut Taps,
    out: &mut [Vec4],
) {
    // Pad to a multiple of 8 with harmless taps (level 0 at the origin).
    while taps.len % 8 != 0 {
        taps.push(0, 0.0, 0.0);
    }
    let lv = LevelRegs::new(t);
    let mut k = 0;
    while k < taps.len {
        // SAFETY: k + 8 <= taps.len <= CAP, within the arrays.
        let (d, u, v) = unsafe {
            (
                _mm256_loadu_si256(taps.d.as_ptr().add(k) as *const __m256i),
                _mm256_loadu_ps(taps.u.as_ptr().add(k)),
                _mm256_loadu_ps(taps.v.as_ptr().add(k)),
            )
        };
        let c = bilinear8::<C, SRGB>(t, &lv, s, border, d, u, v);
        for (ch, reg) in c.iter().enumerate() {
            // SAFETY: as above.
            unsafe { _mm256_storeu_ps(taps.r[ch].as_mut_ptr().add(k), *reg) };
        }
        k += 8;
    }
    for p in &taps.plans {
        let c0 = taps.line(p.l0);
        out[p.out] = match p.l1 {
            None => c0,
            Some((l1, tt)) => {
                let c1 = taps.line(l1);
                c0 + (c1 - c0) * tt
            }
        };
    }
    taps.plans.clear();
    taps.len = 0;
}

/// The level tables in registers: entries 0..8 and 8..16.
struct LevelRegs {
    w: [__m256i; 2],
    h: [__m256i; 2],
    last: [__m256i; 2],
}

impl LevelRegs {
    #[target_feature(enable = "avx2")]
    fn new(t: &Tables) -> LevelRegs {
        // SAFETY: each table has 16 entries; the loads read 0..8 and 8..16.
        let load = |a: &[i32; MAX_LEVELS]| unsafe {
            [
                _mm256_loadu_si256(a.as_ptr() as *const __m256i),
                _mm256_loadu_si256(a.as_ptr().add(8) as *const __m256i),
            ]
        };
        LevelRegs {
            w: load(&t.w),
            h: load(&t.h),
            last: load(&t.last),
        }
    }
}

/// Entry `d` (0..16) of a 16-entry table, per lane.
#[inline]
#[target_feature(enable = "avx2")]
fn lookup16(table: &[__m256i; 2], d: __m256i) -> __m256i {
    let lo = _mm256_permutevar8x32_epi32(table[0], d);
    let hi = _mm256_permutevar8x32_epi32(table[1], d);
    let upper = _mm256_cmpgt_epi32(d, _mm256_set1_epi32(7));
    _mm256_blendv_epi8(lo, hi, upper)
}

/// `floor_frac` per lane: floor(x) and x - floor(x).
#[inline]
#[target_feature(enable = "avx2")]
fn floor_frac8(x: __m256) -> (__m256i, __m256) {
    let i = _mm256_cvttps_epi32(x);
    let gt = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_cvtepi32_ps(i), x));
    // gt is -1 where the truncation rounded up.
    let i = _mm256_add_epi32(i, gt);
    (i, _mm256_sub_ps(x, _mm256_cvtepi32_ps(i)))
}

/// i.rem_euclid(n) per lane, for 1 <= n <= 2^21 (exact in f64).
#[inline]
#[target_feature(enable = "avx2")]
fn rem_euclid8(i: __m256i, n: __m256i) -> __m256i {
    let half = |i: __m128i, n: __m128i| {
        let di = _mm256_cvtepi32_pd(i);
        let dn = _mm256_cvtepi32_pd(n);
        let q = _mm256_floor_pd(_mm256_div_pd(di, dn));
        _mm256_cvtpd_epi32(_mm256_sub_pd(di, _mm256_mul_pd(q, dn)))
    };
    let lo = half(_mm256_castsi256_si128(i), _mm256_castsi256_si128(n));
    let hi = half(
        _mm256_extracti128_si256::<1>(i),
        _mm256_extracti128_si256::<1>(n),
    );
    _mm256_set_m128i(hi, lo)
}

/// `Wrap::texel_index` per lane on axes of `n` texels: the index (0 where
/// outside a border axis) and a mask of the lanes inside.
#[inline]
#[target_feature(enable = "avx2")]
fn wrap8(mode: Wrap, i: __m256i, n: __m256i) -> (__m256i, __m256i) {
    let one = _mm256_set1_epi32(1);
    let all = _mm256_set1_epi32(-1);
    let nm1 = _mm256_sub_epi32(n, one);
    let pow2 = _mm256_movemask_epi8(_mm256_cmpeq_epi32(
        _mm256_and_si256(n, nm1),
        _mm256_setzero_si256(),
    )) == -1;
    match mode {
        Wrap::Repeat => {
            let k = if pow2 {
                _mm256_and_si256(i, nm1)
            } else {
                rem_euclid8(i, n)
            };
            (k, all)
        }
        Wrap::MirroredRepeat => {
            let n2 = _mm256_add_epi32(n, n);
            let n2m1 = _mm256_sub_epi32(n2, one);
            let k = if pow2 {
                _mm256_and_si256(i, n2m1)
            } else {
                rem_euclid8(i, n2)
            };
            let inside = _mm256_cmpgt_epi32(n, k);
            (
                _mm256_blendv_epi8(_mm256_sub_epi32(n2m1, k), k, inside),
                all,
            )
        }
        Wrap::ClampToEdge => (
            _mm256_min_epi32(_mm256_max_epi32(i, _mm256_setzero_si256()), nm1),
            all,
        ),
        Wrap::ClampToBorder => {
            let inside = _mm256_and_si256(
                _mm256_cmpgt_epi32(i, _mm256_set1_epi32(-1)),
                _mm256_cmpgt_epi32(n, i),
            );
            (_mm256_and_si256(i, inside), inside)
        }
    }
}

/// Eight texels at texel indices `texel` of levels `d`, premultiplied
/// linear RGBA, `fetch`'s arithmetic per lane.
#[inline]
#[target_feature(enable = "avx2")]
fn fetch8<const C: usize, const SRGB: bool>(
    t: &Tables,
    rel: [__m256i; 2],
    last: __m256i,
    texel: __m256i,
) -> [__m256; 4] {
    let (off, shift) = if C == 3 {
        // The last texel of a level: load the level's last word, shift out its first byte.
        let off = _mm256_add_epi32(_mm256_add_epi32(texel, texel), texel);
        let at = _mm256_min_epi32(off, last);
        (at, _mm256_slli_epi32::<3>(_mm256_sub_epi32(off, at)))
    } else {
        (_mm256_slli_epi32::<2>(texel), _mm256_setzero_si256())
    };
    let a0 = _mm256_add_epi64(rel[0], _mm256_cvtepi32_epi64(_mm256_castsi256_si128(off)));
    let a1 = _mm256_add_epi64(
        rel[1],
        _mm256_cvtepi32_epi64(_mm256_extracti128_si256::<1>(off)),
    );
    // SAFETY: base + rel[d] is the start of level d's bytes (or its padded
    // copy) and 0 <= off <= len - 4 (texel indices are wrapped into the
    // level, and the RGB offset is capped at the last word), so each lane
    // reads 4 bytes inside the level.
    let word = unsafe {
        _mm256_set_m128i(
            _mm256_i64gather_epi32::<1>(t.base, a1),
            _mm256_i64gather_epi32::<1>(t.base, a0),
        )
    };
    let word = _mm256_srlv_epi32(word, shift);
    let ff = _mm256_set1_epi32(0xff);
    let unit = _mm256_set1_ps(1.0 / 255.0);
    let chan = |b: __m256i| {
        if SRGB {
            // SAFETY: b is in 0..=255 and the table has 256 entries.
            unsafe { _mm256_i32gather_ps::<4>(t.lut, b) }
        } else {
            _mm256_mul_ps(_mm256_cvtepi32_ps(b), unit)
        }
    };
    let r = chan(_mm256_and_si256(word, ff));
    let g = chan(_mm256_and_si256(_mm256_srli_epi32::<8>(word), ff));
    let b = chan(_mm256_and_si256(_mm256_srli_epi32::<16>(word), ff));
    if C == 4 {
        let a = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32::<24>(word)), unit);
        [
            _mm256_mul_ps(r, a),
            _mm256_mul_ps(g, a),
            _mm256_mul_ps(b, a),
            a,
        ]
    } else {
        [r, g, b, _mm256_set1_ps(1.0)]
    }
}

/// `bilinear_on` for eight taps: level `d`, position (u, v).
#[inline]
#[target_feature(enable = "avx2")]
fn bilinear8<const C: usize, const SRGB: bool>(
    t: &Tables,
    lv: &LevelRegs,
    s: &Sampler,
    border: Vec4,
    d: __m256i,
    u: __m256,
    v: __m256,
) -> [__m256; 4] {
    let w = lookup16(&lv.w, d);
    let h = lookup16(&lv.h, d);
    let last = lookup16(&lv.last, d);
    // SAFETY: d is in 0..n <= 16, the table's length.
    let rel = unsafe {
        [
            _mm256_i32gather_epi64::<8>(t.rel.as_ptr(), _mm256_castsi256_si128(d)),
            _mm256_i32gather_epi64::<8>(t.rel.as_ptr(), _mm256_extracti128_si256::<1>(d)),
        ]
    };
    let half = _mm256_set1_ps(0.5);
    let x = _mm256_sub_ps(_mm256_mul_ps(u, _mm256_cvtepi32_ps(w)), half);
    let y = _mm256_sub_ps(_mm256_mul_ps(v, _mm256_cvtepi32_ps(h)), half);
    let (x0, fx) = floor_frac8(x);
    let (y0, fy) = floor_frac8(y);
    let one = _mm256_set1_epi32(1);
    let (xa, vxa) = wrap8(s.wrap_u, x0, w);
    let (xb, vxb) = wrap8(s.wrap_u, _mm256_add_epi32(x0, one), w);
    let (ya, vya) = wrap8(s.wrap_v, y0, h);
    let (yb, vyb) = wrap8(s.wrap_v, _mm256_add_epi32(y0, one), h);
    let ra = _mm256_mullo_epi32(ya, w);
    let rb = _mm256_mullo_epi32(yb, w);
    let bordered = s.wrap_u == Wrap::ClampToBorder || s.wrap_v == Wrap::ClampToBorder;
    let bc = [
        _mm256_set1_ps(border.x),
        _mm256_set1_ps(border.y),
        _mm256_set1_ps(border.z),
        _mm256_set1_ps(border.w),
    ];
    let corner = |row: __m256i, col: __m256i, vr: __m256i, vc: __m256i| {
        let mut c = fetch8::<C, SRGB>(t, rel, last, _mm256_add_epi32(row, col));
        if bordered {
            let inside = _mm256_castsi256_ps(_mm256_and_si256(vr, vc));
            for (ch, b) in c.iter_mut().zip(bc) {
                *ch = _mm256_blendv_ps(b, *ch, inside);
            }
        }
        c
    };
    let t00 = corner(ra, xa, vya, vxa);
    let t10 = corner(ra, xb, vya, vxb);
    let t01 = corner(rb, xa, vyb, vxa);
    let t11 = corner(rb, xb, vyb, vxb);
    let mut res = [_mm256_setzero_ps(); 4];
    for ch in 0..4 {
        let a = _mm256_add_ps(t00[ch], _mm256_mul_ps(_mm256_sub_ps(t10[ch], t00[ch]), fx));
        let b = _mm256_add_ps(t01[ch], _mm256_mul_ps(_mm256_sub_ps(t11[ch], t01[ch]), fx));
        res[ch] = _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), fy));
    }
    res
}

/// Trilinear for the whole batch, eight lookups at a time: the level of
/// detail per lane (the scalar `trilinear`'s arithmetic), then bilinear on
/// the two levels and the blend.
#[target_feature(enable = "avx2")]
fn trilinear_all<const C: usize, const SRGB: bool>(
    t: &Tables,
    levels: &[LevelBytes],
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) {
    let lv = LevelRegs::new(t);
    let (fw, fh) = (levels[0].1 as f32, levels[0].2 as f32);
    let len = coords.len().min(out.len());
    let mut k = 0;
    while k < len {
        let m = (len - k).min(8);
        let mut lanes = [TexCoord2D::default(); 8];
        lanes[..m].copy_from_slice(&coords[k..k + m]);
        let c = trilinear8::<C, SRGB>(t, &lv, s, border, fw, fh, &lanes);
        out[k..k + m].copy_from_slice(&c[..m]);
        k += m;
    }
}

/// Lanes of `x` that are not finite replaced by 0.
#[inline]
#[target_feature(enable = "avx2")]
fn finite_or_zero(x: __m256) -> __m256 {
    let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), x);
    let finite = _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(f32::INFINITY));
    _mm256_and_ps(x, finite)
}

/// `fast_log2` per lane for x >= 0 (lanes of 0, subnormals and infinity
/// take the scalar function).
#[inline]
#[target_feature(enable = "avx2")]
fn fast_log2_8(x: __m256) -> __m256 {
    let bits = _mm256_castps_si256(x);
    let e = _mm256_sub_epi32(
        _mm256_and_si256(_mm256_srli_epi32::<23>(bits), _mm256_set1_epi32(0xff)),
        _mm256_set1_epi32(127),
    );
    let m = _mm256_castsi256_ps(_mm256_or_si256(
        _mm256_and_si256(bits, _mm256_set1_epi32(0x007f_ffff)),
        _mm256_set1_epi32(0x3f80_0000),
    ));
    let tt = _mm256_sub_ps(m, _mm256_set1_ps(1.0));
    let c = |v: f32| _mm256_set1_ps(v);
    let p = _mm256_add_ps(c(-0.190_319_03), _mm256_mul_ps(tt, c(0.044_004_69)));
    let p = _mm256_add_ps(c(0.412_344_2), _mm256_mul_ps(tt, p));
    let p = _mm256_add_ps(c(-0.707_770_2), _mm256_mul_ps(tt, p));
    let p = _mm256_add_ps(c(1.441_740_3), _mm256_mul_ps(tt, p));
    let p = _mm256_mul_ps(tt, p);
    let r = _mm256_add_ps(_mm256_cvtepi32_ps(e), p);
    let special = _mm256_or_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_set1_ps(f32::MIN_POSITIVE)),
        _mm256_cmp_ps::<_CMP_EQ_OQ>(x, _mm256_set1_ps(f32::INFINITY)),
    );
    if _mm256_movemask_ps(special) == 0 {
        return r;
    }
    let mut xs = [0.0f32; 8];
    let mut rs = [0.0f32; 8];
    // SAFETY: both arrays hold 8 floats.
    unsafe {
        _mm256_storeu_ps(xs.as_mut_ptr(), x);
        _mm256_storeu_ps(rs.as_mut_ptr(), r);
    }
    let mask = _mm256_movemask_ps(special);
    for (i, (r, x)) in rs.iter_mut().zip(xs).enumerate() {
        if mask & (1 << i) != 0 {
            *r = fast_log2(x);
        }
    }
    // SAFETY: as above.
    unsafe { _mm256_loadu_ps(rs.as_ptr()) }
}

/// Eight trilinear lookups.
#[inline]
#[target_feature(enable = "avx2")]
fn trilinear8<const C: usize, const SRGB: bool>(
    t: &Tables,
    lv: &LevelRegs,
    s: &Sampler,
    border: Vec4,
    fw: f32,
    fh: f32,
    lanes: &[TexCoord2D; 8],
) -> [Vec4; 8] {
    // Transpose the eight coordinates (6 floats each) into registers.
    let field = |f: fn(&TexCoord2D) -> f32| {
        let a: [f32; 8] = std::array::from_fn(|i| f(&lanes[i]));
        // SAFETY: `a` holds 8 floats.
        unsafe { _mm256_loadu_ps(a.as_ptr()) }
    };
    let u = finite_or_zero(field(|c| c.u));
    let v = finite_or_zero(field(|c| c.v));
    let (w8, h8) = (_mm256_set1_ps(fw), _mm256_set1_ps(fh));
    let ax = _mm256_mul_ps(finite_or_zero(field(|c| c.dudx)), w8);
    let ay = _mm256_mul_ps(finite_or_zero(field(|c| c.dvdx)), h8);
    let bx = _mm256_mul_ps(finite_or_zero(field(|c| c.dudy)), w8);
    let by = _mm256_mul_ps(finite_or_zero(field(|c| c.dvdy)), h8);
    let la = _mm256_add_ps(_mm256_mul_ps(ax, ax), _mm256_mul_ps(ay, ay));
    let lb = _mm256_add_ps(_mm256_mul_ps(bx, bx), _mm256_mul_ps(by, by));
    // f32::max of two non-NaN values.
    let rho2 = _mm256_max_ps(la, lb);
    let lod = _mm256_mul_ps(_mm256_set1_ps(0.5), fast_log2_8(rho2));
    // clamp_lod.
    let l = _mm256_add_ps(lod, _mm256_set1_ps(s.lod_bias));
    let min = _mm256_set1_ps(s.min_lod);
    let max = _mm256_set1_ps(s.max_lod);
    let l = _mm256_blendv_ps(min, l, _mm256_cmp_ps::<_CMP_GT_OQ>(l, min));
    let lod = _mm256_blendv_ps(max, l, _mm256_cmp_ps::<_CMP_LT_OQ>(l, max));
    // trilinear_at: magnification, the top level, or two levels.
    let top = (t.n - 1) as i32;
    let (d0, frac) = floor_frac8(lod);
    let low = _mm256_cmp_ps::<_CMP_LE_OQ>(lod, _mm256_setzero_ps());
    let high = _mm256_cmp_ps::<_CMP_GE_OQ>(lod, _mm256_set1_ps(top as f32));
    let between = _mm256_andnot_ps(_mm256_or_ps(low, high), _mm256_set1_ps(f32::from_bits(!0)));
    let d0 = _mm256_blendv_epi8(
        _mm256_and_si256(_mm256_castps_si256(high), _mm256_set1_epi32(top)),
        d0,
        _mm256_castps_si256(between),
    );
    let blend = _mm256_andnot_ps(
        _mm256_cmp_ps::<_CMP_EQ_OQ>(frac, _mm256_setzero_ps()),
        between,
    );
    let c0 = bilinear8::<C, SRGB>(t, lv, s, border, d0, u, v);
    let mut c = c0;
    if _mm256_movemask_ps(blend) != 0 {
        let d1 = _mm256_sub_epi32(d0, _mm256_castps_si256(blend));
        let c1 = bilinear8::<C, SRGB>(t, lv, s, border, d1, u, v);
        for ch in 0..4 {
            let mixed = _mm256_add_ps(c0[ch], _mm256_mul_ps(_mm256_sub_ps(c1[ch], c0[ch]), frac));
            c[ch] = _mm256_blendv_ps(c0[ch], mixed, blend);
        }
    }
    let mut arr = [[0.0f32; 8]; 4];
    for (a, reg) in arr.iter_mut().zip(c) {
        // SAFETY: `a` holds 8 floats.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), reg) };
    }
    std::array::from_fn(|i| Vec4::new(arr[0][i], arr[1][i], arr[2][i], arr[3][i]))
}
