//! Procedural textures, 2D (uv) and solid (3D), each band-limited by the
//! lookup's footprint. `docs/procedural.md` states every filtering rule.
//!
//! Every pattern first maps the lookup into its own coordinates,
//! `x = scale * p + offset` (with `p = (u, v, 0)` in [`Space::Uv`] and
//! `p = ctx.p` in [`Space::Solid`]); the footprint's edges `dpdx`, `dpdy` are
//! scaled alike. A zero footprint is an exact point sample.

use crate::error::{Error, Result};
use crate::noise::{self, Basis, Fractal, FractalNoise};
use crate::texture::TextureEvalContext;
use glam::{Vec2, Vec3, Vec4};
use std::f32::consts::{PI, TAU};

/// Which coordinates of the [`TextureEvalContext`] a pattern reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    /// `(u, v, 0)` from `ctx.uv`, footprint from its derivatives.
    #[default]
    Uv,
    /// `ctx.p` (already in texture space), footprint `ctx.dpdx`, `ctx.dpdy`.
    Solid,
}

fn solid() -> Space {
    Space::Solid
}

/// A procedural texture: a closed set of patterns, each a value with its
/// parameters (all optional, see each struct's defaults). Deserialises from
/// `{ kind = "checker", scale = 4 }` and the like; call
/// [`Procedural::validate`] after deserialising.
///
/// ```
/// use parvo::{glam::Vec4, Procedural, TexCoord2D, TextureEvalContext};
///
/// let tex = Procedural::from_settings("checker", &[("scale", "2")]).unwrap();
/// // A point sample inside the first square: the even colour.
/// let ctx = TextureEvalContext { uv: TexCoord2D::point(0.25, 0.25), ..Default::default() };
/// assert_eq!(tex.eval(&ctx), Vec4::new(0.8, 0.8, 0.8, 1.0));
/// // A footprint straddling the edge at u = 0.5, half on each colour.
/// let ctx = TextureEvalContext {
///     uv: TexCoord2D { u: 0.5, v: 0.25, dudx: 0.2, dvdy: 0.1, ..Default::default() },
///     ..Default::default()
/// };
/// assert!((tex.eval(&ctx).x - 0.5).abs() < 1e-6);
/// ```
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Procedural {
    /// Two-colour checkerboard, box-filtered in closed form.
    Checker(Checker),
    /// Parallel stripes, box-filtered in closed form.
    Stripes(Stripes),
    /// A grid of round dots, edge-antialiased, fading to their coverage.
    Dots(Dots),
    /// fBm, turbulence or ridged multifractal noise through a colour ramp.
    Noise(Noise),
    /// Worley cellular noise through a colour ramp.
    Cellular(Cellular),
    /// The lecture's wood procedure, exactly as written (rings of 80 units).
    LectureWood(LectureWood),
    /// Natural wood: noise-perturbed rings through a light-to-dark ramp.
    Wood(Wood),
    /// Marble: a colour ramp over `sin(2 pi frequency x + amplitude turbulence(p))`.
    Marble(Marble),
}

// Colour ramps

/// One stop of a [`Ramp`]: the colour at position `at`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stop {
    /// Position along the ramp.
    pub at: f32,
    /// Linear RGB.
    pub color: [f32; 3],
}

/// A colour ramp: stops with non-decreasing positions, linear interpolation
/// in linear RGB between them, the end colours beyond the ends.
/// Deserialises from `[{ at = 0.0, color = [1, 1, 1] }, ...]`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(transparent)]
pub struct Ramp(pub Vec<Stop>);

impl Ramp {
    /// A two-stop ramp from `a` at 0 to `b` at 1.
    pub fn two(a: [f32; 3], b: [f32; 3]) -> Ramp {
        Ramp(vec![Stop { at: 0.0, color: a }, Stop { at: 1.0, color: b }])
    }

    fn validate(&self, kind: &str, field: &str) -> Result<()> {
        if self.0.is_empty() {
            return Err(Error::Parameter(format!(
                "procedural `{kind}`: `{field}` needs at least one stop"
            )));
        }
        for (i, s) in self.0.iter().enumerate() {
            check_finite(kind, &format!("{field}[{i}].at"), &[s.at])?;
            check_finite(kind, &format!("{field}[{i}].color"), &s.color)?;
            if i > 0 && s.at < self.0[i - 1].at {
                return Err(Error::Parameter(format!(
                    "procedural `{kind}`: `{field}` stop positions must not decrease ({} after {})",
                    s.at,
                    self.0[i - 1].at
                )));
            }
        }
        Ok(())
    }

    /// The colour at `t`.
    pub fn eval(&self, t: f32) -> Vec3 {
        Stops(&self.0).eval(t)
    }

    fn sine_mean(&self) -> Vec3 {
        Stops(&self.0).sine_mean()
    }
}

/// A borrowed ramp (so fixed default ramps need no allocation).
#[derive(Clone, Copy)]
struct Stops<'a>(&'a [Stop]);

impl Stops<'_> {
    fn eval(&self, t: f32) -> Vec3 {
        let s = self.0;
        let Some(first) = s.first() else {
            return Vec3::ZERO;
        };
        if t.is_nan() || t <= first.at {
            return Vec3::from(first.color);
        }
        for w in s.windows(2) {
            if t < w[1].at {
                let f = (t - w[0].at) / (w[1].at - w[0].at);
                return Vec3::from(w[0].color).lerp(Vec3::from(w[1].color), f);
            }
        }
        Vec3::from(s[s.len() - 1].color)
    }

    /// `integral_0^t ramp(s) ds` for `t` in [0, 1] (exact: piecewise quadratic).
    fn integral(&self, t: f32) -> Vec3 {
        let s = self.0;
        let Some(first) = s.first() else {
            return Vec3::ZERO;
        };
        let last = &s[s.len() - 1];
        // Constant before the first stop and after the last.
        let mut acc = Vec3::from(first.color) * (t.min(first.at) - 0.0).max(0.0);
        for w in s.windows(2) {
            let (a, b) = (w[0].at.max(0.0), w[1].at.min(t));
            if b > a && w[1].at > w[0].at {
                let ca = self.eval(a);
                let cb = self.eval(b);
                acc += (ca + cb) * (0.5 * (b - a));
            }
        }
        acc + Vec3::from(last.color) * (t - last.at.max(0.0)).max(0.0)
    }

    /// The ramp over [0, 1) repeated with period 1, box-filtered over
    /// `[x - w/2, x + w/2]`; `w = 0` is `ramp(frac(x))`.
    fn periodic_box(&self, x: f32, w: f32) -> Vec3 {
        if w >= HUGE_FOOTPRINT {
            return self.integral(1.0);
        }
        let Some((x0, x1)) = interval(x, w) else {
            return self.eval(x - x.floor());
        };
        let (n0, n1) = (x0.floor(), x1.floor());
        let whole = self.integral(1.0);
        ((n1 - n0) * whole + self.integral(x1 - n1) - self.integral(x0 - n0)) / (x1 - x0)
    }

    /// Mean colour of `ramp(0.5 + 0.5 sin(phi))` over a period of `phi`
    /// (midpoint rule, 32 points).
    fn sine_mean(&self) -> Vec3 {
        let mut acc = Vec3::ZERO;
        for i in 0..32 {
            let phi = (i as f32 + 0.5) * (TAU / 32.0);
            acc += self.eval(0.5 + 0.5 * phi.sin());
        }
        acc / 32.0
    }
}

// Footprints

/// A point with its footprint edges in the pattern's own coordinates.
#[derive(Clone, Copy, Debug)]
struct Footprint {
    p: Vec3,
    dpdx: Vec3,
    dpdy: Vec3,
    space: Space,
}

impl Footprint {
    fn new(ctx: &TextureEvalContext, space: Space, scale: f32, offset: [f32; 3]) -> Footprint {
        let (p, dpdx, dpdy) = match space {
            Space::Uv => (
                Vec3::new(ctx.uv.u, ctx.uv.v, 0.0),
                Vec3::new(ctx.uv.dudx, ctx.uv.dvdx, 0.0),
                Vec3::new(ctx.uv.dudy, ctx.uv.dvdy, 0.0),
            ),
            Space::Solid => (ctx.p, ctx.dpdx, ctx.dpdy),
        };
        Footprint {
            p: p * scale + Vec3::from(offset),
            dpdx: dpdx * scale,
            dpdy: dpdy * scale,
            space,
        }
    }

    /// Side lengths of the footprint parallelogram's axis-aligned bounding box.
    fn box_width(&self) -> Vec3 {
        self.dpdx.abs() + self.dpdy.abs()
    }

    /// The footprint width `w = max(|dpdx|, |dpdy|)`.
    fn width(&self) -> f32 {
        self.dpdx.length().max(self.dpdy.length())
    }

    /// The extent of a function with gradient `g` over the footprint:
    /// `|g . dpdx| + |g . dpdy|`.
    fn extent(&self, g: Vec3) -> f32 {
        g.dot(self.dpdx).abs() + g.dot(self.dpdy).abs()
    }

    /// The changes `(a, b)`, `a >= b >= 0`, of a function with gradient `g`
    /// along the two footprint edges.
    fn edge_changes(&self, g: Vec3) -> (f32, f32) {
        let (a, b) = (g.dot(self.dpdx).abs(), g.dot(self.dpdy).abs());
        if a >= b {
            (a, b)
        } else {
            (b, a)
        }
    }
}

/// Filters a 1D pattern over a parallelogram footprint along which its
/// argument is linear, changing by `a` along one edge and `b` along the other
/// (`a >= b`). The exact filter is the trapezoid `box(a) * box(b)`; `f(x, a)`
/// is the pattern box-filtered over width `a`, and the second box is
/// integrated by the four-point midpoint rule at `x + b (k + 1/2) / 4 - b / 2`.
fn parallelogram_filter<T, F>(x: f32, a: f32, b: f32, f: F) -> T
where
    T: std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
    F: Fn(f32, f32) -> T,
{
    if b > 1e-6 {
        (f(x - 0.375 * b, a) + f(x - 0.125 * b, a) + f(x + 0.125 * b, a) + f(x + 0.375 * b, a))
            * 0.25
    } else {
        f(x, a)
    }
}

/// A band-limited fractal at `q = fp.p * freq` (2D in uv space, 3D in solid
/// space, `period` > 0 tiles the 2D lattice); value and gradient with
/// respect to the pattern coordinates `x`.
fn fractal_at(
    fr: &FractalNoise,
    fp: &Footprint,
    freq: f32,
    stretch: Vec3,
    period: u32,
) -> (f32, Vec3) {
    let q = fp.p * stretch * freq;
    let w = (fp.dpdx * stretch)
        .length()
        .max((fp.dpdy * stretch).length())
        * freq;
    match fp.space {
        Space::Uv => {
            let (n, g) = fr.eval2_d(Vec2::new(q.x, q.y), w, period);
            (n, g.extend(0.0) * stretch * freq)
        }
        Space::Solid => {
            let (n, g) = fr.eval3_d(q, w);
            (n, g * stretch * freq)
        }
    }
}

/// Footprints at least this many periods wide are the pattern's mean (also
/// keeps infinite footprints finite).
const HUGE_FOOTPRINT: f32 = 1e6;

fn opaque(c: Vec3) -> Vec4 {
    c.extend(1.0)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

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
fn filtered_square_wave(x: f32, w: f32) -> f32 {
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

/// The interval `[x - w/2, x + w/2]`, or `None` for a point sample (a
/// footprint below 1e-6 or below the precision of `x`).
fn interval(x: f32, w: f32) -> Option<(f32, f32)> {
    let (x0, x1) = (x - 0.5 * w, x + 0.5 * w);
    (w > 1e-6 && x1 > x0).then_some((x0, x1))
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
fn filtered_pulse2(x: f32, d: f32, a: f32, b: f32) -> f32 {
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

fn check_finite(kind: &str, name: &str, v: &[f32]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` must be finite, got {v:?}"
        )))
    }
}

fn check_range(kind: &str, name: &str, v: f32, lo: f32, hi: f32) -> Result<()> {
    check_finite(kind, name, &[v])?;
    if v < lo || v > hi {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` = {v} is outside [{lo}, {hi}]"
        )));
    }
    Ok(())
}

fn check_positive(kind: &str, name: &str, v: f32) -> Result<()> {
    check_finite(kind, name, &[v])?;
    if v <= 0.0 {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` = {v} must be positive"
        )));
    }
    Ok(())
}

/// The fractal parameters shared by the noise-driven kinds.
fn check_fractal(kind: &str, octaves: u32, lacunarity: f32, gain: f32) -> Result<()> {
    if !(1..=noise::MAX_OCTAVES).contains(&octaves) {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `octaves` = {octaves} is outside [1, {}]",
            noise::MAX_OCTAVES
        )));
    }
    check_range(kind, "lacunarity", lacunarity, 1.0001, 16.0)?;
    check_range(kind, "gain", gain, 0.0, 1.0)
}

/// Rounds a tile count to an integer >= 1 (for tileable patterns).
fn tile_count(x: f32) -> f32 {
    x.round().max(1.0)
}

// Checker

/// Two-colour checkerboard: `color_a` where `floor(x) + floor(y) (+ floor(z))`
/// is even, `color_b` where it is odd.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Checker {
    /// Coordinates read (default `uv`; `solid` checks in 3D).
    pub space: Space,
    /// Squares per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Colour of the even squares, linear RGB (default 0.8 grey).
    pub color_a: [f32; 3],
    /// Colour of the odd squares, linear RGB (default 0.2 grey).
    pub color_b: [f32; 3],
}

impl Default for Checker {
    fn default() -> Self {
        Checker {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            color_a: [0.8; 3],
            color_b: [0.2; 3],
        }
    }
}

impl Checker {
    fn validate(&self) -> Result<()> {
        check_finite("checker", "scale", &[self.scale])?;
        check_finite("checker", "offset", &self.offset)?;
        check_finite("checker", "color_a", &self.color_a)?;
        check_finite("checker", "color_b", &self.color_b)
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        // Box-filter the product of square waves s(x) s(y) (s(z)): the average of
        // a separable function over a box is the product of the 1D averages.
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let w = fp.box_width();
        let mut s = filtered_square_wave(fp.p.x, w.x) * filtered_square_wave(fp.p.y, w.y);
        if self.space == Space::Solid {
            s *= filtered_square_wave(fp.p.z, w.z);
        }
        let a = Vec3::from(self.color_a);
        let b = Vec3::from(self.color_b);
        opaque(b.lerp(a, 0.5 + 0.5 * s))
    }
}

// Stripes

/// Parallel stripes: `color_a` where `frac(s) < width`, `color_b` elsewhere,
/// with `s = x cos(angle) + y sin(angle)`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stripes {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Stripe periods per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Direction across the stripes, degrees from the x (u) axis (default 0:
    /// stripes parallel to v).
    pub angle: f32,
    /// Fraction of each period in `color_a`, in [0, 1] (default 0.5).
    pub width: f32,
    /// Stripe colour, linear RGB (default 0.8 grey).
    pub color_a: [f32; 3],
    /// Gap colour, linear RGB (default 0.2 grey).
    pub color_b: [f32; 3],
}

impl Default for Stripes {
    fn default() -> Self {
        Stripes {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            angle: 0.0,
            width: 0.5,
            color_a: [0.8; 3],
            color_b: [0.2; 3],
        }
    }
}

impl Stripes {
    fn validate(&self) -> Result<()> {
        check_finite("stripes", "scale", &[self.scale])?;
        check_finite("stripes", "offset", &self.offset)?;
        check_finite("stripes", "angle", &[self.angle])?;
        check_range("stripes", "width", self.width, 0.0, 1.0)?;
        check_finite("stripes", "color_a", &self.color_a)?;
        check_finite("stripes", "color_b", &self.color_b)
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (sin, cos) = self.angle.to_radians().sin_cos();
        let g = Vec3::new(cos, sin, 0.0);
        let s = g.dot(fp.p);
        let (a, b) = fp.edge_changes(g);
        let c = filtered_pulse2(s, self.width, a, b);
        opaque(Vec3::from(self.color_b).lerp(Vec3::from(self.color_a), c))
    }
}

// Dots

/// A dot of `radius` (in cells) centred in every unit cell (a ball in every
/// unit cube in solid space).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dots {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Cells per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Dot radius in cell units, in [0, 0.5] (default 0.3).
    pub radius: f32,
    /// Dot colour, linear RGB (default 0.8 grey).
    pub color: [f32; 3],
    /// Background colour, linear RGB (default 0.2 grey).
    pub background: [f32; 3],
}

impl Default for Dots {
    fn default() -> Self {
        Dots {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            radius: 0.3,
            color: [0.8; 3],
            background: [0.2; 3],
        }
    }
}

impl Dots {
    fn validate(&self) -> Result<()> {
        check_finite("dots", "scale", &[self.scale])?;
        check_finite("dots", "offset", &self.offset)?;
        check_range("dots", "radius", self.radius, 0.0, 0.5)?;
        check_finite("dots", "color", &self.color)?;
        check_finite("dots", "background", &self.background)
    }

    /// Area (volume) fraction of a cell inside the dot.
    fn coverage_mean(&self) -> f32 {
        match self.space {
            Space::Uv => PI * self.radius * self.radius,
            Space::Solid => 4.0 / 3.0 * PI * self.radius.powi(3),
        }
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let mut local = fp.p - fp.p.floor() - Vec3::splat(0.5);
        if self.space == Space::Uv {
            local.z = 0.0;
        }
        let d = local.length() - self.radius;
        let w = fp.width();
        // Edge: linear coverage ramp over one footprint width; then fade to
        // the mean coverage as cells shrink to a pixel.
        let edge = if w > 1e-6 {
            (0.5 - d / w).clamp(0.0, 1.0)
        } else if d < 0.0 {
            1.0
        } else {
            0.0
        };
        let c = edge + (self.coverage_mean() - edge) * smoothstep(0.25, 1.0, w);
        opaque(Vec3::from(self.background).lerp(Vec3::from(self.color), c))
    }
}

// Noise

fn default_gray_ramp() -> Ramp {
    Ramp::two([0.0; 3], [1.0; 3])
}

/// A fractal noise through a colour ramp. The ramp is read at `0.5 + 0.5 v`
/// for fBm (`v` in [-1, 1]) and at `v` for turbulence and ridged (in [0, 1]).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Noise {
    /// Coordinates read (default `uv`: 2D noise; `solid`: 3D noise).
    pub space: Space,
    /// Base-octave lattice cells per texture unit (default 4).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `fbm` (default), `turbulence` or `ridged`.
    pub fractal: Fractal,
    /// `perlin` (default) or `value`.
    pub basis: Basis,
    /// Octaves, 1 to 32 (default 6).
    pub octaves: u32,
    /// Frequency ratio between octaves, > 1 (default 2).
    pub lacunarity: f32,
    /// Amplitude ratio between octaves in [0, 1], `lacunarity^-H` (default 0.5).
    pub gain: f32,
    /// Ridged: ridge offset (default 1).
    pub ridge_offset: f32,
    /// Ridged: gate gain (default 2).
    pub ridge_gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale` to an integer >= 1).
    pub tileable: bool,
    /// Colour ramp (default black at 0 to white at 1).
    pub ramp: Ramp,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            space: Space::Uv,
            scale: 4.0,
            offset: [0.0; 3],
            fractal: Fractal::Fbm,
            basis: Basis::Perlin,
            octaves: 6,
            lacunarity: 2.0,
            gain: 0.5,
            ridge_offset: 1.0,
            ridge_gain: 2.0,
            seed: 0,
            tileable: false,
            ramp: default_gray_ramp(),
        }
    }
}

impl Noise {
    fn validate(&self) -> Result<()> {
        check_positive("noise", "scale", self.scale)?;
        check_finite("noise", "offset", &self.offset)?;
        check_fractal("noise", self.octaves, self.lacunarity, self.gain)?;
        check_range("noise", "ridge_offset", self.ridge_offset, 0.01, 4.0)?;
        check_range("noise", "ridge_gain", self.ridge_gain, 0.0, 16.0)?;
        self.ramp.validate("noise", "ramp")
    }

    fn fractal(&self) -> FractalNoise {
        FractalNoise {
            fractal: self.fractal,
            basis: self.basis,
            octaves: self.octaves,
            lacunarity: self.lacunarity,
            gain: self.gain,
            ridge_offset: self.ridge_offset,
            ridge_gain: self.ridge_gain,
            seed: self.seed,
        }
    }

    /// The band-limited fractal value at `ctx`.
    pub fn value(&self, ctx: &TextureEvalContext) -> f32 {
        let tiled = self.tileable && self.space == Space::Uv;
        let scale = if tiled {
            tile_count(self.scale)
        } else {
            self.scale
        };
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        let period = if tiled { scale as u32 } else { 0 };
        fractal_at(&self.fractal(), &fp, 1.0, Vec3::ONE, period).0
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let v = self.value(ctx);
        let t = match self.fractal {
            Fractal::Fbm => 0.5 + 0.5 * v,
            Fractal::Turbulence | Fractal::Ridged => v,
        };
        opaque(self.ramp.eval(t))
    }
}

// Cellular

/// Which cellular distance a [`Cellular`] texture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellFeature {
    /// Distance to the nearest feature point.
    #[default]
    F1,
    /// Distance to the second-nearest feature point.
    F2,
    /// `F2 - F1`: cell borders.
    F2MinusF1,
}

/// Worley cellular noise (one feature point per cell) through a colour ramp.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cellular {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Cells per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `f1` (default), `f2` or `f2_minus_f1`.
    pub feature: CellFeature,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale` to an integer >= 1).
    pub tileable: bool,
    /// Colour ramp over the distance (default white at 0 to black at 1).
    pub ramp: Ramp,
}

impl Default for Cellular {
    fn default() -> Self {
        Cellular {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            feature: CellFeature::F1,
            seed: 0,
            tileable: false,
            ramp: Ramp::two([1.0; 3], [0.0; 3]),
        }
    }
}

impl Cellular {
    fn validate(&self) -> Result<()> {
        check_positive("cellular", "scale", self.scale)?;
        check_finite("cellular", "offset", &self.offset)?;
        self.ramp.validate("cellular", "ramp")
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let tiled = self.tileable && self.space == Space::Uv;
        let scale = if tiled {
            tile_count(self.scale)
        } else {
            self.scale
        };
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        let ((f1, f2), (m1, m2)) = match self.space {
            Space::Uv => {
                let period = if tiled { scale as u32 } else { 0 };
                (
                    noise::worley2(fp.p.truncate(), period, self.seed),
                    (noise::WORLEY2_F1_MEAN, noise::WORLEY2_F2_MEAN),
                )
            }
            Space::Solid => (
                noise::worley3(fp.p, self.seed),
                (noise::WORLEY3_F1_MEAN, noise::WORLEY3_F2_MEAN),
            ),
        };
        let (v, mean) = match self.feature {
            CellFeature::F1 => (f1, m1),
            CellFeature::F2 => (f2, m2),
            CellFeature::F2MinusF1 => (f2 - f1, m2 - m1),
        };
        // Cells smaller than the footprint fade to the ramp at the mean distance.
        let v = v + (mean - v) * smoothstep(0.25, 1.0, fp.width());
        opaque(self.ramp.eval(v))
    }
}

// Wood

const WOOD_LIGHT: [f32; 3] = [0.73, 0.48, 0.24];
const WOOD_DARK: [f32; 3] = [0.26, 0.10, 0.024];

/// The lecture's wood procedure, literally:
///
/// ```text
/// radius := sqrt(x*x + y*y)
/// grain  := round(radius) mod 80
/// if grain < 40 then light else dark
/// ```
///
/// with `(x, y, _) = scale * p + offset` in texture space (solid space: the
/// rings are cylinders around the z axis; uv space: circles around uv (0, 0)).
/// With `scale = 1` the rings are 80 texture units apart (light for radius in
/// `[80k - 0.5, 80k + 39.5)`), as in the lecture, where x, y are in pixel-like
/// units: use e.g. `scale = 400` to see several rings over uv [0, 1].
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LectureWood {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `(r_light, g_light, b_light)`, linear RGB.
    pub light: [f32; 3],
    /// `(r_dark, g_dark, b_dark)`, linear RGB.
    pub dark: [f32; 3],
}

impl Default for LectureWood {
    fn default() -> Self {
        LectureWood {
            space: solid(),
            scale: 1.0,
            offset: [0.0; 3],
            light: WOOD_LIGHT,
            dark: WOOD_DARK,
        }
    }
}

impl LectureWood {
    fn validate(&self) -> Result<()> {
        check_finite("lecture_wood", "scale", &[self.scale])?;
        check_finite("lecture_wood", "offset", &self.offset)?;
        check_finite("lecture_wood", "light", &self.light)?;
        check_finite("lecture_wood", "dark", &self.dark)
    }

    /// The fraction of the footprint that is light (exactly 1 or 0 for a point).
    fn light_fraction(&self, ctx: &TextureEvalContext) -> f32 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (x, y) = (fp.p.x, fp.p.y);
        let radius = (x * x + y * y).sqrt();
        // Radial changes of the footprint edges, grad r . dpdx and grad r . dpdy.
        let (a, b) = if radius > 0.0 {
            fp.edge_changes(Vec3::new(x / radius, y / radius, 0.0))
        } else {
            (fp.dpdx.truncate().length(), fp.dpdy.truncate().length())
        };
        if a > 1e-6 {
            // light <=> frac((radius + 0.5) / 80) < 1/2: a pulse train in radius.
            filtered_pulse2((radius + 0.5) / 80.0, 0.5, a / 80.0, b / 80.0)
        } else {
            // The procedure as written (Pascal's round: half away from zero).
            let grain = (radius.round() as i64).rem_euclid(80);
            if grain < 40 {
                1.0
            } else {
                0.0
            }
        }
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let l = self.light_fraction(ctx);
        opaque(Vec3::from(self.dark).lerp(Vec3::from(self.light), l))
    }
}

/// Natural wood: growth rings around the z axis (solid space; around uv (0, 0)
/// in uv space), perturbed by turbulence,
/// `R = ring_frequency (sqrt(x^2 + y^2) + turbulence T(noise_scale (x, y, z / stretch)))`,
/// coloured by the ring profile `ramp(frac(R))`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Wood {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Rings per unit of radius (default 8).
    pub ring_frequency: f32,
    /// Amplitude of the radius perturbation, in radius units (default 0.06).
    pub turbulence: f32,
    /// Frequency of the perturbing turbulence (default 3).
    pub noise_scale: f32,
    /// Elongation of the noise along the trunk axis z (default 4).
    pub stretch: f32,
    /// Turbulence octaves, 1 to 32 (default 4).
    pub octaves: u32,
    /// Turbulence amplitude ratio between octaves (default 0.5).
    pub gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Earlywood (start of a ring), linear RGB.
    pub light: [f32; 3],
    /// Latewood (end of a ring), linear RGB.
    pub dark: [f32; 3],
    /// Optional ring profile over [0, 1) replacing the light-to-dark default
    /// (light at 0, 35 % towards dark at 0.7, dark at 0.95 and 1).
    pub ramp: Option<Ramp>,
}

impl Default for Wood {
    fn default() -> Self {
        Wood {
            space: solid(),
            scale: 1.0,
            offset: [0.0; 3],
            ring_frequency: 8.0,
            turbulence: 0.06,
            noise_scale: 3.0,
            stretch: 4.0,
            octaves: 4,
            gain: 0.5,
            seed: 0,
            light: WOOD_LIGHT,
            dark: WOOD_DARK,
            ramp: None,
        }
    }
}

impl Wood {
    fn validate(&self) -> Result<()> {
        check_finite("wood", "scale", &[self.scale])?;
        check_finite("wood", "offset", &self.offset)?;
        check_finite("wood", "ring_frequency", &[self.ring_frequency])?;
        check_finite("wood", "turbulence", &[self.turbulence])?;
        check_positive("wood", "noise_scale", self.noise_scale)?;
        check_positive("wood", "stretch", self.stretch)?;
        check_fractal("wood", self.octaves, 2.0, self.gain)?;
        check_finite("wood", "light", &self.light)?;
        check_finite("wood", "dark", &self.dark)?;
        if let Some(r) = &self.ramp {
            r.validate("wood", "ramp")?;
        }
        Ok(())
    }

    /// The ring profile: `ramp`, or the default built from `light` and `dark`.
    pub fn profile(&self) -> Ramp {
        match &self.ramp {
            Some(r) => r.clone(),
            None => Ramp(self.default_profile().to_vec()),
        }
    }

    fn default_profile(&self) -> [Stop; 4] {
        let (l, d) = (Vec3::from(self.light), Vec3::from(self.dark));
        [
            Stop {
                at: 0.0,
                color: self.light,
            },
            Stop {
                at: 0.7,
                color: l.lerp(d, 0.35).into(),
            },
            Stop {
                at: 0.95,
                color: self.dark,
            },
            Stop {
                at: 1.0,
                color: self.dark,
            },
        ]
    }

    /// The ring coordinate `R` and its gradient with respect to the pattern coordinates.
    fn rings(&self, fp: &Footprint) -> (f32, Vec3) {
        let (x, y) = (fp.p.x, fp.p.y);
        let r = (x * x + y * y).sqrt();
        let dr = if r > 0.0 {
            Vec3::new(x / r, y / r, 0.0)
        } else {
            Vec3::ZERO
        };
        let (t, dt) = if self.turbulence != 0.0 {
            let fr = FractalNoise {
                fractal: Fractal::Turbulence,
                octaves: self.octaves,
                gain: self.gain,
                seed: self.seed,
                ..Default::default()
            };
            let stretch = Vec3::new(1.0, 1.0, 1.0 / self.stretch);
            fractal_at(&fr, fp, self.noise_scale, stretch, 0)
        } else {
            (0.0, Vec3::ZERO)
        };
        (
            self.ring_frequency * (r + self.turbulence * t),
            self.ring_frequency * (dr + self.turbulence * dt),
        )
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (ring, grad) = self.rings(&fp);
        // Filter the periodic ring profile over the footprint's extent in R;
        // rings finer than the footprint average to the profile's mean colour.
        let (a, b) = fp.edge_changes(grad);
        let default;
        let profile = Stops(match &self.ramp {
            Some(r) => &r.0,
            None => {
                default = self.default_profile();
                &default
            }
        });
        opaque(parallelogram_filter(ring, a, b, |x, w| {
            profile.periodic_box(x, w)
        }))
    }
}

// Marble

/// Marble: `t = 0.5 + 0.5 sin(2 pi frequency x + amplitude T(noise_scale p))`
/// with `T` the turbulence, coloured by `ramp(t)`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Marble {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Vein periods per unit along x (default 2).
    pub frequency: f32,
    /// Phase perturbation by the turbulence, radians (default 6).
    pub amplitude: f32,
    /// Frequency of the turbulence (default 2).
    pub noise_scale: f32,
    /// Turbulence octaves, 1 to 32 (default 6).
    pub octaves: u32,
    /// Turbulence amplitude ratio between octaves (default 0.5).
    pub gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale`,
    /// `frequency` and `noise_scale` to integers >= 1).
    pub tileable: bool,
    /// Colour ramp over t in [0, 1] (default dark grey vein to white).
    pub ramp: Ramp,
}

impl Default for Marble {
    fn default() -> Self {
        Marble {
            space: solid(),
            scale: 1.0,
            offset: [0.0; 3],
            frequency: 2.0,
            amplitude: 6.0,
            noise_scale: 2.0,
            octaves: 6,
            gain: 0.5,
            seed: 0,
            tileable: false,
            ramp: Ramp(vec![
                Stop {
                    at: 0.0,
                    color: [0.05, 0.05, 0.06],
                },
                Stop {
                    at: 0.35,
                    color: [0.45, 0.45, 0.47],
                },
                Stop {
                    at: 0.7,
                    color: [0.85, 0.85, 0.83],
                },
                Stop {
                    at: 1.0,
                    color: [0.95, 0.95, 0.93],
                },
            ]),
        }
    }
}

/// Veins fade to the mean colour over this range of periods per footprint.
const VEIN_FADE: (f32, f32) = (0.25, 0.75);

impl Marble {
    fn validate(&self) -> Result<()> {
        check_finite("marble", "scale", &[self.scale])?;
        check_finite("marble", "offset", &self.offset)?;
        check_finite("marble", "frequency", &[self.frequency])?;
        check_finite("marble", "amplitude", &[self.amplitude])?;
        check_positive("marble", "noise_scale", self.noise_scale)?;
        check_fractal("marble", self.octaves, 2.0, self.gain)?;
        self.ramp.validate("marble", "ramp")
    }

    fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let tiled = self.tileable && self.space == Space::Uv;
        let (scale, frequency, noise_scale) = if tiled {
            (
                tile_count(self.scale),
                self.frequency.round(),
                tile_count(self.noise_scale),
            )
        } else {
            (self.scale, self.frequency, self.noise_scale)
        };
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        let fr = FractalNoise {
            fractal: Fractal::Turbulence,
            octaves: self.octaves,
            gain: self.gain,
            seed: self.seed,
            ..Default::default()
        };
        let period = if tiled {
            (scale * noise_scale) as u32
        } else {
            0
        };
        let (t, dt) = fractal_at(&fr, &fp, noise_scale, Vec3::ONE, period);
        let phase = TAU * frequency * fp.p.x + self.amplitude * t;
        let dphase = Vec3::new(TAU * frequency, 0.0, 0.0) + self.amplitude * dt;
        let c = self.ramp.eval(0.5 + 0.5 * phase.sin());
        // Vein periods per footprint; fade to the mean colour where they alias.
        let periods = fp.extent(dphase) / TAU;
        let fade = smoothstep(VEIN_FADE.0, VEIN_FADE.1, periods);
        if fade > 0.0 {
            opaque(c.lerp(self.ramp.sine_mean(), fade))
        } else {
            opaque(c)
        }
    }
}

impl Procedural {
    /// Checks that every parameter is in its domain (finite numbers, counts
    /// and ranges, ordered ramps); the error names the kind and the field.
    pub fn validate(&self) -> Result<()> {
        match self {
            Procedural::Checker(k) => k.validate(),
            Procedural::Stripes(k) => k.validate(),
            Procedural::Dots(k) => k.validate(),
            Procedural::Noise(k) => k.validate(),
            Procedural::Cellular(k) => k.validate(),
            Procedural::LectureWood(k) => k.validate(),
            Procedural::Wood(k) => k.validate(),
            Procedural::Marble(k) => k.validate(),
        }
    }

    /// Evaluates the texture at `ctx`, band-limited by its footprint (a zero
    /// footprint is an exact point sample). Linear RGBA, premultiplied alpha;
    /// every pattern is opaque (alpha 1).
    pub fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        match self {
            Procedural::Checker(k) => k.eval(ctx),
            Procedural::Stripes(k) => k.eval(ctx),
            Procedural::Dots(k) => k.eval(ctx),
            Procedural::Noise(k) => k.eval(ctx),
            Procedural::Cellular(k) => k.eval(ctx),
            Procedural::LectureWood(k) => k.eval(ctx),
            Procedural::Wood(k) => k.eval(ctx),
            Procedural::Marble(k) => k.eval(ctx),
        }
    }

    /// The kind's name as written in scene files (`"checker"`, `"wood"`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Procedural::Checker(_) => "checker",
            Procedural::Stripes(_) => "stripes",
            Procedural::Dots(_) => "dots",
            Procedural::Noise(_) => "noise",
            Procedural::Cellular(_) => "cellular",
            Procedural::LectureWood(_) => "lecture_wood",
            Procedural::Wood(_) => "wood",
            Procedural::Marble(_) => "marble",
        }
    }

    /// Every kind's name.
    pub const KINDS: [&'static str; 8] = [
        "checker",
        "stripes",
        "dots",
        "noise",
        "cellular",
        "lecture_wood",
        "wood",
        "marble",
    ];

    /// Whether the kind is a solid (3D) texture by its `space` setting.
    pub fn is_solid(&self) -> bool {
        let space = match self {
            Procedural::Checker(k) => k.space,
            Procedural::Stripes(k) => k.space,
            Procedural::Dots(k) => k.space,
            Procedural::Noise(k) => k.space,
            Procedural::Cellular(k) => k.space,
            Procedural::LectureWood(k) => k.space,
            Procedural::Wood(k) => k.space,
            Procedural::Marble(k) => k.space,
        };
        space == Space::Solid
    }

    /// Sets the seed of a random kind; `false` if the kind has none.
    pub fn set_seed(&mut self, seed: u32) -> bool {
        match self {
            Procedural::Noise(k) => k.seed = seed,
            Procedural::Cellular(k) => k.seed = seed,
            Procedural::Wood(k) => k.seed = seed,
            Procedural::Marble(k) => k.seed = seed,
            _ => return false,
        }
        true
    }

    /// Makes a noise kind tile over the uv unit square; `false` if the kind
    /// cannot tile (no noise, or solid space).
    pub fn set_tileable(&mut self) -> bool {
        match self {
            Procedural::Noise(k) if k.space == Space::Uv => k.tileable = true,
            Procedural::Cellular(k) if k.space == Space::Uv => k.tileable = true,
            Procedural::Marble(k) if k.space == Space::Uv => k.tileable = true,
            _ => return false,
        }
        true
    }
}

impl Procedural {
    /// Builds a kind from `key = value` settings, as the CLI's `--set` gives
    /// them: each value is parsed as a TOML value (numbers, booleans, arrays
    /// such as `[1, 0.5, 0]`, inline tables), or taken as a string if it is
    /// not one (so `fractal=ridged` works unquoted); dotted keys nest.
    /// Unknown kinds and unknown keys are errors that name them.
    pub fn from_settings(kind: &str, settings: &[(&str, &str)]) -> Result<Procedural> {
        if !Procedural::KINDS.contains(&kind) {
            return Err(Error::Parameter(format!(
                "unknown procedural kind `{kind}` (expected one of {})",
                Procedural::KINDS.join(", ")
            )));
        }
        let mut table = toml::Table::new();
        table.insert("kind".into(), toml::Value::String(kind.into()));
        for (key, value) in settings {
            let key = key.trim();
            if key.is_empty() || key == "kind" {
                return Err(Error::Parameter(format!(
                    "procedural `{kind}`: cannot set `{key}`"
                )));
            }
            let v = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
                Ok(mut t) => t
                    .remove("v")
                    .unwrap_or(toml::Value::String(value.to_string())),
                Err(_) => toml::Value::String(value.trim().to_string()),
            };
            let mut parts: Vec<&str> = key.split('.').collect();
            let last = parts.pop().unwrap_or(key);
            let mut t = &mut table;
            for part in parts {
                let entry = t
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                t = match entry {
                    toml::Value::Table(inner) => inner,
                    _ => {
                        return Err(Error::Parameter(format!(
                            "procedural `{kind}`: `{key}`: `{part}` is not a table"
                        )))
                    }
                };
            }
            t.insert(last.to_string(), v);
        }
        Procedural::from_table(table)
    }

    /// Deserialises from a TOML table (`kind = "..."` plus the parameters)
    /// and validates it.
    pub fn from_table(table: toml::Table) -> Result<Procedural> {
        let kind = table
            .get("kind")
            .and_then(|k| k.as_str())
            .unwrap_or("?")
            .to_string();
        let p: Procedural = serde::Deserialize::deserialize(toml::Value::Table(table)).map_err(
            |e: toml::de::Error| {
                Error::Parameter(format!("procedural `{kind}`: {}", e.message().trim()))
            },
        )?;
        p.validate()?;
        Ok(p)
    }
}
