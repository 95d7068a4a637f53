//! Frame time of the two benchmark scenes (SCENES.md) at 640x360: the
//! scene is loaded once, each iteration renders a finished framebuffer.

use criterion::{criterion_group, criterion_main, Criterion};
use parvo::{render, Filter, RenderOptions, Scene};
use std::path::Path;

fn load(name: &str) -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/bench/{name}.toml"));
    let mut s = Scene::load(&path).expect("bench scene");
    s.image.width = 640;
    s.image.height = 360;
    s
}

fn bench(c: &mut Criterion) {
    // `PARVO_SIMD=0` measures the portable path (the library never reads the environment).
    parvo::set_simd(std::env::var("PARVO_SIMD").map_or(true, |v| v != "0"));
    let mut g = c.benchmark_group("render_640x360");
    g.sample_size(20);
    let mut pg = load("plane_grazing");
    for f in [
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
        Filter::Ewa,
        Filter::Area,
    ] {
        pg.set_filter(f);
        g.bench_function(format!("plane_grazing_{}", f.name()), |b| {
            b.iter(|| render(&pg, &RenderOptions::default()).unwrap())
        });
    }
    let ps = load("phong_spheres");
    g.bench_function("phong_spheres", |b| {
        b.iter(|| render(&ps, &RenderOptions::default()).unwrap())
    });
    g.finish();
    // Triangle throughput (issue 18): phong_spheres with 8x finer spheres
    // (1.3 M triangles) at 64x36, where the vertex stage, setup and binning
    // are nearly the whole frame.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bench/phong_spheres.toml");
    let text = std::fs::read_to_string(&path)
        .expect("bench scene")
        .replace("slices = 64, stacks = 32", "slices = 512, stacks = 256");
    let mut fine = Scene::from_toml(
        &text,
        &path,
        path.parent().expect("a folder"),
        &parvo::SceneLimits::default(),
    )
    .expect("the fine scene");
    fine.image.width = 64;
    fine.image.height = 36;
    let triangles = render(&fine, &RenderOptions::default())
        .unwrap()
        .stats
        .triangles;
    let mut g = c.benchmark_group("setup");
    g.sample_size(10);
    g.throughput(criterion::Throughput::Elements(triangles as u64));
    g.bench_function("phong_spheres_1.3m_triangles_64x36", |b| {
        b.iter(|| render(&fine, &RenderOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
