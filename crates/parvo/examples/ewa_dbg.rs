use parvo::*;
fn main() {
    let n = 64u32;
    let mut d = vec![0f32; (n * n * 4) as usize];
    for y in 0..n { for x in 0..n { let v = if (x / 8 + y / 8) % 2 == 0 { 1.0 } else { 0.0 }; let i = ((y*n+x)*4) as usize; d[i]=v; d[i+1]=v; d[i+2]=v; d[i+3]=1.0; } }
    let img = Image::new(n, n, 4, ColorSpace::Linear, TexelData::F32(d)).unwrap();
    let tex = MipPyramid::single(img);
    let t = 1.0 / n as f32;
    let bil = Sampler::new(Filter::Bilinear);
    for k in 0..24 {
        let u = (6.0 + k as f32 * 0.25) * t; // across the edge at x = 8
        let tc = TexCoord2D { u, v: 4.0 * t, dudx: 0.99 * t, dvdx: 0.0, dudy: 0.53 * t, dvdy: 1.79 * t };
        let mut acc = 0.0; let m = 32;
        for a in 0..m { for b in 0..m { let sx = (a as f32 + 0.5)/m as f32 - 0.5; let sy = (b as f32 + 0.5)/m as f32 - 0.5;
            acc += bil.sample(&tex, TexCoord2D::point(u + sx*tc.dudx + sy*tc.dudy, tc.v + sx*tc.dvdx + sy*tc.dvdy)).x; } }
        let e = Sampler::new(Filter::Ewa).sample(&tex, tc).x;
        let f = Sampler::new(Filter::Fpa).sample(&tex, tc).x;
        println!("x {:5.2} truth {:.3} ewa {:.3} fpa {:.3}", u * n as f32, acc / (m*m) as f32, e, f);
    }
}
