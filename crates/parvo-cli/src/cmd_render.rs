//! `parvo render SCENE|MODEL -o OUT.png|OUT.exr [...]`, and the default scene.
//!
//! A model (`.obj`, `.gltf`, `.glb`) is rendered without a scene file: the
//! camera is framed on its bounding box from `--view`, a three-light rig
//! follows the camera, and `--turntable N` writes N frames around it.

use crate::sniff::{self, Input};
use crate::{arg_values, outpath, CliError, CliResult};
use indicatif::{ProgressBar, ProgressStyle};
use parvo::{
    Asset, AssetOptions, Camera, DebugView, Filter, LoadOptions, Orbit, PixelFormat,
    PngCompression, RenderOptions, RenderSettings, Scene, SceneLimits, StageOptions, TextureCache,
    UpAxis,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Arguments of `parvo render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file (TOML, see docs/scene-format.md), or a model
    /// (.obj, .gltf, .glb; see docs/assets.md).
    #[arg(value_name = "SCENE|MODEL")]
    pub scene: PathBuf,
    /// Output image (.png or .exr); its folder must exist.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width in pixels, 1 to 32768 [default: the scene's [image]
    /// width, else 640; models: 640].
    #[arg(long, value_name = "W", value_parser = arg_values::size, allow_negative_numbers = true)]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 32768 [default: the scene's [image]
    /// height, else 360; models: 480].
    #[arg(long, value_name = "H", value_parser = arg_values::size, allow_negative_numbers = true)]
    pub height: Option<u32>,
    /// Samples per pixel, 1 to 4096, stratified, box filter [default: the
    /// scene's [image] spp, else 1; models: 1].
    #[arg(long, value_name = "N", value_parser = arg_values::spp, allow_negative_numbers = true)]
    pub spp: Option<u32>,
    /// Background: `transparent` (PNG and EXR get an alpha channel holding
    /// coverage; straight colour in PNG, premultiplied in EXR) or a linear
    /// RGB colour R,G,B [default: the scene's [image] background, else
    /// black; models: 0.05,0.05,0.05].
    #[arg(long, value_name = "transparent|R,G,B", value_parser = arg_values::background, allow_hyphen_values = true)]
    pub background: Option<arg_values::Background>,
    /// Worker threads, 1 to 1024 [default: all cores].
    #[arg(long, value_name = "N", value_parser = arg_values::threads, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Texture filter for every texture [default: each texture's own
    /// `filter`, else trilinear; models: trilinear].
    #[arg(long, value_name = "FILTER", value_parser = arg_values::filter_values())]
    pub filter: Option<String>,
    /// Maximum anisotropy for fpa, ewa and area, 1 to 1024 [default: each
    /// texture's own `max_aniso`, else 16].
    #[arg(long, value_name = "RATIO", value_parser = arg_values::max_aniso, allow_negative_numbers = true)]
    pub max_aniso: Option<f32>,
    /// Render only the pixels X0..X1 x Y0..Y1 of the frame (the end column
    /// and row excluded): the image is the window's size and its pixels are
    /// byte for byte the full render's (bands rendered apart stitch into
    /// the unsplit image) [default: the whole frame].
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = arg_values::crop)]
    pub crop: Option<parvo::Crop>,
    /// Print one JSON line of timings to stdout.
    #[arg(long)]
    pub stats: bool,
    /// How hard a PNG output is compressed: fast (the quickest to write),
    /// balanced (files 1.2 to 2.7x smaller, 7 to 9x the encoding time) or
    /// best (a little smaller again, slower still); the pixels are the
    /// same (docs/performance.md). EXR output is not affected.
    #[arg(long, value_name = "LEVEL", default_value = "fast", value_parser = arg_values::png_compression_values())]
    pub png_compression: String,
    /// Render N times and report the median render time.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = arg_values::repeat, allow_negative_numbers = true)]
    pub repeat: u32,
    /// Models only: where the camera looks from: front|side|top|iso,
    /// AZIMUTH,ELEVATION in degrees (e.g. 30,20), or `camera` (the file's
    /// first camera) [default: iso].
    #[arg(long, value_name = "VIEW", allow_hyphen_values = true)]
    pub view: Option<String>,
    /// Models only: the model's up axis, y or z (Z-up models from CAD and
    /// many OBJ exporters are turned upright) [default: y, glTF's axis].
    #[arg(long, value_name = "AXIS", value_parser = arg_values::up_values())]
    pub up: Option<String>,
    /// Models only: the key light of the rig casts a soft shadow (a
    /// 2048² shadow map, PCF radius 2.5 texels).
    #[arg(long)]
    pub shadows: bool,
    /// Models only: a grey ground plane under the model (at the bottom of
    /// its bounding box), to catch the --shadows shadow.
    #[arg(long)]
    pub ground: bool,
    /// Models only: write N frames around the model (OUT_000.png, ...),
    /// starting from --view [default: one frame].
    #[arg(long, value_name = "N", value_parser = arg_values::frames, allow_negative_numbers = true)]
    pub turntable: Option<u32>,
    /// A false-colour view instead of the shaded image (docs/debugging.md).
    #[arg(long, value_name = "VIEW", default_value = "off", value_parser = arg_values::debug_values())]
    pub debug: String,
    /// Largest decoded texture, in MiB: raises or lowers the texture memory
    /// limit.
    #[arg(long, value_name = "MIB", default_value_t = LoadOptions::DEFAULT_MAX_BYTES >> 20, value_parser = arg_values::mib)]
    pub max_texture_mib: u64,
    /// Memory cap of the texture cache, in MiB: tiled, mip-mapped texture
    /// files (`parvo maketx`) are read tile by tile through it, whatever
    /// their size (docs/textures-tiled.md). Over a scene's `[texture_cache]
    /// max_mib` [default: the scene's, else 1024].
    #[arg(long, value_name = "MIB", value_parser = arg_values::cache_mib)]
    pub texture_cache_mib: Option<u64>,
    /// Convert untiled textures (PNG, JPEG, plain EXR) once into tiled,
    /// mip-mapped files in DIR (named by a hash of the input and the
    /// settings, so later runs reuse them) and read those through the
    /// texture cache [default DIR: $XDG_CACHE_HOME/parvo/tx, else
    /// ~/.cache/parvo/tx].
    #[arg(long, value_name = "DIR", num_args = 0..=1, default_missing_value = "")]
    pub auto_tx: Option<PathBuf>,
    /// Do not draw back faces (clockwise on screen) of any material. glTF
    /// materials with `doubleSided: false` are culled anyway; OBJ models
    /// and scene materials are two-sided unless this is given.
    #[arg(long)]
    pub cull_backfaces: bool,
    /// Keep the lit colour above 1 (HDR light, for .exr output): by default
    /// the lighting model's total is clamped to [0, 1] per sample, before
    /// texture modulation, transparency and the box filter.
    #[arg(long)]
    pub unclamped_light: bool,
    /// Treat every warning (a skipped primitive, a dropped attribute, a
    /// missing texture, a blank frame) as an error: exit 1 without writing
    /// the image.
    #[arg(long)]
    pub strict: bool,
}

impl Args {
    /// The scene limits, with the texture limit from --max-texture-mib.
    fn scene_limits(&self) -> SceneLimits {
        SceneLimits {
            max_texture_bytes: self.max_texture_mib.saturating_mul(1 << 20),
            ..SceneLimits::default()
        }
    }

    /// The asset options, with the texture limit from --max-texture-mib.
    fn asset_options(&self) -> AssetOptions {
        AssetOptions {
            max_texture_bytes: self.max_texture_mib.saturating_mul(1 << 20),
            up: self
                .up
                .as_deref()
                .and_then(UpAxis::from_name)
                .unwrap_or_default(),
            ..AssetOptions::default()
        }
    }
}

/// The default scene, embedded in the binary.
pub const SHOWCASE: &str = include_str!("../../../scenes/showcase.toml");

pub fn run(args: Args) -> CliResult {
    let t0 = Instant::now();
    // The parsers accepted only known names.
    let filter = args.filter.as_deref().and_then(Filter::from_name);
    let debug = DebugView::from_name(&args.debug).unwrap_or(DebugView::Off);
    let format = output_format(&args.output)?;
    let input = sniff::classify(&args.scene)?;
    outpath::check_output(&args.output, [args.scene.as_path()])?;
    let pool = thread_pool(args.threads)?;
    // The cap: the flag's, else the scene's (set once it is loaded), else
    // the default.
    TextureCache::global().set_capacity(
        args.texture_cache_mib
            .map_or(TextureCache::DEFAULT_CAPACITY, |m| {
                m.saturating_mul(1 << 20)
            }),
    );
    if let Some(dir) = &args.auto_tx {
        let dir = if dir.as_os_str().is_empty() {
            default_tx_dir()
        } else {
            dir.clone()
        };
        TextureCache::global().set_auto_tx(Some(dir));
    }
    if input == Input::Model {
        return pool.install(|| run_model(&args, filter, debug, format, t0));
    }
    if args.shadows || args.ground {
        return Err(CliError::Msg(format!(
            "{}: --shadows and --ground are for model files (.obj, .gltf, .glb); in a scene file, give a light `shadows = true`",
            args.scene.display()
        )));
    }
    if args.up.is_some() {
        return Err(CliError::Msg(format!(
            "{}: --up needs a model file (.obj, .gltf, .glb); in a scene file, give `up = \"z\"` to the object with `file`",
            args.scene.display()
        )));
    }
    if args.view.is_some() || args.turntable.is_some() {
        return Err(CliError::Msg(format!(
            "{}: --view and --turntable need a model file (.obj, .gltf, .glb); a scene file has its own camera",
            args.scene.display()
        )));
    }
    pool.install(|| {
        let mut scene = Scene::load_with_limits(&args.scene, &args.scene_limits())?;
        if args.texture_cache_mib.is_none() {
            scene.apply_texture_cache();
        }
        check_warnings(&scene.warnings, args.strict)?;
        refuse_overwriting_inputs(&args.output, &scene)?;
        RenderSettings {
            width: args.width,
            height: args.height,
            spp: args.spp,
            filter,
            max_aniso: args.max_aniso,
            background: args.background,
            cull_backfaces: args.cull_backfaces,
        }
        .apply(&mut scene);
        SceneLimits::default().render.check(&scene.image)?;
        let load_ms = ms(t0);
        render_and_save(
            &scene,
            format,
            debug,
            (args.unclamped_light, args.crop),
            (&args.output, png_compression(&args)),
            args.repeat,
            args.stats,
            load_ms,
            t0,
            Blank {
                strict: args.strict,
                hint: "the camera may look away from the scene, or see its objects edge-on",
            },
        )
    })
}

/// Prints the loader's warnings; with `--strict` they are an error.
fn check_warnings(warnings: &[String], strict: bool) -> CliResult {
    if strict && !warnings.is_empty() {
        return Err(CliError::Msg(format!(
            "--strict: {} warning(s): {}",
            warnings.len(),
            warnings.join("; ")
        )));
    }
    for w in warnings {
        eprintln!("parvo: warning: {w}");
    }
    Ok(())
}

/// `parvo render MODEL`: the model on stage, one frame or a turntable.
fn run_model(
    args: &Args,
    filter: Option<Filter>,
    debug: DebugView,
    format: PixelFormat,
    t0: Instant,
) -> CliResult {
    let view = args.view.as_deref().unwrap_or("iso");
    let use_camera = view.trim() == "camera";
    let orbit = if use_camera {
        Orbit::ISO
    } else {
        Orbit::parse(view).ok_or_else(|| {
            CliError::Msg(format!(
                "--view {view}: expected front, side, top, iso, camera or AZIMUTH,ELEVATION in degrees (elevation within ±90)"
            ))
        })?
    };
    let frames = args.turntable.unwrap_or(1);
    if use_camera && args.turntable.is_some() {
        return Err(CliError::Msg(
            "--turntable orbits the model: it cannot use --view camera".into(),
        ));
    }
    let asset = Asset::load(&args.scene, &args.asset_options())?;
    check_warnings(&asset.warnings, args.strict)?;
    let defaults = StageOptions::default();
    let stage = StageOptions {
        orbit,
        width: args.width.unwrap_or(defaults.width),
        height: args.height.unwrap_or(defaults.height),
        spp: args.spp.unwrap_or(defaults.spp),
        ..defaults
    };
    // Checked before the framing divides by the height.
    let probe = asset.scene_with_camera(Camera::default(), &stage);
    SceneLimits::default().render.check(&probe.image)?;
    let cameras: Vec<Camera> = if use_camera {
        let c = asset.cameras.first().copied().ok_or_else(|| {
            CliError::Msg(format!(
                "{}: --view camera: the model defines no perspective camera",
                args.scene.display()
            ))
        })?;
        vec![c]
    } else {
        asset.turntable_cameras(orbit, frames, &stage)
    };
    let load_ms = ms(t0);
    for (i, camera) in cameras.into_iter().enumerate() {
        let mut scene = asset.scene_with_camera(camera, &stage);
        // The size and samples are the stage's (from the same arguments).
        RenderSettings {
            filter,
            max_aniso: args.max_aniso,
            background: args.background,
            cull_backfaces: args.cull_backfaces,
            ..RenderSettings::default()
        }
        .apply(&mut scene);
        let bounds = asset.bounds().expect("a loaded asset has triangles");
        if args.ground {
            scene.add_ground(bounds);
        }
        if args.shadows {
            scene.add_key_shadow(bounds);
        }
        let out = if args.turntable.is_some() {
            frame_path(&args.output, i, frames)
        } else {
            args.output.clone()
        };
        refuse_overwriting_inputs(&out, &scene)?;
        render_and_save(
            &scene,
            format,
            debug,
            (args.unclamped_light, args.crop),
            (&out, png_compression(args)),
            args.repeat,
            args.stats,
            load_ms,
            t0,
            Blank {
                strict: args.strict,
                hint: "the model may be seen exactly edge-on (a flat model from --view front, side or top): try --view iso or AZIMUTH,ELEVATION",
            },
        )?;
    }
    Ok(())
}

/// `out.png` → `out_007.png` for frame 7 (at least three digits).
fn frame_path(out: &Path, i: usize, frames: u32) -> PathBuf {
    let digits = (frames.saturating_sub(1)).to_string().len().max(3);
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    out.with_file_name(format!("{stem}_{i:0digits$}{ext}"))
}

/// `parvo` without arguments: renders the embedded showcase scene to
/// `showcase.png` in the current folder and says where (the full path).
pub fn run_default() -> CliResult {
    let t0 = Instant::now();
    let scene = Scene::from_toml(
        SHOWCASE,
        Path::new("showcase.toml"),
        Path::new("."),
        &SceneLimits::default(),
    )?;
    let out = PathBuf::from("showcase.png");
    outpath::check_output(&out, [])?;
    render_and_save(
        &scene,
        PixelFormat::U8,
        DebugView::Off,
        (false, None),
        (&out, PngCompression::default()),
        1,
        false,
        ms(t0),
        t0,
        Blank {
            strict: false,
            hint: "",
        },
    )?;
    // Always said (on stderr): the file lands in the current folder,
    // wherever that is.
    let full = out
        .canonicalize()
        .or_else(|_| std::env::current_dir().map(|d| d.join(&out)))
        .unwrap_or(out);
    eprintln!(
        "parvo: rendered the showcase scene to {} ({}x{}); try `parvo render --help`",
        full.display(),
        scene.image.width,
        scene.image.height
    );
    Ok(())
}

fn output_format(out: &Path) -> Result<PixelFormat, CliError> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(PixelFormat::U8),
        Some("exr") => Ok(PixelFormat::F32),
        _ => Err(CliError::Msg(format!(
            "{}: the output must end in .png or .exr",
            out.display()
        ))),
    }
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| CliError::Msg(format!("cannot start worker threads: {e}")))
}

fn refuse_overwriting_inputs(out: &Path, scene: &Scene) -> CliResult {
    outpath::check_not_input(out, scene.input_files.iter().map(PathBuf::as_path))
}

/// `--png-compression` (the parser accepts only the levels' names).
fn png_compression(args: &Args) -> PngCompression {
    PngCompression::from_name(&args.png_compression).unwrap_or_default()
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

/// What to do about a frame that shows (almost) nothing.
struct Blank {
    /// An error instead of a warning (`--strict`); the image is not written.
    strict: bool,
    /// The likely causes, for the message.
    hint: &'static str,
}

#[allow(clippy::too_many_arguments)]
fn render_and_save(
    scene: &Scene,
    format: PixelFormat,
    debug: DebugView,
    (unclamped_light, crop): (bool, Option<parvo::Crop>),
    (out, png): (&Path, PngCompression),
    repeat: u32,
    stats: bool,
    load_ms: f64,
    t0: Instant,
    blank: Blank,
) -> CliResult {
    // A progress bar on a terminal, shown only once a render takes > 1 s.
    let interactive = std::io::stderr().is_terminal() && std::io::stdout().is_terminal();
    let bar = ProgressBar::hidden();
    let started = Instant::now();
    let progress = |done: usize, total: usize| {
        if !interactive {
            return;
        }
        if bar.is_hidden() && started.elapsed() > Duration::from_secs(1) && done < total {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} rendering [{bar:40}] {pos}/{len} tiles {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
        }
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let options = RenderOptions {
        format,
        debug,
        progress: Some(&progress),
        unclamped_light,
        crop,
        ..Default::default()
    };
    let mut runs = Vec::with_capacity(repeat as usize);
    let mut last = None;
    for _ in 0..repeat {
        let r = parvo::render(scene, &options)?;
        runs.push(r.stats);
        last = Some(r);
    }
    bar.finish_and_clear();
    let rendered = last.expect("repeat >= 1");
    check_warnings(&rendered.warnings, blank.strict)?;
    let (w, h) = (rendered.image.width(), rendered.image.height());
    if rendered.stats.looks_blank(w, h) {
        let msg = format!(
            "{}: the frame shows almost nothing ({:.4} % of the samples hit a surface){}{}",
            out.display(),
            rendered.stats.coverage * 100.0,
            if blank.hint.is_empty() { "" } else { ": " },
            blank.hint
        );
        if blank.strict {
            return Err(CliError::Msg(format!("--strict: {msg}")));
        }
        eprintln!("parvo: warning: {msg}");
    }
    let t_save = Instant::now();
    rendered.image.save_with(out, png)?;
    let save_ms = ms(t_save);
    if stats {
        // Median by render time.
        runs.sort_by(|a, b| a.render_ms.total_cmp(&b.render_ms));
        let m = runs[runs.len() / 2];
        let line = serde_json::json!({
            "scene": scene.path.display().to_string(),
            "width": w,
            "height": h,
            "spp": scene.image.spp,
            "threads": rayon::current_num_threads(),
            "triangles": m.triangles,
            "repeat": repeat,
            "load_ms": round3(load_ms),
            "setup_ms": round3(m.setup_ms),
            "raster_ms": round3(m.raster_ms),
            "shade_ms": round3(m.shade_ms),
            "render_ms": round3(m.render_ms),
            "render_ms_min": round3(runs[0].render_ms),
            "coverage": m.coverage,
            "save_ms": round3(save_ms),
            "total_ms": round3(ms(t0)),
        });
        let mut line = line;
        let cache = TextureCache::global().stats();
        if !cache.files.is_empty() {
            line["texture_cache"] = cache_json(&cache);
        }
        println!("{line}");
    }
    Ok(())
}

/// `--auto-tx`'s default folder: $XDG_CACHE_HOME/parvo/tx, else
/// ~/.cache/parvo/tx, else one in the temporary folder.
fn default_tx_dir() -> PathBuf {
    let home = |v: &str| {
        std::env::var_os(v)
            .filter(|s| !s.is_empty())
            .map(PathBuf::from)
    };
    home("XDG_CACHE_HOME")
        .or_else(|| home("HOME").map(|h| h.join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("parvo")
        .join("tx")
}

/// The texture cache's statistics in `--stats` (like OpenImageIO's).
fn cache_json(s: &parvo::CacheStats) -> serde_json::Value {
    let files: Vec<serde_json::Value> = s
        .files
        .iter()
        .map(|f| {
            serde_json::json!({
                "path": f.path.display().to_string(),
                "tiles": f.tiles,
                "hits": f.hits,
                "misses": f.misses,
                "tiles_read": f.tiles_read,
                "bytes_read": f.bytes_read,
                "resident_bytes": f.resident_bytes,
            })
        })
        .collect();
    serde_json::json!({
        "capacity_bytes": s.capacity_bytes,
        "hits": s.hits,
        "misses": s.misses,
        "tiles_read": s.tiles_read,
        "bytes_read": s.bytes_read,
        "evictions": s.evictions,
        "resident_bytes": s.resident_bytes,
        "peak_resident_bytes": s.peak_resident_bytes,
        "files": files,
    })
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
