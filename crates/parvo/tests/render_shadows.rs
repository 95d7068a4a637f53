//! Shadow maps in the renderer: a point whose only light is blocked gets
//! only its ambient terms (hand-computed), for every kind of light; the
//! default (no shadows) still lights it.

use parvo::glam::Vec3;
use parvo::{Light, LightKind, Material, Mesh, Shadow};

mod common;
use common::{floats, scene, square};

/// A 0.4-wide square facing +z at (2, 0, 1), halfway between the origin
/// and (4, 0, 2), outside the camera's view of the origin.
fn blocker() -> Mesh {
    let mut m = square(1.0, 0.2);
    for p in &mut m.positions {
        p.x += 2.0;
    }
    m
}

fn lights() -> Vec<(&'static str, LightKind)> {
    let at = Vec3::new(4.0, 0.0, 2.0);
    vec![
        ("point", LightKind::Point { position: at }),
        (
            "spot",
            LightKind::Spot {
                position: at,
                direction: -at,
                cutoff_deg: 30.0,
                exponent: 0.0,
            },
        ),
        (
            "directional",
            LightKind::Directional {
                direction: at / 2.0,
            },
        ),
    ]
}

/// The centre pixel of the 5 x 5 view of the plane z = 0 (it sees the
/// origin) lit by `kind`, with or without shadows.
fn centre(kind: LightKind, shadow: Option<Shadow>) -> Vec3 {
    let m = Material {
        m_amb: Vec3::splat(0.5),
        m_diff: Vec3::splat(0.8),
        m_spec: Vec3::ZERO,
        ..Default::default()
    };
    let light = Light {
        kind,
        s_amb: Vec3::splat(0.1),
        shadow,
        ..Default::default()
    };
    let s = scene(
        5,
        5,
        vec![(square(0.0, 10.0), m.clone()), (blocker(), m)],
        vec![light],
    );
    let f = floats(&s);
    let c = &f[(2 * 5 + 2) * 3..][..3];
    Vec3::new(c[0], c[1], c[2])
}

#[test]
fn a_point_behind_a_blocker_gets_only_its_ambient_terms() {
    // i = a_glob m_amb + c_spot s_amb m_amb = 0.2 · 0.5 + 1 · 0.1 · 0.5 = 0.15
    // (c_spot = 1: exponent 0 inside the cone), no diffuse term.
    let want = 0.15;
    for (name, kind) in lights() {
        let shadowed = centre(kind, Some(Shadow::default()));
        for c in shadowed.to_array() {
            assert!((c - want).abs() < 1e-6, "{name}: {shadowed}, want {want}");
        }
        // Without shadows the light reaches it: n·l = 1/√5 of the direction
        // (2, 0, 1)/√5, at least 0.15 + 0.8 · 0.447 / attenuation 1.
        let lit = centre(kind, None);
        assert!(lit.x > want + 0.3, "{name}: unshadowed {lit}");
    }
}

#[test]
fn shadow_maps_are_the_same_for_any_thread_count() {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                lights()
                    .into_iter()
                    .map(|(_, k)| centre(k, Some(Shadow::default())))
                    .collect::<Vec<_>>()
            })
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn the_shadow_scenes_load_with_shadows_and_bad_settings_name_the_field() {
    use parvo::{Scene, SceneLimits};
    use std::path::Path;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/shadows");
    let mut found = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(
                s.lights.iter().any(|l| l.shadow.is_some()),
                "{}",
                p.display()
            );
            found += 1;
        }
    }
    assert_eq!(found, 4, "spot, projector, directional, point");
    let load = |fields: &str| {
        Scene::from_toml(
            &format!("[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n{fields}\n"),
            Path::new("s.toml"),
            Path::new("."),
            &SceneLimits::default(),
        )
    };
    let l = load("shadows = true").unwrap().lights[0];
    assert_eq!(l.shadow, Some(Shadow::default()));
    assert_eq!(load("").unwrap().lights[0].shadow, None);
    for (fields, field) in [
        (
            "shadows = true\nshadow_map_size = 8",
            "lights[0].shadow_map_size",
        ),
        ("shadows = true\nshadow_pcf = -1", "lights[0].shadow_pcf"),
        ("shadow_bias = 0.1", "lights[0].shadows"),
    ] {
        let e = load(fields).unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains(field), "{fields}: {e}");
    }
}
