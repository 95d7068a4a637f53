//! `--mask` values of `parvo compare`: `all`, `rows:START..END`, and coverage
//! masks computed from a scene's camera and geometry (pixels whose four
//! corners all see a triangle): `plane_grazing` (the benchmark scene of
//! SCENES.md, built into the binary) and `scene:FILE`, each optionally cut to
//! a depth band (`:far`, `:mid`, `:near`).

use parvo::{Mask, Scene};
use std::path::Path;
use std::sync::Arc;

/// The plane_grazing scene and its texture, as in `scenes/bench/`.
const PLANE_GRAZING: &str = include_str!("../../../scenes/bench/plane_grazing.toml");
const PLANE_GRAZING_TEXTURE: (&str, &[u8]) = (
    "plane_grazing_checker_1024.png",
    include_bytes!("../../../scenes/bench/plane_grazing_checker_1024.png"),
);

/// Parses a `--mask` value.
pub fn parse_mask(s: &str) -> Result<Mask, String> {
    let (name, band) = Mask::split_band(s);
    let scene = if name == "plane_grazing" {
        plane_grazing()
    } else if let Some(file) = name.strip_prefix("scene:") {
        Scene::load(Path::new(file)).map_err(|e| e.to_string())
    } else {
        return s.parse().map_err(|e: parvo::Error| e.to_string());
    }?;
    Ok(Mask::Covered {
        name: name.to_string(),
        coverage: Arc::new(scene.coverage()),
        band,
    })
}

/// The built-in plane_grazing scene (its texture written to a private
/// temporary folder for the loader, removed again).
fn plane_grazing() -> Result<Scene, String> {
    let dir = std::env::temp_dir().join(format!("parvo-mask-{}", std::process::id()));
    let load = || -> Result<Scene, String> {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let (name, bytes) = PLANE_GRAZING_TEXTURE;
        std::fs::write(dir.join(name), bytes).map_err(|e| format!("{}: {e}", dir.display()))?;
        Scene::from_toml(
            PLANE_GRAZING,
            Path::new("plane_grazing.toml"),
            &dir,
            &parvo::SceneLimits::default(),
        )
        .map_err(|e| e.to_string())
    };
    let scene = load();
    let _ = std::fs::remove_dir_all(&dir);
    scene
}
