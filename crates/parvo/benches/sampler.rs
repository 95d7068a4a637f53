//! Samples per second of each filter, for random footprints and for the
//! coherent footprints of the plane_grazing scene (SCENES.md).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use parvo::{
    linear_to_srgb8, ColorSpace, Filter, Image, MipPyramid, Sampler, TexCoord2D, TexelData,
};

/// The plane_grazing texture: 1024^2 sRGB8 RGB checker of 8-texel squares,
/// with a plain 2x2 box pyramid built here (the bench measures sampling only).
fn checker_pyramid() -> MipPyramid {
    let n = 1024u32;
    let mut d = vec![0u8; (n * n * 3) as usize];
    for y in 0..n {
        for x in 0..n {
            let v = if (x / 8 + y / 8) % 2 == 0 { 255 } else { 0 };
            let i = ((y * n + x) * 3) as usize;
            d[i..i + 3].fill(v);
        }
    }
    let mut levels = vec![Image::new(n, n, 3, ColorSpace::Srgb, TexelData::U8(d)).unwrap()];
    while levels.last().unwrap().width() > 1 {
        let p = levels.last().unwrap();
        let w = p.width() / 2;
        let mut o = vec![0u8; (w * w * 3) as usize];
        for y in 0..w {
            for x in 0..w {
                let c = (p.texel(2 * x, 2 * y)
                    + p.texel(2 * x + 1, 2 * y)
                    + p.texel(2 * x, 2 * y + 1)
                    + p.texel(2 * x + 1, 2 * y + 1))
                    * 0.25;
                let i = ((y * w + x) * 3) as usize;
                o[i] = linear_to_srgb8(c.x);
                o[i + 1] = linear_to_srgb8(c.y);
                o[i + 2] = linear_to_srgb8(c.z);
            }
        }
        levels.push(Image::new(w, w, 3, ColorSpace::Srgb, TexelData::U8(o)).unwrap());
    }
    MipPyramid::from_levels(levels).unwrap()
}

/// A small deterministic generator (xorshift), so runs compare.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Random positions with random footprints of 0.25 to 64 texels, aniso up to 16.
fn random_coords(n: usize) -> Vec<TexCoord2D> {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15);
    let texel = 1.0 / 1024.0;
    (0..n)
        .map(|_| {
            let size = (r.next() * 8.0 - 2.0).exp2() * texel;
            let aniso = 1.0 + 15.0 * r.next();
            let a = r.next() * std::f32::consts::TAU;
            let (c, s) = (a.cos(), a.sin());
            TexCoord2D {
                u: r.next() * 4.0,
                v: r.next() * 4.0,
                dudx: size * aniso * c,
                dvdx: size * aniso * s,
                dudy: -size * s,
                dvdy: size * c,
            }
        })
        .collect()
}

/// The footprints of every 4th pixel of plane_grazing's rows 385..1079 at
/// 1920x1080 (exact ray-plane intersection, derivatives by the chain rule).
fn grazing_coords() -> Vec<TexCoord2D> {
    let (w, h) = (1920.0f64, 1080.0f64);
    let t = (30f64).to_radians().tan();
    let (sp, cp) = ((-10f64).to_radians().sin(), (10f64).to_radians().cos());
    let f = [0.0, sp, -cp];
    let up = [0.0, cp, sp]; // right x forward, right = +x
    let uv = |px: f64, py: f64| {
        let x = (2.0 * px / w - 1.0) * t * w / h;
        let y = (1.0 - 2.0 * py / h) * t;
        let d = [x, f[1] + up[1] * y, f[2] + up[2] * y];
        let s = -1.0 / d[1];
        ((d[0] * s + 100.0) / 2.0, (d[2] * s + 100.0) / 2.0)
    };
    let mut out = Vec::new();
    for j in (385..1080).step_by(2) {
        for i in (0..1920).step_by(2) {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            let (u, v) = uv(px, py);
            let e = 1e-3;
            let (ux, vx) = uv(px + e, py);
            let (uy, vy) = uv(px, py + e);
            out.push(TexCoord2D {
                u: u as f32,
                v: v as f32,
                dudx: ((ux - u) / e) as f32,
                dvdx: ((vx - v) / e) as f32,
                dudy: ((uy - u) / e) as f32,
                dvdy: ((vy - v) / e) as f32,
            });
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    // `PARVO_SIMD=0` measures the portable path (the library never reads the environment).
    parvo::set_simd(std::env::var("PARVO_SIMD").map_or(true, |v| v != "0"));
    let tex = checker_pyramid();
    for (name, coords) in [
        ("random", random_coords(1 << 16)),
        ("grazing", grazing_coords()),
    ] {
        let mut g = c.benchmark_group(format!("sample_{name}"));
        g.throughput(Throughput::Elements(coords.len() as u64));
        g.sample_size(10);
        let mut out = vec![parvo::glam::Vec4::ZERO; coords.len()];
        for f in Filter::ALL {
            let s = Sampler::new(f);
            g.bench_with_input(
                BenchmarkId::from_parameter(f.name()),
                &coords,
                |b, coords| b.iter(|| s.sample_batch(&tex, coords, &mut out)),
            );
        }
        g.finish();
    }
    // Two threads (the batch split in chunks of 4096, as the renderer's
    // tiles split it), for the filters of the benchmark table.
    let coords = grazing_coords();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool");
    let mut g = c.benchmark_group("sample_grazing_2_threads");
    g.throughput(Throughput::Elements(coords.len() as u64));
    g.sample_size(10);
    let mut out = vec![parvo::glam::Vec4::ZERO; coords.len()];
    for f in [Filter::Trilinear, Filter::Fpa, Filter::Ewa, Filter::Area] {
        let s = Sampler::new(f);
        g.bench_function(f.name(), |b| {
            b.iter(|| {
                use rayon::prelude::*;
                pool.install(|| {
                    out.par_chunks_mut(4096)
                        .zip(coords.par_chunks(4096))
                        .for_each(|(o, c)| s.sample_batch(&tex, c, o))
                })
            })
        });
    }
    g.finish();
    // The same texture as a tiled file (half, 64² tiles): read through a
    // texture cache that holds it, and decoded whole (the float path the
    // cache's lookups equal); the in-memory 8-bit pyramid above is the
    // reference (docs/textures-tiled.md).
    let dir = std::env::temp_dir().join(format!("parvo-bench-tx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join("checker.exr");
    tex.write_tx(&path, &parvo::TxOptions::default())
        .expect("a tiled file");
    let load = parvo::LoadOptions::default();
    let mip = parvo::MipOptions::default();
    let cache = parvo::TextureCache::new(1 << 30);
    let cached = MipPyramid::open_cached(&path, &load, &mip, &cache).expect("cached");
    let whole = MipPyramid::open(&path, &load, &mip).expect("whole");
    let mut g = c.benchmark_group("sample_grazing_tiled");
    g.throughput(Throughput::Elements(coords.len() as u64));
    g.sample_size(10);
    for f in [Filter::Trilinear, Filter::Fpa] {
        let s = Sampler::new(f);
        g.bench_function(format!("{}_cached", f.name()), |b| {
            b.iter(|| s.sample_batch(&cached, &coords, &mut out))
        });
        g.bench_function(format!("{}_whole_float", f.name()), |b| {
            b.iter(|| s.sample_batch(&whole, &coords, &mut out))
        });
        g.bench_function(format!("{}_memory", f.name()), |b| {
            b.iter(|| s.sample_batch(&tex, &coords, &mut out))
        });
        // In batches of 64, as the renderer's spans call it: each batch
        // makes its own tile cursor.
        let spans = |p: &MipPyramid, out: &mut [parvo::glam::Vec4]| {
            for (c, o) in coords.chunks(64).zip(out.chunks_mut(64)) {
                s.sample_batch(p, c, o);
            }
        };
        g.bench_function(format!("{}_cached_spans_64", f.name()), |b| {
            b.iter(|| spans(&cached, &mut out))
        });
        g.bench_function(format!("{}_memory_spans_64", f.name()), |b| {
            b.iter(|| spans(&tex, &mut out))
        });
        // The renderer's way: the batches of a screen tile (64 of them here)
        // share one thread's tile cursors.
        g.bench_function(format!("{}_cached_spans_64_cursors", f.name()), |b| {
            b.iter(|| {
                let mut cursors = parvo::Cursors::default();
                for (k, (c, o)) in coords.chunks(64).zip(out.chunks_mut(64)).enumerate() {
                    s.sample_batch_in(&cached, c, o, &cursors);
                    if k % 64 == 63 {
                        cursors.clear();
                    }
                }
            })
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
