//! Perspective-correct interpolation of `1/w`, `(u, v)` and the uv
//! derivatives over a run of samples of one triangle (see the module
//! documentation of [`crate::render`] for the formulas).
//!
//! The AVX2 path evaluates eight samples at a time: the planes in f64 lanes,
//! the derivative formulas in f32 lanes, with the scalar path's operations
//! in the same order and without fused multiply-adds, so the two are
//! bit-identical (`avx2_and_scalar_interpolation_agree_bit_for_bit`). Chosen
//! at run time by [`crate::cpu`]; [`crate::set_simd`] turns it off.

use crate::raster::Plane;
use crate::sampler::TexCoord2D;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The planes of one triangle that the interpolation reads.
#[derive(Clone, Copy)]
pub(super) struct UvPlanes<'a> {
    /// `1/w`.
    pub q: &'a Plane,
    /// `u/w` and `v/w`, when the samples need texture coordinates.
    pub uv: Option<(&'a Plane, &'a Plane)>,
}

/// For every sample `k` at film position (`x[k]`, `y[k]`) of one triangle:
/// `w[k] = 1 / q(x, y)` and, with `planes.uv`, `coords[k]`: `u = (u/w) w`,
/// `du/dx = (d(u/w)/dx − u d(1/w)/dx) w`, likewise for v and y, the
/// derivatives scaled by the footprint `fp`. `coords` is not touched
/// without `planes.uv`.
pub(super) fn interpolate(
    planes: UvPlanes,
    fp: f32,
    x: &[f64],
    y: &[f64],
    w: &mut [f32],
    coords: &mut [TexCoord2D],
) {
    let n = x.len();
    assert!(y.len() == n && w.len() == n && coords.len() == n);
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
        unsafe { interpolate_avx2(planes, fp, x, y, w, coords) };
        return;
    }
    interpolate_scalar(planes, fp, x, y, w, coords);
}

/// The reference path, one sample at a time.
#[inline(always)]
fn interpolate_scalar(
    planes: UvPlanes,
    fp: f32,
    x: &[f64],
    y: &[f64],
    ws: &mut [f32],
    coords: &mut [TexCoord2D],
) {
    let q = planes.q;
    let (qa, qb) = (q.a as f32, q.b as f32);
    for k in 0..x.len().min(y.len()).min(ws.len()) {
        let (x, y) = (x[k], y[k]);
        let w = (1.0 / q.at(x, y)) as f32;
        ws[k] = w;
        if let Some((pu, pv)) = planes.uv {
            let u = (pu.at(x, y) as f32) * w;
            let v = (pv.at(x, y) as f32) * w;
            coords[k] = TexCoord2D {
                u,
                v,
                dudx: (pu.a as f32 - u * qa) * w * fp,
                dvdx: (pv.a as f32 - v * qa) * w * fp,
                dudy: (pu.b as f32 - u * qb) * w * fp,
                dvdy: (pv.b as f32 - v * qb) * w * fp,
            };
        }
    }
}

/// A plane's coefficients in f64 lanes.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Lanes {
    a: __m256d,
    b: __m256d,
    c: __m256d,
}

#[cfg(target_arch = "x86_64")]
impl Lanes {
    #[inline]
    #[target_feature(enable = "avx2")]
    fn new(p: &Plane) -> Lanes {
        Lanes {
            a: _mm256_set1_pd(p.a),
            b: _mm256_set1_pd(p.b),
            c: _mm256_set1_pd(p.c),
        }
    }

    /// [`Plane::at`]: `(a x + b y) + c`, rounded after each operation.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn at(&self, x: __m256d, y: __m256d) -> __m256d {
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(self.a, x), _mm256_mul_pd(self.b, y)),
            self.c,
        )
    }
}

/// [`interpolate_scalar`] eight samples at a time (the rest one at a time):
/// the planes in two halves of four f64 lanes, the rest in eight f32 lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn interpolate_avx2(
    planes: UvPlanes,
    fp: f32,
    x: &[f64],
    y: &[f64],
    ws: &mut [f32],
    coords: &mut [TexCoord2D],
) {
    let n = x.len().min(y.len()).min(ws.len()).min(coords.len());
    let q = Lanes::new(planes.q);
    let one = _mm256_set1_pd(1.0);
    let (qa, qb) = (
        _mm256_set1_ps(planes.q.a as f32),
        _mm256_set1_ps(planes.q.b as f32),
    );
    let fp8 = _mm256_set1_ps(fp);
    let uv = planes.uv.map(|(pu, pv)| {
        (
            Lanes::new(pu),
            Lanes::new(pv),
            [pu.a, pu.b, pv.a, pv.b].map(|c| _mm256_set1_ps(c as f32)),
        )
    });
    // ((d − c qd) w) fp: the derivative formula, in the scalar order.
    let deriv = |d: __m256, c: __m256, qd: __m256, w: __m256| {
        _mm256_mul_ps(
            _mm256_mul_ps(_mm256_sub_ps(d, _mm256_mul_ps(c, qd)), w),
            fp8,
        )
    };
    let mut k = 0;
    while k + 8 <= n {
        // SAFETY: k + 8 <= n, within `x` and `y`.
        let (x0, x1, y0, y1) = unsafe {
            (
                _mm256_loadu_pd(x.as_ptr().add(k)),
                _mm256_loadu_pd(x.as_ptr().add(k + 4)),
                _mm256_loadu_pd(y.as_ptr().add(k)),
                _mm256_loadu_pd(y.as_ptr().add(k + 4)),
            )
        };
        // Both halves of f64 lanes, each rounded to f32.
        let join =
            |lo: __m256d, hi: __m256d| _mm256_set_m128(_mm256_cvtpd_ps(hi), _mm256_cvtpd_ps(lo));
        let w = join(
            _mm256_div_pd(one, q.at(x0, y0)),
            _mm256_div_pd(one, q.at(x1, y1)),
        );
        // SAFETY: k + 8 <= n <= ws.len().
        unsafe { _mm256_storeu_ps(ws.as_mut_ptr().add(k), w) };
        if let Some((pu, pv, [pua, pub_, pva, pvb])) = uv {
            let u = _mm256_mul_ps(join(pu.at(x0, y0), pu.at(x1, y1)), w);
            let v = _mm256_mul_ps(join(pv.at(x0, y0), pv.at(x1, y1)), w);
            let mut r = [[0.0f32; 8]; 6];
            let vals = [
                u,
                v,
                deriv(pua, u, qa, w),
                deriv(pva, v, qa, w),
                deriv(pub_, u, qb, w),
                deriv(pvb, v, qb, w),
            ];
            for (r, v) in r.iter_mut().zip(vals) {
                // SAFETY: `r` holds eight floats.
                unsafe { _mm256_storeu_ps(r.as_mut_ptr(), v) };
            }
            for (j, c) in coords[k..k + 8].iter_mut().enumerate() {
                *c = TexCoord2D {
                    u: r[0][j],
                    v: r[1][j],
                    dudx: r[2][j],
                    dvdx: r[3][j],
                    dudy: r[4][j],
                    dvdy: r[5][j],
                };
            }
        }
        k += 8;
    }
    interpolate_scalar(
        planes,
        fp,
        &x[k..n],
        &y[k..n],
        &mut ws[k..n],
        &mut coords[k..n],
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Planes with awkward coefficients (from a grazing-angle setup and a
    /// few made-up ones), samples along rows and scattered.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_scalar_interpolation_agree_bit_for_bit() {
        if !is_x86_feature_detected!("avx2") {
            return;
        }
        let planes = [
            Plane {
                a: 1.234_567_890_123e-7,
                b: -3.141_592_653_589_793e-4,
                c: 0.170_000_000_000_001,
            },
            Plane {
                a: -2.5e-3,
                b: 7.75e-3,
                c: 1.0 / 3.0,
            },
            Plane {
                a: 0.0,
                b: 1e-9,
                c: -1e-300,
            },
            Plane {
                a: 9.87e5,
                b: -1.11e6,
                c: 3.0e8,
            },
        ];
        let mut x = Vec::new();
        let mut y = Vec::new();
        for row in 0..7 {
            for k in 0..61 {
                x.push(1000.5 + k as f64);
                y.push(540.5 + row as f64 * 17.25);
            }
        }
        // Scattered positions, including the origin and far away.
        let mut h = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..203 {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            x.push((h % 40_000) as f64 / 7.0 - 1000.0);
            y.push(((h >> 20) % 40_000) as f64 / 3.0 - 500.0);
        }
        x.push(0.0);
        y.push(0.0);
        let n = x.len();
        let mut checked = 0;
        for q in &planes {
            for pu in &planes {
                for pv in planes.iter().rev() {
                    for fp in [1.0, 0.5, 1.0 / 3.0] {
                        for with_uv in [true, false] {
                            let p = UvPlanes {
                                q,
                                uv: with_uv.then_some((pu, pv)),
                            };
                            let (mut w0, mut w1) = (vec![0.0; n], vec![0.0; n]);
                            let mut c0 = vec![TexCoord2D::default(); n];
                            let mut c1 = c0.clone();
                            interpolate_scalar(p, fp, &x, &y, &mut w0, &mut c0);
                            // SAFETY: the CPU has AVX2 (checked above).
                            unsafe { interpolate_avx2(p, fp, &x, &y, &mut w1, &mut c1) };
                            for k in 0..n {
                                let a = [w0[k], c0[k].u, c0[k].v, c0[k].dudx, c0[k].dvdy];
                                let b = [w1[k], c1[k].u, c1[k].v, c1[k].dudx, c1[k].dvdy];
                                assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "sample {k}");
                                assert_eq!(
                                    [c0[k].dvdx, c0[k].dudy].map(f32::to_bits),
                                    [c1[k].dvdx, c1[k].dudy].map(f32::to_bits),
                                    "sample {k}"
                                );
                            }
                            checked += n;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 4 * 4 * 4 * 3 * 2 * n);
    }

    #[test]
    fn interpolation_known_values() {
        // 1/w = 0.5 + x/4 at (2, 0): 1, w = 1; u/w = x: u = 2;
        // du/dx = (1 - 2 * 0.25) * 1 = 0.5, du/dy = 0; v/w = 3: v = 3,
        // dv/dx = (0 - 3 * 0.25) = -0.75. Halved by fp = 0.5.
        let q = Plane {
            a: 0.25,
            b: 0.0,
            c: 0.5,
        };
        let pu = Plane {
            a: 1.0,
            b: 0.0,
            c: 0.0,
        };
        let pv = Plane {
            a: 0.0,
            b: 0.0,
            c: 3.0,
        };
        let x = [2.0, 2.0, 2.0, 2.0, 2.0];
        let y = [0.0, 1.0, 2.0, 3.0, 4.0];
        let mut w = [0.0; 5];
        let mut c = [TexCoord2D::default(); 5];
        let p = UvPlanes {
            q: &q,
            uv: Some((&pu, &pv)),
        };
        interpolate(p, 0.5, &x, &y, &mut w, &mut c);
        for k in 0..5 {
            assert_eq!(w[k], 1.0);
            let want = TexCoord2D {
                u: 2.0,
                v: 3.0,
                dudx: 0.25,
                dvdx: -0.375,
                dudy: 0.0,
                dvdy: 0.0,
            };
            assert_eq!(c[k], want, "sample {k}");
        }
    }
}
