//! Scene files: the benchmark scenes at a small size, and scene errors.

use parvo::{render, Error, RenderOptions, Scene, SceneLimits, TexelData};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn render_rgb8(scene: &Scene) -> Vec<u8> {
    match render(scene, &RenderOptions::default())
        .unwrap()
        .image
        .into_data()
    {
        TexelData::U8(d) => d,
        _ => panic!("expected 8-bit output"),
    }
}

#[test]
fn plane_grazing_covers_exactly_the_rows_below_the_horizon() {
    let mut s = Scene::load(&scenes_dir().join("bench/plane_grazing.toml")).unwrap();
    assert_eq!(s.triangle_count(), 2);
    let (w, h) = (320usize, 180usize);
    s.image.width = w as u32;
    s.image.height = h as u32;
    let px = render_rgb8(&s);
    // Far edge at row 384.71/1080 · 180 = 64.1: rows up to 63 are black,
    // rows from 65 on lie entirely on the plane.
    for y in 0..64 {
        assert!(
            px[y * w * 3..(y + 1) * w * 3].iter().all(|&b| b == 0),
            "row {y} not black"
        );
    }
    for y in 65..h {
        let row = &px[y * w * 3..(y + 1) * w * 3];
        for x in 0..w {
            assert!(
                row[x * 3..x * 3 + 3].iter().any(|&b| b > 0),
                "pixel ({x}, {y}) black"
            );
        }
    }
}

#[test]
fn phong_spheres_has_the_scenes_md_triangles_and_lights() {
    let mut s = Scene::load(&scenes_dir().join("bench/phong_spheres.toml")).unwrap();
    assert_eq!(s.triangle_count(), 19_842);
    assert_eq!(s.lights.len(), 3);
    let (w, h) = (320usize, 180usize);
    s.image.width = w as u32;
    s.image.height = h as u32;
    let px = render_rgb8(&s);
    let at = |x: usize, y: usize| &px[(y * w + x) * 3..(y * w + x) * 3 + 3];
    // Top-left corner: background. Bottom centre: the lit floor.
    assert_eq!(at(0, 0), &[0, 0, 0]);
    assert!(
        at(w / 2, h - 2).iter().all(|&b| b > 20),
        "floor {:?}",
        at(w / 2, h - 2)
    );
    // The middle sphere covers the image centre.
    assert!(at(w / 2, h / 2 - 10).iter().any(|&b| b > 40));
}

#[test]
fn showcase_scene_parses_and_renders() {
    let text = std::fs::read_to_string(scenes_dir().join("showcase.toml")).unwrap();
    let mut s = Scene::from_toml(
        &text,
        Path::new("showcase.toml"),
        Path::new("."),
        &SceneLimits::default(),
    )
    .unwrap();
    s.image.width = 64;
    s.image.height = 36;
    s.image.spp = 1;
    let px = render_rgb8(&s);
    assert!(px.iter().any(|&b| b > 100));
}

#[test]
fn a_cancelled_render_stops_before_the_tiles_and_says_so() {
    let mut s = Scene::load(&scenes_dir().join("bench/plane_grazing.toml")).unwrap();
    s.image.width = 64;
    s.image.height = 36;
    let cancel = AtomicBool::new(true);
    let tiles = AtomicUsize::new(0);
    let progress = |_: usize, _: usize| {
        tiles.fetch_add(1, Ordering::Relaxed);
    };
    let options = RenderOptions {
        cancel: Some(&cancel),
        progress: Some(&progress),
        ..Default::default()
    };
    assert!(matches!(render(&s, &options), Err(Error::Cancelled)));
    assert_eq!(tiles.load(Ordering::Relaxed), 0, "no tile is rendered");
    // Not set: the same options render.
    cancel.store(false, Ordering::Relaxed);
    assert!(render(&s, &options).is_ok());
}

fn parse(text: &str) -> Result<Scene, Error> {
    Scene::from_toml(
        text,
        Path::new("test.toml"),
        Path::new("."),
        &SceneLimits::default(),
    )
}

fn scene_error(text: &str) -> (String, String) {
    match parse(text) {
        Err(Error::Scene {
            location, message, ..
        }) => (location.unwrap_or_default(), message),
        Err(e) => panic!("expected a scene error, got {e}"),
        Ok(_) => panic!("expected a scene error, got a scene"),
    }
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let (loc, msg) = scene_error("[camera]\nfov_y = 45\n\n[image]\nwidht = 10\n");
    assert!(loc.starts_with("line 5"), "location {loc}");
    assert!(msg.contains("widht"), "message {msg}");
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let (loc, msg) = scene_error("[image]\nwidth = \"wide\"\n");
    assert!(loc.starts_with("line 2"), "location {loc}");
    assert!(loc.contains("width"), "location {loc}");
    assert!(msg.contains("string"), "message {msg}");
}

#[test]
fn nan_and_infinity_are_refused() {
    let (loc, msg) = scene_error("[camera]\neye = [0, 0, 5]\nfov_y = nan\n");
    assert!(
        loc.starts_with("line 3") && loc.contains("fov_y"),
        "location {loc}"
    );
    assert!(msg.contains("finite"), "message {msg}");
    let (loc, _) = scene_error("[ambient]\na_glob = [0.1, inf, 0.1]\n");
    assert!(loc.starts_with("line 2"), "location {loc}");
}

#[test]
fn missing_texture_file_is_named() {
    let text = "[textures.wood]\nfile = \"no_such_wood.png\"\n";
    let (loc, msg) = scene_error(text);
    assert!(loc.contains("textures.wood.file"), "location {loc}");
    assert!(msg.contains("no_such_wood.png"), "message {msg}");
}

#[test]
fn missing_mesh_file_and_unknown_names_are_reported() {
    let text = "[materials.m]\n[[objects]]\nmaterial = \"m\"\nmesh = { file = \"gone.obj\" }\n";
    let (loc, msg) = scene_error(text);
    assert!(loc.contains("objects[0].mesh.file"), "location {loc}");
    assert!(msg.contains("gone.obj"), "message {msg}");
    let (loc, msg) = scene_error("[[objects]]\nmaterial = \"nope\"\nsphere = {}\n");
    assert!(
        loc.starts_with("line 1") && loc.contains("objects[0].material"),
        "location {loc}"
    );
    assert!(msg.contains("nope"), "message {msg}");
}

#[test]
fn huge_or_empty_images_are_refused_before_allocating() {
    match parse("[image]\nwidth = 2000000\nheight = 2000000\n") {
        Err(Error::Limits(m)) => assert!(m.contains("2000000"), "{m}"),
        other => panic!("expected a limits error, got {other:?}"),
    }
    match parse("[image]\nwidth = 30000\nheight = 30000\nspp = 100000\n") {
        Err(Error::Limits(m)) => assert!(m.contains("100000"), "{m}"),
        other => panic!("expected a limits error, got {other:?}"),
    }
    let (loc, _) = scene_error("[image]\nwidth = 0\n");
    assert!(loc.contains("image"), "{loc}");
    // A render with sizes changed after loading is checked again.
    let mut s = parse("").unwrap();
    s.image.width = 100_000;
    assert!(matches!(
        render(&s, &RenderOptions::default()),
        Err(Error::Limits(_))
    ));
}

#[test]
fn inline_meshes_and_primitives_load() {
    let text = r#"
[materials.m]
m_diff = [1, 0, 0]

[[objects]]
material = "m"
mesh = { positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]], indices = [[0, 1, 2]] }

[[objects]]
material = "m"
box = { size = [1, 2, 3] }
translate = [1, 2, 3]
rotate = [0, 90, 0]
scale = 2

[[objects]]
material = "m"
torus = {}

[[lights]]
type = "spot"
position = [0, 5, 0]
spot_direction = [0, -1, 0]
cutoff = 30
"#;
    let s = parse(text).unwrap();
    assert_eq!(s.objects.len(), 3);
    assert_eq!(s.objects[0].mesh.triangle_count(), 1);
    assert_eq!(s.objects[1].mesh.triangle_count(), 12);
    let (loc, msg) = scene_error("[materials.m]\n[[objects]]\nmaterial = \"m\"\nmesh = { positions = [[0, 0, 0]], indices = [[0, 1, 2]] }\n");
    assert!(loc.contains("objects[0]"), "{loc}");
    assert!(msg.contains("vertex 1"), "{msg}");
}

#[test]
fn radii_and_heights_must_be_positive() {
    let base = "[materials.m]\ndiffuse = [1, 1, 1]\n\n[[objects]]\nmaterial = \"m\"\n";
    for (shape, field) in [
        ("sphere = { radius = -1 }", "sphere.radius"),
        ("sphere = { radius = 0 }", "sphere.radius"),
        ("cylinder = { height = -2 }", "cylinder.height"),
        ("torus = { minor_radius = -0.5 }", "torus.minor_radius"),
    ] {
        let (loc, msg) = scene_error(&format!("{base}{shape}\n"));
        assert!(loc.contains(field), "{shape}: location {loc}");
        assert!(msg.contains("positive"), "{shape}: message {msg}");
    }
}

#[test]
fn texture_cache_cap_is_read_and_checked() {
    assert_eq!(parse("").unwrap().texture_cache_bytes, None);
    let s = parse("[texture_cache]\nmax_mib = 64\n").unwrap();
    assert_eq!(s.texture_cache_bytes, Some(64 << 20));
    for bad in ["0", "1048577"] {
        let (loc, msg) = scene_error(&format!("\n[texture_cache]\nmax_mib = {bad}\n"));
        assert!(
            loc.starts_with("line 2") && loc.contains("texture_cache.max_mib"),
            "{loc}"
        );
        assert!(msg.contains("expected 1 to 1048576"), "{msg}");
    }
    let (loc, msg) = scene_error("[texture_cache]\nmax_mb = 64\n");
    assert!(loc.starts_with("line 2"), "{loc}");
    assert!(msg.contains("max_mb"), "{msg}");
}
