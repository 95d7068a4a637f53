//! Colour spaces: the sRGB transfer curve of IEC 61966-2-1, exact 8-bit
//! encoding and table-driven 8-bit decoding.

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
}

const BUCKET_SHIFT: u32 = 15;
const BUCKETS: usize = 1 << (32 - BUCKET_SHIFT);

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
        Srgb8Encoder {
            buckets,
            thresholds,
        }
    })
}

/// Linear value to an 8-bit sRGB code, exactly `floor(255 * linear_to_srgb(c) + 0.5)`
/// evaluated in f64 (a table lookup and one comparison, no branches).
/// Negative values and NaN give 0, values above 1 give 255.
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    let enc = encoder();
    // `max` maps NaN and negatives to 0; above 1 the buckets hold 255, and no
    // value compares >= the NaN threshold of 255.
    let c = c.max(0.0);
    let code = enc.buckets[(c.to_bits() >> BUCKET_SHIFT) as usize];
    code + (c >= enc.thresholds[code as usize]) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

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
