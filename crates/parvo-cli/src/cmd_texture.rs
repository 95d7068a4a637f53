//! `parvo texture KIND --size N -o OUT.png [--set key=value ...] [--seed S] [--tileable]`

use crate::{CliError, CliResult};
use parvo::{linear_to_srgb8, ColorSpace, Image, Procedural, TexelData, TextureEvalContext};
use rayon::prelude::*;
use std::path::PathBuf;

/// The largest image side `parvo texture` bakes.
const MAX_SIZE: u32 = 16384;

/// Arguments of `parvo texture`.
///
/// Bakes a procedural texture over uv [0, 1]^2 into an N x N sRGB 8-bit image,
/// each texel box-filtered over its own footprint (du = dv = 1/N). Solid (3D)
/// kinds are baked as their z = 0 slice, with p = (u, v, 0).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The kind: checker, stripes, dots, noise, cellular, lecture_wood, wood, marble.
    pub kind: String,
    /// Output image (.png; .exr also works).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width and height in texels (1 to 16384).
    #[arg(long, default_value_t = 512)]
    pub size: u32,
    /// A parameter of the kind, `key=value`; the value is read as TOML
    /// (`scale=4`, `color_a=[1,0,0]`, `fractal=ridged`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Seed of a random kind (noise, cellular, wood, marble).
    #[arg(long)]
    pub seed: Option<u32>,
    /// Make 2D noise periodic over the image so that it tiles without seams
    /// (noise, cellular, marble in uv space; rounds their frequencies to integers).
    #[arg(long)]
    pub tileable: bool,
}

pub fn run(args: Args) -> CliResult {
    let n = args.size;
    if n == 0 || n > MAX_SIZE {
        return Err(CliError::Msg(format!(
            "texture: --size {n} is outside 1 to {MAX_SIZE}"
        )));
    }
    crate::outpath::check_output(&args.output, [])?;
    let mut sets = Vec::with_capacity(args.set.len());
    for s in &args.set {
        let Some((k, v)) = s.split_once('=') else {
            return Err(CliError::Msg(format!(
                "texture: --set `{s}`: expected key=value"
            )));
        };
        sets.push((k.trim(), v.trim()));
    }
    let mut texture = Procedural::from_settings(&args.kind, &sets)?;
    if let Some(seed) = args.seed {
        if !texture.set_seed(seed) {
            return Err(CliError::Msg(format!(
                "texture: --seed: kind `{}` is not random",
                args.kind
            )));
        }
    }
    if args.tileable && !texture.set_tileable() {
        return Err(CliError::Msg(format!(
            "texture: --tileable: kind `{}` has no 2D noise to tile (noise, cellular and marble in uv space can tile)",
            args.kind
        )));
    }
    if texture.is_solid() {
        eprintln!(
            "parvo: `{}` is a solid texture: baking its z = 0 slice",
            args.kind
        );
    }
    let image = bake(&texture, n)?;
    image.save(&args.output)?;
    Ok(())
}

/// Evaluates `texture` at every texel centre of an `n x n` image with the
/// texel's footprint, and encodes it as sRGB 8-bit RGB.
fn bake(texture: &Procedural, n: u32) -> Result<Image, CliError> {
    let side = n as usize;
    let mut data = vec![0u8; side * side * 3];
    data.par_chunks_mut(side * 3)
        .enumerate()
        .for_each(|(j, row)| {
            for (i, texel) in row.chunks_exact_mut(3).enumerate() {
                let ctx = TextureEvalContext::texel_centre(i, j, n);
                let c = texture.eval(&ctx);
                texel[0] = linear_to_srgb8(c.x);
                texel[1] = linear_to_srgb8(c.y);
                texel[2] = linear_to_srgb8(c.z);
            }
        });
    Ok(Image::new(n, n, 3, ColorSpace::Srgb, TexelData::U8(data))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(kind: &str, size: u32, set: &[&str]) -> Args {
        Args {
            kind: kind.into(),
            output: std::env::temp_dir().join("parvo-texture-test-unused.png"),
            size,
            set: set.iter().map(|s| s.to_string()).collect(),
            seed: None,
            tileable: false,
        }
    }

    fn texels(image: &Image) -> Vec<f32> {
        match image.data() {
            TexelData::U8(d) => d.iter().map(|&v| v as f32).collect(),
            _ => unreachable!(),
        }
    }

    /// Mean |difference| across the wrap-around (last column/row to the first)
    /// and between interior neighbours, over both axes.
    fn seam_and_interior(image: &Image) -> (f32, f32) {
        let n = image.width() as usize;
        let t = texels(image);
        let at = |x: usize, y: usize, c: usize| t[(y * n + x) * 3 + c];
        let (mut seam, mut inner, mut ns, mut ni) = (0.0, 0.0, 0, 0);
        for a in 0..n {
            for c in 0..3 {
                seam +=
                    (at(n - 1, a, c) - at(0, a, c)).abs() + (at(a, n - 1, c) - at(a, 0, c)).abs();
                ns += 2;
                for b in 0..n - 1 {
                    inner += (at(b + 1, a, c) - at(b, a, c)).abs()
                        + (at(a, b + 1, c) - at(a, b, c)).abs();
                    ni += 2;
                }
            }
        }
        (seam / ns as f32, inner / ni as f32)
    }

    fn bake_kind(kind: &str, sets: &[(&str, &str)], tileable: bool) -> Image {
        let mut p = Procedural::from_settings(kind, sets).unwrap();
        if tileable {
            assert!(p.set_tileable());
        }
        bake(&p, 128).unwrap()
    }

    #[test]
    fn tileable_noise_has_no_seam() {
        for (kind, sets) in [
            ("noise", vec![("scale", "5.3")]),
            ("noise", vec![("fractal", "ridged"), ("basis", "value")]),
            ("cellular", vec![("scale", "6")]),
            (
                "marble",
                vec![("space", "uv"), ("scale", "1"), ("noise_scale", "3")],
            ),
        ] {
            let (seam, inner) = seam_and_interior(&bake_kind(kind, &sets, true));
            assert!(
                seam <= 1.5 * inner + 0.5,
                "{kind} {sets:?} tileable: seam {seam}, interior {inner}"
            );
            // The same texture without --tileable shows its seam: the test can fail.
            let (seam, inner) = seam_and_interior(&bake_kind(kind, &sets, false));
            assert!(
                seam > 3.0 * inner,
                "{kind} {sets:?} plain: seam {seam}, interior {inner}"
            );
        }
    }

    #[test]
    fn bakes_each_texel_over_its_footprint() {
        // 8 x 8 checks on 16 x 16 texels: each texel lies inside one square (exact colours);
        // 8 x 8 checks on 12 x 12 texels: texels straddling edges are mixtures.
        let image = bake(&Procedural::from_settings("checker", &[]).unwrap(), 16).unwrap();
        let t = texels(&image);
        let (a, b) = (
            parvo::linear_to_srgb8(0.8) as f32,
            parvo::linear_to_srgb8(0.2) as f32,
        );
        assert!(t.iter().all(|&v| v == a || v == b));
        assert_eq!(t[0], a);
        assert_eq!(t[6], b);
        let image = bake(&Procedural::from_settings("checker", &[]).unwrap(), 12).unwrap();
        assert!(texels(&image).iter().any(|&v| v != a && v != b));
    }

    #[test]
    fn refuses_bad_sizes_seeds_and_tiling_with_clear_messages() {
        let msg = |r: CliResult| match r {
            Err(e) => e.to_string(),
            Ok(()) => panic!("expected an error"),
        };
        assert!(msg(run(args("noise", 20000, &[]))).contains("--size 20000"));
        assert!(msg(run(args("noise", 0, &[]))).contains("--size 0"));
        assert!(msg(run(args("noise", 64, &["octaves"]))).contains("key=value"));
        assert!(msg(run(args("noise", 64, &["octavs=3"]))).contains("octavs"));
        let mut a = args("checker", 64, &[]);
        a.seed = Some(3);
        assert!(msg(run(a)).contains("--seed"));
        let mut a = args("wood", 64, &[]);
        a.tileable = true;
        assert!(msg(run(a)).contains("--tileable"));
    }
}
