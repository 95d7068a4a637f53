//! `parvo render SCENE -o OUT.png|OUT.exr [...]`, and the default scene.

use crate::{CliError, CliResult};
use indicatif::{ProgressBar, ProgressStyle};
use parvo::{Filter, PixelFormat, RenderOptions, Scene, SceneLimits};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Arguments of `parvo render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file (TOML, see docs/scene-format.md).
    pub scene: PathBuf,
    /// Output image (.png or .exr).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width (overrides the scene).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (overrides the scene).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel, stratified, box filter (overrides the scene).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Texture filter for every texture: nearest|bilinear|trilinear|fpa|ewa.
    #[arg(long)]
    pub filter: Option<String>,
    /// Maximum anisotropy for fpa and ewa.
    #[arg(long)]
    pub max_aniso: Option<f32>,
    /// Print one JSON line of timings to stdout.
    #[arg(long)]
    pub stats: bool,
    /// Render N times and report the median render time.
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
}

/// The default scene, embedded in the binary.
pub const SHOWCASE: &str = include_str!("../../../scenes/showcase.toml");

pub fn run(args: Args) -> CliResult {
    let t0 = Instant::now();
    let filter = match &args.filter {
        None => None,
        Some(name) => Some(Filter::from_name(name).ok_or_else(|| {
            CliError::Msg(format!(
                "--filter {name}: expected one of nearest, bilinear, trilinear, fpa, ewa"
            ))
        })?),
    };
    if let Some(a) = args.max_aniso {
        if !(1.0..=1024.0).contains(&a) {
            return Err(CliError::Msg(format!(
                "--max-aniso {a}: expected 1 to 1024"
            )));
        }
    }
    if args.repeat == 0 {
        return Err(CliError::Msg("--repeat must be at least 1".into()));
    }
    let format = output_format(&args.output)?;
    let pool = thread_pool(args.threads)?;
    pool.install(|| {
        let mut scene = Scene::load(&args.scene)?;
        refuse_overwriting_inputs(&args.output, &scene)?;
        if let Some(w) = args.width {
            scene.image.width = w;
        }
        if let Some(h) = args.height {
            scene.image.height = h;
        }
        if let Some(s) = args.spp {
            scene.image.spp = s;
        }
        if let Some(f) = filter {
            scene.set_filter(f);
        }
        if let Some(a) = args.max_aniso {
            scene.set_max_aniso(a);
        }
        SceneLimits::default().render.check(&scene.image)?;
        let load_ms = ms(t0);
        render_and_save(
            &scene,
            format,
            &args.output,
            args.repeat,
            args.stats,
            load_ms,
            t0,
        )
    })
}

/// `parvo` without arguments: renders the embedded showcase scene to
/// `showcase.png` in the current folder.
pub fn run_default() -> CliResult {
    let t0 = Instant::now();
    let scene = Scene::from_toml(
        SHOWCASE,
        Path::new("showcase.toml"),
        Path::new("."),
        &SceneLimits::default(),
    )?;
    let out = PathBuf::from("showcase.png");
    render_and_save(&scene, PixelFormat::U8, &out, 1, false, ms(t0), t0)?;
    if std::io::stderr().is_terminal() {
        eprintln!(
            "parvo: rendered the showcase scene to {} ({}x{}); try `parvo render --help`",
            out.display(),
            scene.image.width,
            scene.image.height
        );
    }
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
        if n == 0 {
            return Err(CliError::Msg("--threads must be at least 1".into()));
        }
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| CliError::Msg(format!("cannot start worker threads: {e}")))
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

fn refuse_overwriting_inputs(out: &Path, scene: &Scene) -> CliResult {
    for input in &scene.input_files {
        if same_file(out, input) {
            return Err(CliError::Msg(format!(
                "{}: the output would overwrite an input of the scene",
                out.display()
            )));
        }
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

#[allow(clippy::too_many_arguments)]
fn render_and_save(
    scene: &Scene,
    format: PixelFormat,
    out: &Path,
    repeat: u32,
    stats: bool,
    load_ms: f64,
    t0: Instant,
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
        progress: Some(&progress),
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
    let t_save = Instant::now();
    rendered.image.save(out)?;
    let save_ms = ms(t_save);
    if stats {
        // Median by render time.
        runs.sort_by(|a, b| a.render_ms.total_cmp(&b.render_ms));
        let m = runs[runs.len() / 2];
        let line = serde_json::json!({
            "scene": scene.path.display().to_string(),
            "width": scene.image.width,
            "height": scene.image.height,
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
            "save_ms": round3(save_ms),
            "total_ms": round3(ms(t0)),
        });
        println!("{line}");
    }
    Ok(())
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
