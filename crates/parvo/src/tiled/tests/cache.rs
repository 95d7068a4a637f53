//! Reading through the texture cache: lookups against the file decoded
//! whole, the cap, statistics, errors mid-render, `--auto-tx`, UDIM sets.

use super::*;
use crate::sampler::LookupInfo;
use crate::sampling::{Filter, Sampler, TexCoord2D, Wrap};
use glam::Vec4;
use std::path::PathBuf;

/// Lookups of every kind: magnified, minified, anisotropic, sheared, across
/// the edges, far outside [0, 1].
fn lookups(n: u32) -> Vec<TexCoord2D> {
    (0..n)
        .map(|i| {
            let r = |k: u32| (hash(i, k, 77) % 100_000) as f32 / 100_000.0;
            let scale = (r(1) * 12.0 - 9.0).exp2();
            let aniso = 1.0 + r(2) * 15.0;
            let angle = r(3) * std::f32::consts::TAU;
            let (s, c) = angle.sin_cos();
            TexCoord2D {
                u: r(4) * 3.0 - 1.0,
                v: r(5) * 3.0 - 1.0,
                dudx: c * scale * aniso,
                dvdx: s * scale * aniso,
                dudy: -s * scale + r(6) * scale,
                dvdy: c * scale,
            }
        })
        .collect()
}

fn samplers() -> Vec<Sampler> {
    let mut out = Vec::new();
    for filter in [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
        Filter::Ewa,
        Filter::Area,
    ] {
        for (wrap_u, wrap_v) in [
            (Wrap::Repeat, Wrap::Repeat),
            (Wrap::ClampToEdge, Wrap::MirroredRepeat),
            (Wrap::ClampToBorder, Wrap::Repeat),
        ] {
            out.push(Sampler {
                filter,
                wrap_u,
                wrap_v,
                border: Vec4::new(0.25, 0.5, 0.75, 1.0),
                ..Sampler::default()
            });
        }
    }
    out
}

fn sample_all(p: &MipPyramid, s: &Sampler, coords: &[TexCoord2D]) -> Vec<[u32; 4]> {
    let mut out = vec![Vec4::ZERO; coords.len()];
    // In batches of a few, as the renderer calls it.
    for (c, o) in coords.chunks(7).zip(out.chunks_mut(7)) {
        s.sample_batch(p, c, o);
    }
    out.iter().map(|v| v.to_array().map(f32::to_bits)).collect()
}

fn cached(path: &Path, cache: &TextureCache) -> MipPyramid {
    MipPyramid::open_cached(path, &LoadOptions::default(), &MipOptions::default(), cache).unwrap()
}

#[test]
fn cached_lookups_equal_the_whole_file_for_every_filter_wrap_and_cache_size() {
    let d = Dir::new("cached-eq");
    let coords = lookups(400);
    for (c, w, h, tile, format) in [
        // Half files without alpha are cached as halves, the others as floats.
        (4u8, 200u32, 120u32, 16u32, TxFormat::Half),
        (3, 96, 160, 32, TxFormat::Float),
        (3, 96, 160, 32, TxFormat::Half),
        (2, 64, 64, 8, TxFormat::Half),
        (1, 50, 30, 16, TxFormat::Float),
        (1, 50, 30, 16, TxFormat::Half),
    ] {
        let img = noise(w, h, c, SampleFormat::U8, ColorSpace::Srgb);
        let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
        let path = d.0.join(format!("t{c}-{format:?}.exr"));
        p.write_tx(&path, &tx(tile, format, MipOptions::default()))
            .unwrap();
        let whole = open(&path).unwrap();
        assert!(!whole.is_cached());
        // A cache far too small for the file (every tile evicted at once),
        // one of a few tiles, and one that holds it all.
        let tiny = TextureCache::new(1);
        let some = TextureCache::new(6 * (tile * tile * c as u32 * 4) as u64);
        let big = TextureCache::new(1 << 30);
        let views: Vec<MipPyramid> = [&tiny, &some, &big]
            .iter()
            .map(|cache| cached(&path, cache))
            .collect();
        assert!(views.iter().all(MipPyramid::is_cached));
        assert_eq!(views[0].sizes(), whole.sizes());
        assert_eq!(
            (views[0].width(), views[0].height(), views[0].channels()),
            (w, h, c)
        );
        for s in samplers() {
            let want = sample_all(&whole, &s, &coords);
            for (k, v) in views.iter().enumerate() {
                let got = sample_all(v, &s, &coords);
                let bad = want.iter().zip(&got).position(|(a, b)| a != b);
                assert!(
                    bad.is_none(),
                    "{c} channels, {:?} {:?}/{:?}, cache {k}: lookup {} differs",
                    s.filter,
                    s.wrap_u,
                    s.wrap_v,
                    bad.unwrap()
                );
            }
        }
        for v in &views {
            assert!(v.take_error().is_none());
        }
        let t = tiny.stats();
        assert!(t.evictions > 0 && t.tiles_read > t.files[0].tiles, "{t:?}");
    }
}

#[test]
fn cached_lookups_do_not_depend_on_the_thread_count() {
    let d = Dir::new("cached-threads");
    let p = MipPyramid::build(
        noise(256, 192, 4, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    let path = d.0.join("t.exr");
    p.write_tx(&path, &tx(16, TxFormat::Half, MipOptions::default()))
        .unwrap();
    let coords = lookups(3000);
    let s = Sampler {
        filter: Filter::Fpa,
        ..Sampler::default()
    };
    let run = |threads: usize, cap: u64| {
        let cache = TextureCache::new(cap);
        let v = cached(&path, &cache);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            use rayon::prelude::*;
            coords
                .par_chunks(16)
                .flat_map_iter(|c| sample_all(&v, &s, c))
                .collect::<Vec<_>>()
        })
    };
    let one = run(1, 1 << 30);
    assert_eq!(one, run(4, 1 << 30));
    assert_eq!(one, run(4, 20_000));
}

#[test]
fn lookups_through_shared_cursors_equal_lookups_through_fresh_ones() {
    // More files than a `Cursors` keeps, each sampled in batches of a few
    // that share one, in turns (so that cursors are dropped and made again),
    // through a cache of one byte (every tile evicted at once, kept alive
    // only by the cursors).
    let d = Dir::new("cached-cursors");
    let n = crate::sampler::Cursors::FILES + 2;
    let cache = TextureCache::new(1);
    let views: Vec<MipPyramid> = (0..n)
        .map(|i| {
            let c = [1u8, 3, 4][i % 3];
            let img = noise(40 + i as u32, 24, c, SampleFormat::U8, ColorSpace::Srgb);
            let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
            let path = d.0.join(format!("t{i}.exr"));
            p.write_tx(&path, &tx(8, TxFormat::Half, MipOptions::default()))
                .unwrap();
            cached(&path, &cache)
        })
        .collect();
    let coords = lookups(300);
    for s in samplers() {
        let want: Vec<_> = views.iter().map(|v| sample_all(v, &s, &coords)).collect();
        let mut cursors = crate::sampler::Cursors::default();
        let mut got = vec![vec![Vec4::ZERO; coords.len()]; n];
        for (k, c) in coords.chunks(7).enumerate() {
            for (i, v) in views.iter().enumerate() {
                let o = &mut got[i][k * 7..k * 7 + c.len()];
                s.sample_batch_in(v, c, o, &cursors);
            }
            if k % 10 == 9 {
                cursors.clear();
            }
        }
        for i in 0..n {
            let bits: Vec<[u32; 4]> = got[i]
                .iter()
                .map(|v| v.to_array().map(f32::to_bits))
                .collect();
            assert!(
                bits == want[i],
                "{:?} {:?}/{:?}, file {i}",
                s.filter,
                s.wrap_u,
                s.wrap_v
            );
        }
    }
    assert!(views.iter().all(|v| v.take_error().is_none()));
}

#[test]
fn the_cache_keeps_within_its_cap_and_counts_its_work() {
    let d = Dir::new("cached-cap");
    let p = MipPyramid::build(
        noise(512, 512, 3, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    let path = d.0.join("t.exr");
    p.write_tx(&path, &tx(32, TxFormat::Half, MipOptions::default()))
        .unwrap();
    // A tile is resident as premultiplied RGBA floats, 16 bytes a texel.
    let tile_bytes = 32 * 32 * 16u64;
    let cap = 10 * tile_bytes;
    let cache = TextureCache::new(cap);
    let v = cached(&path, &cache);
    assert_eq!(cache.stats().tiles_read, 0, "opening reads no tile");
    let coords = lookups(5000);
    let s = Sampler::default();
    sample_all(&v, &s, &coords);
    let st = cache.stats();
    // Over the cap by at most the tile being loaded (and its record).
    assert!(
        st.peak_resident_bytes <= cap + tile_bytes + 64,
        "peak {} over the cap {cap}",
        st.peak_resident_bytes
    );
    assert!(st.resident_bytes <= cap, "{st:?}");
    assert!(st.evictions > 0 && st.misses >= st.tiles_read, "{st:?}");
    assert_eq!(st.files.len(), 1);
    assert_eq!(st.files[0].path, path);
    assert_eq!(st.files[0].tiles, 16 * 16 + 8 * 8 + 4 * 4 + 2 * 2 + 6);
    assert!(st.bytes_read > 0);
    // With room for everything, a second pass reads nothing more.
    let big = TextureCache::new(1 << 30);
    let v = cached(&path, &big);
    sample_all(&v, &s, &coords);
    let first = big.stats().tiles_read;
    assert!(first > 0);
    sample_all(&v, &s, &coords);
    let again = big.stats();
    assert_eq!(again.tiles_read, first, "{again:?}");
    assert!(again.hits > 0 && again.evictions == 0);
    big.reset_stats();
    assert_eq!(big.stats().tiles_read, 0);
    // Dropping the pyramid gives its memory back.
    drop(v);
    assert_eq!(big.stats().resident_bytes, 0);
    assert!(big.stats().files.is_empty());
}

#[test]
fn a_corrupt_tile_met_while_sampling_is_an_error_naming_the_file_and_tile() {
    let d = Dir::new("cached-corrupt");
    let p = MipPyramid::build(
        noise(128, 128, 4, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    let good = d.0.join("good.exr");
    p.write_tx(&good, &tx(16, TxFormat::Half, MipOptions::default()))
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let broken = d.0.join("broken.exr");
    let coords = lookups(2000);
    let mut met = 0;
    // Flip bytes at places past the offset table (in the tiles' chunks).
    for at in (bytes.len() / 2..bytes.len() - 64).step_by(bytes.len() / 11) {
        let mut b = bytes.clone();
        for v in &mut b[at..at + 48] {
            *v ^= 0xA5;
        }
        std::fs::write(&broken, &b).unwrap();
        let cache = TextureCache::new(1 << 30);
        // Opening reads the header and the offset table only.
        let v = cached(&broken, &cache);
        for s in samplers().iter().step_by(3) {
            sample_all(&v, s, &coords);
        }
        if let Some(e) = v.take_error() {
            let e = e.to_string();
            assert!(e.contains("broken.exr") && e.contains("tile"), "{e}");
            met += 1;
            assert!(v.take_error().is_none(), "the error is taken");
        }
    }
    assert!(met > 0, "no corruption was met");
    // Truncated: refused on opening, naming a tile.
    std::fs::write(&broken, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let e = MipPyramid::open_cached(
        &broken,
        &LoadOptions::default(),
        &MipOptions::default(),
        &TextureCache::new(1 << 20),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("broken.exr") && e.contains("tile"), "{e}");
}

#[test]
fn a_render_that_meets_a_corrupt_tile_fails_with_its_error() {
    let d = Dir::new("cached-render");
    let p = MipPyramid::build(
        noise(256, 256, 3, SampleFormat::U8, ColorSpace::Srgb),
        &MipOptions::default(),
    )
    .unwrap();
    let tex = d.0.join("tex.exr");
    p.write_tx(&tex, &tx(16, TxFormat::Half, MipOptions::default()))
        .unwrap();
    let scene_text = |file: &Path| {
        format!(
            r#"
[camera]
eye = [0.0, 0.0, 2.0]
target = [0.0, 0.0, 0.0]
[image]
width = 96
height = 96
[textures.t]
file = "{}"
filter = "trilinear"
[materials.m]
unlit = true
layers = [{{ texture = "t", mode = "replace" }}]
[[objects]]
material = "m"
plane = {{ size = [2.0, 2.0] }}
rotate = [90.0, 0.0, 0.0]
"#,
            file.display()
        )
    };
    let scene_path = d.0.join("s.toml");
    std::fs::write(&scene_path, scene_text(&tex)).unwrap();
    let scene = crate::Scene::load(&scene_path).unwrap();
    let ok = crate::render(&scene, &crate::RenderOptions::default()).unwrap();
    assert!(ok.stats.coverage > 0.5, "the plane fills the frame");
    // Corrupt every tile of level 0 but keep the header and offsets.
    let bytes = std::fs::read(&tex).unwrap();
    let mut b = bytes.clone();
    let from = bytes.len() / 2;
    for v in &mut b[from..] {
        *v ^= 0x3C;
    }
    let broken = d.0.join("broken.exr");
    std::fs::write(&broken, &b).unwrap();
    std::fs::write(&scene_path, scene_text(&broken)).unwrap();
    let scene = crate::Scene::load(&scene_path).unwrap();
    let e = crate::render(&scene, &crate::RenderOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken.exr") && e.contains("tile"), "{e}");
}

#[test]
fn auto_tx_converts_an_untiled_texture_once_and_reads_it_through_the_cache() {
    let d = Dir::new("auto-tx");
    let png = d.0.join("albedo.png");
    noise(100, 60, 4, SampleFormat::U8, ColorSpace::Srgb)
        .save(&png)
        .unwrap();
    let folder = d.0.join("tx");
    let cache = TextureCache::new(1 << 30);
    assert_eq!(cache.auto_tx(), None);
    cache.set_auto_tx(Some(folder.clone()));
    let load = LoadOptions::default();
    let list = || {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v
    };
    let p = MipPyramid::open_cached(&png, &load, &MipOptions::default(), &cache).unwrap();
    assert!(p.is_cached());
    let files = list();
    assert_eq!(files.len(), 1, "{files:?}");
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("albedo-") && name.ends_with(".exr"),
        "{name}"
    );
    assert_eq!(p.cached_path(), Some(files[0].as_path()));
    let made = std::fs::metadata(&files[0]).unwrap().modified().unwrap();
    // Opened again (another cache, as in another run): found, not rebuilt.
    let again = TextureCache::new(1 << 30);
    again.set_auto_tx(Some(folder.clone()));
    let q = MipPyramid::open_cached(&png, &load, &MipOptions::default(), &again).unwrap();
    assert_eq!(list(), files);
    assert_eq!(
        std::fs::metadata(&files[0]).unwrap().modified().unwrap(),
        made
    );
    // Its lookups are those of the converted file, and near the PNG's.
    let direct = open(&files[0]).unwrap();
    let from_png = MipPyramid::open(&png, &load, &MipOptions::default()).unwrap();
    let coords = lookups(300);
    let s = Sampler::default();
    assert_eq!(
        sample_all(&q, &s, &coords),
        sample_all(&direct, &s, &coords)
    );
    let mut a = vec![Vec4::ZERO; coords.len()];
    let mut b = a.clone();
    s.sample_batch(&q, &coords, &mut a);
    s.sample_batch(&from_png, &coords, &mut b);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x - *y).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(worst < 2e-3, "worst difference {worst}");
    // Other settings, or another input, make another file.
    let linear = LoadOptions {
        color_space: Some(ColorSpace::Linear),
        ..load
    };
    MipPyramid::open_cached(&png, &linear, &MipOptions::default(), &cache).unwrap();
    assert_eq!(list().len(), 2);
    noise(100, 61, 4, SampleFormat::U8, ColorSpace::Srgb)
        .save(&png)
        .unwrap();
    MipPyramid::open_cached(&png, &load, &MipOptions::default(), &cache).unwrap();
    assert_eq!(list().len(), 3);
    // Without auto-tx an untiled file is an in-memory pyramid, as before.
    cache.set_auto_tx(None);
    let m = MipPyramid::open_cached(&png, &load, &MipOptions::default(), &cache).unwrap();
    assert!(!m.is_cached());
}

/// A solid 8-bit sRGB RGB image.
fn solid(w: u32, h: u32, rgb: [f32; 3]) -> Image {
    Image::from_fn(w, h, 3, SampleFormat::U8, ColorSpace::Srgb, |_, _| {
        [rgb[0], rgb[1], rgb[2], 1.0]
    })
    .unwrap()
}

#[test]
fn a_udim_set_samples_each_tile_and_reports_the_missing_ones() {
    let d = Dir::new("udim");
    // 1001 and 1011 as PNGs, 1002 as a tiled file; no 1012; a stray name.
    solid(32, 32, [1.0, 0.0, 0.0])
        .save(&d.0.join("albedo.1001.png"))
        .unwrap();
    solid(16, 16, [0.0, 0.0, 1.0])
        .save(&d.0.join("albedo.1011.png"))
        .unwrap();
    let green = MipPyramid::build(solid(64, 64, [0.0, 1.0, 0.0]), &MipOptions::default()).unwrap();
    // (A tiled file is found by its bytes, whatever its name.)
    let g = d.0.join("g.exr");
    green
        .write_tx(&g, &tx(16, TxFormat::Half, MipOptions::default()))
        .unwrap();
    std::fs::rename(&g, d.0.join("albedo.1002.png")).unwrap();
    solid(8, 8, [1.0, 1.0, 1.0])
        .save(&d.0.join("albedo.12.png"))
        .unwrap();
    let cache = TextureCache::new(1 << 30);
    let pattern = d.0.join("albedo.<UDIM>.png");
    let set = MipPyramid::open_cached(
        &pattern,
        &LoadOptions::default(),
        &MipOptions::default(),
        &cache,
    )
    .unwrap();
    // The lowest tile gives the size; only it is open so far.
    assert_eq!((set.width(), set.height(), set.channels()), (32, 32, 3));
    assert_eq!(
        cache.stats().files.len(),
        0,
        "the tiled tile is not open yet"
    );
    let mut names: Vec<String> = set
        .source_files()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["albedo.1001.png", "albedo.1002.png", "albedo.1011.png"]
    );
    let at = |u: f32, v: f32| TexCoord2D {
        u,
        v,
        dudx: 0.01,
        dvdy: 0.01,
        ..TexCoord2D::default()
    };
    let s = Sampler {
        border: Vec4::new(1.0, 0.0, 1.0, 1.0),
        ..Sampler::default()
    };
    let coords = [
        at(0.5, 0.5),
        at(1.5, 0.25),
        at(0.5, 1.5),
        at(1.5, 1.5),
        at(-0.5, 0.5),
        at(0.99, 0.5),
    ];
    let mut out = [Vec4::ZERO; 6];
    s.sample_batch(&set, &coords, &mut out);
    let near = |a: Vec4, b: [f32; 4]| (a - Vec4::from(b)).abs().max_element() < 2e-3;
    assert!(near(out[0], [1.0, 0.0, 0.0, 1.0]), "{:?}", out[0]);
    assert!(near(out[1], [0.0, 1.0, 0.0, 1.0]), "{:?}", out[1]);
    assert!(near(out[2], [0.0, 0.0, 1.0, 1.0]), "{:?}", out[2]);
    // 1012 has no file, u < 0 is outside the range: the border colour.
    assert!(near(out[3], [1.0, 0.0, 1.0, 1.0]), "{:?}", out[3]);
    assert!(near(out[4], [1.0, 0.0, 1.0, 1.0]), "{:?}", out[4]);
    // At a tile's edge the filter clamps: no green from the next tile.
    assert!(near(out[5], [1.0, 0.0, 0.0, 1.0]), "{:?}", out[5]);
    assert_eq!(cache.stats().files.len(), 1, "1002 opened on first touch");
    let w = set.take_warning().expect("a warning");
    assert!(w.contains("albedo.<UDIM>.png") && w.contains("1012"), "{w}");
    assert!(set.take_warning().is_none(), "one warning, taken");
    assert!(set.take_error().is_none());
    // Each lookup is its tile's own lookup at the local coordinates.
    let one = MipPyramid::open(
        &d.0.join("albedo.1001.png"),
        &LoadOptions::default(),
        &MipOptions::default(),
    )
    .unwrap();
    let clamp = Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..s
    };
    let probe = lookups(200)
        .into_iter()
        .map(|c| TexCoord2D {
            u: c.u.rem_euclid(1.0),
            v: c.v.rem_euclid(1.0),
            ..c
        })
        .collect::<Vec<_>>();
    assert_eq!(
        sample_all(&set, &s, &probe),
        sample_all(&one, &clamp, &probe)
    );
    // One lookup with its info: the tile's own, at the local coordinates
    // (a missing tile: the border colour and no level).
    let tiled_tile = open(&d.0.join("albedo.1002.png")).unwrap();
    let wide = |u: f32, v: f32| TexCoord2D {
        dudx: 0.1,
        dvdy: 0.1,
        ..at(u, v)
    };
    let (c, info) = s.sample_with_info(&set, wide(1.5, 0.25));
    assert!(near(c, [0.0, 1.0, 0.0, 1.0]), "{c:?}");
    assert_eq!(info, clamp.sample_with_info(&tiled_tile, wide(0.5, 0.25)).1);
    assert!(info.lod > 0.0, "{info:?}");
    let (c, info) = s.sample_with_info(&set, at(1.5, 1.5));
    assert!(near(c, [1.0, 0.0, 1.0, 1.0]) && info == LookupInfo::default());
    // No tile at all: an error naming the pattern.
    let e = MipPyramid::open_cached(
        &d.0.join("none.<UDIM>.png"),
        &LoadOptions::default(),
        &MipOptions::default(),
        &cache,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("none.<UDIM>.png") && e.contains("no UDIM tile"),
        "{e}"
    );
}

#[test]
fn a_render_of_a_udim_set_warns_of_missing_tiles() {
    let d = Dir::new("udim-render");
    solid(32, 32, [1.0, 0.0, 0.0])
        .save(&d.0.join("t.1001.png"))
        .unwrap();
    solid(32, 32, [0.0, 1.0, 0.0])
        .save(&d.0.join("t.1002.png"))
        .unwrap();
    solid(32, 32, [0.0, 0.0, 1.0])
        .save(&d.0.join("t.1011.png"))
        .unwrap();
    let scene = r#"
[camera]
eye = [0.0, 1.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_y = 90.0
[image]
width = 64
height = 64
[textures.t]
file = "t.<UDIM>.png"
filter = "trilinear"
[materials.m]
unlit = true
layers = [{ texture = "t", mode = "replace" }]
[[objects]]
material = "m"
plane = { size = [2.0, 2.0], uv_repeat = [2.0, 2.0] }
"#;
    let path = d.0.join("s.toml");
    std::fs::write(&path, scene).unwrap();
    let scene = crate::Scene::load(&path).unwrap();
    assert_eq!(scene.input_files.len(), 4, "{:?}", scene.input_files);
    let r = crate::render(&scene, &crate::RenderOptions::default()).unwrap();
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(r.warnings[0].contains("1012"), "{:?}", r.warnings);
    // The four quarters: red, green, blue and the border (black).
    let px = |x: u32, y: u32| r.image.texel(x, y).to_array();
    let colours: Vec<[f32; 4]> = [(16, 16), (48, 16), (16, 48), (48, 48)]
        .iter()
        .map(|&(x, y)| px(x, y))
        .collect();
    let count = |want: [f32; 3]| {
        colours
            .iter()
            .filter(|c| (0..3).all(|k| (c[k] - want[k]).abs() < 0.02))
            .count()
    };
    for want in [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
    ] {
        assert_eq!(count(want), 1, "{want:?} in {colours:?}");
    }
}
