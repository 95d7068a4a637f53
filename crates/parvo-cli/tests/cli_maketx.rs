//! `parvo maketx` and `parvo info` on its output, and renders from the
//! tiled file against renders from the original PNG.

use parvo::{psnr_srgb, ColorSpace, Image, LoadOptions, Mask, Rgb8View, SampleFormat};
use std::path::Path;

mod common;
use common::{parvo, s, stderr, temp_dir};

/// A smooth colour texture with some detail, so that every level differs.
fn write_texture(path: &Path, w: u32, h: u32) {
    Image::from_fn(w, h, 3, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
        let checks = ((x / 8 + y / 8) % 2) as f32;
        [
            0.5 + 0.4 * (std::f32::consts::TAU * u).sin(),
            0.2 + 0.6 * v,
            0.3 + 0.5 * checks * (1.0 - u),
            1.0,
        ]
    })
    .unwrap()
    .save(path)
    .unwrap();
}

#[test]
fn maketx_writes_a_tiled_mip_mapped_file_that_info_describes() {
    let dir = temp_dir("maketx");
    let input = dir.join("in.png");
    write_texture(&input, 300, 70);
    let out = dir.join("in.exr");
    let o = parvo(&["maketx", s(&input), "-o", s(&out), "--tile", "32"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("9 levels, 32x32 tiles, half"), "{stdout}");
    assert_eq!(stdout.lines().count(), 10, "{stdout}");

    let o = parvo(&["info", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = String::from_utf8_lossy(&o.stdout);
    for want in [
        "size:         300 x 70",
        "tiled:        32 x 32 tiles, half",
        "stored:       mip-mapped, sizes rounded down",
        "wrap modes:   periodic,periodic",
        "stored levels: 9",
        "level  0:   300 x 70",
        "level  3:    37 x 8",
        "level  8:     1 x 1",
    ] {
        assert!(info.contains(want), "missing {want:?} in\n{info}");
    }
    // A PNG has no tiled section.
    let o = parvo(&["info", s(&input)]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("tiled:"));

    // Options: float samples, another kernel and wrap mode.
    let out2 = dir.join("f.exr");
    let o = parvo(&[
        "maketx",
        s(&input),
        "-o",
        s(&out2),
        "--format",
        "float",
        "--kernel",
        "lanczos",
        "--wrap",
        "mirror",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = String::from_utf8_lossy(&parvo(&["info", s(&out2)]).stdout).into_owned();
    assert!(info.contains("64 x 64 tiles, float"), "{info}");
    assert!(info.contains("wrap modes:   mirror,mirror"), "{info}");
}

#[test]
fn maketx_refuses_bad_arguments_with_clear_messages() {
    let dir = temp_dir("maketx-bad");
    let input = dir.join("in.png");
    write_texture(&input, 16, 16);
    let cases: [(&[&str], &str); 3] = [
        (&["--tile", "48"], "power of two"),
        (&["-o", "x.png"], "name the output .exr"),
        (&["-o", "noext"], "name the output .exr"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["maketx", s(&input)];
        if !extra.contains(&"-o") {
            args.extend(["-o", "never.exr"]);
        }
        args.extend(extra);
        let o = parvo(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    // Never the input itself.
    let exr_in = dir.join("in.exr");
    assert!(parvo(&["maketx", s(&input), "-o", s(&exr_in)])
        .status
        .success());
    let before = std::fs::read(&exr_in).unwrap();
    let o = parvo(&["maketx", s(&exr_in), "-o", s(&exr_in)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&exr_in).unwrap(), before);
    // A missing input names the file.
    let o = parvo(&["maketx", "nope.png", "-o", s(&dir.join("o.exr"))]);
    assert!(stderr(&o).contains("nope.png"), "{}", stderr(&o));
}

fn scene(texture: &str, filter: &str) -> String {
    format!(
        r#"
[camera]
eye = [0.0, 1.0, 0.0]
target = [0.0, 0.8263518223330697, -0.984807753012208]
up = [0.0, 1.0, 0.0]
fov_y = 60.0

[image]
width = 240
height = 135

[textures.t]
file = "{texture}"
filter = "{filter}"

[materials.m]
unlit = true
layers = [{{ texture = "t", mode = "replace" }}]

[[objects]]
material = "m"
plane = {{ size = [200.0, 200.0], uv_repeat = [40.0, 40.0] }}
"#
    )
}

/// The render of a texture from its tiled file matches the render from the
/// PNG: the levels are the same pyramid, rounded to half (and sampled from
/// float instead of the sampler's 16-bit copy of 8-bit levels).
#[test]
fn renders_from_the_tiled_file_match_renders_from_the_png() {
    let dir = temp_dir("maketx-render");
    let png = dir.join("tex.png");
    write_texture(&png, 256, 256);
    let exr = dir.join("tex.exr");
    assert!(parvo(&["maketx", s(&png), "-o", s(&exr)]).status.success());
    for filter in ["trilinear", "ewa"] {
        let mut out = Vec::new();
        for tex in ["tex.png", "tex.exr"] {
            let sc = dir.join(format!("{tex}.{filter}.toml"));
            std::fs::write(&sc, scene(tex, filter)).unwrap();
            let img = dir.join(format!("{tex}.{filter}.png"));
            let o = parvo(&["render", s(&sc), "-o", s(&img)]);
            assert!(o.status.success(), "{}", stderr(&o));
            out.push(Image::open(&img, &LoadOptions::default()).unwrap());
        }
        let (a, b) = (&out[0], &out[1]);
        let view = |i| Rgb8View::from_image(i).unwrap();
        let db = psnr_srgb(&view(a), &view(b), &Mask::All).unwrap();
        assert!(db >= 50.0, "{filter}: {db:.2} dB");
        // Not trivially equal: the textured plane covers the frame's lower part.
        assert!(a.data() != &parvo::TexelData::U8(vec![0; a.data().len()]));
    }
}

/// A tiled `in.exr` seen from above, filling the frame: levels 1 and 2
/// (several MiB of tiles) are sampled.
const TOP_DOWN: &str = r#"
[camera]
eye = [0.0, 1.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_y = 90.0
[image]
width = 480
height = 480
[textures.t]
file = "in.exr"
filter = "trilinear"
[materials.m]
unlit = true
layers = [{ texture = "t", mode = "replace" }]
[[objects]]
material = "m"
plane = { size = [2.0, 2.0] }
"#;

#[test]
fn the_texture_cache_cap_does_not_change_the_render_and_stats_report_it() {
    let dir = temp_dir("maketx-cache");
    let input = dir.join("in.png");
    write_texture(&input, 1024, 1024);
    let tx = dir.join("in.exr");
    assert!(parvo(&["maketx", s(&input), "-o", s(&tx), "--tile", "16"])
        .status
        .success());
    let scene_path = dir.join("s.toml");
    let text = TOP_DOWN;
    std::fs::write(&scene_path, text).unwrap();
    let render = |name: &str, mib: &str| {
        let out = dir.join(name);
        let o = parvo(&[
            "render",
            s(&scene_path),
            "-o",
            s(&out),
            "--texture-cache-mib",
            mib,
            "--stats",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let line = String::from_utf8_lossy(&o.stdout).into_owned();
        let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
        (std::fs::read(&out).unwrap(), v)
    };
    let (small, st) = render("small.png", "1");
    let (big, bt) = render("big.png", "4096");
    assert_eq!(small, big, "the cache's cap changed the image");
    let c = &st["texture_cache"];
    assert_eq!(c["capacity_bytes"], 1 << 20);
    assert!(c["tiles_read"].as_u64().unwrap() > 0, "{c}");
    assert!(c["evictions"].as_u64().unwrap() > 0, "{c}");
    assert!(
        c["peak_resident_bytes"].as_u64().unwrap() <= (1 << 20) + 16 * 16 * 12 + 64,
        "{c}"
    );
    assert_eq!(bt["texture_cache"]["evictions"], 0);
    assert!(c["files"][0]["path"].as_str().unwrap().ends_with("in.exr"));
    // A bad cap is refused.
    let o = parvo(&[
        "render",
        s(&scene_path),
        "-o",
        s(&dir.join("x.png")),
        "--texture-cache-mib",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `[texture_cache] max_mib` in a scene sets the cache's cap; the flag, when
/// given, wins; without either the cap is the default 1024 MiB.
#[test]
fn a_scene_sets_the_texture_cache_cap_and_the_flag_overrides_it() {
    let dir = temp_dir("maketx-scene-cap");
    let input = dir.join("in.png");
    write_texture(&input, 1024, 1024);
    let tx = dir.join("in.exr");
    assert!(parvo(&["maketx", s(&input), "-o", s(&tx), "--tile", "16"])
        .status
        .success());
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, TOP_DOWN).unwrap();
    let capped = dir.join("capped.toml");
    std::fs::write(&capped, format!("[texture_cache]\nmax_mib = 1\n{TOP_DOWN}")).unwrap();
    let render = |scene: &Path, out: &str, flag: &[&str]| {
        let out = dir.join(out);
        let mut args = vec!["render", s(scene), "-o", s(&out), "--stats"];
        args.extend_from_slice(flag);
        let o = parvo(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let line = String::from_utf8_lossy(&o.stdout).into_owned();
        let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
        (std::fs::read(&out).unwrap(), v["texture_cache"].clone())
    };
    let (a, ca) = render(&capped, "a.png", &[]);
    assert_eq!(ca["capacity_bytes"], 1 << 20, "{ca}");
    assert!(ca["evictions"].as_u64().unwrap() > 0, "{ca}");
    let (b, cb) = render(&capped, "b.png", &["--texture-cache-mib", "4096"]);
    assert_eq!(cb["capacity_bytes"], 4096u64 << 20, "{cb}");
    assert_eq!(cb["evictions"], 0, "{cb}");
    let (c, cc) = render(&plain, "c.png", &[]);
    assert_eq!(cc["capacity_bytes"], 1u64 << 30, "{cc}");
    assert!(a == b && b == c, "the cache's cap changed the image");
    // A cap out of range is an error naming the field and its line.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, format!("[texture_cache]\nmax_mib = 0\n{TOP_DOWN}")).unwrap();
    let o = parvo(&["render", s(&bad), "-o", s(&dir.join("x.png"))]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml") && e.contains("line 1") && e.contains("texture_cache.max_mib"),
        "{e}"
    );
    assert!(!dir.join("x.png").exists());
}

#[test]
fn auto_tx_converts_untiled_textures_once_into_the_folder() {
    let dir = temp_dir("maketx-auto");
    let input = dir.join("in.png");
    write_texture(&input, 256, 128);
    let scene_path = dir.join("s.toml");
    std::fs::write(&scene_path, scene("in.png", "trilinear")).unwrap();
    let folder = dir.join("txcache");
    let render = |name: &str, auto: bool| {
        let out = dir.join(name);
        let mut args = vec!["render", s(&scene_path), "-o", s(&out), "--stats"];
        let flag = format!("--auto-tx={}", folder.display());
        if auto {
            args.push(&flag);
        }
        let o = parvo(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let line = String::from_utf8_lossy(&o.stdout).into_owned();
        let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
        (Image::open(&out, &LoadOptions::default()).unwrap(), v)
    };
    let (plain, pv) = render("plain.png", false);
    assert!(pv.get("texture_cache").is_none(), "{pv}");
    let (first, fv) = render("auto1.png", true);
    let made: Vec<_> = std::fs::read_dir(&folder).unwrap().collect();
    assert_eq!(made.len(), 1);
    assert!(fv["texture_cache"]["tiles_read"].as_u64().unwrap() > 0);
    let (second, _) = render("auto2.png", true);
    assert_eq!(
        std::fs::read_dir(&folder).unwrap().count(),
        1,
        "converted again"
    );
    assert_eq!(first.data(), second.data());
    let (a, b) = (
        Rgb8View::from_image(&first).unwrap(),
        Rgb8View::from_image(&plain).unwrap(),
    );
    let db = psnr_srgb(&a, &b, &Mask::All).unwrap();
    assert!(db > 50.0, "auto-tx render {db:.1} dB from the PNG render");
}
