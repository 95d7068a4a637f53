//! Closed-form box filters of the periodic 1D waves the simple patterns are
//! made of: the square wave (checker) and the pulse train (stripes, the
//! lecture's wood).

use super::footprint::{interval, HUGE_FOOTPRINT};

/// Integral of the unit square wave `s(x) = +1 on [0, 1), -1 on [1, 2)` (period 2)
/// from 0 to `x`: a triangle wave.
fn square_wave_integral(x: f32) -> f32 {
    let t = x.rem_euclid(2.0);
    if t < 1.0 {
        t
    } else {
        2.0 - t
    }
}

/// The square wave `s(x)` box-filtered over `[x - w/2, x + w/2]`; `w = 0` is a point sample.
pub(super) fn filtered_square_wave(x: f32, w: f32) -> f32 {
    if w >= HUGE_FOOTPRINT {
        return 0.0;
    }
    match interval(x, w) {
        Some((x0, x1)) => {
            ((square_wave_integral(x1) - square_wave_integral(x0)) / (x1 - x0)).clamp(-1.0, 1.0)
        }
        None if x.rem_euclid(2.0) < 1.0 => 1.0,
        None => -1.0,
    }
}

/// `G(x) = integral_0^x integral_0^t pulse(s) ds dt` for the pulse train of
/// duty `d` (in f64: the four-term difference below cancels heavily).
fn pulse_integral2(x: f64, d: f64) -> f64 {
    let n = x.floor();
    let f = x - n;
    let h = if f <= d {
        0.5 * f * f
    } else {
        0.5 * d * d + d * (f - d)
    };
    0.5 * d * n * (n - 1.0) + n * (d - 0.5 * d * d) + n * d * f + h
}

/// The pulse train of duty `d` filtered over a parallelogram footprint whose
/// edges change its argument by `a` and `b`: the trapezoid `box(a) * box(b)`,
/// in closed form from the second antiderivative.
pub(super) fn filtered_pulse2(x: f32, d: f32, a: f32, b: f32) -> f32 {
    let (a, b) = if a >= b { (a, b) } else { (b, a) };
    if a >= HUGE_FOOTPRINT {
        return d;
    }
    if b <= 1e-3 * a || b <= 1e-6 {
        return filtered_pulse(x, d, a);
    }
    // The filtered train is periodic: work near 0, where G is small and the
    // differences keep their precision.
    let (x, d, a, b) = ((x - x.floor()) as f64, d as f64, a as f64, b as f64);
    let g = |t: f64| pulse_integral2(t, d);
    let v = (g(x + 0.5 * (a + b)) - g(x + 0.5 * (a - b)) - g(x - 0.5 * (a - b))
        + g(x - 0.5 * (a + b)))
        / (a * b);
    (v as f32).clamp(0.0, 1.0)
}

/// Fraction of `[x - w/2, x + w/2]` covered by the pulse train of duty `d`
/// (1 on `[k, k + d)`); `w = 0` is a point sample.
fn filtered_pulse(x: f32, d: f32, w: f32) -> f32 {
    if w >= HUGE_FOOTPRINT {
        return d;
    }
    match interval(x, w) {
        Some((x0, x1)) => {
            let (n0, n1) = (x0.floor(), x1.floor());
            (((n1 - n0) * d + (x1 - n1).min(d) - (x0 - n0).min(d)) / (x1 - x0)).clamp(0.0, 1.0)
        }
        None if x - x.floor() < d => 1.0,
        None => 0.0,
    }
}
