//! Wood (the lecture's procedure and the natural one) and marble: exact
//! point values, and fading to the mean colour where rings and veins are
//! finer than the footprint.

use parvo::glam::{Vec3, Vec4};
use parvo::{LectureWood, Marble, Procedural, Ramp, Stop, TextureEvalContext, Wood};

const LIGHT: [f32; 3] = [0.9, 0.7, 0.4];
const DARK: [f32; 3] = [0.3, 0.1, 0.05];

fn at(p: Vec3, dpdx: Vec3, dpdy: Vec3) -> TextureEvalContext {
    TextureEvalContext {
        p,
        dpdx,
        dpdy,
        ..Default::default()
    }
}

fn point(x: f32, y: f32) -> TextureEvalContext {
    at(Vec3::new(x, y, 3.0), Vec3::ZERO, Vec3::ZERO)
}

fn lecture() -> Procedural {
    Procedural::LectureWood(LectureWood {
        light: LIGHT,
        dark: DARK,
        ..Default::default()
    })
}

fn rgb(c: Vec4) -> [f32; 3] {
    assert_eq!(c.w, 1.0);
    [c.x, c.y, c.z]
}

#[test]
fn lecture_wood_gives_the_exact_colours_at_chosen_radii() {
    let w = lecture();
    // grain = round(radius) mod 80; light if grain < 40.
    let cases = [
        (0.0, LIGHT),
        (10.0, LIGHT),
        (39.4, LIGHT),
        (39.5, DARK), // round(39.5) = 40 (half away from zero, as Pascal's round)
        (50.0, DARK),
        (79.4, DARK),
        (79.6, LIGHT), // round(79.6) = 80, 80 mod 80 = 0
        (100.0, LIGHT),
        (130.0, DARK),
    ];
    for (r, expected) in cases {
        assert_eq!(rgb(w.eval(&point(r, 0.0))), expected, "radius {r} on x");
        assert_eq!(rgb(w.eval(&point(0.0, -r))), expected, "radius {r} on -y");
    }
    // Off axis: (6, 8) has radius 10, (30, 40) radius 50.
    assert_eq!(rgb(w.eval(&point(6.0, 8.0))), LIGHT);
    assert_eq!(rgb(w.eval(&point(30.0, 40.0))), DARK);
    // z does not matter: the rings are cylinders around the z axis.
    let c = w.eval(&at(Vec3::new(50.0, 0.0, -1e4), Vec3::ZERO, Vec3::ZERO));
    assert_eq!(rgb(c), DARK);
}

#[test]
fn lecture_wood_scale_and_uv_space() {
    let w: Procedural = toml::from_str(
        "kind = \"lecture_wood\"\nspace = \"uv\"\nscale = 400\nlight = [1, 1, 1]\ndark = [0, 0, 0]",
    )
    .unwrap();
    let uv = |u, v| TextureEvalContext {
        uv: parvo::TexCoord2D::point(u, v),
        ..Default::default()
    };
    assert_eq!(w.eval(&uv(0.025, 0.0)).x, 1.0); // radius 10
    assert_eq!(w.eval(&uv(0.125, 0.0)).x, 0.0); // radius 50
}

#[test]
fn lecture_wood_filtered_straddling_a_ring_edge_is_half_light() {
    let w = lecture();
    let mix = |t: f32| Vec3::from(DARK).lerp(Vec3::from(LIGHT), t);
    // The light-to-dark edge at radius 39.5, footprint 2 units wide across it.
    let c = w.eval(&at(
        Vec3::new(39.5, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::ZERO,
    ));
    assert!((c.truncate() - mix(0.5)).abs().max_element() < 1e-4, "{c}");
    // Tangential footprint: no radial extent, the exact colour.
    let c = w.eval(&at(
        Vec3::new(20.0, 0.0, 0.0),
        Vec3::new(0.0, 5.0, 0.0),
        Vec3::ZERO,
    ));
    assert!(
        (c.truncate() - Vec3::from(LIGHT)).abs().max_element() < 1e-3,
        "{c}"
    );
    // Many rings under the footprint: the mean, half light.
    let c = w.eval(&at(
        Vec3::new(1000.0, 0.0, 0.0),
        Vec3::new(800.0, 0.0, 0.0),
        Vec3::ZERO,
    ));
    assert!((c.truncate() - mix(0.5)).abs().max_element() < 1e-3, "{c}");
}

fn plain_wood() -> Wood {
    Wood {
        ring_frequency: 1.0,
        turbulence: 0.0,
        ramp: Some(Ramp(vec![
            Stop {
                at: 0.0,
                color: [0.0; 3],
            },
            Stop {
                at: 1.0,
                color: [1.0; 3],
            },
        ])),
        ..Default::default()
    }
}

#[test]
fn natural_wood_rings_follow_the_ring_profile() {
    let w = Procedural::Wood(plain_wood());
    // Without turbulence R = ring_frequency * radius, colour = ramp(frac(R)).
    for r in [0.25f32, 1.5, 2.75, 7.1] {
        let c = w.eval(&point(r, 0.0));
        assert!((c.x - r.fract()).abs() < 1e-5, "radius {r}: {c}");
    }
    // Far footprint: the ramp's mean colour (0.5 for a black-to-white ramp).
    let c = w.eval(&at(
        Vec3::new(40.0, 0.0, 0.0),
        Vec3::new(30.0, 0.0, 0.0),
        Vec3::ZERO,
    ));
    assert!((c.x - 0.5).abs() < 1e-3, "{c}");
    // One whole ring under the footprint: exactly the mean.
    let c = w.eval(&at(
        Vec3::new(5.3, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::ZERO,
    ));
    assert!((c.x - 0.5).abs() < 1e-4, "{c}");
}

#[test]
fn natural_wood_filtered_matches_supersampling_and_fades_with_distance() {
    let w = Procedural::Wood(Wood {
        turbulence: 0.05,
        seed: 3,
        ..plain_wood()
    });
    // Box-supersample the footprint and compare.
    for (p, d) in [
        (Vec3::new(3.3, 1.2, 0.4), 0.3f32),
        (Vec3::new(-2.0, 6.0, 1.0), 0.8),
    ] {
        let f = w
            .eval(&at(p, Vec3::new(d, 0.0, 0.0), Vec3::new(0.0, d, 0.0)))
            .x;
        let n = 64;
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                let o = Vec3::new(
                    (i as f32 + 0.5) / n as f32 - 0.5,
                    (j as f32 + 0.5) / n as f32 - 0.5,
                    0.0,
                ) * d;
                s += w.eval(&at(p + o, Vec3::ZERO, Vec3::ZERO)).x;
            }
        }
        s /= (n * n) as f32;
        assert!(
            (f - s).abs() < 0.06,
            "at {p} footprint {d}: filtered {f} supersampled {s}"
        );
    }
    // Far away, many rings per pixel: the mean.
    let c = w.eval(&at(
        Vec3::new(20.0, 20.0, 0.0),
        Vec3::new(8.0, 0.0, 0.0),
        Vec3::new(0.0, 8.0, 0.0),
    ));
    assert!((c.x - 0.5).abs() < 0.02, "{c}");
}

#[test]
fn marble_veins_fade_to_the_ramp_mean_where_they_alias() {
    let m = Procedural::Marble(Marble {
        ramp: Ramp(vec![
            Stop {
                at: 0.0,
                color: [0.0; 3],
            },
            Stop {
                at: 1.0,
                color: [1.0; 3],
            },
        ]),
        amplitude: 0.0,
        ..Default::default()
    });
    // Without turbulence: t = 0.5 + 0.5 sin(2 pi frequency x), frequency 2.
    for x in [0.0f32, 0.125, 0.3, 0.375] {
        let c = m
            .eval(&at(Vec3::new(x, 0.7, 0.2), Vec3::ZERO, Vec3::ZERO))
            .x;
        let t = 0.5 + 0.5 * (std::f32::consts::TAU * 2.0 * x).sin();
        assert!((c - t).abs() < 1e-5, "x {x}: {c} vs {t}");
    }
    // Footprint of 4 units along x = 8 vein periods: the mean of the ramp over the sine, 0.5.
    let c = m
        .eval(&at(
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::ZERO,
        ))
        .x;
    assert!((c - 0.5).abs() < 1e-3, "{c}");
    // A footprint along the veins (y) does not blur them.
    let c = m
        .eval(&at(
            Vec3::new(0.125, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::ZERO,
        ))
        .x;
    assert!((c - 1.0).abs() < 1e-4, "{c}");
    // With turbulence, the far value is still the mean.
    let m = Procedural::Marble(Marble::default());
    let near = m.eval(&at(Vec3::new(0.1, 0.2, 0.3), Vec3::ZERO, Vec3::ZERO));
    let far = m.eval(&at(
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(50.0, 0.0, 0.0),
        Vec3::new(0.0, 50.0, 0.0),
    ));
    assert!(near.is_finite() && far.is_finite());
    let mean = {
        let Procedural::Marble(k) = &m else {
            unreachable!()
        };
        let mut acc = Vec3::ZERO;
        for i in 0..1000 {
            let phi = (i as f32 + 0.5) / 1000.0 * std::f32::consts::TAU;
            acc += k.ramp.eval(0.5 + 0.5 * phi.sin());
        }
        acc / 1000.0
    };
    assert!(
        (far.truncate() - mean).abs().max_element() < 0.01,
        "{far} vs {mean}"
    );
}
