//! `parvo render MODEL` without a scene: framing, views, turntables, debug
//! views, warnings and errors, run as a process on models the tests write,
//! and on the shared sample models where they exist.

mod common;

use common::fixtures;
use common::shared::shared_assets;
use common::temp_dir;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn parvo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parvo"))
}

/// One set of models the tests render.
struct Models {
    /// A textured GLB with a camera of its own (Duck.glb).
    camera_glb: PathBuf,
    /// A textured cube (BoxTextured.glb).
    cube_glb: PathBuf,
    /// A textured OBJ (fuze.obj).
    textured_obj: PathBuf,
    /// An OBJ without a camera (box.obj).
    plain_obj: PathBuf,
    /// An OBJ without faces (bad/empty.obj).
    empty_obj: PathBuf,
}

/// The models written by the test into a fresh folder, then the shared
/// sample models where they exist (saying so where not).
fn model_sets(test: &str) -> Vec<Models> {
    let dir = temp_dir(&format!("{test}-models"));
    let mut sets = vec![Models {
        camera_glb: fixtures::textured_cube_gltf(&dir.join("camera.glb"), true),
        cube_glb: fixtures::textured_cube_gltf(&dir.join("cube.glb"), false),
        textured_obj: fixtures::textured_cube_obj(&dir.join("meshlab")),
        plain_obj: fixtures::two_material_box_obj(&dir.join("blender")),
        empty_obj: fixtures::bad_objs(&dir.join("bad")).join("empty.obj"),
    }];
    if let Some(a) = shared_assets("the same checks ran on models the test writes") {
        sets.push(Models {
            camera_glb: a.join("gltf/Duck.glb"),
            cube_glb: a.join("gltf/BoxTextured.glb"),
            textured_obj: a.join("obj/fuze.obj"),
            plain_obj: a.join("obj/box.obj"),
            empty_obj: a.join("bad/empty.obj"),
        });
    }
    sets
}

fn run(model: &Path, out: &Path, extra: &[&str]) -> Output {
    parvo()
        .arg("render")
        .arg(model)
        .arg("-o")
        .arg(out)
        .args(["--width", "96", "--height", "72", "--threads", "2"])
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

fn pixels(p: &Path) -> Vec<u8> {
    let img = image::open(p).unwrap().into_rgb8();
    assert_eq!(img.dimensions(), (96, 72));
    img.into_raw()
}

/// Pixels that are not the stage's background (linear 0.05 → sRGB code 63).
fn covered(px: &[u8]) -> usize {
    px.chunks_exact(3).filter(|p| *p != [63, 63, 63]).count()
}

#[test]
fn renders_a_model_without_a_scene() {
    let dir = temp_dir("plain");
    for (k, m) in model_sets("plain").iter().enumerate() {
        for model in [&m.camera_glb, &m.textured_obj] {
            let out = dir.join(format!(
                "{k}-{}.png",
                model.file_stem().unwrap().to_string_lossy()
            ));
            let o = run(model, &out, &[]);
            ok(&o);
            let px = pixels(&out);
            let c = covered(&px);
            let model = model.display();
            assert!(
                c > 96 * 72 / 20 && c < 96 * 72 * 9 / 10,
                "{model}: {c} covered"
            );
            // The default view frames the whole model: the border rows and
            // columns are background.
            for x in 0..96 {
                assert_eq!(&px[x * 3..x * 3 + 3], [63, 63, 63], "{model}: top row");
            }
        }
    }
}

#[test]
fn views_look_from_different_sides() {
    for m in model_sets("views") {
        check_views(&m);
    }
}

fn check_views(m: &Models) {
    let dir = temp_dir("views");
    let duck = &m.camera_glb;
    let mut images = Vec::new();
    for v in ["front", "side", "top", "iso", "30,20", "-30,-10"] {
        let out = dir.join(format!("v{}.png", images.len()));
        let o = run(duck, &out, &["--view", v]);
        ok(&o);
        let px = pixels(&out);
        assert!(covered(&px) > 100, "{}: --view {v}", duck.display());
        images.push(px);
    }
    for i in 0..images.len() {
        for j in i + 1..images.len() {
            assert_ne!(
                images[i],
                images[j],
                "{}: views {i} and {j} render the same",
                duck.display()
            );
        }
    }
    // The file's own camera.
    ok(&run(duck, &dir.join("cam.png"), &["--view", "camera"]));
    let o = run(&m.plain_obj, &dir.join("nocam.png"), &["--view", "camera"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no perspective camera"));
    for bad in ["diagonal", "10,100", "nan,0"] {
        let o = run(duck, &dir.join("bad.png"), &["--view", bad]);
        assert!(!o.status.success(), "--view {bad}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("--view") && e.contains("front"), "{e}");
    }
}

#[test]
fn a_turntable_writes_numbered_frames() {
    for m in model_sets("turntable") {
        check_turntable(&m);
    }
}

fn check_turntable(m: &Models) {
    let dir = temp_dir("turntable");
    let out = dir.join("spin.png");
    let o = run(&m.cube_glb, &out, &["--turntable", "3", "--view", "0,20"]);
    ok(&o);
    assert!(!out.exists(), "frames are numbered, no spin.png");
    let frames: Vec<Vec<u8>> = (0..3)
        .map(|i| pixels(&dir.join(format!("spin_{i:03}.png"))))
        .collect();
    assert!(!dir.join("spin_003.png").exists());
    assert_ne!(frames[0], frames[1]);
    assert_ne!(frames[1], frames[2]);
    // A cube turned by 120° about its vertical axis, seen from the same
    // elevation at one distance, covers about the same area.
    let c: Vec<usize> = frames.iter().map(|f| covered(f)).collect();
    let (lo, hi) = (c.iter().min().unwrap(), c.iter().max().unwrap());
    assert!(
        *hi as f64 / *lo as f64 <= 1.3,
        "{}: coverage {c:?}",
        m.cube_glb.display()
    );
    let o = run(&m.camera_glb, &out, &["--turntable", "0"]);
    assert!(!o.status.success());
}

#[test]
fn debug_views_are_selected_by_name() {
    for m in model_sets("debug") {
        let dir = temp_dir("debug");
        let duck = &m.camera_glb;
        ok(&run(duck, &dir.join("shaded.png"), &[]));
        ok(&run(duck, &dir.join("n.png"), &["--debug", "normals"]));
        ok(&run(duck, &dir.join("off.png"), &["--debug", "off"]));
        assert_eq!(
            pixels(&dir.join("shaded.png")),
            pixels(&dir.join("off.png"))
        );
        assert_ne!(pixels(&dir.join("shaded.png")), pixels(&dir.join("n.png")));
        let o = run(duck, &dir.join("x.png"), &["--debug", "sparkles"]);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("mip-level") && e.contains("normals"), "{e}");
    }
}

#[test]
fn warnings_and_errors_name_the_file() {
    let dir = temp_dir("warnings");
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl m\nKd 1 0 0\nmap_Kd no such.png\n",
    )
    .unwrap();
    let obj = dir.join("m.obj");
    std::fs::write(
        &obj,
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let out = dir.join("m.png");
    let o = run(&obj, &out, &["--view", "front"]);
    ok(&o);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("warning") && e.contains("no such.png"), "{e}");
    assert!(covered(&pixels(&out)) > 100);
    // A broken model: exit 1, the file named.
    for m in model_sets("warnings") {
        let o = run(&m.empty_obj, &dir.join("e.png"), &[]);
        assert_eq!(o.status.code(), Some(1));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("empty.obj") && e.contains("no faces"), "{e}");
    }
    // --view belongs to models.
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bench/phong_spheres.toml");
    let o = run(&scene, &dir.join("s.png"), &["--view", "top"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("model file"));
    // The output may not overwrite an input of the model (its texture).
    std::fs::copy(&out, dir.join("t.png")).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl m\nmap_Kd t.png\n").unwrap();
    let o = run(&obj, &dir.join("t.png"), &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("overwrite an input"));
}

/// The rows and columns of `img` whose alpha is not 0: (width, height).
fn alpha_extent(img: &image::RgbaImage) -> (u32, u32) {
    let (mut x0, mut x1, mut y0, mut y1) = (u32::MAX, 0, u32::MAX, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if p.0[3] > 0 {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x + 1), y0.min(y), y1.max(y + 1));
        }
    }
    assert!(x1 > x0, "nothing covered");
    (x1 - x0, y1 - y0)
}

/// A box of half-extents `half` written as a plain OBJ in `dir`.
fn write_box_obj(dir: &Path, name: &str, half: [f32; 3]) -> std::path::PathBuf {
    let obj = dir.join(name);
    let text = fixtures::obj_text(
        &fixtures::box_mesh(half),
        &fixtures::ObjStyle {
            header: "",
            materials: &[],
            quads: false,
            normal_scale: 1.0,
        },
    );
    std::fs::write(&obj, text).unwrap();
    obj
}

#[test]
fn up_z_stands_a_z_up_model_upright_and_the_background_can_be_transparent() {
    let dir = temp_dir("up");
    let obj = write_box_obj(&dir, "tower.obj", [0.5, 0.5, 1.5]);
    let run = |up: &str, out: &Path| {
        let o = parvo()
            .arg("render")
            .arg(&obj)
            .arg("-o")
            .arg(out)
            .args(["--width", "64", "--height", "64", "--view", "front"])
            .args(["--background", "transparent", "--up", up])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(out).unwrap();
        assert!(img.color().has_alpha(), "{:?}", img.color());
        img.to_rgba8()
    };
    let (w, h) = alpha_extent(&run("z", &dir.join("z.png")));
    assert!(h > 2 * w, "--up z: {w} x {h}");
    let (w, h) = alpha_extent(&run("y", &dir.join("y.png")));
    assert!(w.abs_diff(h) <= 1, "--up y: {w} x {h}");
    // A bad value is a usage error naming the choices.
    let o = parvo()
        .arg("render")
        .arg(&obj)
        .args(["-o", "x.png", "--up", "x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--up") && e.contains('z'), "{e}");
}

#[test]
fn shadows_and_ground_darken_the_ground_under_the_model() {
    let dir = temp_dir("shadows");
    let obj = write_box_obj(&dir, "cube.obj", [0.5, 0.5, 0.5]);
    let run = |extra: &[&str], out: &Path| {
        let o = parvo()
            .arg("render")
            .arg(&obj)
            .arg("-o")
            .arg(out)
            .args(["--width", "96", "--height", "72"])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        image::open(out).unwrap().to_rgb8()
    };
    let lit = run(&["--ground"], &dir.join("lit.png"));
    let shadowed = run(&["--ground", "--shadows"], &dir.join("shadow.png"));
    // The model is the same; some ground pixels get darker, none lighter.
    let (mut darker, mut lighter) = (0, 0);
    for (a, b) in lit.pixels().zip(shadowed.pixels()) {
        let (sa, sb) = (
            a.0.iter().map(|&v| v as u32).sum::<u32>(),
            b.0.iter().map(|&v| v as u32).sum::<u32>(),
        );
        if sb + 3 < sa {
            darker += 1;
        } else if sb > sa + 3 {
            lighter += 1;
        }
    }
    assert!(darker > 50, "{darker} pixels in shadow");
    assert_eq!(lighter, 0);
    // A scene file refuses them with a pointer to `shadows = true`.
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[image]\nwidth = 4\nheight = 4\n").unwrap();
    let o = parvo()
        .arg("render")
        .arg(&scene)
        .args(["-o"])
        .arg(dir.join("s.png"))
        .arg("--shadows")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("shadows = true"));
}
