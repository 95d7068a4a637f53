//! The messages of `parvo render` for inputs and options it cannot use: each
//! says what is wrong and what to change, with the exit-code convention
//! (1 bad input, 2 usage). Every file is written here, in a temporary folder.

mod common;

use common::{parvo, s, stderr, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Output;

/// A scene with one plane lit by one point light (renders in milliseconds).
const SCENE: &str = "[image]\nwidth = 16\nheight = 12\n\n\
    [materials.m]\nm_diff = [0.8, 0.8, 0.8]\n\n\
    [[objects]]\nplane = { size = [2.0, 2.0] }\nmaterial = \"m\"\n\n\
    [[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 4.0]\n";

/// One triangle.
const OBJ: &str = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A `w x h` RGB PNG.
fn png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, 7]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// Asserts the exit code, one `parvo: error:` line (or clap's `error:`)
/// and every needle in stderr; returns stderr.
#[track_caller]
fn fails_with(o: &Output, code: i32, needles: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected `{n}` in: {e}");
    }
    e
}

fn render(input: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", s(input), "-o", s(out)];
    args.extend_from_slice(extra);
    parvo(&args)
}

#[test]
fn unsupported_files_say_so_and_list_what_is_supported() {
    let d = temp_dir("unsupported");
    let out = d.join("out.png");
    let mut binary_stl = vec![0u8; 84 + 50];
    binary_stl[80] = 1; // one triangle
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            write(
                &d,
                "part.stl",
                "solid part\n facet normal 0 0 1\n  outer loop\n",
            ),
            "STL model",
        ),
        (write(&d, "binary.stl", &binary_stl), "binary STL model"),
        // By the extension alone: an empty STL.
        (write(&d, "empty.stl", ""), "STL model"),
        (
            write(
                &d,
                "cloud.ply",
                "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n",
            ),
            "PLY model",
        ),
        (
            write(&d, "rig.fbx", b"Kaydara FBX Binary  \0\x1a\0\xe8\x1c\0\0"),
            "FBX model",
        ),
        (write(&d, "photo.png", png(4, 4)), "PNG image"),
        // The first bytes decide, whatever the name: a PNG called .toml.
        (write(&d, "picture.toml", png(4, 4)), "PNG image"),
        (
            write(&d, "photo.jpg", [0xFFu8, 0xD8, 0xFF, 0xE0, 0, 16]),
            "JPEG image",
        ),
        (
            write(&d, "sky.hdr", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n"),
            "Radiance HDR image",
        ),
        (
            write(&d, "look.exr", [0x76u8, 0x2F, 0x31, 0x01, 2, 0]),
            "OpenEXR image",
        ),
        (
            write(&d, "paint.mtl", "newmtl red\nKd 1 0 0\n"),
            "material library (.mtl)",
        ),
        // A material library under a scene's name is still one.
        (
            write(&d, "mats.toml", "# exported\nnewmtl red\nKd 1 0 0\n"),
            ".mtl",
        ),
    ];
    for (file, what) in &cases {
        let e = fails_with(
            &render(file, &out, &[]),
            1,
            &[
                "parvo: error: ",
                s(file),
                *what,
                "scene files (.toml",
                ".obj",
                ".gltf",
                ".glb",
            ],
        );
        assert!(e.contains("unsupported format"), "{e}");
        // Not the TOML parser's words.
        assert!(!e.contains("line 1") && !e.contains("TOML"), "{e}");
    }
    // Models under another extension are told to be renamed.
    let renamed = [
        (write(&d, "tri.toml", OBJ), ".obj"),
        (write(&d, "tri.model", b"glTF\x02\0\0\0\x0c\0\0\0"), ".glb"),
    ];
    for (file, ext) in &renamed {
        fails_with(
            &render(file, &out, &[]),
            1,
            &[s(file), "rename it to", *ext],
        );
    }
    // The supported kinds still render.
    let scene = write(&d, "ok.toml", SCENE);
    let o = render(&scene, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let obj = write(&d, "tri.obj", OBJ);
    let o = render(
        &obj,
        &d.join("tri.png"),
        &["--width", "16", "--height", "16"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_output_folder_is_checked_before_anything_is_read() {
    let d = temp_dir("outpath");
    let scene = write(&d, "ok.toml", SCENE);
    // A missing folder fails at once and names it, even before a broken
    // scene is parsed.
    let missing = d.join("renders").join("frame.png");
    let broken = write(&d, "broken.toml", "[[[ not toml");
    for input in [&scene, &broken] {
        fails_with(
            &render(input, &missing, &[]),
            1,
            &[
                "parvo: error: ",
                &format!(
                    "the output folder {} does not exist",
                    d.join("renders").display()
                ),
            ],
        );
    }
    assert!(!d.join("renders").exists());
    // A file where the folder should be.
    let file = write(&d, "notes.txt", "x");
    fails_with(
        &render(&scene, &file.join("out.png"), &[]),
        1,
        &["notes.txt", "is not a folder"],
    );
    // A folder where the file should be.
    std::fs::create_dir(d.join("dir.png")).unwrap();
    fails_with(
        &render(&scene, &d.join("dir.png"), &[]),
        1,
        &["dir.png", "is a folder"],
    );
    // An input as the output: a texture of the scene.
    write(&d, "t.png", png(8, 8));
    let textured = write(
        &d,
        "textured.toml",
        format!(
            "{}\n[textures.t]\nfile = \"t.png\"\n[materials.tm]\n\
             layers = [{{ texture = \"t\", mode = \"modulate\" }}]\n",
            SCENE.replace("material = \"m\"", "material = \"tm\"")
        ),
    );
    let before = std::fs::read(d.join("t.png")).unwrap();
    fails_with(
        &render(&textured, &d.join("t.png"), &[]),
        1,
        &["t.png", "overwrite an input"],
    );
    assert_eq!(std::fs::read(d.join("t.png")).unwrap(), before);
    // A folder that cannot be written to.
    let locked = d.join("locked");
    std::fs::create_dir(&locked).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        if std::fs::write(locked.join("probe"), "x").is_ok() {
            println!("skipped the read-only folder case: this user (root?) writes anyway");
        } else {
            fails_with(
                &render(&scene, &locked.join("out.png"), &[]),
                1,
                &["cannot write to the output folder", "locked"],
            );
        }
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    // No check left a file behind.
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "broken.toml",
            "dir.png",
            "locked",
            "notes.txt",
            "ok.toml",
            "t.png",
            "textured.toml"
        ]
    );
}

#[test]
fn limit_errors_name_the_flag_or_the_field() {
    let d = temp_dir("limits");
    let out = d.join("out.png");
    let wide = write(
        &d,
        "wide.toml",
        SCENE.replace("width = 16", "width = 40000"),
    );
    let e = fails_with(
        &render(&wide, &out, &[]),
        1,
        &[
            "wide.toml",
            "40000x12",
            "limited to 32768",
            "lower --width/--height or [image] width/height",
        ],
    );
    assert!(!e.contains("RenderLimits"), "{e}");
    let scene = write(&d, "ok.toml", SCENE);
    let e = fails_with(
        &render(&scene, &out, &["--width", "30000", "--height", "30000"]),
        1,
        &["30000x30000", "frame memory", "lower --width/--height"],
    );
    assert!(!e.contains("RenderLimits"), "{e}");
    let many = write(
        &d,
        "many.toml",
        SCENE.replace("height = 12", "height = 12\nspp = 5000"),
    );
    let e = fails_with(
        &render(&many, &out, &[]),
        1,
        &[
            "5000 samples",
            "limited to 4096",
            "lower --spp or [image] spp",
        ],
    );
    assert!(!e.contains("RenderLimits"), "{e}");
    // A texture over --max-texture-mib (600 x 600 RGB is 1.03 MiB).
    write(&d, "big.png", png(600, 600));
    let textured = write(
        &d,
        "textured.toml",
        format!(
            "{}\n[textures.t]\nfile = \"big.png\"\n[materials.tm]\n\
             layers = [{{ texture = \"t\", mode = \"modulate\" }}]\n",
            SCENE.replace("material = \"m\"", "material = \"tm\"")
        ),
    );
    fails_with(
        &render(&textured, &out, &["--max-texture-mib", "1"]),
        1,
        &["big.png", "limit of 1048576 bytes", "--max-texture-mib"],
    );
    let o = render(&textured, &out, &["--max-texture-mib", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_option_values_are_usage_errors_that_say_what_is_expected() {
    let d = temp_dir("usage");
    let scene = write(&d, "ok.toml", SCENE);
    let out = d.join("out.png");
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--width", "-5"],
            &[
                "--width",
                "-5 is not a size: expected a whole number from 1 to 32768",
            ],
        ),
        (
            &["--height", "0"],
            &["--height", "0 is out of range", "1 to 32768"],
        ),
        (&["--width", "100000"], &["--width", "out of range"]),
        (&["--width", "wide"], &["wide is not a size"]),
        (&["--spp", "0"], &["--spp", "1 to 4096"]),
        (&["--spp", "100000"], &["--spp", "1 to 4096"]),
        (&["--threads", "0"], &["--threads", "1 to 1024"]),
        (&["--max-aniso", "0.5"], &["--max-aniso", "1 to 1024"]),
        (&["--repeat", "-1"], &["--repeat", "not a count"]),
        (
            &["--max-texture-mib", "0"],
            &["--max-texture-mib", "out of range"],
        ),
        (
            &["--filter", "cubic"],
            &["cubic", "nearest", "trilinear", "ewa"],
        ),
        (
            &["--debug", "sparkles"],
            &["sparkles", "mip-level", "normals"],
        ),
        (&["--widht", "5"], &["--widht"]),
    ];
    for (args, needles) in cases {
        let e = fails_with(&render(&scene, &out, args), 2, needles);
        assert!(e.starts_with("error: "), "{e}");
    }
    let o = render(&d.join("t.obj"), &out, &["--turntable", "0"]);
    fails_with(&o, 2, &["--turntable", "out of range"]);
    // The same value in a scene file is bad input: exit code 1.
    let neg = write(&d, "neg.toml", SCENE.replace("width = 16", "width = 0"));
    fails_with(&render(&neg, &out, &[]), 1, &["neg.toml", "at least 1"]);
    assert!(!out.exists());
}

#[test]
fn render_help_shows_every_default_and_a_legend_for_each_debug_view() {
    let o = parvo(&["render", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for needle in [
        // Size, for scenes and for models.
        "[default: the scene's [image] width, else 640; models: 640]",
        "[default: the scene's [image] height, else 360; models: 480]",
        "[default: the scene's [image] spp, else 1; models: 1]",
        "else trilinear; models: trilinear]",
        "else 16]",
        "[default: all cores]",
        "[default: iso]",
        "[default: one frame]",
        "[default: 4096]",
        "[default: off]",
        "[default: 1]",
    ] {
        assert!(help.contains(needle), "`{needle}` missing from:\n{help}");
    }
    // One line for each debug view and each filter.
    for view in ["off", "mip-level", "anisotropy", "uv", "normals"] {
        let line = help
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("- {view}:")))
            .unwrap_or_else(|| panic!("no legend for --debug {view}:\n{help}"));
        assert!(line.len() > view.len() + 20, "{line}");
    }
    for filter in ["nearest", "bilinear", "trilinear", "fpa", "ewa"] {
        assert!(
            help.lines()
                .any(|l| l.trim_start().starts_with(&format!("- {filter}:"))),
            "no legend for --filter {filter}:\n{help}"
        );
    }
}

#[test]
fn the_readme_documents_the_exit_codes_and_the_texture_limit() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    for needle in ["code 1", "code 2", "--max-texture-mib"] {
        assert!(readme.contains(needle), "README lacks `{needle}`");
    }
}

#[test]
fn no_arguments_says_where_the_showcase_went() {
    let d = temp_dir("showcase");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_parvo"))
        .current_dir(&d)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let full = d.canonicalize().unwrap().join("showcase.png");
    assert!(full.is_file());
    // Said even though stderr is not a terminal here.
    assert!(
        e.contains(&format!(
            "rendered the showcase scene to {}",
            full.display()
        )),
        "{e}"
    );
}

#[test]
fn strict_turns_warnings_into_errors_without_writing_the_image() {
    let d = temp_dir("strict");
    // A texture coordinate index past the end: one warning, then it renders.
    let obj = write(
        &d,
        "past.obj",
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
    );
    let out = d.join("past.png");
    let o = render(&obj, &out, &["--width", "16", "--height", "12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("parvo: warning:") && e.contains("texture coordinate 2"),
        "{e}"
    );
    assert!(out.is_file());
    let strict = d.join("strict.png");
    fails_with(
        &render(
            &obj,
            &strict,
            &["--width", "16", "--height", "12", "--strict"],
        ),
        1,
        &[
            "parvo: error: --strict: 1 warning(s)",
            "past.obj: line 5",
            "texture coordinate 2",
        ],
    );
    assert!(!strict.exists(), "--strict wrote the image");
}

#[test]
fn an_edge_on_model_warns_that_the_frame_is_blank() {
    let d = temp_dir("blank");
    // A flat square in the xz plane, seen from the front: exactly edge-on.
    let obj = write(
        &d,
        "flat.obj",
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 2 3 4\n",
    );
    let out = d.join("edge.png");
    let args = ["--width", "32", "--height", "24", "--view", "0,0"];
    let o = render(&obj, &out, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("parvo: warning:") && e.contains("almost nothing") && e.contains("edge-on"),
        "{e}"
    );
    assert!(out.is_file(), "the blank frame is still written");
    // From above it shows, and says nothing.
    let o = render(
        &obj,
        &d.join("top.png"),
        &["--width", "32", "--height", "24", "--view", "top"],
    );
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
    // With --strict the blank frame is an error, and nothing is written.
    let strict = d.join("strict.png");
    let mut with_strict = args.to_vec();
    with_strict.push("--strict");
    fails_with(
        &render(&obj, &strict, &with_strict),
        1,
        &["--strict:", "almost nothing"],
    );
    assert!(!strict.exists());
}

#[test]
fn cull_backfaces_makes_an_obj_single_sided() {
    let d = temp_dir("cull");
    // One square facing +z, seen from behind (azimuth 180).
    let obj = write(
        &d,
        "sq.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n",
    );
    let args = ["--width", "32", "--height", "24", "--view", "180,0"];
    let o = render(&obj, &d.join("two.png"), &args);
    assert!(
        o.status.success() && !stderr(&o).contains("almost nothing"),
        "{}",
        stderr(&o)
    );
    let mut culled = args.to_vec();
    culled.push("--cull-backfaces");
    let o = render(&obj, &d.join("one.png"), &culled);
    assert!(
        o.status.success() && stderr(&o).contains("almost nothing"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn serve_takes_a_texture_cache_cap_and_checks_it() {
    // Out of range: a usage error before anything listens.
    let o = parvo(&["serve", "--texture-cache-mib", "0"]);
    fails_with(
        &o,
        2,
        &["--texture-cache-mib", "0 is out of range", "1 to 1048576"],
    );
    let o = parvo(&["serve", "--texture-cache-mib", "lots"]);
    fails_with(&o, 2, &["--texture-cache-mib"]);
    // Accepted: the run goes on to listening, here on a loopback port
    // this test holds (so it never serves).
    let held = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = held.local_addr().unwrap().port().to_string();
    let o = parvo(&["serve", "--texture-cache-mib", "8", "--port", &port]);
    fails_with(
        &o,
        1,
        &[
            "parvo: error:",
            &format!("cannot listen on 127.0.0.1:{port}"),
        ],
    );
    drop(held);
    let help = parvo(&["serve", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("--texture-cache-mib") && text.contains("[default: 1024]"),
        "{text}"
    );
}
