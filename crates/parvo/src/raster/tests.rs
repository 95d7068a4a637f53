//! The rasterizer's tests: coverage, the span walk against a test of
//! every sample, rounding, culling, homogeneous interpolation.

use super::*;
use crate::math::xorshift::XorShift;

fn fixed(x: f64, y: f64) -> [i64; 2] {
    [
        (x * SUBPIXEL as f64).round() as i64,
        (y * SUBPIXEL as f64).round() as i64,
    ]
}

/// A fan of triangles around an inner point covering a square: every
/// pixel centre is covered exactly once (top-left rule, no cracks).
#[test]
fn fan_covers_every_pixel_exactly_once() {
    let (w, h) = (64u32, 64u32);
    for &(cx, cy, m) in &[(32.0, 32.0, 3usize), (20.5, 41.5, 2), (31.0, 30.0, 5)] {
        // The square [8, 56]^2 (shifted by half a pixel below): its four
        // corners and m - 1 more points per side, walked around. Vertices
        // and the centre sit on pixel centres to provoke ties.
        let n = 4 * m;
        let mut pts = Vec::new();
        for k in 0..n {
            let (side, f) = (k / m, (k % m) as f64 / m as f64);
            let s = 8.0 + 48.0 * f;
            let p = match side {
                0 => (s, 8.0),
                1 => (56.0, s),
                2 => (64.0 - s, 56.0),
                _ => (8.0, 64.0 - s),
            };
            pts.push(fixed(p.0 + 0.5, p.1 + 0.5));
        }
        let centre = fixed(cx, cy);
        let mut tris = Vec::new();
        for k in 0..n {
            let t = RasterTri::new([centre, pts[k], pts[(k + 1) % n]], false, k as u32);
            tris.extend(t);
        }
        let planes = vec![Plane::default(); n];
        let rect = Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        };
        let mut count = vec![0u32; (w * h) as usize];
        for t in &tris {
            let mut depth = vec![1.0f32; (w * h) as usize];
            let mut ids = vec![NO_TRIANGLE; (w * h) as usize];
            let src = SliceTris {
                tris: std::slice::from_ref(t),
                depth_planes: &planes,
            };
            rasterize_tile(
                rect,
                &src,
                &[0],
                [SUBPIXEL / 2, SUBPIXEL / 2],
                &mut depth,
                &mut ids,
            );
            for (c, id) in count.iter_mut().zip(&ids) {
                *c += (*id != NO_TRIANGLE) as u32;
            }
        }
        for y in 0..h {
            for x in 0..w {
                let c = count[(y * w + x) as usize];
                // The square is [8.5, 56.5]^2: the centres of columns and
                // rows 8 and 56 lie on its edges; the left and top edges
                // are included, the right and bottom ones are not.
                let want = if (8..=55).contains(&x) && (8..=55).contains(&y) {
                    1
                } else {
                    0
                };
                assert_eq!(
                    c, want,
                    "pixel ({x}, {y}), fan centre ({cx}, {cy}), n = {n}"
                );
            }
        }
    }
}

/// The walk before spans were solved per row: every column tested.
fn walk_per_sample(
    rect: Rect,
    tris: &[RasterTri],
    depth_planes: &[Plane],
    offset: [i64; 2],
    mut visit: impl FnMut(usize, f32, u32),
) {
    let stride = rect.width() as usize;
    let (sx, sy) = (
        offset[0] as f64 / SUBPIXEL as f64,
        offset[1] as f64 / SUBPIXEL as f64,
    );
    for t in tris {
        let [bx0, by0, bx1, by1] = t.bounds();
        let ceil_px = |a: i64| -((-a) >> SUBPIXEL_BITS);
        let px0 = ceil_px(bx0 - offset[0]).max(rect.x0 as i64);
        let py0 = ceil_px(by0 - offset[1]).max(rect.y0 as i64);
        let px1 = ((bx1 - offset[0]) >> SUBPIXEL_BITS).min(rect.x1 as i64 - 1);
        let py1 = ((by1 - offset[1]) >> SUBPIXEL_BITS).min(rect.y1 as i64 - 1);
        let zp = &depth_planes[t.tri as usize];
        for y in py0..=py1 {
            for x in px0..=px1 {
                let p = [x * SUBPIXEL + offset[0], y * SUBPIXEL + offset[1]];
                let inside = (0..3).all(|k| {
                    let (a, b) = (t.v[k], t.v[(k + 1) % 3]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    dx * (p[1] - a[1]) - dy * (p[0] - a[0]) + t.bias[k] >= 0
                });
                if inside {
                    let z_row = zp.at(px0 as f64 + sx, y as f64 + sy) as f32;
                    let z = z_row + zp.a as f32 * (x - px0) as f32;
                    let i = (y as u32 - rect.y0) as usize * stride + (x as u32 - rect.x0) as usize;
                    visit(i, z, t.tri);
                }
            }
        }
    }
}

/// Random triangles (slivers, small ones, huge ones reaching far outside
/// the tile, vertices on sample positions) on an offset tile: the span
/// walk finds the same samples, depths and fragments, in the same order,
/// as a test of every sample.
#[test]
fn span_walk_matches_a_per_sample_walk() {
    let mut h = XorShift::new(0x2545_F491_4F6C_DD1D);
    let mut rnd = |m: i64| h.below(m);
    let rect = Rect {
        x0: 64,
        y0: 128,
        x1: 128,
        y1: 170,
    };
    let (w, hgt) = (rect.width() as usize, rect.height() as usize);
    let mut tris = Vec::new();
    let mut planes = Vec::new();
    while tris.len() < 1000 {
        let kind = rnd(5);
        // Small triangles: a box of one to five columns (walked column by
        // column, see `NARROW`).
        let (cx, cy, size) = (
            rnd(70 * 256) + 60 * 256,
            rnd(50 * 256) + 122 * 256,
            rnd(5) + 1,
        );
        let v: [[i64; 2]; 3] = std::array::from_fn(|_| match kind {
            4 => [cx + rnd(size * 256), cy + rnd(size * 256)],
            // Inside and around the tile, any sub-pixel position.
            0 => [rnd(96 * 256) + 48 * 256, rnd(80 * 256) + 110 * 256],
            // On pixel centres, to provoke edge ties.
            1 => [(rnd(80) + 56) * 256 + 128, (rnd(60) + 120) * 256 + 128],
            // Far outside (a big triangle over the whole tile).
            2 => [
                rnd(20_000 * 256) - 10_000 * 256,
                rnd(20_000 * 256) - 10_000 * 256,
            ],
            // Slivers: two vertices close together.
            _ => [rnd(6 * 256) + 90 * 256, rnd(70 * 256) + 120 * 256],
        });
        let id = planes.len() as u32;
        if let Some(t) = RasterTri::new(v, false, id) {
            tris.push(t);
            planes.push(Plane {
                a: (rnd(2001) - 1000) as f64 * 1.37e-6,
                b: (rnd(2001) - 1000) as f64 * 0.91e-6,
                c: 0.3 + rnd(1000) as f64 * 3.3e-4,
            });
        }
    }
    let bin: Vec<u32> = (0..tris.len() as u32).collect();
    let mut covered = 0;
    for offset in [[128, 128], [0, 0], [255, 3], [37, 201]] {
        let (mut d0, mut i0) = (vec![1.0f32; w * hgt], vec![NO_TRIANGLE; w * hgt]);
        let mut f0 = Vec::new();
        walk_per_sample(rect, &tris, &planes, offset, |i, z, tri| {
            f0.push(Fragment {
                at: i as u32,
                z,
                tri,
            });
            if z < d0[i] {
                d0[i] = z;
                i0[i] = tri;
            }
        });
        let src = SliceTris {
            tris: &tris,
            depth_planes: &planes,
        };
        let (mut d1, mut i1) = (vec![1.0f32; w * hgt], vec![NO_TRIANGLE; w * hgt]);
        rasterize_tile(rect, &src, &bin, offset, &mut d1, &mut i1);
        assert_eq!(i0, i1, "offset {offset:?}");
        let bits = |d: &[f32]| d.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&d0), bits(&d1), "offset {offset:?}");
        // The scalar depth test too (the dispatch above takes AVX2 if it can).
        let (mut d2, mut i2) = (vec![1.0f32; w * hgt], vec![NO_TRIANGLE; w * hgt]);
        walk_tile(rect, &src, &bin, offset, |sp| {
            let r = sp.at..sp.at + sp.len;
            depth_span(&sp, 0, &mut d2[r.clone()], &mut i2[r]);
        });
        assert_eq!(
            (i0.clone(), bits(&d0)),
            (i2, bits(&d2)),
            "offset {offset:?}"
        );
        // Fragments in front of depth 2 (all of them), in walk order.
        let mut f1 = Vec::new();
        let far = vec![2.0f32; w * hgt];
        rasterize_fragments(rect, &src, &bin, offset, &far, &mut f1);
        assert_eq!(f0, f1, "offset {offset:?}");
        covered += f0.len();
    }
    // The test covers a good share of the tile's samples many times over.
    assert!(covered > 4 * w * hgt, "{covered} samples covered");
}

#[test]
fn round_to_int_is_round() {
    let mut rng = XorShift::new(0x2545_F491_4F6C_DD1D);
    let half = 0.5f64;
    let mut cases = vec![
        0.0,
        -0.0,
        half,
        -half,
        1.5,
        -1.5,
        2.5,
        f64::from_bits(half.to_bits() - 1),
        f64::from_bits(half.to_bits() + 1),
        -f64::from_bits(half.to_bits() - 1),
        (1u64 << 52) as f64 - 0.5,
        (1u64 << 52) as f64,
        -((1u64 << 52) as f64) + 0.5,
        1e300,
        -1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for _ in 0..100_000 {
        let h = rng.next_u64();
        // Any bits (all magnitudes), and values near halves.
        cases.push(f64::from_bits(h));
        let k = (h >> 11) as i64 % 1_000_000 - 500_000;
        cases.push(k as f64 + 0.5);
        cases.push((k as f64 + 0.5) * (1.0 + f64::EPSILON * ((h & 3) as f64 - 1.5)));
        cases.push(k as f64 / 256.0 * 255.75);
    }
    for v in cases {
        assert_eq!(round_to_int(v), v.round() as i64, "{v:e}");
    }
}

#[test]
fn floor_div_is_exact() {
    let mut rng = XorShift::new(0x9E37_79B9_7F4A_7C15);
    let mut cases = vec![
        (0, 1),
        (-1, 256),
        (-256, 256),
        (-257, 256),
        (255, 256),
        (256, 256),
        ((1 << 52) - 1, 3),
        (-(1 << 52), 7),
        (1 << 52, 7),
        (i64::MIN + 1, 1 << 40),
        (i64::MAX, 3),
        ((1 << 50) + 1, (1 << 50) + 1),
        ((1 << 50) - 1, (1 << 25) + 3),
    ];
    for _ in 0..100_000 {
        let h = rng.next_u64();
        let shift = (h >> 58) as u32; // 0..64
        let a = (h as i64) >> shift;
        let d = ((h >> 20) as i64 & ((1 << 40) - 1)) >> ((h >> 8) % 40) | 1;
        cases.push((a, d));
        // Multiples and their neighbours, where rounding matters most.
        let m = (a >> 24).wrapping_mul(d);
        cases.extend([(m, d), (m - 1, d), (m + 1, d)]);
    }
    for (a, d) in cases {
        assert_eq!(floor_div(a, d), a.div_euclid(d), "{a} / {d}");
    }
}

#[test]
fn culling_drops_clockwise_triangles_only() {
    // Counter-clockwise in NDC = clockwise with y down = negative area here.
    let ccw_ndc = [fixed(0.0, 10.0), fixed(10.0, 10.0), fixed(0.0, 0.0)];
    assert!(RasterTri::new(ccw_ndc, true, 0).is_some());
    let cw_ndc = [ccw_ndc[0], ccw_ndc[2], ccw_ndc[1]];
    assert!(RasterTri::new(cw_ndc, true, 0).is_none());
    assert!(RasterTri::new(cw_ndc, false, 0).is_some());
    // Degenerate.
    assert!(RasterTri::new(
        [fixed(0.0, 0.0), fixed(1.0, 1.0), fixed(2.0, 2.0)],
        false,
        0
    )
    .is_none());
}

#[test]
fn homogeneous_planes_interpolate_perspective_correctly() {
    // A triangle with different w: attribute = vertex index.
    let clip = [
        DVec4::new(-1.0, -1.0, 0.0, 1.0),
        DVec4::new(3.0, -3.0, 0.0, 3.0),
        DVec4::new(-2.0, 2.0, 0.0, 2.0),
    ];
    let h = Homogeneous::new(&clip, 100, 100).unwrap();
    let q = h.q();
    // At each vertex's screen position, 1/w and f/w reproduce it.
    for (i, p) in clip.iter().enumerate() {
        let x = 50.0 * (p.x / p.w + 1.0);
        let y = 50.0 * (1.0 - p.y / p.w);
        assert!((q.at(x, y) - 1.0 / p.w).abs() < 1e-12);
        let mut f = [0.0; 3];
        f[i] = 1.0;
        let fp = h.plane(f);
        assert!((fp.at(x, y) / q.at(x, y) - 1.0).abs() < 1e-12);
    }
}
