//! Experiment: plane_grazing filter quality straight from the sampler.
use parvo::glam::{Vec3, Vec4};
use parvo::*;
use rayon::prelude::*;

fn pyramid() -> MipPyramid {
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
                let c = (p.texel(2 * x, 2 * y) + p.texel(2 * x + 1, 2 * y) + p.texel(2 * x, 2 * y + 1) + p.texel(2 * x + 1, 2 * y + 1)) * 0.25;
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

fn main() {
    let (w, h) = (1920.0f32, 1080.0f32);
    let fov = 60f32.to_radians();
    let t = (fov / 2.0).tan();
    let f = Vec3::new(0.0, (-10f32).to_radians().sin(), -(10f32).to_radians().cos());
    let r = Vec3::X;
    let up = r.cross(f);
    let uv = |px: f64, py: f64| -> (f64, f64) {
        let x = (2.0 * px / w as f64 - 1.0) * (t * w / h) as f64;
        let y = (1.0 - 2.0 * py / h as f64) * t as f64;
        let d = f.as_dvec3() + r.as_dvec3() * x + up.as_dvec3() * y;
        let s = -1.0 / d.y;
        let hx = d.x * s;
        let hz = d.z * s;
        ((hx + 100.0) / 2.0, (hz + 100.0) / 2.0)
    };
    let tex = pyramid();
    let rows: Vec<u32> = (385..1080).step_by(5).collect();
    let args: Vec<String> = std::env::args().collect();
    let bias: f32 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let truth: Vec<Vec<f32>> = rows
        .par_iter()
        .map(|&j| {
            let bil = Sampler::new(Filter::Bilinear);
            (0..1920)
                .map(|i| {
                    let mut acc = 0.0;
                    let n = 16;
                    for a in 0..n {
                        for b in 0..n {
                            let (u, v) = uv(i as f64 + (a as f64 + 0.5) / n as f64, j as f64 + (b as f64 + 0.5) / n as f64);
                            acc += bil.sample(&tex, TexCoord2D::point(u.fract() as f32, v.fract() as f32)).x;
                        }
                    }
                    acc / (n * n) as f32
                })
                .collect()
        })
        .collect();
    for filter in Filter::ALL {
        let mut s = Sampler::new(filter);
        s.lod_bias = bias;
        let start = std::time::Instant::now();
        let mut mse = [0.0f64; 3];
        let mut cnt = [0usize; 3];
        for (ri, &j) in rows.iter().enumerate() {
            for i in 0..1920 {
                let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
                let (u, v) = uv(px, py);
                let e = 1e-3;
                let (ux, vx) = uv(px + e, py);
                let (uy, vy) = uv(px, py + e);
                let tc = TexCoord2D {
                    u: u as f32,
                    v: v as f32,
                    dudx: ((ux - u) / e) as f32,
                    dvdx: ((vx - v) / e) as f32,
                    dudy: ((uy - u) / e) as f32,
                    dvdy: ((vy - v) / e) as f32,
                };
                let c: Vec4 = s.sample(&tex, tc);
                if std::env::var("DBG").is_ok() && j == 900 && i % 13 == 0 && i < 300 {
                    println!("{} {i} {j} tc {:?} got {:.3} truth {:.3}", filter.name(), tc, c.x, truth[ri][i]);
                }
                let a = linear_to_srgb8(c.x) as f64 / 255.0;
                let b = linear_to_srgb8(truth[ri][i]) as f64 / 255.0;
                let band = if j < 454 { 0 } else if j < 648 { 1 } else { 2 };
                mse[band] += (a - b) * (a - b);
                cnt[band] += 1;
            }
        }
        let tot: f64 = mse.iter().sum::<f64>() / cnt.iter().sum::<usize>() as f64;
        let p = |m: f64| 10.0 * (1.0 / m).log10();
        println!(
            "{:10} all {:6.2} dB  far {:6.2} mid {:6.2} near {:6.2}   ({:.0} ms)",
            filter.name(),
            p(tot),
            p(mse[0] / cnt[0] as f64),
            p(mse[1] / cnt[1] as f64),
            p(mse[2] / cnt[2] as f64),
            start.elapsed().as_secs_f64() * 1e3
        );
    }
}
#[allow(dead_code)]
fn debug() {}
