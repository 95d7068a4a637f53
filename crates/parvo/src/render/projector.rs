//! Projector lights: the colour a spot light's slide casts on a world
//! point, looked up with the point's screen derivatives (or at the finest
//! level where none are known, per vertex).

use crate::light::PreparedProjector;
use crate::texture::{Texture, TextureEvalContext};
use glam::Vec3;

/// The colour a projector casts on world point `p` (black behind it and
/// outside its slide, with the default border wrap).
pub(super) fn projector_tint(
    textures: &[Texture],
    pr: &PreparedProjector,
    p: Vec3,
    dpdx: Vec3,
    dpdy: Vec3,
) -> Vec3 {
    match pr.coords(p, dpdx, dpdy) {
        None => Vec3::ZERO,
        Some(uv) => {
            let ctx = TextureEvalContext {
                p,
                dpdx,
                dpdy,
                n: Vec3::ZERO,
                uv,
            };
            textures[pr.texture]
                .eval(pr.sampler.as_ref(), &ctx)
                .truncate()
        }
    }
}
