//! The lecture's extended Blinn-Phong model (after Krömker 2001), in f32:
//!
//! ```text
//! i_tot = m_emi + a_glob ⊗ m_amb + Σ_k c_spot^k (i_amb^k + d^k (i_diff^k + i_spec^k))
//! i_amb  = m_amb ⊗ s_amb
//! i_diff = max(n·l, 0) m_diff ⊗ s_diff
//! i_spec = f · max(n·h, 0)^m_shi m_spec ⊗ s_spec,   f = (n·l > 0)
//! ```
//!
//! with a local viewer (`v = normalize(eye − p)`, `h = normalize(l + v)`),
//! one-sided lighting, `d = 1 / (kc + kl·dist + kq·dist²)` for positional
//! lights and `c_spot = c^exponent` when `c = −l·spot_dir ≥ cos(cutoff)`
//! (else 0). Directional lights have `d = c_spot = 1`.
//!
//! The sum is linear in the three material colours, so it is evaluated as
//! [`LightSums`]: `i_tot = m_emi + m_amb ⊗ amb + m_diff ⊗ diff + m_spec ⊗ spec`.
//! That one evaluation serves every shading mode and every texture mode
//! (a texture that modulates `m_diff` just scales `diff`'s coefficient).

// The span loops index several parallel lane arrays with one counter, the
// form that vectorises; iterator zips of five arrays would only obscure it.
#![allow(clippy::needless_range_loop)]

use crate::light::{Exponent, PreparedLight};
use glam::Vec3;

/// Where the lighting is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ShadingMode {
    /// One normal per triangle (the face normal), lit once at its centroid.
    Flat,
    /// Lit per vertex, the total colour interpolated (texture modes that
    /// change material colours act as `modulate`, as the lecture notes).
    Gouraud,
    /// Lit per vertex, ambient + diffuse and specular interpolated
    /// separately, so `diffuse` texturing leaves highlights untouched.
    GouraudSeparate,
    /// Lit per pixel with the interpolated, renormalised normal.
    #[default]
    Phong,
}

impl ShadingMode {
    /// All modes.
    pub const ALL: [ShadingMode; 4] = [
        ShadingMode::Flat,
        ShadingMode::Gouraud,
        ShadingMode::GouraudSeparate,
        ShadingMode::Phong,
    ];

    /// The mode's name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Flat => "flat",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::GouraudSeparate => "gouraud-separate",
            ShadingMode::Phong => "phong",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<ShadingMode> {
        ShadingMode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The light-dependent factors of `i_tot`: the coefficients of `m_amb`,
/// `m_diff` and `m_spec`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LightSums {
    /// `a_glob + Σ c_spot s_amb`.
    pub amb: Vec3,
    /// `Σ c_spot d max(n·l, 0) s_diff`.
    pub diff: Vec3,
    /// `Σ c_spot d f max(n·h, 0)^m_shi s_spec`.
    pub spec: Vec3,
}

impl LightSums {
    /// `i_tot = m_emi + m_amb ⊗ amb + m_diff ⊗ diff + m_spec ⊗ spec`.
    #[inline(always)]
    pub fn total(&self, m_emi: Vec3, m_amb: Vec3, m_diff: Vec3, m_spec: Vec3) -> Vec3 {
        m_emi + m_amb * self.amb + m_diff * self.diff + m_spec * self.spec
    }
}

/// Evaluates the lights at world point `p` with unit normal `n`, seen from `eye`.
#[inline(always)]
pub fn light_sums(
    lights: &[PreparedLight],
    a_glob: Vec3,
    p: Vec3,
    n: Vec3,
    eye: Vec3,
    shininess: Exponent,
) -> LightSums {
    light_sums_tinted(lights, a_glob, p, n, eye, shininess, |_| Vec3::ONE)
}

/// [`light_sums`] with the colours of light `k` multiplied by `tint(k)`
/// (projector lights; called only for lights with a projector).
#[inline(always)]
pub fn light_sums_tinted(
    lights: &[PreparedLight],
    a_glob: Vec3,
    p: Vec3,
    n: Vec3,
    eye: Vec3,
    shininess: Exponent,
    tint: impl Fn(usize) -> Vec3,
) -> LightSums {
    let v = (eye - p).normalize_or_zero();
    let mut s = LightSums {
        amb: a_glob,
        diff: Vec3::ZERO,
        spec: Vec3::ZERO,
    };
    for (li, l) in lights.iter().enumerate() {
        let (dir, att, spot) = if l.positional {
            let vp = l.position - p;
            let dist = vp.length();
            let dir = if dist > 0.0 { vp / dist } else { Vec3::ZERO };
            let att = 1.0 / (l.kc + l.kl * dist + l.kq * dist * dist);
            let spot = if l.has_cone {
                let c = (-dir).dot(l.spot_dir);
                if c >= l.cos_cutoff {
                    l.spot_exp.pow(c.max(0.0))
                } else {
                    0.0
                }
            } else {
                1.0
            };
            (dir, att, spot)
        } else {
            (l.to_light, 1.0, 1.0)
        };
        if spot == 0.0 {
            continue;
        }
        let t = if l.projector.is_some() {
            tint(li)
        } else {
            Vec3::ONE
        };
        s.amb += spot * l.s_amb * t;
        let ndl = n.dot(dir);
        if ndl > 0.0 {
            let h = (dir + v).normalize_or_zero();
            let nh = n.dot(h).max(0.0);
            let sd = spot * att;
            s.diff += (sd * ndl) * l.s_diff * t;
            s.spec += (sd * shininess.pow(nh)) * l.s_spec * t;
        }
    }
    s
}

/// Samples per span of the span-wise (structure-of-arrays) shader.
pub(crate) const SPAN: usize = 64;

/// Inputs, outputs and temporaries of [`light_sums_span`], one lane per
/// sample, so that the per-light loops vectorise.
#[derive(Clone)]
pub(crate) struct SpanLighting {
    /// World positions (x, y, z lanes).
    pub p: [[f32; SPAN]; 3],
    /// Normals, not necessarily unit length (normalised here).
    pub n: [[f32; SPAN]; 3],
    /// Output [`LightSums::amb`].
    pub amb: [[f32; SPAN]; 3],
    /// Output [`LightSums::diff`].
    pub diff: [[f32; SPAN]; 3],
    /// Output [`LightSums::spec`].
    pub spec: [[f32; SPAN]; 3],
    /// Per-lane shininess, used when `per_lane_shininess` is passed.
    pub shi: [f32; SPAN],
    /// Per light (by index), the RGB tint of projector lights.
    pub tint: Vec<[[f32; SPAN]; 3]>,
    /// Per light (by index), the shadow maps' visibility of shadowed lights.
    pub vis: Vec<[f32; SPAN]>,
    v: [[f32; SPAN]; 3],
    l: [[f32; SPAN]; 3],
    att: [f32; SPAN],
    spot: [f32; SPAN],
}

impl Default for SpanLighting {
    fn default() -> Self {
        let z = [[0.0; SPAN]; 3];
        SpanLighting {
            p: z,
            n: z,
            amb: z,
            diff: z,
            spec: z,
            shi: [0.0; SPAN],
            tint: Vec::new(),
            vis: Vec::new(),
            v: z,
            l: z,
            att: [0.0; SPAN],
            spot: [0.0; SPAN],
        }
    }
}

/// `x[k] = x[k]^e` for the first `len` lanes, with the same operations
/// (and so the same results) as [`Exponent::pow`]: a span's lanes, or
/// (`N` = `len` = [`CHUNK`]) a chunk's.
#[inline(always)]
fn pow_lanes<const N: usize>(e: Exponent, x: &mut [f32; N], len: usize) {
    let len = len.min(N);
    match e {
        Exponent::Int(mut n) => {
            let mut base = *x;
            let mut acc = [1.0f32; N];
            while n > 0 {
                if n & 1 == 1 {
                    for k in 0..len {
                        acc[k] *= base[k];
                    }
                }
                for k in 0..len {
                    base[k] *= base[k];
                }
                n >>= 1;
            }
            x[..len].copy_from_slice(&acc[..len]);
        }
        Exponent::Real(p) => {
            for v in &mut x[..len] {
                *v = v.powf(p);
            }
        }
    }
}

/// Normalises lanes like `Vec3::normalize_or_zero`.
#[inline(always)]
fn normalize_lanes(v: &mut [[f32; SPAN]; 3], len: usize) {
    let [x, y, z] = v;
    for k in 0..len.min(SPAN) {
        let rcp = 1.0 / (x[k] * x[k] + y[k] * y[k] + z[k] * z[k]).sqrt();
        let ok = rcp.is_finite() && rcp > 0.0;
        let r = if ok { rcp } else { 0.0 };
        x[k] *= r;
        y[k] *= r;
        z[k] *= r;
    }
}

/// [`light_sums`] for the first `len` lanes of `s` (positions `s.p`,
/// normals `s.n`), writing `s.amb`, `s.diff`, `s.spec`. The same formula,
/// evaluated light by light over all lanes.
///
/// `shininess = None` takes each lane's exponent from `s.shi` (shininess
/// maps); lights with a projector are tinted by `s.tint[light]`.
///
/// On x86-64 CPUs with AVX2 the same code is compiled a second time for
/// 8-wide vectors and chosen at run time. No fused multiply-adds are formed
/// (Rust never contracts `a * b + c`), so both versions give identical results.
pub(crate) fn light_sums_span(
    lights: &[PreparedLight],
    a_glob: Vec3,
    eye: Vec3,
    shininess: Option<Exponent>,
    s: &mut SpanLighting,
    len: usize,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::avx2() {
            // SAFETY: the CPU supports AVX2 (checked by `cpu::avx2`).
            unsafe { light_sums_span_avx2(lights, a_glob, eye, shininess, s, len) };
            return;
        }
    }
    light_sums_span_impl(lights, a_glob, eye, shininess, s, len);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn light_sums_span_avx2(
    lights: &[PreparedLight],
    a_glob: Vec3,
    eye: Vec3,
    shininess: Option<Exponent>,
    s: &mut SpanLighting,
    len: usize,
) {
    light_sums_span_impl(lights, a_glob, eye, shininess, s, len);
}

#[inline(always)]
fn light_sums_span_impl(
    lights: &[PreparedLight],
    a_glob: Vec3,
    eye: Vec3,
    shininess: Option<Exponent>,
    s: &mut SpanLighting,
    len: usize,
) {
    // The lights are added a chunk of lanes at a time, the last one padded
    // with the lanes after `len` (left from earlier spans, or zero): their
    // results are never read.
    let len = len.div_ceil(CHUNK).min(SPAN / CHUNK) * CHUNK;
    normalize_lanes(&mut s.n, len);
    for c in 0..3 {
        for k in 0..len {
            s.v[c][k] = eye[c] - s.p[c][k];
        }
    }
    normalize_lanes(&mut s.v, len);
    for c in 0..3 {
        s.amb[c][..len].fill(a_glob[c]);
        s.diff[c][..len].fill(0.0);
        s.spec[c][..len].fill(0.0);
    }
    let SpanLighting {
        p,
        n,
        amb,
        diff,
        spec,
        shi,
        tint,
        vis,
        v,
        l: sl,
        att: satt,
        spot: sspot,
    } = s;
    let mut sums = Sums { amb, diff, spec };
    for (li, l) in lights.iter().enumerate() {
        let lanes = ChunkLight {
            l,
            shininess,
            n,
            v,
            shi,
            tint: l.projector.and(tint.get(li)),
            vis: if l.shadowed { vis.get(li) } else { None },
        };
        if l.has_cone {
            // Direction, attenuation and spot factor over the span first: a
            // cone that lights no lane of the span is skipped.
            let [lx, ly, lz] = sl;
            for k in 0..len {
                let (dir, att) = positional(l, p, k);
                (lx[k], ly[k], lz[k]) = dir;
                satt[k] = att;
            }
            let sd = l.spot_dir;
            let mut inside = [false; SPAN];
            for k in 0..len {
                let c = -(lx[k] * sd.x + ly[k] * sd.y + lz[k] * sd.z);
                inside[k] = c >= l.cos_cutoff;
                sspot[k] = c.max(0.0);
            }
            if !inside[..len].iter().any(|&b| b) {
                continue;
            }
            pow_lanes(l.spot_exp, sspot, len);
            for k in 0..len {
                if !inside[k] {
                    sspot[k] = 0.0;
                }
            }
            for at in (0..len).step_by(CHUNK) {
                let d = Direction {
                    l: [load(lx, at), load(ly, at), load(lz, at)],
                    att: load(satt, at),
                    spot: load(sspot, at),
                };
                lanes.add(&mut sums, at, d);
            }
        } else if l.positional {
            for at in (0..len).step_by(CHUNK) {
                let mut d = Direction {
                    l: [[0.0; CHUNK]; 3],
                    att: [0.0; CHUNK],
                    spot: [1.0; CHUNK],
                };
                for j in 0..CHUNK {
                    let (dir, att) = positional(l, p, at + j);
                    (d.l[0][j], d.l[1][j], d.l[2][j]) = dir;
                    d.att[j] = att;
                }
                lanes.add(&mut sums, at, d);
            }
        } else {
            for at in (0..len).step_by(CHUNK) {
                let d = Direction {
                    l: l.to_light.to_array().map(|c| [c; CHUNK]),
                    att: [1.0; CHUNK],
                    spot: [1.0; CHUNK],
                };
                lanes.add(&mut sums, at, d);
            }
        }
    }
}

/// Lanes per step of the fused light loop ([`ChunkLight::add`]): one
/// AVX2 register of f32 (16 spilled registers and was slower); [`SPAN`] is
/// a multiple of it.
const CHUNK: usize = 8;
const _: () = assert!(SPAN.is_multiple_of(CHUNK));

/// `CHUNK` lanes of `a` from lane `at` (a multiple of `CHUNK` below `SPAN`).
#[inline(always)]
fn load(a: &[f32; SPAN], at: usize) -> [f32; CHUNK] {
    a[at..at + CHUNK]
        .try_into()
        .expect("a chunk inside the span")
}

/// The unit direction towards a positional light from lane `k`'s position
/// `p`, and the attenuation `d`.
#[inline(always)]
fn positional(l: &PreparedLight, p: &[[f32; SPAN]; 3], k: usize) -> ((f32, f32, f32), f32) {
    let (x, y, z) = (
        l.position.x - p[0][k],
        l.position.y - p[1][k],
        l.position.z - p[2][k],
    );
    let dist = (x * x + y * y + z * z).sqrt();
    let inv = if dist > 0.0 { 1.0 / dist } else { 0.0 };
    let att = 1.0 / (l.kc + l.kl * dist + l.kq * dist * dist);
    ((x * inv, y * inv, z * inv), att)
}

/// The outputs of [`light_sums_span`].
struct Sums<'a> {
    amb: &'a mut [[f32; SPAN]; 3],
    diff: &'a mut [[f32; SPAN]; 3],
    spec: &'a mut [[f32; SPAN]; 3],
}

/// A light's direction (`l`), attenuation and spot factor for `CHUNK` lanes.
struct Direction {
    l: [[f32; CHUNK]; 3],
    att: [f32; CHUNK],
    spot: [f32; CHUNK],
}

/// One light's terms, added `CHUNK` lanes at a time: n·l, n·h and its
/// power, and the sums, with the intermediate values in registers (one pass
/// over the lanes' arrays, not one per term).
struct ChunkLight<'a> {
    l: &'a PreparedLight,
    shininess: Option<Exponent>,
    /// Unit normals, unit directions to the eye, per-lane shininess.
    n: &'a [[f32; SPAN]; 3],
    v: &'a [[f32; SPAN]; 3],
    shi: &'a [f32; SPAN],
    /// The projector's tint, for a light with one.
    tint: Option<&'a [[f32; SPAN]; 3]>,
    /// The shadow map's visibility, for a shadowed light.
    vis: Option<&'a [f32; SPAN]>,
}

impl ChunkLight<'_> {
    /// Adds the light's terms for lanes `at..at + CHUNK` (`d`: its
    /// direction there) to `s`.
    #[inline(always)]
    fn add(&self, s: &mut Sums, at: usize, d: Direction) {
        let l = self.l;
        let Direction {
            l: dir,
            mut att,
            spot,
        } = d;
        // Shadows scale the attenuated (diffuse and specular) terms only.
        if let Some(vis) = self.vis {
            for j in 0..CHUNK {
                att[j] *= vis[at + j];
            }
        }
        // n·l and n·h
        let [lx, ly, lz] = dir;
        let [nx, ny, nz] = self.n.each_ref().map(|n| load(n, at));
        let [vx, vy, vz] = self.v.each_ref().map(|v| load(v, at));
        let mut ndl = [0.0; CHUNK];
        let mut nh = [0.0; CHUNK];
        for j in 0..CHUNK {
            ndl[j] = nx[j] * lx[j] + ny[j] * ly[j] + nz[j] * lz[j];
            let (hx, hy, hz) = (lx[j] + vx[j], ly[j] + vy[j], lz[j] + vz[j]);
            let rcp = 1.0 / (hx * hx + hy * hy + hz * hz).sqrt();
            let r = if rcp.is_finite() && rcp > 0.0 {
                rcp
            } else {
                0.0
            };
            nh[j] = (nx[j] * hx * r + ny[j] * hy * r + nz[j] * hz * r).max(0.0);
        }
        match self.shininess {
            // (Two chunks' powers interleaved, to hide the chain of dependent
            // products, measured slower.)
            Some(e) => pow_lanes(e, &mut nh, CHUNK),
            None => {
                for j in 0..CHUNK {
                    nh[j] = nh[j].powf(self.shi[at + j]);
                }
            }
        }
        // Accumulate c_spot (i_amb + d (i_diff + i_spec))
        let mut fd = [0.0; CHUNK];
        let mut fs = [0.0; CHUNK];
        for j in 0..CHUNK {
            let lit = ndl[j] > 0.0;
            let sd = spot[j] * att[j];
            fd[j] = if lit { sd * ndl[j] } else { 0.0 };
            fs[j] = if lit { sd * nh[j] } else { 0.0 };
        }
        for c in 0..3 {
            let (amb, diff, spec) = (l.s_amb[c], l.s_diff[c], l.s_spec[c]);
            let tint = self.tint.map(|t| load(&t[c], at));
            for j in 0..CHUNK {
                let k = at + j;
                match tint {
                    Some(t) => {
                        s.amb[c][k] += spot[j] * amb * t[j];
                        s.diff[c][k] += fd[j] * diff * t[j];
                        s.spec[c][k] += fs[j] * spec * t[j];
                    }
                    None => {
                        s.amb[c][k] += spot[j] * amb;
                        s.diff[c][k] += fd[j] * diff;
                        s.spec[c][k] += fs[j] * spec;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{Light, LightKind};

    #[test]
    fn head_on_point_light_is_hand_computable() {
        // Light 2 units above the surface, kc=1, kl=0.5, kq=0.25: d = 1/(1+1+1) = 1/3.
        let l = Light {
            kind: LightKind::Point {
                position: Vec3::new(0.0, 2.0, 0.0),
            },
            s_amb: Vec3::splat(0.1),
            s_diff: Vec3::ONE,
            s_spec: Vec3::ONE,
            kc: 1.0,
            kl: 0.5,
            kq: 0.25,
            projector: None,
            shadow: None,
        }
        .prepare();
        let s = light_sums(
            &[l],
            Vec3::splat(0.2),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::new(0.0, 5.0, 0.0),
            Exponent::new(8.0),
        );
        assert!((s.amb.x - 0.3).abs() < 1e-6);
        assert!((s.diff.x - 1.0 / 3.0).abs() < 1e-6);
        assert!((s.spec.x - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn spot_cutoff_switches_the_light() {
        let l = Light {
            kind: LightKind::Spot {
                position: Vec3::new(0.0, 1.0, 0.0),
                direction: Vec3::NEG_Y,
                cutoff_deg: 30.0,
                exponent: 2.0,
            },
            ..Default::default()
        }
        .prepare();
        let eval = |x: f32| {
            light_sums(
                &[l],
                Vec3::ZERO,
                Vec3::new(x, 0.0, 0.0),
                Vec3::Y,
                Vec3::new(0.0, 10.0, 0.0),
                Exponent::new(1.0),
            )
            .diff
            .x
        };
        // 20° off-axis: inside; c = cos 20°, n·l = cos 20°, d = 1.
        let x_in = 20f32.to_radians().tan();
        let c = 20f32.to_radians().cos();
        assert!((eval(x_in) - c * c * c).abs() < 1e-5);
        // 40° off-axis: outside the 30° cone.
        assert_eq!(eval(40f32.to_radians().tan()), 0.0);
    }

    #[test]
    fn span_evaluation_matches_the_scalar_formula() {
        let lights = [
            Light {
                kind: LightKind::Point {
                    position: Vec3::new(4.0, 5.0, 4.0),
                },
                kl: 0.05,
                kq: 0.01,
                ..Default::default()
            }
            .prepare(),
            Light {
                kind: LightKind::Directional {
                    direction: Vec3::new(-0.5, 1.0, 0.3),
                },
                s_amb: Vec3::splat(0.05),
                ..Default::default()
            }
            .prepare(),
            Light {
                kind: LightKind::Spot {
                    position: Vec3::new(0.0, 6.0, 3.0),
                    direction: Vec3::new(0.0, -6.0, -2.5),
                    cutoff_deg: 20.0,
                    exponent: 16.0,
                },
                kq: 0.01,
                ..Default::default()
            }
            .prepare(),
        ];
        let eye = Vec3::new(0.0, 3.0, 9.0);
        let mut s = SpanLighting::default();
        let len = 37;
        for k in 0..len {
            let t = k as f32 / len as f32;
            let p = Vec3::new(-3.0 + 6.0 * t, 0.5 * t, 2.0 - 3.0 * t);
            let n = Vec3::new(0.3 - t, 1.0, t * t - 0.2);
            for c in 0..3 {
                s.p[c][k] = p[c];
                s.n[c][k] = n[c];
            }
        }
        let a_glob = Vec3::splat(0.15);
        let shi = Exponent::new(32.0);
        let inputs: Vec<(Vec3, Vec3)> = (0..len)
            .map(|k| {
                (
                    Vec3::new(s.p[0][k], s.p[1][k], s.p[2][k]),
                    Vec3::new(s.n[0][k], s.n[1][k], s.n[2][k]).normalize_or_zero(),
                )
            })
            .collect();
        let check = |s: &SpanLighting, shi: &dyn Fn(usize) -> Exponent| {
            for (k, &(p, n)) in inputs.iter().enumerate() {
                let want = light_sums(&lights, a_glob, p, n, eye, shi(k));
                for c in 0..3 {
                    assert!((s.amb[c][k] - want.amb[c]).abs() < 1e-6, "amb lane {k}");
                    assert!((s.diff[c][k] - want.diff[c]).abs() < 1e-5, "diff lane {k}");
                    assert!((s.spec[c][k] - want.spec[c]).abs() < 1e-5, "spec lane {k}");
                }
            }
        };
        light_sums_span(&lights, a_glob, eye, Some(shi), &mut s, len);
        check(&s, &|_| shi);
        // Each lane's own exponent (shininess maps), after a longer span
        // left other values in the lanes past `len`.
        light_sums_span(&lights, a_glob, eye, Some(shi), &mut s, SPAN);
        let lane_shi = |k: usize| 2.0 + 1.5 * k as f32;
        for k in 0..SPAN {
            s.shi[k] = lane_shi(k);
        }
        let mut again = s.clone();
        light_sums_span(&lights, a_glob, eye, None, &mut again, len);
        check(&again, &|k| Exponent::new(lane_shi(k)));
    }
}
