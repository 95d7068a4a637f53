//! Noise: determinism, range, mean, continuity, derivatives, spectrum, and
//! footprint filtering of fBm against supersampling.

use parvo::glam::{Vec2, Vec3};
use parvo::noise::*;

/// A deterministic sequence of points (a 64-bit LCG), independent of the noise hash.
struct Points(u64);

impl Points {
    fn next_f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn v2(&mut self, r: f32) -> Vec2 {
        Vec2::new(self.next_f(), self.next_f()) * 2.0 * r - r
    }
    fn v3(&mut self, r: f32) -> Vec3 {
        Vec3::new(self.next_f(), self.next_f(), self.next_f()) * 2.0 * r - r
    }
}

/// Bit patterns recorded on x86-64; integer hashing and IEEE basic
/// arithmetic only, so every platform must reproduce them exactly.
#[test]
fn values_are_bit_exact_for_a_seed() {
    let p = Vec3::new(0.3, 1.7, -2.2);
    let q = Vec3::new(123.456, -78.9, 0.5);
    assert_eq!(perlin3(p, 42).to_bits(), 1043374480);
    assert_eq!(perlin2(p.truncate(), 0, 42).to_bits(), 3185548772);
    assert_eq!(value3_d(p, 42).0.to_bits(), 3206753342);
    assert_eq!(worley3(p, 42).0.to_bits(), 1062019031);
    assert_eq!(FractalNoise::fbm(6, 42).eval3(p, 0.0).to_bits(), 1000665684);
    assert_eq!(perlin3(q, 42).to_bits(), 3206823740);
    assert_eq!(perlin2(q.truncate(), 0, 42).to_bits(), 3204671782);
    assert_eq!(value3_d(q, 42).0.to_bits(), 1040892078);
    assert_eq!(worley3(q, 42).0.to_bits(), 1057216629);
    assert_eq!(FractalNoise::fbm(6, 42).eval3(q, 0.0).to_bits(), 1040825832);
}

/// Prints the values of `values_are_bit_exact_for_a_seed`. Update them only
/// when the hash or the gradient set changes on purpose (it changes every
/// texture made with a seed): `cargo test --test procedural_noise -- --ignored --nocapture`.
#[test]
#[ignore]
fn print_golden_values() {
    for p in [Vec3::new(0.3, 1.7, -2.2), Vec3::new(123.456, -78.9, 0.5)] {
        println!(
            "{} {} {} {} {}",
            perlin3(p, 42).to_bits(),
            perlin2(p.truncate(), 0, 42).to_bits(),
            value3_d(p, 42).0.to_bits(),
            worley3(p, 42).0.to_bits(),
            FractalNoise::fbm(6, 42).eval3(p, 0.0).to_bits()
        );
    }
}

#[test]
fn same_seed_same_values_different_seed_different_values() {
    let mut pts = Points(1);
    let n = 10_000;
    let mut differ = [0usize; 5];
    for _ in 0..n {
        let p = pts.v3(40.0);
        let q = p.truncate();
        let fbm = |s| FractalNoise::fbm(5, s).eval3(p, 0.0);
        let a = [
            perlin3(p, 7),
            perlin2(q, 0, 7),
            value3_d(p, 7).0,
            worley2(q, 0, 7).0,
            fbm(7),
        ];
        let again = [
            perlin3(p, 7),
            perlin2(q, 0, 7),
            value3_d(p, 7).0,
            worley2(q, 0, 7).0,
            fbm(7),
        ];
        let other = [
            perlin3(p, 8),
            perlin2(q, 0, 8),
            value3_d(p, 8).0,
            worley2(q, 0, 8).0,
            fbm(8),
        ];
        for k in 0..5 {
            assert_eq!(a[k].to_bits(), again[k].to_bits());
            if (a[k] - other[k]).abs() > 1e-4 {
                differ[k] += 1;
            }
        }
    }
    for (k, d) in differ.iter().enumerate() {
        assert!(
            *d > n * 95 / 100,
            "function {k}: only {d} of {n} values changed with the seed"
        );
    }
}

#[test]
fn perlin_range_bound_and_mean() {
    let mut pts = Points(2);
    let n = 1_000_000;
    let (mut max2, mut max3, mut sum2, mut sum3) = (0f32, 0f32, 0f64, 0f64);
    for _ in 0..n {
        let a = perlin2(pts.v2(300.0), 0, 3);
        let b = perlin3(pts.v3(300.0), 3);
        assert!(
            (-1.0..=1.0).contains(&a) && (-1.0..=1.0).contains(&b),
            "{a} {b}"
        );
        max2 = max2.max(a.abs());
        max3 = max3.max(b.abs());
        sum2 += a as f64;
        sum3 += b as f64;
    }
    // The scaling makes [-1, 1] tight: the empirical extremes come close.
    assert!(max2 > 0.93, "2D empirical bound {max2}");
    assert!(max3 > 0.88, "3D empirical bound {max3}");
    // Standard deviation ~0.3, 10^6 samples (correlated within cells): 0.005 is many sigmas.
    assert!(
        (sum2 / n as f64).abs() < 0.005,
        "2D mean {}",
        sum2 / n as f64
    );
    assert!(
        (sum3 / n as f64).abs() < 0.005,
        "3D mean {}",
        sum3 / n as f64
    );
}

#[test]
fn measured_constants_match_the_noise() {
    let mut pts = Points(4);
    let n = 300_000;
    let mut acc = [0f64; 12];
    for _ in 0..n {
        let p = pts.v3(200.0);
        let q = p.truncate();
        let v = [
            perlin2(q, 0, 9),
            perlin3(p, 9),
            value2_d(q, 0, 9).0,
            value3_d(p, 9).0,
        ];
        for (k, x) in v.iter().enumerate() {
            acc[2 * k] += x.abs() as f64;
            acc[2 * k + 1] += (x * x) as f64;
        }
        let (a, b) = worley2(q, 0, 9);
        let (c, d) = worley3(p, 9);
        for (k, x) in [a, b, c, d].iter().enumerate() {
            acc[8 + k] += *x as f64;
        }
    }
    let m = |k: usize| (acc[k] / n as f64) as f32;
    let expect = [
        basis_abs_mean(Basis::Perlin, false),
        basis_sq_mean(Basis::Perlin, false),
        basis_abs_mean(Basis::Perlin, true),
        basis_sq_mean(Basis::Perlin, true),
        basis_abs_mean(Basis::Value, false),
        basis_sq_mean(Basis::Value, false),
        basis_abs_mean(Basis::Value, true),
        basis_sq_mean(Basis::Value, true),
        WORLEY2_F1_MEAN,
        WORLEY2_F2_MEAN,
        WORLEY3_F1_MEAN,
        WORLEY3_F2_MEAN,
    ];
    for (k, e) in expect.iter().enumerate() {
        assert!(
            (m(k) - e).abs() < 0.02 * e,
            "constant {k}: measured {} stored {e}",
            m(k)
        );
    }
}

/// Measured maxima of |grad n| are 2.83 (2D) and 3.14 (3D); the bounds add a margin.
const GRAD_BOUND_2D: f32 = 3.2;
const GRAD_BOUND_3D: f32 = 3.6;

#[test]
fn neighbours_differ_by_at_most_gradient_bound_times_distance() {
    let mut pts = Points(5);
    for &delta in &[1e-3f32, 1e-2, 0.1] {
        for _ in 0..50_000 {
            let p = pts.v3(50.0);
            let dir = (pts.v3(1.0) + Vec3::splat(1e-3)).normalize();
            let d3 = (perlin3(p + dir * delta, 11) - perlin3(p, 11)).abs();
            assert!(
                d3 <= GRAD_BOUND_3D * delta * 1.01 + 1e-5,
                "3D: {d3} over {delta}"
            );
            let d2 =
                (perlin2((p + dir * delta).truncate(), 0, 11) - perlin2(p.truncate(), 0, 11)).abs();
            let dist = (dir * delta).truncate().length();
            assert!(
                d2 <= GRAD_BOUND_2D * dist * 1.01 + 1e-5,
                "2D: {d2} over {dist}"
            );
        }
    }
}

/// A noise with its gradient.
type NoiseFn = dyn Fn(Vec3) -> (f32, Vec3);

#[test]
fn analytic_derivatives_match_finite_differences() {
    let mut pts = Points(6);
    let h = 1e-3f32;
    let fbm = FractalNoise::fbm(4, 3);
    let ridged = FractalNoise {
        fractal: Fractal::Ridged,
        octaves: 1,
        ..FractalNoise::fbm(1, 3)
    };
    let fns: [(&str, Box<NoiseFn>); 6] = [
        ("perlin3", Box::new(|p| perlin3_d(p, 1))),
        (
            "perlin2",
            Box::new(|p: Vec3| {
                let (n, g) = perlin2_d(p.truncate(), 0, 1);
                (n, g.extend(0.0))
            }),
        ),
        ("value3", Box::new(|p| value3_d(p, 1))),
        (
            "value2",
            Box::new(|p: Vec3| {
                let (n, g) = value2_d(p.truncate(), 0, 1);
                (n, g.extend(0.0))
            }),
        ),
        ("fbm3", Box::new(move |p| fbm.eval3_d(p, 0.0))),
        ("ridged1", Box::new(move |p| ridged.eval3_d(p, 0.0))),
    ];
    for (name, f) in &fns {
        let mut bad = 0;
        for _ in 0..2000 {
            let p = pts.v3(20.0);
            let (_, g) = f(p);
            let fd = Vec3::new(
                (f(p + Vec3::X * h).0 - f(p - Vec3::X * h).0) / (2.0 * h),
                (f(p + Vec3::Y * h).0 - f(p - Vec3::Y * h).0) / (2.0 * h),
                (f(p + Vec3::Z * h).0 - f(p - Vec3::Z * h).0) / (2.0 * h),
            );
            // Ridges (|n| kinks) and cell borders allow rare mismatches.
            if (g - fd).length() > 2e-2 * (1.0 + g.length()) {
                bad += 1;
            }
        }
        assert!(bad <= 20, "{name}: {bad} of 2000 gradients disagree");
    }
}

/// Averaged periodogram of fBm sampled along lines: returns (log f, log P).
fn spectrum(h: f32) -> Vec<(f64, f64)> {
    let octaves = 6;
    let fbm = FractalNoise {
        gain: gain_from_h(h, 2.0),
        ..FractalNoise::fbm(octaves, 17)
    };
    let n = 2048;
    let dx = 1.0 / 128.0; // the finest octave (32 cells per unit) gets 4 samples per cell
    let lines = 24;
    let mut power = vec![0f64; n / 2];
    for l in 0..lines {
        let y = 10.37 * l as f32 + 0.5;
        let s: Vec<f64> = (0..n)
            .map(|i| fbm.eval2(Vec2::new(i as f32 * dx, y), 0.0, 0) as f64)
            .collect();
        // Hann window against leakage.
        let s: Vec<f64> = s
            .iter()
            .enumerate()
            .map(|(i, v)| v * (0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos()))
            .collect();
        for (k, pk) in power.iter_mut().enumerate().skip(1) {
            let (mut re, mut im) = (0f64, 0f64);
            let w = std::f64::consts::TAU * k as f64 / n as f64;
            for (i, v) in s.iter().enumerate() {
                let (sn, cs) = (w * i as f64).sin_cos();
                re += v * cs;
                im -= v * sn;
            }
            *pk += re * re + im * im;
        }
    }
    // Frequency k / (n dx) cycles per unit; keep the band between the base
    // octave's peak and the finest octave's (0.5 to 16 cycles per unit) with margin.
    let length = n as f64 * dx as f64;
    power
        .iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let f = k as f64 / length;
            (1.0..=8.0)
                .contains(&f)
                .then(|| (f.ln(), (p / lines as f64).ln()))
        })
        .collect()
}

fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn fbm_power_spectrum_falls_with_slope_2h_plus_1() {
    for h in [0.5f32, 1.0] {
        let beta = -slope(&spectrum(h));
        let expected = 2.0 * h as f64 + 1.0;
        println!("H = {h}: measured beta {beta:.3}, expected {expected}");
        assert!(
            (beta - expected).abs() < 0.35,
            "H = {h}: beta {beta:.3}, expected {expected}"
        );
    }
}

/// Variance over many footprints of: the filtered fBm, the average of 16 x 16
/// point samples inside each footprint, and single point samples.
fn variances(fbm: &FractalNoise, w: f32, dims3: bool) -> (f64, f64, f64) {
    let mut pts = Points(8);
    let m = 3000;
    let k = 16;
    let eval = |p: Vec3, w: f32| {
        if dims3 {
            fbm.eval3(p, w)
        } else {
            fbm.eval2(p.truncate(), w, 0)
        }
    };
    let (mut vf, mut vs, mut vp) = (0f64, 0f64, 0f64);
    for _ in 0..m {
        let p = pts.v3(500.0);
        let filtered = eval(p, w) as f64;
        let mut sum = 0f64;
        for i in 0..k {
            for j in 0..k {
                let o = Vec3::new(
                    (i as f32 + 0.5) / k as f32 - 0.5,
                    (j as f32 + 0.5) / k as f32 - 0.5,
                    0.0,
                );
                sum += eval(p + o * w, 0.0) as f64;
            }
        }
        let point = eval(p, 0.0) as f64;
        vf += filtered * filtered;
        vs += (sum / (k * k) as f64).powi(2);
        vp += point * point;
    }
    (vf / m as f64, vs / m as f64, vp / m as f64)
}

#[test]
fn filtered_fbm_variance_matches_supersampling_far_below_point_sampling() {
    for dims3 in [false, true] {
        for basis in [Basis::Perlin, Basis::Value] {
            let fbm = FractalNoise {
                basis,
                ..FractalNoise::fbm(6, 21)
            };
            // Footprints of 0.5 and 1.5 base-lattice cells: octaves 1.. are at
            // or beyond the pixel.
            for w in [0.5f32, 1.5] {
                let (vf, vs, vp) = variances(&fbm, w, dims3);
                println!("{basis:?} 3D={dims3} w={w}: filtered {vf:.5} supersampled {vs:.5} point {vp:.5}");
                assert!(
                    (vf / vs - 1.0).abs() < 0.2,
                    "{basis:?} 3D={dims3} w={w}: filtered {vf} vs supersampled {vs}"
                );
                if w > 1.0 {
                    // Value noise keeps more low frequencies under a box than Perlin noise.
                    let bound = if basis == Basis::Perlin { 0.2 } else { 0.4 };
                    assert!(
                        vf < bound * vp,
                        "{basis:?} 3D={dims3} w={w}: filtered {vf} vs point {vp}"
                    );
                }
            }
            // Far away every octave is finer than the footprint: the mean, 0.
            let (vf, vs, vp) = variances(&fbm, 8.0, dims3);
            assert!(vf == 0.0 && vs < 0.1 * vp, "{vf} {vs} {vp}");
        }
    }
}

#[test]
fn zero_footprint_is_the_point_sample_and_filtering_keeps_the_mean() {
    for basis in [Basis::Perlin, Basis::Value] {
        for dims3 in [false, true] {
            assert_eq!(octave_weight(basis, dims3, 0.0), 1.0);
            let mut last = 1.0;
            for i in 1..=100 {
                let a = octave_weight(basis, dims3, i as f32 * 0.05);
                assert!(
                    a <= last && a >= 0.0,
                    "weight must not grow with the footprint"
                );
                last = a;
            }
            assert_eq!(last, 0.0, "beyond FADE_END every octave is gone");
        }
    }
    let mut pts = Points(10);
    let fbm = FractalNoise::fbm(6, 2);
    let turb = FractalNoise {
        fractal: Fractal::Turbulence,
        ..fbm
    };
    let (mut mean, mut tmean_point, mut tmean_far) = (0f64, 0f64, 0f64);
    let n = 20_000;
    for _ in 0..n {
        let p = pts.v3(100.0);
        // A vanishing footprint is (bit for bit) the point sample.
        assert_eq!(fbm.eval3(p, 1e-9), fbm.eval3(p, 0.0));
        mean += fbm.eval3(p, 0.7) as f64;
        tmean_point += turb.eval3(p, 0.0) as f64;
        tmean_far += turb.eval3(p, 100.0) as f64;
    }
    let n = n as f64;
    assert!((mean / n).abs() < 0.01, "filtered fBm mean {}", mean / n);
    // Turbulence fades to E|n|, so its mean does not drift with distance.
    assert!(
        (tmean_point / n - tmean_far / n).abs() < 0.01,
        "{} {}",
        tmean_point / n,
        tmean_far / n
    );
}

#[test]
fn periodic_noise_repeats_with_its_period() {
    let mut pts = Points(12);
    let fbm = FractalNoise::fbm(5, 4);
    for _ in 0..2000 {
        let p = pts.v2(10.0);
        for period in [3u32, 8] {
            let a = fbm.eval2(p, 0.0, period);
            let b = fbm.eval2(p + Vec2::new(period as f32, 0.0), 0.0, period);
            let c = fbm.eval2(p + Vec2::new(0.0, -(period as f32)), 0.0, period);
            assert!((a - b).abs() < 1e-4 && (a - c).abs() < 1e-4, "{a} {b} {c}");
            let w = worley2(p, period, 4).0;
            assert!((w - worley2(p + Vec2::splat(period as f32), period, 4).0).abs() < 1e-4);
        }
    }
    // Without a period it does not repeat.
    let moved = (0..2000)
        .filter(|_| {
            let p = pts.v2(10.0);
            (perlin2(p, 0, 4) - perlin2(p + Vec2::new(8.0, 0.0), 0, 4)).abs() > 1e-3
        })
        .count();
    assert!(moved > 1800, "{moved}");
}
