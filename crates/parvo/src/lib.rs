//! parvo (*multum in parvo*): a fast, deterministic CPU renderer and texture
//! toolkit that implements the classic texture-mapping pipeline: mip-mapping,
//! footprint assembly, EWA, bump and displacement mapping, procedural
//! textures and the extended Blinn-Phong model.
//!
//! The library never prints and never exits; every failure is an [`Error`].
#![warn(missing_docs)]

mod assets;
mod batch;
mod camera;
mod color;
mod compare;
mod cpu;
mod error;
mod image;
mod io;
mod mipmap;
pub mod noise;
mod sampler;
mod sampling;
mod texture;
mod tiled;
// The renderer.
mod displace;
mod geometry;
mod light;
mod material;
mod math;
mod normalmap;
mod output;
pub mod raster;
mod render;
mod scene;
mod shading;
mod tangent;

pub use assets::{
    light_rig, orbit_cameras, Asset, AssetFormat, AssetOptions, AssetPart, Orbit, StageOptions,
    UpAxis,
};
pub use color::{
    heat_ramp, linear_to_srgb, linear_to_srgb8, srgb8_to_linear, srgb_to_linear, unorm8, ColorSpace,
};
pub use compare::{
    compare, error_heatmap, error_stats, error_stats_masked, image_to_rgb8, max_abs_error,
    psnr_from_mse, psnr_linear, psnr_srgb, ssim, ssim_masked, Band, Comparison, Coverage,
    ErrorStats, HeatmapOptions, Mask, PixelMask, Rgb8View, SsimWindow,
};
pub use cpu::set_simd;
pub use error::{Error, Result};
pub use image::{Image, SampleFormat, TexelData};
pub use io::{ImageInfo, LoadOptions, PngCompression};
pub use mipmap::{MipKernel, MipOptions, MipPyramid};
pub use sampler::{Cursors, Filter, LookupTrace, Sampler, TexCoord2D, TraceProbe, Wrap};
pub use texture::procedural::{
    CellFeature, Cellular, Checker, Dots, LectureWood, Marble, Noise, Procedural, Ramp, Space,
    Stop, Stripes, Wood,
};
pub use texture::{Texture, TextureEvalContext};
pub use tiled::{CacheStats, FileStats, TextureCache, TiledInfo, TiledLevels, TxFormat, TxOptions};
// The renderer.
pub use batch::{
    absolute_normal, finished_outputs, render_task, sha256_file, BandWriter, BatchBackground,
    BatchSettings, BatchView, InputCache, Jobs, Manifest, ManifestLine, OutputDone, OutputFailed,
    Task, TaskInput, TaskRender, MANIFEST, MAX_TASKS,
};
pub use camera::Camera;
pub use displace::{displace, View};
pub use geometry::{Mesh, MeshData};
pub use light::{Exponent, Light, LightKind, PreparedLight, Projector, Shadow};
pub use material::{
    AlphaMode, Channel, GreenAxis, LengthSpace, Material, Tessellation, TextureLayer, TextureMode,
    UvTransform,
};
pub use math::{look_at, perspective, Transform};
pub use normalmap::bake_normal_map;
pub use output::{Crop, Encoding, ImageSettings, PixelFormat, RenderLimits};
pub use render::{
    allowed_modes, render, sample_offsets, DebugView, RenderOptions, RenderStats, Rendered,
};
pub use scene::{Background, Object, RenderSettings, Scene, SceneLimits};
pub use shading::{light_sums, LightSums, ShadingMode};
pub use tangent::{mikktspace, uv_derivatives};

pub use glam;
