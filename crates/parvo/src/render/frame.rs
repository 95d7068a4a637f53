//! The per-frame record that the stages share: every set-up triangle's
//! planes (`1/w` and `attr/w`, see [`crate::raster::Plane`]), the light-sum
//! and tangent-frame planes, the material plans, the lights and the bins.
//! Written once by the setup, then read by all tiles.

use super::debug::DebugView;
use super::plan::MaterialPlan;
use super::shadow::ShadowMap;
use super::store::TriStore;
use crate::geometry::Mesh;
use crate::light::PreparedLight;
use crate::raster::{Bins, Plane, Rect};
use crate::scene::Scene;
use glam::{DVec2, Vec3, Vec4};

/// Attribute slots of the interpolation planes.
pub(super) const A_U: usize = 0;
pub(super) const A_V: usize = 1;
pub(super) const A_P: usize = 2;
pub(super) const A_N: usize = 5;
pub(super) const N_ATTR: usize = 8;

/// The light sums ([`crate::LightSums`]: ambient, diffuse and specular
/// coefficients) per vertex (Gouraud) or per face (flat), in
/// the tile's light-sum planes (not made for Phong shading).
pub(super) const L_AMB: usize = 0;
pub(super) const L_DIFF: usize = 3;
pub(super) const L_SPEC: usize = 6;
pub(super) const N_LIT: usize = 9;

/// Tangent-frame slots, for triangles whose material perturbs normals:
/// Blinn's `dP/du`, `dP/dv` (bump) and the MikkTSpace `t`, `b` (normal maps).
pub(super) const F_PU: usize = 0;
pub(super) const F_PV: usize = 3;
pub(super) const F_T: usize = 6;
pub(super) const F_B: usize = 9;
pub(super) const N_FRAME: usize = 12;
pub(super) const NO_FRAME: u32 = u32::MAX;

/// Per-corner tangent frames of one object (only what its material needs).
pub(super) struct ObjectFrames {
    pub(super) bump: Option<Vec<[[Vec3; 2]; 3]>>,
    pub(super) mikk: Option<Vec<[Vec4; 3]>>,
}

/// One set-up scene triangle's shading planes (made per tile,
/// [`super::planes`]): the planes of `1/w` and `attr/w` for every
/// attribute slot.
#[derive(Clone, Copy, Debug)]
pub(super) struct TriSetup {
    /// Index into the tile's tangent frames, or [`NO_FRAME`].
    pub(super) frame: u32,
    pub(super) q: Plane,
    pub(super) attr: [Plane; N_ATTR],
    /// The even integers taken out of the uv planes `attr[A_U]`,
    /// `attr[A_V]` (see [`super::interp`]).
    pub(super) uv_base: DVec2,
}

/// Everything the tiles share.
pub(super) struct Frame<'a> {
    pub(super) scene: &'a Scene,
    pub(super) width: u32,
    pub(super) height: u32,
    /// The pixels to output (the whole frame unless cropped): the tiles
    /// that meet it are rendered whole, and its part of them written.
    pub(super) crop: Rect,
    pub(super) spp: u32,
    pub(super) offsets: Vec<[i64; 2]>,
    pub(super) footprint: f32,
    pub(super) plans: Vec<MaterialPlan>,
    pub(super) lights: Vec<PreparedLight>,
    pub(super) eye: Vec3,
    pub(super) a_glob: Vec3,
    /// Whether the lit colour `i_tot` is clamped to [0, 1] per sample
    /// (see [`super::RenderOptions::unclamped_light`]).
    pub(super) clamp_light: bool,
    pub(super) debug: DebugView,
    /// Per object, its displaced mesh if its material displaces.
    pub(super) displaced: Vec<Option<Mesh>>,
    /// Per object, the tangent frames its material needs.
    pub(super) obj_frames: Vec<ObjectFrames>,
    /// The set-up triangles (by id): where each came from, its material,
    /// its pieces and depth plane.
    pub(super) store: TriStore,
    /// Opaque triangles' pieces, rasterized into the depth buffer.
    pub(super) bins: Bins,
    /// Transparent and cut-out triangles' pieces, rasterized into fragment
    /// lists.
    pub(super) bins_t: Bins,
    /// Fragments per sample of one A-buffer pass (at least 1).
    pub(super) max_fragments: usize,
    /// Per light, its shadow maps (`None`: no shadows).
    pub(super) shadows: Vec<Option<ShadowMap>>,
}

impl Frame<'_> {
    /// The mesh object `o` is drawn with (displaced, if it is).
    #[inline]
    pub(super) fn mesh(&self, o: usize) -> &Mesh {
        self.displaced[o]
            .as_ref()
            .unwrap_or(&self.scene.objects[o].mesh)
    }
}

/// A 3-vector attribute of planes `planes[i..i + 3]` at (x, y), times `w`.
#[inline(always)]
pub(super) fn plane_vec(planes: &[Plane], i: usize, x: f64, y: f64, w: f32) -> Vec3 {
    Vec3::new(
        planes[i].at(x, y) as f32,
        planes[i + 1].at(x, y) as f32,
        planes[i + 2].at(x, y) as f32,
    ) * w
}
