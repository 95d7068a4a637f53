//! Colour spaces: the sRGB transfer curve of IEC 61966-2-1, exact 8-bit
//! encoding and table-driven 8-bit decoding.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::sync::OnceLock;

/// How the numbers stored in an image relate to linear light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ColorSpace {
    /// Colour channels are sRGB-encoded (IEC 61966-2-1); alpha is linear.
    #[default]
    Srgb,
    /// All channels are linear (data textures: heights, normals, masks, HDR).
    Linear,
}

/// Premultiplied RGBA from `C` decoded linear samples of a texel (grey,
/// grey + alpha, RGB or RGBA; straight alpha is the last sample when `C` is
/// 2 or 4): what every texel format and the texture cache's tiles sample.
#[inline(always)]
pub(crate) fn premultiplied<const C: usize>(s: [f32; 4]) -> glam::Vec4 {
    use glam::Vec4;
    match C {
        1 => Vec4::new(s[0], s[0], s[0], 1.0),
        2 => {
            let c = s[0] * s[1];
            Vec4::new(c, c, c, s[1])
        }
        3 => Vec4::new(s[0], s[1], s[2], 1.0),
        _ => Vec4::new(s[0] * s[3], s[1] * s[3], s[2] * s[3], s[3]),
    }
}

/// sRGB-encoded value in [0, 1] to linear (IEC 61966-2-1).
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear value to sRGB encoding (IEC 61966-2-1); the input is clamped to [0, 1].
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Float in [0, 1] to 8 bit with round-to-nearest, `floor(255 c + 0.5)`, clamped.
#[inline]
pub fn unorm8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (255.0 * c + 0.5) as u8
}

/// The 256 linear values of the 8-bit sRGB codes, computed in f64 and rounded once.
pub fn srgb8_decode_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0f32; 256];
        for (i, v) in t.iter_mut().enumerate() {
            let c = i as f64 / 255.0;
            *v = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            } as f32;
        }
        t
    })
}

/// Decodes one 8-bit sRGB code to linear.
#[inline]
pub fn srgb8_to_linear(v: u8) -> f32 {
    srgb8_decode_table()[v as usize]
}

/// The exact 8-bit encoder, branch-free: one table entry per 2^15 float bit
/// patterns (all 2^17 of them, so the index needs no bounds check) holds the
/// code of the bucket's lowest value; no bucket in [0, 1] spans more than one
/// code boundary (a bucket is 0.4 % wide, codes at least 0.9 % apart; tested),
/// so one threshold comparison finishes the job.
struct Srgb8Encoder {
    /// Code of the lowest value of each bucket of `bits >> 15`.
    buckets: Box<[u8; BUCKETS]>,
    /// `thresholds[k]`: the smallest f32 whose code is `k + 1`;
    /// `thresholds[255]` is NaN, which no value reaches.
    thresholds: [f32; 256],
    /// For the buckets of [0, 1]: `code << 16 | t`, with `t` the low
    /// [`BUCKET_SHIFT`] bits of the next threshold if it lies in the bucket
    /// (the bucket's values at or above it have code + 1), else `1 << 15`,
    /// which no value reaches. One load per value instead of two dependent
    /// ones (used by the AVX2 row encoder: one gather instead of two).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    packed: Box<[u32]>,
}

const BUCKET_SHIFT: u32 = 15;
/// [`BUCKET_SHIFT`] as the shift intrinsics' constant argument.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
const BUCKET_SHIFT_I: i32 = BUCKET_SHIFT as i32;
const BUCKETS: usize = 1 << (32 - BUCKET_SHIFT);
/// The bucket of 1.0, the last one of [`Srgb8Encoder::packed`].
const PACKED_LAST: u32 = 0x3F80_0000 >> BUCKET_SHIFT;

fn encoder() -> &'static Srgb8Encoder {
    static ENC: OnceLock<Srgb8Encoder> = OnceLock::new();
    ENC.get_or_init(|| {
        // Code k is chosen when 255 * srgb(c) + 0.5 >= k, i.e. srgb(c) >= (k - 0.5) / 255.
        let mut thresholds = [f32::NAN; 256];
        for (k, t) in thresholds.iter_mut().enumerate().take(255) {
            let s = (k as f64 + 0.5) / 255.0;
            let lin = if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            };
            // Smallest f32 not below the exact threshold.
            let mut f = lin as f32;
            if (f as f64) < lin {
                f = f32::from_bits(f.to_bits() + 1);
            }
            *t = f;
        }
        let mut buckets = Box::new([0u8; BUCKETS]);
        for (b, code) in buckets.iter_mut().enumerate() {
            let lo = f32::from_bits((b as u32) << BUCKET_SHIFT);
            *code = thresholds[..255].partition_point(|&t| t <= lo) as u8;
        }
        let packed = (0..=PACKED_LAST)
            .map(|b| {
                let code = buckets[b as usize];
                let t = thresholds[code as usize];
                let low = if t.to_bits() >> BUCKET_SHIFT == b {
                    t.to_bits() & ((1 << BUCKET_SHIFT) - 1)
                } else {
                    1 << BUCKET_SHIFT
                };
                (code as u32) << 16 | low
            })
            .collect();
        Srgb8Encoder {
            buckets,
            thresholds,
            packed,
        }
    })
}

/// Linear value to an 8-bit sRGB code, exactly `floor(255 * linear_to_srgb(c) + 0.5)`
/// evaluated in f64 (a table lookup and one comparison, no branches).
/// Negative values and NaN give 0, values above 1 give 255.
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    encoder().encode(c)
}

impl Srgb8Encoder {
    /// [`linear_to_srgb8`] with the table at hand.
    #[inline(always)]
    fn encode(&self, c: f32) -> u8 {
        // `max` maps NaN and negatives to 0; above 1 the buckets hold 255,
        // and no value compares >= the NaN threshold of 255.
        let c = c.max(0.0);
        let code = self.buckets[(c.to_bits() >> BUCKET_SHIFT) as usize];
        code + (c >= self.thresholds[code as usize]) as u8
    }
}

/// `dst[i] = linear_to_srgb8(src[i] * scale)` for a row of samples (flat
/// channels), bit-identical to the per-value function but with the table
/// fetched once per row and, with AVX2, eight values per step.
pub(crate) fn encode_srgb8_row(src: &[f32], scale: f32, dst: &mut [u8]) {
    debug_assert_eq!(src.len(), dst.len());
    let enc = encoder();
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
        unsafe { srgb8_row_avx2(enc, src, scale, dst) };
        return;
    }
    srgb8_row_scalar(enc, src, scale, dst);
}

/// `dst[i] = unorm8(src[i] * scale)` for a row of samples, bit-identical to
/// the per-value function.
pub(crate) fn encode_unorm8_row(src: &[f32], scale: f32, dst: &mut [u8]) {
    debug_assert_eq!(src.len(), dst.len());
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
        unsafe { unorm8_row_avx2(src, scale, dst) };
        return;
    }
    for (o, &c) in dst.iter_mut().zip(src) {
        *o = unorm8(c * scale);
    }
}

/// The scalar row encoder: [`linear_to_srgb8`] with the table passed in.
#[inline(always)]
fn srgb8_row_scalar(enc: &Srgb8Encoder, src: &[f32], scale: f32, dst: &mut [u8]) {
    for (o, &c) in dst.iter_mut().zip(src) {
        *o = enc.encode(c * scale);
    }
}

/// Eight codes (`0..=255` in 32-bit lanes) as eight bytes at `dst`.
///
/// # Safety
/// `dst` must be valid for writing 8 bytes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn store_codes8(codes: __m256i, dst: *mut u8) {
    // Per 128-bit half: 32 -> 16 -> 8 bits (no saturation happens: the
    // codes fit), leaving lanes 0..4 in the low 4 bytes of each half.
    let w = _mm256_packus_epi32(codes, codes);
    let b = _mm256_packus_epi16(w, w);
    let lo = _mm_cvtsi128_si32(_mm256_castsi256_si128(b)) as u32 as u64;
    let hi = _mm_cvtsi128_si32(_mm256_extracti128_si256::<1>(b)) as u32 as u64;
    // SAFETY: the caller's promise.
    unsafe { std::ptr::write_unaligned(dst as *mut u64, lo | (hi << 32)) }
}

/// [`srgb8_row_scalar`] eight values at a time, with one gather from the
/// packed table: the same product, then `min(max(c, 0), 1)`
/// (`_mm256_max_ps(c, 0)` returns 0 for NaN c, as `f32::max`; for −0 it
/// returns +0, which has the same code; values above 1 have the code of 1,
/// 255), so that the bucket `bits >> 15` is at most that of 1.0. Within a
/// bucket, non-negative floats order as their low bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn srgb8_row_avx2(enc: &Srgb8Encoder, src: &[f32], scale: f32, dst: &mut [u8]) {
    let n = src.len().min(dst.len());
    let s8 = _mm256_set1_ps(scale);
    let (zero, one) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0));
    let low_mask = _mm256_set1_epi32((1 << BUCKET_SHIFT) - 1);
    let t_mask = _mm256_set1_epi32(0xFFFF);
    let plus_one = _mm256_set1_epi32(1);
    debug_assert_eq!(enc.packed.len(), PACKED_LAST as usize + 1);
    let packed = enc.packed.as_ptr() as *const i32;
    let mut i = 0;
    while i + 8 <= n {
        // SAFETY: i + 8 <= n <= src.len().
        let c = unsafe { _mm256_loadu_ps(src.as_ptr().add(i)) };
        let c = _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(c, s8), zero), one);
        // Eight zeros (the background, black texels) or eight ones (white)
        // are common, in long runs: their codes 0 and 255 without the
        // gather, which is what the loop's time goes to.
        let uniform = if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(c, zero)) == 0xff {
            Some(0u64)
        } else if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(c, one)) == 0xff {
            Some(u64::MAX)
        } else {
            None
        };
        if let Some(bytes) = uniform {
            // SAFETY: i + 8 <= n <= dst.len().
            unsafe { std::ptr::write_unaligned(dst.as_mut_ptr().add(i) as *mut u64, bytes) };
            i += 8;
            continue;
        }
        let bits = _mm256_castps_si256(c);
        let idx = _mm256_srli_epi32::<BUCKET_SHIFT_I>(bits);
        // SAFETY: c is in [+0, 1], so idx <= PACKED_LAST < packed.len().
        let e = unsafe { _mm256_i32gather_epi32::<4>(packed, idx) };
        let code = _mm256_srli_epi32::<16>(e);
        // code + 1 - (low < t): the mask is -1 where the value lies below
        // the bucket's threshold (and everywhere for t = 1 << 15).
        let below = _mm256_cmpgt_epi32(
            _mm256_and_si256(e, t_mask),
            _mm256_and_si256(bits, low_mask),
        );
        let code = _mm256_add_epi32(_mm256_add_epi32(code, plus_one), below);
        // SAFETY: i + 8 <= n <= dst.len().
        unsafe { store_codes8(code, dst.as_mut_ptr().add(i)) };
        i += 8;
    }
    srgb8_row_scalar(enc, &src[i..n], scale, &mut dst[i..n]);
}

/// [`unorm8`] eight values at a time: the same product, the clamp (NaN and
/// −0 to +0, which give the same code), `255 c + 0.5` without fusing and the
/// truncating conversion (the value lies in [0.5, 255.5], and 255.5
/// truncates to 255 as the saturating `as u8` does).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn unorm8_row_avx2(src: &[f32], scale: f32, dst: &mut [u8]) {
    let n = src.len().min(dst.len());
    let s8 = _mm256_set1_ps(scale);
    let (zero, one) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0));
    let (k255, half) = (_mm256_set1_ps(255.0), _mm256_set1_ps(0.5));
    let mut i = 0;
    while i + 8 <= n {
        // SAFETY: i + 8 <= n <= src.len().
        let c = unsafe { _mm256_loadu_ps(src.as_ptr().add(i)) };
        let c = _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(c, s8), zero), one);
        let v = _mm256_add_ps(_mm256_mul_ps(c, k255), half);
        let code = _mm256_cvttps_epi32(v);
        // SAFETY: i + 8 <= n <= dst.len().
        unsafe { store_codes8(code, dst.as_mut_ptr().add(i)) };
        i += 8;
    }
    for (o, &c) in dst[i..n].iter_mut().zip(&src[i..n]) {
        *o = unorm8(c * scale);
    }
}

// The heat ramp of error maps and false-colour debug views

/// Control points of the ramp (close to matplotlib's *inferno*): black for
/// no error, through purple and orange, to pale yellow at full scale.
const RAMP: [[f32; 3]; 9] = [
    [0.0, 0.0, 4.0],
    [31.0, 12.0, 72.0],
    [85.0, 15.0, 109.0],
    [136.0, 34.0, 106.0],
    [186.0, 54.0, 85.0],
    [227.0, 89.0, 51.0],
    [249.0, 140.0, 10.0],
    [249.0, 201.0, 50.0],
    [252.0, 255.0, 164.0],
];

/// The ramp colour at `t` in [0, 1] (clamped), as sRGB bytes.
pub fn heat_ramp(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let f = t * (RAMP.len() - 1) as f32;
    let i = (f as usize).min(RAMP.len() - 2);
    let s = f - i as f32;
    let (p, q) = (RAMP[i], RAMP[i + 1]);
    std::array::from_fn(|k| (p[k] + s * (q[k] - p[k]) + 0.5) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_ends() {
        assert_eq!(heat_ramp(0.0), [0, 0, 4]);
        assert_eq!(heat_ramp(1.0), [252, 255, 164]);
        assert_eq!(heat_ramp(2.0), [252, 255, 164]);
        assert_eq!(heat_ramp(f32::NAN), [0, 0, 4]);
    }

    fn reference_encode(c: f64) -> u8 {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (255.0 * s + 0.5).floor() as u8
    }

    #[test]
    fn encode_decode_roundtrips_all_256_codes() {
        for v in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb8_to_linear(v)), v, "code {v}");
            let f = srgb_to_linear(v as f32 / 255.0);
            assert_eq!(unorm8(linear_to_srgb(f)), v, "float path, code {v}");
        }
    }

    #[test]
    fn table_encoder_matches_the_formula() {
        // Dense sweep plus every f32 near each threshold.
        for i in 0..=200_000u32 {
            let c = i as f32 / 200_000.0;
            assert_eq!(linear_to_srgb8(c), reference_encode(c as f64), "c = {c}");
        }
        for &t in encoder().thresholds[..255].iter() {
            for d in -3i32..=3 {
                let c = f32::from_bits((t.to_bits() as i32 + d) as u32);
                assert_eq!(linear_to_srgb8(c), reference_encode(c as f64), "c = {c:e}");
            }
        }
    }

    #[test]
    fn no_bucket_in_0_1_spans_two_code_boundaries() {
        let enc = encoder();
        let one = (1.0f32.to_bits() >> BUCKET_SHIFT) as usize;
        for b in 0..one {
            let last = f32::from_bits(((b as u32 + 1) << BUCKET_SHIFT) - 1);
            assert!(
                reference_encode(last as f64) as u32 <= enc.buckets[b] as u32 + 1,
                "bucket {b}"
            );
        }
    }

    /// Test inputs for the row encoders: specials, every bucket's first and
    /// last value, every f32 within 3 ulps of each threshold and of the unorm
    /// rounding points, and a sweep of all bit patterns (every 3001st).
    fn row_inputs() -> Vec<f32> {
        let mut v = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7F80_0001), // signalling NaN
            f32::from_bits(0xFFC1_2345),
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x007F_FFFF),
            -f32::from_bits(1),
            1.0 + f32::EPSILON,
            1.0 - f32::EPSILON / 2.0,
        ];
        for b in 0..BUCKETS as u32 {
            v.push(f32::from_bits(b << BUCKET_SHIFT));
            v.push(f32::from_bits(
                (b << BUCKET_SHIFT) | ((1 << BUCKET_SHIFT) - 1),
            ));
        }
        let near = |v: &mut Vec<f32>, t: f32| {
            for d in -3i64..=3 {
                v.push(f32::from_bits((t.to_bits() as i64 + d) as u32));
            }
        };
        for &t in &encoder().thresholds[..255] {
            near(&mut v, t);
        }
        for k in 0..=255 {
            near(&mut v, (k as f32 - 0.5) / 255.0);
        }
        v.extend((0..=u32::MAX).step_by(3001).map(f32::from_bits));
        // Runs of values that all give code 0 or all 255 (long enough for
        // whole groups of eight in rows of 61), and such runs with one
        // other value at each place.
        let enc = encoder();
        let zeros = [0.0, -0.0, f32::NAN, -1.0, f32::from_bits(1), 0.0, -0.0, 0.0];
        let ones = [
            1.0,
            2.0,
            f32::INFINITY,
            f32::MAX,
            1.0,
            1.0,
            1.0 + f32::EPSILON,
            1.0,
        ];
        for (run, odd) in [
            (zeros, enc.thresholds[0]),
            (ones, f32::from_bits(enc.thresholds[254].to_bits() - 1)),
        ] {
            for at in 0..=24 {
                for j in 0..24 {
                    v.push(if j == at { odd } else { run[j % 8] });
                }
            }
        }
        v
    }

    /// A row encoder under test: (source, scale, destination).
    type RowEncoder = dyn Fn(&[f32], f32, &mut [u8]);

    /// Runs `row` on `src` in rows of 61 values (not a multiple of 8, so
    /// the tails run too) and compares with `one(c * scale)`.
    fn check_rows(name: &str, src: &[f32], row: &RowEncoder, one: fn(f32) -> u8) {
        for scale in [1.0, 0.25, 1.0 / 3.0, 1.0 / 9.0, 3.0] {
            let mut dst = vec![0u8; src.len()];
            for (s, d) in src.chunks(61).zip(dst.chunks_mut(61)) {
                row(s, scale, d);
            }
            for (&c, &got) in src.iter().zip(&dst) {
                let want = one(c * scale);
                assert_eq!(
                    got,
                    want,
                    "{name}: c = {c:e} ({:#x}), scale {scale}",
                    c.to_bits()
                );
            }
        }
    }

    #[test]
    fn row_encoders_match_the_per_value_encoders() {
        let src = row_inputs();
        let enc = encoder();
        check_rows(
            "srgb scalar",
            &src,
            &|s, k, d| srgb8_row_scalar(enc, s, k, d),
            linear_to_srgb8,
        );
        check_rows(
            "srgb dispatch",
            &src,
            &|s, k, d| encode_srgb8_row(s, k, d),
            linear_to_srgb8,
        );
        check_rows(
            "unorm dispatch",
            &src,
            &|s, k, d| encode_unorm8_row(s, k, d),
            unorm8,
        );
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            let avx = |s: &[f32], k: f32, d: &mut [u8]| unsafe { srgb8_row_avx2(enc, s, k, d) };
            check_rows("srgb avx2", &src, &avx, linear_to_srgb8);
            // SAFETY: as above.
            let avx = |s: &[f32], k: f32, d: &mut [u8]| unsafe { unorm8_row_avx2(s, k, d) };
            check_rows("unorm avx2", &src, &avx, unorm8);
        }
    }

    #[test]
    fn row_encoders_known_values() {
        // Times 0.25: 0.125 -> sRGB 0.38857 -> 255 s + 0.5 = 99.59 -> 99;
        // 1 -> 255; 0.5 -> 188; 0.03125 -> 0.19395 -> 49.96 -> 49; NaN and
        // negatives -> 0.
        let src = [0.5, 4.0, f32::NAN, -3.0, 0.0, 2.0, 0.125, 100.0, 0.5];
        let mut d = [0u8; 9];
        encode_srgb8_row(&src, 0.25, &mut d);
        assert_eq!(d, [99, 255, 0, 0, 0, 188, 49, 255, 99]);
        encode_unorm8_row(&src, 0.25, &mut d);
        // floor(255 * 0.125 + 0.5) = 32, 0.5 -> 128, 0.03125 -> 8.
        assert_eq!(d, [32, 255, 0, 0, 0, 128, 8, 255, 32]);
    }

    #[test]
    fn known_values() {
        assert_eq!(srgb8_to_linear(0), 0.0);
        assert_eq!(srgb8_to_linear(255), 1.0);
        // 0.5 linear encodes to 0.7354 -> 188.
        assert_eq!(linear_to_srgb8(0.5), 188);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-6);
    }
}
