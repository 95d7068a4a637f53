//! Seeded, deterministic noise: improved Perlin gradient noise (Perlin 2002)
//! in 2D and 3D with analytic derivatives, value noise, cellular (Worley)
//! noise, and the fractal sums fBm, turbulence and ridged multifractal
//! (Musgrave), each band-limited by a footprint width.
//!
//! Lattice points are hashed with integer arithmetic only (no tables, no
//! platform-dependent maths), so a seed gives the same values everywhere:
//! `mix(mix(seed) ^ (x PX + y PY + z PZ))` with odd multipliers and a
//! full-avalanche finaliser.
//!
//! ```
//! use parvo::glam::Vec3;
//! use parvo::noise::{perlin3, perlin3_d, FractalNoise};
//!
//! let p = Vec3::new(0.5, 1.25, -2.0);
//! let (n, grad) = perlin3_d(p, 7);
//! assert!(n.abs() <= 1.0 && n == perlin3(p, 7) && grad.is_finite());
//! let fbm = FractalNoise::fbm(6, 7);
//! // A point sample, and a footprint of 100 cells: every octave faded to its mean.
//! assert!(fbm.eval3(p, 0.0).abs() <= 1.0);
//! assert_eq!(fbm.eval3(p, 100.0), 0.0);
//! ```
//! 2D lattices may be wrapped with a period, which makes the noise tile.

use glam::{Vec2, Vec3};

// Hashing

/// A 32-bit integer finaliser ("lowbias32", C. Wellons): every input bit
/// affects every output bit.
#[inline(always)]
fn mix(mut h: u32) -> u32 {
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

/// The seed of octave `i` of a fractal sum with base seed `seed`.
#[inline]
pub fn octave_seed(seed: u32, i: u32) -> u32 {
    mix(seed ^ mix(i.wrapping_add(0x9e37_79b9)))
}

#[inline(always)]
fn wrap(i: i32, period: u32) -> i32 {
    if period == 0 {
        i
    } else {
        i.rem_euclid(period as i32)
    }
}

/// Per-axis odd multipliers: a lattice point hashes as
/// `mix(seed_hash ^ (x PX + y PY + z PZ))`.
const PX: u32 = 0x8da6_b343;
const PY: u32 = 0xd816_3841;
const PZ: u32 = 0xcb1a_b31f;

/// The axis terms `i k` and `(i + 1) k` of the lattice coordinates `i`, `i + 1`
/// (wrapped by `period`, 0 = none).
#[inline(always)]
fn axis_pair(i: i32, period: u32, k: u32) -> (u32, u32) {
    (
        (wrap(i, period) as u32).wrapping_mul(k),
        (wrap(i.wrapping_add(1), period) as u32).wrapping_mul(k),
    )
}

/// Maps the top 24 bits of a hash to [-1, 1).
#[inline(always)]
fn unit_signed(h: u32) -> f32 {
    (h >> 8) as f32 * (2.0 / 16_777_216.0) - 1.0
}

/// Maps the top 24 bits of a hash to [0, 1).
#[inline(always)]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

// Interpolants

/// Perlin's quintic fade `6t^5 - 15t^4 + 10t^3` and its derivative.
#[inline(always)]
fn fade(t: f32) -> (f32, f32) {
    let f = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let d = 30.0 * t * t * (t * (t - 2.0) + 1.0);
    (f, d)
}

/// Split `x` into its lattice cell and the offset inside it. `floor` without
/// the libm call that baseline x86-64 (no SSE4.1) makes of `f32::floor`;
/// coordinates beyond +-2^31 saturate.
#[inline(always)]
fn cell(x: f32) -> (i32, f32) {
    let f = x.floor();
    (f as i32, x - f)
}

// Gradients

/// 2D Perlin noise with 8 unit gradients peaks at sqrt(2)/2 (cell centre, all
/// gradients aligned): scaled by sqrt(2) the range is exactly [-1, 1].
const PERLIN2_SCALE: f32 = std::f32::consts::SQRT_2;

/// The worst case of improved 3D noise with Perlin's 12 edge gradients is
/// 1.03635 (found by maximising over positions in the cell with each corner's
/// best gradient); dividing by 1.0364 keeps the range inside [-1, 1].
const PERLIN3_SCALE: f32 = 1.0 / 1.0364;

const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// One of 8 unit gradients (the compass directions).
#[inline(always)]
fn grad2(h: u32) -> Vec2 {
    const G: [[f32; 2]; 8] = [
        [1.0, 0.0],
        [FRAC_1_SQRT_2, FRAC_1_SQRT_2],
        [0.0, 1.0],
        [-FRAC_1_SQRT_2, FRAC_1_SQRT_2],
        [-1.0, 0.0],
        [-FRAC_1_SQRT_2, -FRAC_1_SQRT_2],
        [0.0, -1.0],
        [FRAC_1_SQRT_2, -FRAC_1_SQRT_2],
    ];
    Vec2::from(G[(h >> 29) as usize])
}

/// Perlin 2002's gradients: the 12 cube edges, 4 of them twice (16 entries).
#[inline(always)]
fn grad3(h: u32) -> Vec3 {
    const G: [[f32; 3]; 16] = [
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
        [1.0, -1.0, 0.0],
        [-1.0, -1.0, 0.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
        [1.0, 0.0, -1.0],
        [-1.0, 0.0, -1.0],
        [0.0, 1.0, 1.0],
        [0.0, -1.0, 1.0],
        [0.0, 1.0, -1.0],
        [0.0, -1.0, -1.0],
        [1.0, 1.0, 0.0],
        [0.0, -1.0, 1.0],
        [-1.0, 1.0, 0.0],
        [0.0, -1.0, -1.0],
    ];
    Vec3::from(G[(h >> 28) as usize])
}

// Perlin noise

/// Improved Perlin gradient noise in 2D, in [-1, 1]; zero at lattice points.
///
/// `period` wraps the lattice (0 = no wrapping): with period `P` the noise
/// satisfies `n(x + P, y) = n(x, y + P) = n(x, y)`.
#[inline]
pub fn perlin2(p: Vec2, period: u32, seed: u32) -> f32 {
    perlin2_d(p, period, seed).0
}

/// [`perlin2`] and its analytic gradient.
#[inline]
pub fn perlin2_d(p: Vec2, period: u32, seed: u32) -> (f32, Vec2) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let s = mix(seed);
    let (x0, x1) = axis_pair(ix, period, PX);
    let (y0, y1) = axis_pair(iy, period, PY);
    let h00 = mix(s ^ x0.wrapping_add(y0));
    let h10 = mix(s ^ x1.wrapping_add(y0));
    let h01 = mix(s ^ x0.wrapping_add(y1));
    let h11 = mix(s ^ x1.wrapping_add(y1));
    let (g00, g10, g01, g11) = (grad2(h00), grad2(h10), grad2(h01), grad2(h11));
    let n00 = g00.x * fx + g00.y * fy;
    let n10 = g10.x * (fx - 1.0) + g10.y * fy;
    let n01 = g01.x * fx + g01.y * (fy - 1.0);
    let n11 = g11.x * (fx - 1.0) + g11.y * (fy - 1.0);
    let (u, du) = fade(fx);
    let (v, dv) = fade(fy);
    // n = k0 + k1 u + k2 v + k3 u v
    let k1 = n10 - n00;
    let k2 = n01 - n00;
    let k3 = n00 - n10 - n01 + n11;
    let n = n00 + k1 * u + k2 * v + k3 * u * v;
    let g = g00.lerp(g10, u).lerp(g01.lerp(g11, u), v);
    let d = g + Vec2::new(du * (k1 + k3 * v), dv * (k2 + k3 * u));
    (n * PERLIN2_SCALE, d * PERLIN2_SCALE)
}

/// Improved Perlin gradient noise (Perlin 2002) in 3D, in [-1, 1].
#[inline]
pub fn perlin3(p: Vec3, seed: u32) -> f32 {
    perlin3_d(p, seed).0
}

/// [`perlin3`] and its analytic gradient.
#[inline]
pub fn perlin3_d(p: Vec3, seed: u32) -> (f32, Vec3) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let (iz, fz) = cell(p.z);
    let s = mix(seed);
    let (x0, x1) = axis_pair(ix, 0, PX);
    let (y0, y1) = axis_pair(iy, 0, PY);
    let (z0, z1) = axis_pair(iz, 0, PZ);
    let (xy00, xy10) = (x0.wrapping_add(y0), x1.wrapping_add(y0));
    let (xy01, xy11) = (x0.wrapping_add(y1), x1.wrapping_add(y1));
    let h000 = mix(s ^ xy00.wrapping_add(z0));
    let h100 = mix(s ^ xy10.wrapping_add(z0));
    let h010 = mix(s ^ xy01.wrapping_add(z0));
    let h110 = mix(s ^ xy11.wrapping_add(z0));
    let h001 = mix(s ^ xy00.wrapping_add(z1));
    let h101 = mix(s ^ xy10.wrapping_add(z1));
    let h011 = mix(s ^ xy01.wrapping_add(z1));
    let h111 = mix(s ^ xy11.wrapping_add(z1));
    let g000 = grad3(h000);
    let g100 = grad3(h100);
    let g010 = grad3(h010);
    let g110 = grad3(h110);
    let g001 = grad3(h001);
    let g101 = grad3(h101);
    let g011 = grad3(h011);
    let g111 = grad3(h111);
    let d0 = Vec3::new(fx, fy, fz);
    let n000 = g000.dot(d0);
    let n100 = g100.dot(d0 - Vec3::X);
    let n010 = g010.dot(d0 - Vec3::Y);
    let n110 = g110.dot(d0 - Vec3::X - Vec3::Y);
    let n001 = g001.dot(d0 - Vec3::Z);
    let n101 = g101.dot(d0 - Vec3::X - Vec3::Z);
    let n011 = g011.dot(d0 - Vec3::Y - Vec3::Z);
    let n111 = g111.dot(d0 - Vec3::ONE);
    let (u, du) = fade(fx);
    let (v, dv) = fade(fy);
    let (w, dw) = fade(fz);
    // n = k0 + k1 u + k2 v + k3 w + k4 u v + k5 v w + k6 w u + k7 u v w
    let k1 = n100 - n000;
    let k2 = n010 - n000;
    let k3 = n001 - n000;
    let k4 = n000 - n100 - n010 + n110;
    let k5 = n000 - n010 - n001 + n011;
    let k6 = n000 - n100 - n001 + n101;
    let k7 = -n000 + n100 + n010 - n110 + n001 - n101 - n011 + n111;
    let n = n000 + k1 * u + k2 * v + k3 * w + k4 * u * v + k5 * v * w + k6 * w * u + k7 * u * v * w;
    let g = (g000.lerp(g100, u).lerp(g010.lerp(g110, u), v))
        .lerp(g001.lerp(g101, u).lerp(g011.lerp(g111, u), v), w);
    let d = g + Vec3::new(
        du * (k1 + k4 * v + k6 * w + k7 * v * w),
        dv * (k2 + k5 * w + k4 * u + k7 * w * u),
        dw * (k3 + k6 * u + k5 * v + k7 * u * v),
    );
    (n * PERLIN3_SCALE, d * PERLIN3_SCALE)
}

// Value noise

/// Value noise in 2D: random values in [-1, 1) at the lattice points, quintic
/// interpolation; with its gradient. `period` as in [`perlin2`].
#[inline]
pub fn value2_d(p: Vec2, period: u32, seed: u32) -> (f32, Vec2) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let s = mix(seed);
    let (x0, x1) = axis_pair(ix, period, PX);
    let (y0, y1) = axis_pair(iy, period, PY);
    let h00 = mix(s ^ x0.wrapping_add(y0));
    let h10 = mix(s ^ x1.wrapping_add(y0));
    let h01 = mix(s ^ x0.wrapping_add(y1));
    let h11 = mix(s ^ x1.wrapping_add(y1));
    let (n00, n10, n01, n11) = (
        unit_signed(h00),
        unit_signed(h10),
        unit_signed(h01),
        unit_signed(h11),
    );
    let (u, du) = fade(fx);
    let (v, dv) = fade(fy);
    let k1 = n10 - n00;
    let k2 = n01 - n00;
    let k3 = n00 - n10 - n01 + n11;
    let n = n00 + k1 * u + k2 * v + k3 * u * v;
    (n, Vec2::new(du * (k1 + k3 * v), dv * (k2 + k3 * u)))
}

/// Value noise in 3D with its gradient, in [-1, 1).
#[inline]
pub fn value3_d(p: Vec3, seed: u32) -> (f32, Vec3) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let (iz, fz) = cell(p.z);
    let s = mix(seed);
    let (x0, x1) = axis_pair(ix, 0, PX);
    let (y0, y1) = axis_pair(iy, 0, PY);
    let (z0, z1) = axis_pair(iz, 0, PZ);
    let (xy00, xy10) = (x0.wrapping_add(y0), x1.wrapping_add(y0));
    let (xy01, xy11) = (x0.wrapping_add(y1), x1.wrapping_add(y1));
    let h000 = mix(s ^ xy00.wrapping_add(z0));
    let h100 = mix(s ^ xy10.wrapping_add(z0));
    let h010 = mix(s ^ xy01.wrapping_add(z0));
    let h110 = mix(s ^ xy11.wrapping_add(z0));
    let h001 = mix(s ^ xy00.wrapping_add(z1));
    let h101 = mix(s ^ xy10.wrapping_add(z1));
    let h011 = mix(s ^ xy01.wrapping_add(z1));
    let h111 = mix(s ^ xy11.wrapping_add(z1));
    let n000 = unit_signed(h000);
    let n100 = unit_signed(h100);
    let n010 = unit_signed(h010);
    let n110 = unit_signed(h110);
    let n001 = unit_signed(h001);
    let n101 = unit_signed(h101);
    let n011 = unit_signed(h011);
    let n111 = unit_signed(h111);
    let (u, du) = fade(fx);
    let (v, dv) = fade(fy);
    let (w, dw) = fade(fz);
    let k1 = n100 - n000;
    let k2 = n010 - n000;
    let k3 = n001 - n000;
    let k4 = n000 - n100 - n010 + n110;
    let k5 = n000 - n010 - n001 + n011;
    let k6 = n000 - n100 - n001 + n101;
    let k7 = -n000 + n100 + n010 - n110 + n001 - n101 - n011 + n111;
    let n = n000 + k1 * u + k2 * v + k3 * w + k4 * u * v + k5 * v * w + k6 * w * u + k7 * u * v * w;
    let d = Vec3::new(
        du * (k1 + k4 * v + k6 * w + k7 * v * w),
        dv * (k2 + k5 * w + k4 * u + k7 * w * u),
        dw * (k3 + k6 * u + k5 * v + k7 * u * v),
    );
    (n, d)
}

// Cellular noise

/// The two smallest squared distances `(F1², F2²)` so far, with `d2` added.
#[inline(always)]
fn nearest_two((f1, f2): (f32, f32), d2: f32) -> (f32, f32) {
    if d2 < f1 {
        (d2, f1)
    } else if d2 < f2 {
        (f1, d2)
    } else {
        (f1, f2)
    }
}

/// Worley cellular noise in 2D, one jittered feature point per unit cell:
/// `(F1, F2)`, the distances to the nearest and second-nearest feature points.
/// `period` as in [`perlin2`].
pub fn worley2(p: Vec2, period: u32, seed: u32) -> (f32, f32) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let s = mix(seed);
    let mut f = (f32::INFINITY, f32::INFINITY);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let cx = ix.wrapping_add(dx);
            let cy = iy.wrapping_add(dy);
            let h = mix(s
                ^ (wrap(cx, period) as u32)
                    .wrapping_mul(PX)
                    .wrapping_add((wrap(cy, period) as u32).wrapping_mul(PY)));
            let jx = unit(h);
            let jy = unit(mix(h));
            let ox = dx as f32 + jx - fx;
            let oy = dy as f32 + jy - fy;
            f = nearest_two(f, ox * ox + oy * oy);
        }
    }
    (f.0.sqrt(), f.1.sqrt())
}

/// Worley cellular noise in 3D: `(F1, F2)` as in [`worley2`].
pub fn worley3(p: Vec3, seed: u32) -> (f32, f32) {
    let (ix, fx) = cell(p.x);
    let (iy, fy) = cell(p.y);
    let (iz, fz) = cell(p.z);
    let s = mix(seed);
    let mut f = (f32::INFINITY, f32::INFINITY);
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                let h = mix(s
                    ^ (ix.wrapping_add(dx) as u32)
                        .wrapping_mul(PX)
                        .wrapping_add((iy.wrapping_add(dy) as u32).wrapping_mul(PY))
                        .wrapping_add((iz.wrapping_add(dz) as u32).wrapping_mul(PZ)));
                let h2 = mix(h);
                let o = Vec3::new(
                    dx as f32 + unit(h) - fx,
                    dy as f32 + unit(h2) - fy,
                    dz as f32 + unit(mix(h2)) - fz,
                );
                f = nearest_two(f, o.length_squared());
            }
        }
    }
    (f.0.sqrt(), f.1.sqrt())
}

/// Mean of `F1` of [`worley2`] (one point per cell), measured over 10^6
/// samples; a cellular pattern finer than the footprint fades to it.
pub const WORLEY2_F1_MEAN: f32 = 0.4299;
/// Mean of `F2` of [`worley2`].
pub const WORLEY2_F2_MEAN: f32 = 0.6996;
/// Mean of `F1` of [`worley3`].
pub const WORLEY3_F1_MEAN: f32 = 0.5205;
/// Mean of `F2` of [`worley3`].
pub const WORLEY3_F2_MEAN: f32 = 0.7171;

// Fractal sums

/// The lattice noise summed by the fractal functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// Improved Perlin gradient noise.
    #[default]
    Perlin,
    /// Value noise.
    Value,
}

/// How the octaves are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fractal {
    /// Fractional Brownian motion: `sum_i gain^i n(lacunarity^i p) / sum_i gain^i`, in [-1, 1], mean 0.
    #[default]
    Fbm,
    /// Turbulence: `sum_i gain^i |n(lacunarity^i p)| / sum_i gain^i`, in [0, 1].
    Turbulence,
    /// Musgrave's ridged multifractal, normalised to [0, 1].
    Ridged,
}

/// The row of a basis and dimension in the measured tables below: Perlin 2D,
/// Perlin 3D, value 2D, value 3D.
const fn basis_row(basis: Basis, dims3: bool) -> usize {
    match (basis, dims3) {
        (Basis::Perlin, false) => 0,
        (Basis::Perlin, true) => 1,
        (Basis::Value, false) => 2,
        (Basis::Value, true) => 3,
    }
}

/// Mean of `|n|` for each basis and dimension (rows of [`basis_row`]),
/// measured over 10^6 samples: the value a faded turbulence octave is
/// replaced by.
const ABS_MEAN: [f32; 4] = [0.2492, 0.2124, 0.3770, 0.3303];

/// Mean of `n^2` for each basis and dimension.
const SQ_MEAN: [f32; 4] = [0.0933, 0.0678, 0.2028, 0.1605];

const fn abs_mean(basis: Basis, dims3: bool) -> f32 {
    ABS_MEAN[basis_row(basis, dims3)]
}

const fn sq_mean(basis: Basis, dims3: bool) -> f32 {
    SQ_MEAN[basis_row(basis, dims3)]
}

/// Measured `E|n|` of a basis (2D or 3D), exposed for tests and docs.
pub fn basis_abs_mean(basis: Basis, dims3: bool) -> f32 {
    abs_mean(basis, dims3)
}

/// Measured `E[n^2]` of a basis (2D or 3D), exposed for tests and docs.
pub fn basis_sq_mean(basis: Basis, dims3: bool) -> f32 {
    sq_mean(basis, dims3)
}

/// Measured standard-deviation attenuation of one octave box-filtered over a
/// square footprint of side `x` lattice cells, at `x = 0, 0.25, ..., 2`
/// (`sqrt(Var[box mean] / Var[n])`, 30 000 footprints of 12 x 12 samples each).
/// Rows of [`basis_row`] (Perlin 3D: footprint in a plane).
const BOX_ATTENUATION: [[f32; 9]; 4] = [
    [
        1.0, 0.9553, 0.8447, 0.6997, 0.5552, 0.4349, 0.3457, 0.2820, 0.2357,
    ],
    [
        1.0, 0.9702, 0.8791, 0.7595, 0.6392, 0.5363, 0.4562, 0.3954, 0.3485,
    ],
    [
        1.0, 0.9869, 0.9358, 0.8634, 0.7822, 0.7021, 0.6296, 0.5670, 0.5140,
    ],
    [
        1.0, 0.9775, 0.9275, 0.8567, 0.7772, 0.6990, 0.6281, 0.5669, 0.5148,
    ],
];

/// Where the octave weight reaches 0: octaves with more than this many
/// lattice cells per footprint are replaced by their mean.
pub const FADE_END: f32 = 4.0;

/// The weight of an octave with `x = f w` lattice cells under the footprint
/// (frequency `f`, footprint width `w`): the measured box-filter attenuation
/// of that basis for `x <= 2`, then `att(2) (1 - smoothstep(2, 4, x))`, 0
/// beyond [`FADE_END`]. 1 for a point sample (`x = 0`).
#[inline]
pub fn octave_weight(basis: Basis, dims3: bool, x: f32) -> f32 {
    let row = &BOX_ATTENUATION[basis_row(basis, dims3)];
    if x.is_nan() || x <= 0.0 {
        1.0
    } else if x < 2.0 {
        let t = x * 4.0;
        let k = (t as usize).min(7);
        let f = t - k as f32;
        row[k] + (row[k + 1] - row[k]) * f
    } else if x < FADE_END {
        let t = (x - 2.0) / (FADE_END - 2.0);
        row[8] * (1.0 - t * t * (3.0 - 2.0 * t))
    } else {
        0.0
    }
}

/// A fractal sum of octaves of a lattice noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractalNoise {
    /// How octaves combine.
    pub fractal: Fractal,
    /// The summed noise.
    pub basis: Basis,
    /// Number of octaves (at least 1).
    pub octaves: u32,
    /// Frequency ratio between successive octaves (usually 2).
    pub lacunarity: f32,
    /// Amplitude ratio between successive octaves; `gain = lacunarity^-H`.
    pub gain: f32,
    /// Ridged only: the ridge offset (Musgrave's `offset`, usually 1).
    pub ridge_offset: f32,
    /// Ridged only: how strongly one octave's ridges gate the next (usually 2).
    pub ridge_gain: f32,
    /// The seed; each octave hashes its own seed from it.
    pub seed: u32,
}

impl Default for FractalNoise {
    fn default() -> Self {
        FractalNoise {
            fractal: Fractal::Fbm,
            basis: Basis::Perlin,
            octaves: 6,
            lacunarity: 2.0,
            gain: 0.5,
            ridge_offset: 1.0,
            ridge_gain: 2.0,
            seed: 0,
        }
    }
}

/// `gain = lacunarity^-H`: the octave amplitude ratio for Hurst exponent `h`.
pub fn gain_from_h(h: f32, lacunarity: f32) -> f32 {
    lacunarity.powf(-h)
}

impl FractalNoise {
    /// fBm with the usual settings: `octaves`, lacunarity 2, gain 0.5, `seed`.
    pub fn fbm(octaves: u32, seed: u32) -> FractalNoise {
        FractalNoise {
            octaves,
            seed,
            ..Default::default()
        }
    }

    /// Evaluates in 3D at `p`, band-limited to a footprint of width `w` (in
    /// the units of `p`; 0 = point sample). Returns the value and its gradient.
    pub fn eval3_d(&self, p: Vec3, w: f32) -> (f32, Vec3) {
        match self.basis {
            Basis::Perlin => self.sum(p, w, 0, true, |q, _, s| perlin3_d(q, s)),
            Basis::Value => self.sum(p, w, 0, true, |q, _, s| value3_d(q, s)),
        }
    }

    /// [`FractalNoise::eval3_d`] without the gradient.
    pub fn eval3(&self, p: Vec3, w: f32) -> f32 {
        self.eval3_d(p, w).0
    }

    /// Evaluates in 2D at `p` with footprint width `w`. `period` > 0 wraps
    /// octave `i`'s lattice with period `P_i = max(1, round(period lacunarity^i))`
    /// and scales it by `P_i / period` instead of `lacunarity^i`, so the sum
    /// tiles with period `period` in `p`.
    pub fn eval2_d(&self, p: Vec2, w: f32, period: u32) -> (f32, Vec2) {
        let p3 = p.extend(0.0);
        let (v, d) = match self.basis {
            Basis::Perlin => self.sum(p3, w, period, false, |q, per, s| {
                let (n, g) = perlin2_d(q.truncate(), per, s);
                (n, g.extend(0.0))
            }),
            Basis::Value => self.sum(p3, w, period, false, |q, per, s| {
                let (n, g) = value2_d(q.truncate(), per, s);
                (n, g.extend(0.0))
            }),
        };
        (v, d.truncate())
    }

    /// [`FractalNoise::eval2_d`] without the gradient.
    pub fn eval2(&self, p: Vec2, w: f32, period: u32) -> f32 {
        self.eval2_d(p, w, period).0
    }

    /// The octave loop shared by all fractals, bases and dimensions.
    ///
    /// Octave `i` has frequency `f_i` and weight `a_i = octave_weight(f_i, w)`;
    /// its noise `n_i` enters as `a_i g(n_i) + (1 - a_i) E[g(n)]`, where `g` is
    /// the fractal's octave function (identity, `|.|`, or the ridge), so faded
    /// octaves are replaced by their mean.
    #[inline(always)]
    fn sum<F>(&self, p: Vec3, w: f32, period: u32, dims3: bool, f: F) -> (f32, Vec3)
    where
        F: Fn(Vec3, u32, u32) -> (f32, Vec3),
    {
        let octaves = self.octaves.clamp(1, MAX_OCTAVES);
        let abs_m = abs_mean(self.basis, dims3);
        let o = self.ridge_offset;
        let ridge_m = o * o - 2.0 * o * abs_m + sq_mean(self.basis, dims3);
        let mut value = 0.0f32;
        let mut grad = Vec3::ZERO;
        let mut amp = 1.0f32;
        let mut norm = 0.0f32;
        let mut freq = 1.0f32;
        // Ridged: the gate of the current octave and its gradient.
        let mut weight = 1.0f32;
        let mut dweight = Vec3::ZERO;
        for i in 0..octaves {
            let (scale, per) = if period > 0 {
                let pi = (period as f32 * freq).round().max(1.0);
                (pi / period as f32, pi as u32)
            } else {
                (freq, 0)
            };
            let a = octave_weight(self.basis, dims3, scale * w);
            norm += amp;
            let (n, g) = if a > 0.0 {
                let s = octave_seed(self.seed, i);
                let off = Vec3::new(
                    unit(s),
                    unit(mix(s)),
                    if dims3 { unit(mix(s ^ 1)) } else { 0.0 },
                );
                let (n, g) = f(p * scale + off, per, s);
                (n, g * scale)
            } else {
                (0.0, Vec3::ZERO)
            };
            match self.fractal {
                Fractal::Fbm => {
                    value += amp * a * n;
                    grad += (amp * a) * g;
                }
                Fractal::Turbulence => {
                    value += amp * (a * n.abs() + (1.0 - a) * abs_m);
                    grad += (amp * a * n.signum()) * g;
                }
                Fractal::Ridged => {
                    let r = o - n.abs();
                    let dr = -n.signum() * g;
                    let s = (a * r * r + (1.0 - a) * ridge_m) * weight;
                    let ds =
                        (2.0 * a * r * weight) * dr + (a * r * r + (1.0 - a) * ridge_m) * dweight;
                    value += amp * s;
                    grad += amp * ds;
                    let gate = s * self.ridge_gain;
                    if gate > 0.0 && gate < 1.0 {
                        weight = gate;
                        dweight = self.ridge_gain * ds;
                    } else {
                        weight = gate.clamp(0.0, 1.0);
                        dweight = Vec3::ZERO;
                    }
                }
            }
            amp *= self.gain;
            freq *= self.lacunarity;
            if a == 0.0 && self.lacunarity >= 1.0 && self.fractal != Fractal::Ridged {
                // Every later octave is finer still: all faded, all at their mean.
                let mut rest = 0.0;
                for _ in i + 1..octaves {
                    rest += amp;
                    amp *= self.gain;
                }
                norm += rest;
                if self.fractal == Fractal::Turbulence {
                    value += rest * abs_m;
                }
                break;
            }
        }
        if self.fractal == Fractal::Ridged {
            norm *= (o * o).max(f32::MIN_POSITIVE);
        }
        (value / norm, grad / norm)
    }
}

/// The most octaves a fractal sum evaluates (more are ignored).
pub const MAX_OCTAVES: u32 = 32;
