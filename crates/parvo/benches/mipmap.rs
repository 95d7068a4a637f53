//! Pyramid construction: the 8-bit sRGB box fast path on a 4096x4096 RGBA8
//! image, and the general path with the Kaiser kernel on a 1024x1024 one.
//!
//! `cargo bench -p parvo --bench mipmap`

use criterion::{criterion_group, criterion_main, Criterion};
use parvo::{ColorSpace, Image, MipKernel, MipOptions, MipPyramid, SampleFormat};
use std::hint::black_box;

/// A deterministic hash noise (no RNG dependency), 0..=255.
fn hash8(x: u32, y: u32, k: u32) -> f32 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h & 255) as f32 / 255.0
}

/// Hash-noise RGBA8 sRGB colour; alpha is a cut-out mask of 16x16 blocks
/// (a fifth of them transparent), like a foliage or fence texture.
fn noise_image(size: u32) -> Image {
    Image::from_fn(size, size, 4, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
        let a = if hash8(x / 16, y / 16, 7) < 0.2 {
            0.0
        } else {
            1.0
        };
        [hash8(x, y, 0), hash8(x, y, 1), hash8(x, y, 2), a]
    })
    .expect("valid size")
}

fn pyramids(c: &mut Criterion) {
    let big = noise_image(4096);
    let mut group = c.benchmark_group("mipmap");
    group.sample_size(20);
    group.bench_function("pyramid_4096_rgba8_srgb_box", |b| {
        b.iter_batched(
            || big.clone(),
            |img| black_box(MipPyramid::build(img, &MipOptions::default()).expect("build")),
            criterion::BatchSize::LargeInput,
        )
    });
    let small = noise_image(1024);
    let kaiser = MipOptions {
        kernel: MipKernel::Kaiser,
        ..Default::default()
    };
    group.bench_function("pyramid_1024_rgba8_srgb_kaiser", |b| {
        b.iter_batched(
            || small.clone(),
            |img| black_box(MipPyramid::build(img, &kaiser).expect("build")),
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, pyramids);
criterion_main!(benches);
