//! What a scene file may ask for ([`SceneLimits`]), checked before allocating.

use crate::io::LoadOptions;
use crate::output::RenderLimits;

/// Limits on what a scene file may ask for, checked before allocating.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneLimits {
    /// Image and frame limits.
    pub render: RenderLimits,
    /// Largest decoded texture, bytes.
    pub max_texture_bytes: u64,
    /// Largest tessellation (slices, stacks, sides) of a primitive.
    pub max_tessellation: u32,
    /// Largest generated pattern texture side.
    pub max_pattern_size: u32,
    /// Largest `tessellation.max_triangles` a material may ask for.
    pub max_displaced_triangles: usize,
    /// Largest scene file read, bytes (checked before reading).
    pub max_scene_bytes: u64,
}

impl Default for SceneLimits {
    fn default() -> Self {
        SceneLimits {
            render: RenderLimits::default(),
            max_texture_bytes: LoadOptions::DEFAULT_MAX_BYTES,
            max_tessellation: 4096,
            max_pattern_size: 8192,
            max_displaced_triangles: 64_000_000,
            max_scene_bytes: 64 << 20,
        }
    }
}
