//! Perspective-correct interpolation of `1/w`, `(u, v)` and the uv
//! derivatives over a run of samples of one triangle (see the module
//! documentation of [`crate::render`] for the formulas).
//!
//! # Texture coordinates in two parts
//!
//! An f32 `u` near 100 keeps 17 fraction bits, 7 of them below a texel of a
//! 1024-texel texture; near 10 000 none. So `(u, v)` come out split:
//! `u = base_u + coords.u` with `base_u` an even integer (f64) and
//! `coords.u` in [0, 2]. The triangle's planes interpolate `u − u_tri`
//! (an even integer of the triangle, [`UvPlanes::base`], subtracted at
//! setup, so that the derivative formula does not cancel large values),
//! the value is formed in f64, and the even integer below it is moved into
//! the base. Repeat and mirrored repeat have periods dividing 2, so a layer
//! with those wrap modes and no uv transform samples `coords` as they are;
//! the others rebuild `u` from both parts (see `layers::lookup_layer`). The
//! derivatives are those of the local value, which an integer shift does
//! not change.
//!
//! The AVX2 path evaluates eight samples at a time: the planes in f64 lanes,
//! the derivative formulas in f32 lanes, with the scalar path's operations
//! in the same order and without fused multiply-adds, so the two are
//! bit-identical (`avx2_and_scalar_interpolation_agree_bit_for_bit`). Chosen
//! at run time by [`crate::cpu`]; [`crate::set_simd`] turns it off.

use crate::raster::Plane;
use crate::sampler::TexCoord2D;
#[cfg(target_arch = "x86_64")]
use crate::sampling::coords8;
use glam::DVec2;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The planes of one triangle that the interpolation reads.
#[derive(Clone, Copy)]
pub(super) struct UvPlanes<'a> {
    /// `1/w`.
    pub q: &'a Plane,
    /// `(u − base_u)/w` and `(v − base_v)/w`, when the samples need
    /// texture coordinates.
    pub uv: Option<(&'a Plane, &'a Plane)>,
    /// The triangle's even integers `(base_u, base_v)` taken out of the uv
    /// planes.
    pub base: DVec2,
}

/// `t` as `(t − e, e)` with `e = 2 floor(t/2)`, the even integer at or
/// below `t`: the first part is in [0, 2) (exact for `t >= 0`).
#[inline(always)]
fn split_even(t: f64) -> (f64, f64) {
    let e = 2.0 * (t * 0.5).floor();
    (t - e, e)
}

/// For every sample `k` at film position (`x[k]`, `y[k]`) of one triangle:
/// `w[k] = 1 / q(x, y)` and, with `planes.uv`, `coords[k]` and `bases[k]`:
/// `u = (u/w) w` in f64, split into `bases[k].x + coords[k].u` (see the
/// module documentation), `du/dx = (d(u/w)/dx − u d(1/w)/dx) w`, likewise
/// for v and y, the derivatives scaled by the footprint `fp`. `coords` and
/// `bases` are not touched without `planes.uv`.
pub(super) fn interpolate(
    planes: UvPlanes,
    fp: f32,
    x: &[f64],
    y: &[f64],
    w: &mut [f32],
    coords: &mut [TexCoord2D],
    bases: &mut [DVec2],
) {
    let n = x.len();
    assert!(y.len() == n && w.len() == n && coords.len() == n && bases.len() == n);
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
        unsafe { interpolate_avx2(planes, fp, x, y, w, coords, bases) };
        return;
    }
    interpolate_scalar(planes, fp, x, y, w, coords, bases);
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
    bases: &mut [DVec2],
) {
    let q = planes.q;
    let (qa, qb) = (q.a as f32, q.b as f32);
    for k in 0..x.len().min(y.len()).min(ws.len()) {
        let (x, y) = (x[k], y[k]);
        let w64 = 1.0 / q.at(x, y);
        let w = w64 as f32;
        ws[k] = w;
        if let Some((pu, pv)) = planes.uv {
            let (uw, vw) = (pu.at(x, y), pv.at(x, y));
            // The value in f64, split; the derivatives from the f32 value.
            let (su, eu) = split_even(uw * w64);
            let (sv, ev) = split_even(vw * w64);
            let u = (uw as f32) * w;
            let v = (vw as f32) * w;
            coords[k] = TexCoord2D {
                u: su as f32,
                v: sv as f32,
                dudx: (pu.a as f32 - u * qa) * w * fp,
                dvdx: (pv.a as f32 - v * qa) * w * fp,
                dudy: (pu.b as f32 - u * qb) * w * fp,
                dvdy: (pv.b as f32 - v * qb) * w * fp,
            };
            bases[k] = DVec2::new(planes.base.x + eu, planes.base.y + ev);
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
    bases: &mut [DVec2],
) {
    let n = x
        .len()
        .min(y.len())
        .min(ws.len())
        .min(coords.len())
        .min(bases.len());
    let q = Lanes::new(planes.q);
    let one = _mm256_set1_pd(1.0);
    let (qa, qb) = (
        _mm256_set1_ps(planes.q.a as f32),
        _mm256_set1_ps(planes.q.b as f32),
    );
    let fp8 = _mm256_set1_ps(fp);
    let (half, two) = (_mm256_set1_pd(0.5), _mm256_set1_pd(2.0));
    let (base_u, base_v) = (_mm256_set1_pd(planes.base.x), _mm256_set1_pd(planes.base.y));
    // `split_even` of four lanes.
    let split = |t: __m256d| {
        let e = _mm256_mul_pd(two, _mm256_floor_pd(_mm256_mul_pd(t, half)));
        (_mm256_sub_pd(t, e), e)
    };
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
        let (w0, w1) = (
            _mm256_div_pd(one, q.at(x0, y0)),
            _mm256_div_pd(one, q.at(x1, y1)),
        );
        let w = join(w0, w1);
        // SAFETY: k + 8 <= n <= ws.len().
        unsafe { _mm256_storeu_ps(ws.as_mut_ptr().add(k), w) };
        if let Some((pu, pv, [pua, pub_, pva, pvb])) = uv {
            let (uw0, uw1, vw0, vw1) = (pu.at(x0, y0), pu.at(x1, y1), pv.at(x0, y0), pv.at(x1, y1));
            let (su0, eu0) = split(_mm256_mul_pd(uw0, w0));
            let (su1, eu1) = split(_mm256_mul_pd(uw1, w1));
            let (sv0, ev0) = split(_mm256_mul_pd(vw0, w0));
            let (sv1, ev1) = split(_mm256_mul_pd(vw1, w1));
            let parts = [
                _mm256_add_pd(base_u, eu0),
                _mm256_add_pd(base_u, eu1),
                _mm256_add_pd(base_v, ev0),
                _mm256_add_pd(base_v, ev1),
            ];
            let u = _mm256_mul_ps(join(uw0, uw1), w);
            let v = _mm256_mul_ps(join(vw0, vw1), w);
            let vals = [
                join(su0, su1),
                join(sv0, sv1),
                deriv(pua, u, qa, w),
                deriv(pva, v, qa, w),
                deriv(pub_, u, qb, w),
                deriv(pvb, v, qb, w),
            ];
            // SAFETY: k + 8 <= n <= coords.len().
            unsafe { coords8::store(coords.as_mut_ptr().add(k), vals) };
            // The bases as (u, v) pairs: DVec2 is two f64, x then y.
            let b = bases[k..k + 8].as_mut_ptr() as *mut f64;
            for h in 0..2 {
                let (bu, bv) = (parts[h], parts[2 + h]);
                let (lo, hi) = (_mm256_unpacklo_pd(bu, bv), _mm256_unpackhi_pd(bu, bv));
                // SAFETY: bases[k + 4 h .. k + 4 h + 4] are 8 f64.
                unsafe {
                    _mm256_storeu_pd(b.add(8 * h), _mm256_permute2f128_pd::<0x20>(lo, hi));
                    _mm256_storeu_pd(b.add(8 * h + 4), _mm256_permute2f128_pd::<0x31>(lo, hi));
                }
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
        &mut bases[k..n],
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
        let mut rng = crate::math::xorshift::XorShift::new(0x9E37_79B9_7F4A_7C15);
        for _ in 0..203 {
            let h = rng.next_u64();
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
                                base: DVec2::new(-4.0, 1e6),
                            };
                            let (mut w0, mut w1) = (vec![0.0; n], vec![0.0; n]);
                            let mut c0 = vec![TexCoord2D::default(); n];
                            let mut c1 = c0.clone();
                            let mut b0 = vec![DVec2::ZERO; n];
                            let mut b1 = b0.clone();
                            interpolate_scalar(p, fp, &x, &y, &mut w0, &mut c0, &mut b0);
                            // SAFETY: the CPU has AVX2 (checked above).
                            unsafe { interpolate_avx2(p, fp, &x, &y, &mut w1, &mut c1, &mut b1) };
                            for k in 0..n {
                                assert_eq!(
                                    b0[k].to_array().map(f64::to_bits),
                                    b1[k].to_array().map(f64::to_bits),
                                    "sample {k}"
                                );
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
        // dv/dx = (0 - 3 * 0.25) = -0.75. Halved by fp = 0.5. Split:
        // u = 2 + 0 (+ the triangle's 10), v = 2 + 1 (+ the triangle's -4).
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
        let mut b = [DVec2::ZERO; 5];
        let p = UvPlanes {
            q: &q,
            uv: Some((&pu, &pv)),
            base: DVec2::new(10.0, -4.0),
        };
        interpolate(p, 0.5, &x, &y, &mut w, &mut c, &mut b);
        for k in 0..5 {
            assert_eq!(w[k], 1.0);
            let want = TexCoord2D {
                u: 0.0,
                v: 1.0,
                dudx: 0.25,
                dvdx: -0.375,
                dudy: 0.0,
                dvdy: 0.0,
            };
            assert_eq!(c[k], want, "sample {k}");
            assert_eq!(b[k], DVec2::new(12.0, -2.0), "sample {k}");
        }
    }

    #[test]
    fn large_coordinates_keep_their_fraction() {
        // u = 9999.000123 from a plane of constant u/w and w = 1: as one
        // f32 it would be 9999.0; split it is 9998 + 1.000123.
        let q = Plane {
            a: 0.0,
            b: 0.0,
            c: 1.0,
        };
        let pu = Plane {
            a: 0.0,
            b: 0.0,
            c: 9999.000123,
        };
        let pv = Plane {
            a: 0.0,
            b: 0.0,
            c: -0.25,
        };
        let p = UvPlanes {
            q: &q,
            uv: Some((&pu, &pv)),
            base: DVec2::ZERO,
        };
        let x = [0.5; 9];
        let y = [0.5; 9];
        let (mut w, mut c, mut b) = ([0.0; 9], [TexCoord2D::default(); 9], [DVec2::ZERO; 9]);
        interpolate(p, 1.0, &x, &y, &mut w, &mut c, &mut b);
        for k in 0..9 {
            assert_eq!(b[k], DVec2::new(9998.0, -2.0));
            assert_eq!(c[k].u, 1.000123);
            assert_eq!(c[k].v, 1.75);
        }
    }
}
