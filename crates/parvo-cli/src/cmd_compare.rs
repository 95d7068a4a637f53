//! `parvo compare A B [--mask ...] [--heatmap OUT.png] [--json]`
//!
//! The metrics are the library's (`parvo::compare`); this file reads the two
//! files, checks their sizes, and prints.

use crate::mask::parse_mask;
use crate::{CliError, CliResult};
use parvo::{Comparison, HeatmapOptions, Image, LoadOptions, Mask, Rgb8View, SsimWindow};
use std::path::{Path, PathBuf};

/// Arguments of `parvo compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// First image (e.g. the render under test).
    pub a: PathBuf,
    /// Second image (the reference).
    pub b: PathBuf,
    /// Pixels to compare: all, plane_grazing, plane_grazing:far|mid|near
    /// (the pixels entirely on the plane of the benchmark scene, computed
    /// from its camera and plane), scene:FILE[:far|mid|near] (the same for
    /// any scene file's camera and geometry), or rows:START..END (inclusive,
    /// rows from the top).
    #[arg(long, default_value = "all", value_parser = parse_mask)]
    pub mask: Mask,
    /// Write an error heat map (max |a - b| over R, G, B per pixel, through
    /// an inferno-like ramp; pixels outside the mask are grey).
    #[arg(long, value_name = "OUT.png")]
    pub heatmap: Option<PathBuf>,
    /// Error in 8-bit codes at the top of the heat-map ramp [default: the
    /// largest masked error].
    #[arg(long, value_name = "CODES")]
    pub heatmap_scale: Option<f64>,
    /// SSIM window: gaussian11 (11x11, sigma 1.5) or box8 (8x8 uniform).
    #[arg(long, default_value = "gaussian11", value_parser = parse_window)]
    pub ssim_window: SsimWindow,
    /// Skip SSIM (the slowest metric).
    #[arg(long)]
    pub no_ssim: bool,
    /// Print one JSON line instead of text (a PSNR of identical images is
    /// the string "inf"; SSIM is null when skipped or when no window fits).
    #[arg(long)]
    pub json: bool,
}

fn parse_window(s: &str) -> Result<SsimWindow, String> {
    match s {
        "gaussian11" => Ok(SsimWindow::Gaussian11),
        "box8" => Ok(SsimWindow::Box8),
        _ => Err(format!("{s:?}: expected gaussian11 or box8")),
    }
}

fn window_name(w: SsimWindow) -> &'static str {
    match w {
        SsimWindow::Gaussian11 => "gaussian11",
        SsimWindow::Box8 => "box8",
    }
}

/// An image file as 8-bit RGB: (width, height, bytes).
fn load_rgb8(path: &Path) -> Result<(u32, u32, Vec<u8>), CliError> {
    let image = Image::open(path, &LoadOptions::default())?;
    Ok((image.width(), image.height(), parvo::image_to_rgb8(&image)))
}

/// A dB figure: `inf` for identical images, else 4 decimals.
fn db(v: f64) -> String {
    if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v:.4}")
    }
}

/// A dB figure in JSON: a number, or the string "inf" (JSON has no infinity).
fn db_json(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::json!("inf")
    }
}

pub fn run(args: Args) -> CliResult {
    if let Some(out) = &args.heatmap {
        refuse_to_overwrite(&[&args.a, &args.b], out)?;
        crate::outpath::check_output(out, [])?;
    }
    let (wa, ha, da) = load_rgb8(&args.a)?;
    let (wb, hb, db_) = load_rgb8(&args.b)?;
    if (wa, ha) != (wb, hb) {
        return Err(CliError::Msg(format!(
            "compare: image sizes differ: {} is {wa}x{ha}, {} is {wb}x{hb}",
            args.a.display(),
            args.b.display()
        )));
    }
    let va = Rgb8View::new(wa, ha, 3, &da)?;
    let vb = Rgb8View::new(wb, hb, 3, &db_)?;
    let resolved = args.mask.resolve(wa, ha)?;
    if resolved.count() == 0 {
        return Err(CliError::Msg(format!(
            "compare: mask {} selects no pixel of a {wa}x{ha} image",
            args.mask
        )));
    }
    let stats = parvo::error_stats_masked(&va, &vb, &resolved)?;
    let ssim = if args.no_ssim {
        None
    } else {
        parvo::ssim_masked(&va, &vb, &resolved, args.ssim_window).ok()
    };
    let cmp = Comparison { stats, ssim };
    let heat_scale = match &args.heatmap {
        Some(out) => {
            let options = HeatmapOptions {
                full_scale: args.heatmap_scale,
                ..HeatmapOptions::default()
            };
            let (map, scale) = parvo::error_heatmap(&va, &vb, &args.mask, &options)?;
            map.save(out)?;
            Some(scale)
        }
        None => None,
    };
    if args.json {
        let line = serde_json::json!({
            "a": args.a.display().to_string(),
            "b": args.b.display().to_string(),
            "width": wa,
            "height": ha,
            "mask": args.mask.to_string(),
            "pixels": cmp.stats.pixels,
            "differing": cmp.stats.differing,
            "psnr_srgb": db_json(cmp.stats.psnr_srgb),
            "psnr_linear": db_json(cmp.stats.psnr_linear),
            "mse_srgb": cmp.stats.mse_srgb,
            "mse_linear": cmp.stats.mse_linear,
            "ssim": cmp.ssim,
            "ssim_window": window_name(args.ssim_window),
            "max_error": cmp.stats.max_error,
            "heatmap": args.heatmap.as_ref().map(|p| p.display().to_string()),
            "heatmap_full_scale": heat_scale,
        });
        println!("{line}");
    } else {
        println!("a:           {} ({wa}x{ha})", args.a.display());
        println!("b:           {} ({wb}x{hb})", args.b.display());
        println!("mask:        {}", args.mask);
        println!("pixels:      {}", cmp.stats.pixels);
        println!(
            "differing:   {} ({:.3}%)",
            cmp.stats.differing,
            100.0 * cmp.stats.differing as f64 / cmp.stats.pixels as f64
        );
        println!("psnr_srgb:   {} dB", db(cmp.stats.psnr_srgb));
        println!("psnr_linear: {} dB", db(cmp.stats.psnr_linear));
        match cmp.ssim {
            Some(s) => println!(
                "ssim:        {s:.6} ({}, mean of R, G, B)",
                window_name(args.ssim_window)
            ),
            None if args.no_ssim => println!("ssim:        skipped"),
            None => println!("ssim:        n/a (no SSIM window fits in the mask)"),
        }
        println!("max_error:   {} (8-bit codes)", cmp.stats.max_error);
        if let (Some(out), Some(scale)) = (&args.heatmap, heat_scale) {
            println!("heatmap:     {} (full scale {scale} codes)", out.display());
        }
    }
    Ok(())
}

/// Fails if `output` is one of the inputs, compared by canonical path (the
/// output's folder canonicalised when the file does not exist yet), so
/// `./x/../a.png` and symbolic links are caught.
fn refuse_to_overwrite(inputs: &[&Path], output: &Path) -> CliResult {
    let out = output.canonicalize().ok().or_else(|| {
        let parent = match output.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        Some(parent.canonicalize().ok()?.join(output.file_name()?))
    });
    for input in inputs {
        if out.is_some() && input.canonicalize().ok() == out {
            return Err(CliError::Msg(format!(
                "{}: refusing to overwrite the input {}; choose another --heatmap file",
                output.display(),
                input.display()
            )));
        }
    }
    Ok(())
}
