//! Golden images: the two benchmark scenes of SCENES.md at 320x180 with
//! every filter, against references committed in `tests/golden/`, PSNR
//! (sRGB, every pixel) at least 50 dB. They catch a silent change of what a
//! filter computes (a quality regression, or an unexplained improvement)
//! that the property tests let through.
//!
//! After an intended change, rewrite the references with
//! `PARVO_UPDATE_GOLDEN=1 cargo test -p parvo --test golden` and say why
//! in the commit.

use parvo::{psnr_srgb, render, Filter, Image, Mask, RenderOptions, Rgb8View, Scene};
use std::path::{Path, PathBuf};

const WIDTH: u32 = 320;
const HEIGHT: u32 = 180;
/// Least PSNR against the reference.
const MIN_PSNR: f64 = 50.0;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden(scene: &str, filter: Filter) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{scene}_{}.png", filter.name()))
}

fn check_scene(scene: &str) {
    let update = std::env::var_os("PARVO_UPDATE_GOLDEN").is_some();
    let mut base = Scene::load(&repo().join(format!("scenes/bench/{scene}.toml"))).unwrap();
    base.image.width = WIDTH;
    base.image.height = HEIGHT;
    let mut failures = Vec::new();
    for filter in Filter::ALL {
        let mut s = base.clone();
        s.set_filter(filter);
        let got = render(&s, &RenderOptions::default()).unwrap().image;
        let path = golden(scene, filter);
        if update {
            got.save(&path).unwrap();
            continue;
        }
        let want = Image::open(&path, &Default::default()).unwrap_or_else(|e| {
            panic!("{}: {e} (PARVO_UPDATE_GOLDEN=1 writes it)", path.display())
        });
        let a = Rgb8View::from_image(&got).unwrap();
        let b = Rgb8View::from_image(&want).unwrap();
        let psnr = psnr_srgb(&a, &b, &Mask::All).unwrap();
        if psnr < MIN_PSNR {
            failures.push(format!("{scene} {}: {psnr:.2} dB", filter.name()));
        }
    }
    assert!(
        failures.is_empty(),
        "below {MIN_PSNR} dB against tests/golden: {failures:?}"
    );
}

#[test]
fn plane_grazing_matches_its_golden_images() {
    check_scene("plane_grazing");
}

#[test]
fn phong_spheres_matches_its_golden_images() {
    check_scene("phong_spheres");
}
