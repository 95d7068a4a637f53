//! Procedural textures, 2D (uv) and solid (3D), each band-limited by the
//! lookup's footprint. `docs/procedural.md` states every filtering rule.
//!
//! Every pattern first maps the lookup into its own coordinates,
//! `x = scale * p + offset` (with `p = (u, v, 0)` in [`Space::Uv`] and
//! `p = ctx.p` in [`Space::Solid`]); the footprint's edges `dpdx`, `dpdy` are
//! scaled alike. A zero footprint is an exact point sample.
//!
//! One file per family: [`Checker`], [`Stripes`], [`Dots`] (closed-form box
//! filters of `waves`), [`Noise`], [`Cellular`], [`LectureWood`] and [`Wood`],
//! [`Marble`]; the colour [`Ramp`]; the shared `footprint` (mapping,
//! parallelogram filter, band-limited fractal, tiling) and `params` checks;
//! `settings` builds a kind from `key = value` pairs or a TOML table.

mod cellular;
mod checker;
mod dots;
mod footprint;
mod marble;
mod noise;
mod params;
mod ramp;
mod settings;
mod stripes;
mod waves;
mod wood;

pub use cellular::{CellFeature, Cellular};
pub use checker::Checker;
pub use dots::Dots;
pub use footprint::Space;
pub use marble::Marble;
pub use noise::Noise;
pub use ramp::{Ramp, Stop};
pub use stripes::Stripes;
pub use wood::{LectureWood, Wood};

use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::Vec4;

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
