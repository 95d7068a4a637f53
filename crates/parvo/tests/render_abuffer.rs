//! The bounded A-buffer: 200 stacked transparent quads render within a
//! memory limit that the unbounded fragment lists would exceed, in more
//! passes, to the same bits whatever the cap and whatever the order the
//! quads are listed in, and equal to the hand-computed front-to-back sum.

use parvo::glam::Vec3;
use parvo::{render, Material, PixelFormat, RenderLimits, RenderOptions, Scene, TexelData};

mod common;
use common::{scene, square};

const LAYERS: usize = 200;

/// Quad k at z = k / 100 (the nearest, k = 199, at z = 1.99), opacity 0.02,
/// a colour ramp by k; listed in `order`.
fn stack(order: &[usize]) -> Scene {
    let objects = order
        .iter()
        .map(|&k| {
            let t = k as f32 / (LAYERS - 1) as f32;
            (
                square(k as f32 / 100.0, 3.0),
                Material {
                    m_diff: Vec3::new(t, 1.0 - t, 0.5),
                    unlit: true,
                    opacity: 0.02,
                    ..Default::default()
                },
            )
        })
        .collect();
    let mut s = scene(8, 8, objects, vec![]);
    s.image.background = Vec3::new(0.0, 0.0, 1.0);
    s
}

fn floats(s: &Scene, limits: RenderLimits) -> (Vec<f32>, u32) {
    let r = render(
        s,
        &RenderOptions {
            format: PixelFormat::F32,
            limits,
            ..Default::default()
        },
    )
    .unwrap();
    let passes = r.stats.fragment_passes;
    let TexelData::F32(d) = r.image.into_data() else {
        panic!("float output")
    };
    (d, passes)
}

/// 16 MiB, with 8 fragments per sample: 1 MiB of A-buffer per thread.
/// Unbounded, the 200 layers would be 200 · 64² · 32 bytes = 25 MiB a tile.
fn tight(max_fragments: u32) -> RenderLimits {
    RenderLimits {
        max_bytes: 16 << 20,
        max_fragments,
        ..RenderLimits::default()
    }
}

#[test]
fn two_hundred_layers_render_within_the_limit_in_the_same_bits_in_any_order() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let forward: Vec<usize> = (0..LAYERS).collect();
        let (a, passes) = floats(&stack(&forward), tight(8));
        // 200 layers, 8 a pass.
        assert_eq!(passes, 25);

        // Any other order of the quads: the same bits.
        let reversed: Vec<usize> = (0..LAYERS).rev().collect();
        let shuffled: Vec<usize> = (0..LAYERS).map(|i| (i * 73 + 11) % LAYERS).collect();
        for order in [&reversed, &shuffled] {
            assert_eq!(floats(&stack(order), tight(8)).0, a);
        }
        // Any cap: the same bits (peeling is exact), one pass when all fit.
        let (b, passes) = floats(&stack(&shuffled), tight(7));
        assert_eq!((b == a, passes), (true, 29));
        let (c, passes) = floats(
            &stack(&reversed),
            RenderLimits {
                max_fragments: 256,
                ..RenderLimits::default()
            },
        );
        assert_eq!((c == a, passes), (true, 1));

        // The hand-computed sum at the centre, nearest (k = 199) first.
        let mut want = Vec3::ZERO;
        let mut transmit = 1.0f64;
        for k in (0..LAYERS).rev() {
            let t = k as f64 / (LAYERS - 1) as f64;
            let c = [t, 1.0 - t, 0.5];
            for ch in 0..3 {
                want[ch] += (transmit * 0.02 * c[ch]) as f32;
            }
            transmit *= 0.98;
        }
        want.z += transmit as f32;
        let px = &a[(4 * 8 + 4) * 3..][..3];
        for ch in 0..3 {
            assert!((px[ch] - want[ch]).abs() < 1e-4, "{px:?}, want {want:?}");
        }
    });
}

#[test]
fn an_a_buffer_over_the_limit_is_a_limits_error() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let s = stack(&[0, 1, 2]);
    // 200 fragments per sample: 25 MiB a thread, over 16 MiB.
    let e = pool
        .install(|| {
            render(
                &s,
                &RenderOptions {
                    limits: tight(200),
                    ..Default::default()
                },
            )
        })
        .unwrap_err();
    assert!(matches!(e, parvo::Error::Limits(_)), "{e}");
    assert!(e.to_string().contains("max_fragments"), "{e}");
}
