//! Noise throughput: Perlin 2D and 3D (with and without gradients), value and
//! cellular noise, 6-octave fBm point-sampled and footprint-filtered, and the
//! wood and marble textures. Each iteration evaluates 4096 points.
//!
//! `cargo bench -p parvo --bench noise`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use parvo::glam::{Vec2, Vec3};
use parvo::noise::{self, FractalNoise};
use parvo::{Procedural, TextureEvalContext};
use std::hint::black_box;

const N: usize = 4096;

/// Points spread over 64 lattice cells per axis (no cache effects: the noise has no tables).
fn points() -> Vec<Vec3> {
    let mut s = 1u64;
    (0..N)
        .map(|_| {
            let mut f = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32 * 64.0
            };
            Vec3::new(f(), f(), f())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let pts = points();
    let pts2: Vec<Vec2> = pts.iter().map(|p| p.truncate()).collect();
    let mut g = c.benchmark_group("noise");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("perlin2", |b| {
        b.iter(|| {
            pts2.iter()
                .map(|&p| noise::perlin2(black_box(p), 0, 1))
                .sum::<f32>()
        })
    });
    g.bench_function("perlin2_d", |b| {
        b.iter(|| {
            pts2.iter()
                .map(|&p| noise::perlin2_d(black_box(p), 0, 1).1.x)
                .sum::<f32>()
        })
    });
    g.bench_function("perlin3", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| noise::perlin3(black_box(p), 1))
                .sum::<f32>()
        })
    });
    g.bench_function("perlin3_d", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| noise::perlin3_d(black_box(p), 1).1.x)
                .sum::<f32>()
        })
    });
    g.bench_function("value3", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| noise::value3_d(black_box(p), 1).0)
                .sum::<f32>()
        })
    });
    g.bench_function("worley3", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| noise::worley3(black_box(p), 1).0)
                .sum::<f32>()
        })
    });
    let fbm = FractalNoise::fbm(6, 1);
    g.bench_function("fbm3_6oct_point", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| fbm.eval3(black_box(p), 0.0))
                .sum::<f32>()
        })
    });
    g.bench_function("fbm2_6oct_point", |b| {
        b.iter(|| {
            pts2.iter()
                .map(|&p| fbm.eval2(black_box(p), 0.0, 0))
                .sum::<f32>()
        })
    });
    // A footprint of 1/8 cell: octaves 4 and 5 are faded, 5 is skipped.
    g.bench_function("fbm3_6oct_footprint_0.125", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| fbm.eval3(black_box(p), 0.125))
                .sum::<f32>()
        })
    });
    for kind in ["wood", "marble"] {
        let tex = Procedural::from_settings(kind, &[]).unwrap();
        let ctxs: Vec<TextureEvalContext> = pts
            .iter()
            .map(|&p| TextureEvalContext {
                p: p / 64.0,
                dpdx: Vec3::new(1e-3, 0.0, 0.0),
                dpdy: Vec3::new(0.0, 1e-3, 0.0),
                ..Default::default()
            })
            .collect();
        g.bench_function(format!("{kind}_texture"), |b| {
            b.iter(|| ctxs.iter().map(|c| tex.eval(black_box(c)).x).sum::<f32>())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
