//! The Rust side of the Python sampling benchmark (python/bench/bench.py):
//! times `Sampler::sample_batch` on the texture and coordinates the Python
//! benchmark wrote, single-threaded, best of `REPEAT` runs, and prints one
//! JSON line of samples per second per filter.
//!
//! `cargo run --release --manifest-path crates/parvo-py/Cargo.toml --example sample_timing -- TEXTURE.png COORDS.f32 REPEAT`
//! (COORDS: N x 6 little-endian f32: u, v, dudx, dvdx, dudy, dvdy).

use parvo::glam::Vec4;
use parvo::{Filter, Image, LoadOptions, MipOptions, MipPyramid, Sampler, TexCoord2D};
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        return Err("usage: sample_timing TEXTURE.png COORDS.f32 REPEAT".into());
    }
    let image = Image::open(Path::new(&args[1]), &LoadOptions::default())?;
    let pyramid = MipPyramid::build(image, &MipOptions::default())?;
    let bytes = std::fs::read(&args[2])?;
    let f: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let coords: Vec<TexCoord2D> = f
        .chunks_exact(6)
        .map(|c| TexCoord2D {
            u: c[0],
            v: c[1],
            dudx: c[2],
            dvdx: c[3],
            dudy: c[4],
            dvdy: c[5],
        })
        .collect();
    let repeat: usize = args[3].parse()?;
    let mut out = vec![Vec4::ZERO; coords.len()];
    let mut fields = Vec::new();
    for filter in Filter::ALL {
        let sampler = Sampler::new(filter);
        let mut best = f64::INFINITY;
        for _ in 0..repeat.max(1) {
            let t = Instant::now();
            sampler.sample_batch(&pyramid, &coords, &mut out);
            best = best.min(t.elapsed().as_secs_f64());
        }
        let checksum: f64 = out.iter().map(|c| c.x as f64).sum();
        fields.push(format!(
            "\"{}\": {{\"samples_per_s\": {:.0}, \"checksum\": {checksum:.6}}}",
            filter.name(),
            coords.len() as f64 / best
        ));
    }
    println!("{{\"n\": {}, {}}}", coords.len(), fields.join(", "));
    Ok(())
}
