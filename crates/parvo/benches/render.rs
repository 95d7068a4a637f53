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
}

criterion_group!(benches, bench);
criterion_main!(benches);
