//! The footprint a pattern is filtered over: the lookup mapped into the
//! pattern's own coordinates `x = scale * p + offset` with its edges, the
//! filters every pattern shares, and the tiling of the tileable kinds.

use crate::noise::{Fractal, FractalNoise};
use crate::texture::context::TextureEvalContext;
use glam::{Vec2, Vec3};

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

/// A point with its footprint edges in the pattern's own coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) struct Footprint {
    pub(super) p: Vec3,
    pub(super) dpdx: Vec3,
    pub(super) dpdy: Vec3,
    pub(super) space: Space,
}

impl Footprint {
    pub(super) fn new(
        ctx: &TextureEvalContext,
        space: Space,
        scale: f32,
        offset: [f32; 3],
    ) -> Footprint {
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
    pub(super) fn box_width(&self) -> Vec3 {
        self.dpdx.abs() + self.dpdy.abs()
    }

    /// The footprint width `w = max(|dpdx|, |dpdy|)`.
    pub(super) fn width(&self) -> f32 {
        self.dpdx.length().max(self.dpdy.length())
    }

    /// The extent of a function with gradient `g` over the footprint:
    /// `|g . dpdx| + |g . dpdy|`.
    pub(super) fn extent(&self, g: Vec3) -> f32 {
        g.dot(self.dpdx).abs() + g.dot(self.dpdy).abs()
    }

    /// The changes `(a, b)`, `a >= b >= 0`, of a function with gradient `g`
    /// along the two footprint edges.
    pub(super) fn edge_changes(&self, g: Vec3) -> (f32, f32) {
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
#[inline]
pub(super) fn parallelogram_filter<T, F>(x: f32, a: f32, b: f32, f: F) -> T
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
pub(super) fn fractal_at(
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

/// The turbulence the noise-perturbed kinds (wood, marble) sum: `octaves`
/// octaves of Perlin noise, lacunarity 2, amplitude ratio `gain`.
pub(super) fn turbulence(octaves: u32, gain: f32, seed: u32) -> FractalNoise {
    FractalNoise {
        fractal: Fractal::Turbulence,
        octaves,
        gain,
        seed,
        ..Default::default()
    }
}

/// Footprints at least this many periods wide are the pattern's mean (also
/// keeps infinite footprints finite).
pub(super) const HUGE_FOOTPRINT: f32 = 1e6;

pub(super) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The interval `[x - w/2, x + w/2]`, or `None` for a point sample (a
/// footprint below 1e-6 or below the precision of `x`).
pub(super) fn interval(x: f32, w: f32) -> Option<(f32, f32)> {
    let (x0, x1) = (x - 0.5 * w, x + 0.5 * w);
    (w > 1e-6 && x1 > x0).then_some((x0, x1))
}

// Tiling

/// Rounds a tile count to an integer >= 1 (for tileable patterns).
pub(super) fn tile_count(x: f32) -> f32 {
    x.round().max(1.0)
}

/// The scale and lattice period of a tileable kind: when `tileable` in uv
/// space, `scale` rounded to a whole number of tiles ([`tile_count`]), which
/// is also the period; otherwise `scale` and no period (0).
pub(super) fn tiling(tileable: bool, space: Space, scale: f32) -> (f32, u32) {
    if tileable && space == Space::Uv {
        let scale = tile_count(scale);
        (scale, scale as u32)
    } else {
        (scale, 0)
    }
}
