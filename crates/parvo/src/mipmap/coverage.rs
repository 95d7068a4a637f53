//! Alpha coverage: each level's alpha scaled so that the fraction of texels
//! passing the alpha test matches level 0 (I. Castaño, "Computing alpha
//! mipmaps", 2010).

use super::samples::{alpha_index, Sample};
use crate::image::{Image, TexelData};

/// The fraction of texels of `img` whose alpha, scaled by `scale` and stored
/// again, is at least `t`.
pub(super) fn alpha_coverage(img: &Image, t: f32, scale: f32) -> f64 {
    let Some(ka) = alpha_index(img.channels() as usize) else {
        return 1.0;
    };
    let c = img.channels() as usize;
    let n = (img.width() as usize * img.height() as usize) as f64;
    let count = match img.data() {
        TexelData::U8(d) => count_histogram(&histogram(d, c, ka, 256), t, scale, 255.0),
        TexelData::U16(d) => count_histogram(&histogram(d, c, ka, 65536), t, scale, 65535.0),
        TexelData::F32(d) => d
            .iter()
            .skip(ka)
            .step_by(c)
            .filter(|&&a| scale_f32(a, scale) >= t)
            .count(),
    };
    count as f64 / n
}

fn histogram<S: Sample + Into<u32>>(d: &[S], c: usize, ka: usize, bins: usize) -> Vec<usize> {
    let mut hist = vec![0usize; bins];
    for &a in d.iter().skip(ka).step_by(c) {
        hist[a.into() as usize] += 1;
    }
    hist
}

/// An integer alpha code scaled and requantised, back as a normalised value.
#[inline]
fn scale_code(code: usize, scale: f32, max: f32) -> f32 {
    let v = (code as f32 / max * scale).clamp(0.0, 1.0);
    (max * v + 0.5).floor() / max
}

#[inline]
fn scale_f32(a: f32, scale: f32) -> f32 {
    (a * scale).clamp(0.0, 1.0)
}

fn count_histogram(hist: &[usize], t: f32, scale: f32, max: f32) -> usize {
    hist.iter()
        .enumerate()
        .filter(|&(code, &n)| n > 0 && scale_code(code, scale, max) >= t)
        .map(|(_, &n)| n)
        .sum()
}

/// The smallest alpha above 0 (normalised) of texels of `c` samples whose
/// alpha is sample `ka`, if any.
fn min_positive_alpha<S: Sample>(d: &[S], c: usize, ka: usize) -> Option<f32> {
    d.iter()
        .skip(ka)
        .step_by(c)
        .map(|a| a.unorm())
        .filter(|&a| a > 0.0)
        .min_by(f32::total_cmp)
}

/// Bisection on the alpha scale so the level's coverage matches `target`.
pub(super) fn scale_alpha_to_coverage(img: &mut Image, t: f32, target: f64) {
    let Some(ka) = alpha_index(img.channels() as usize) else {
        return;
    };
    let c = img.channels() as usize;
    let min_positive = match img.data() {
        TexelData::U8(d) => min_positive_alpha(d, c, ka),
        TexelData::U16(d) => min_positive_alpha(d, c, ka),
        TexelData::F32(d) => min_positive_alpha(d, c, ka),
    };
    let Some(min_positive) = min_positive else {
        return; // Fully transparent: no scale changes anything.
    };
    // At `hi`, every texel with a non-zero alpha passes.
    let (mut lo, mut hi) = (0.0f32, (t / min_positive * 1.01).max(1.0));
    let (mut best, mut best_err) = (1.0f32, (alpha_coverage(img, t, 1.0) - target).abs());
    let mut scale = 1.0f32;
    for _ in 0..32 {
        let cov = alpha_coverage(img, t, scale);
        let err = (cov - target).abs();
        if err < best_err {
            (best, best_err) = (scale, err);
        }
        if cov < target {
            lo = scale;
        } else if cov > target {
            hi = scale;
        } else {
            break;
        }
        scale = 0.5 * (lo + hi);
    }
    if best == 1.0 {
        return;
    }
    match img.data_mut() {
        TexelData::U8(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = (scale_code(*a as usize, best, 255.0) * 255.0).round() as u8;
            }
        }
        TexelData::U16(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = (scale_code(*a as usize, best, 65535.0) * 65535.0).round() as u16;
            }
        }
        TexelData::F32(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = scale_f32(*a, best);
            }
        }
    }
}
