//! The scene-file side of the texture modes: every field parses into the
//! material model, and each mistake gets an error naming the field.

use parvo::{AlphaMode, Channel, Error, GreenAxis, LengthSpace, Scene, SceneLimits, TextureMode};
use std::path::Path;

fn parse(text: &str) -> parvo::Result<Scene> {
    Scene::from_toml(
        text,
        Path::new("test.toml"),
        Path::new("."),
        &SceneLimits::default(),
    )
}

fn error(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

const TEXTURES: &str = r#"
[textures.t]
procedural = { kind = "checker" }
[textures.img]
pattern = { kind = "grid", size = 16, cells = 4 }
"#;

#[test]
fn every_layer_field_reaches_the_material() {
    let s = parse(&format!(
        r#"{TEXTURES}
[materials.m]
opacity = 0.5
alpha_mode = "mask"
alpha_cutoff = 0.25
double_sided = true
tessellation = {{ edge_length = 2.5, space = "world", max_triangles = 1000 }}
layers = [
  {{ texture = "t", mode = "specular", factor = 0.5 }},
  {{ texture = "t", mode = "alpha", channel = "r" }},
  {{ texture = "img", mode = "normal", green = "dx", strength = 2.0 }},
  {{ texture = "t", mode = "displacement", midlevel = 0.5, factor = 0.1 }},
]
"#
    ))
    .unwrap();
    let m = &s.materials[0];
    assert_eq!(m.alpha_mode, AlphaMode::Mask { cutoff: 0.25 });
    assert!(m.double_sided);
    assert_eq!(m.tessellation.edge_length, 2.5);
    assert_eq!(m.tessellation.space, LengthSpace::World);
    assert_eq!(m.tessellation.max_triangles, 1000);
    let modes: Vec<TextureMode> = m.layers.iter().map(|l| l.mode).collect();
    assert_eq!(
        modes,
        [
            TextureMode::Specular,
            TextureMode::Alpha,
            TextureMode::Normal,
            TextureMode::Displacement
        ]
    );
    assert_eq!(m.layers[0].factor, 0.5);
    assert_eq!(m.layers[1].channel, Channel::R);
    assert_eq!(m.layers[2].green, GreenAxis::Dx);
    assert_eq!(m.layers[2].factor, 2.0);
    assert_eq!(m.layers[3].midlevel, 0.5);
}

#[test]
fn every_mode_name_parses() {
    for mode in TextureMode::ALL {
        let s = parse(&format!(
            "{TEXTURES}\n[materials.m]\nlayers = [{{ texture = \"t\", mode = \"{}\" }}]\n",
            mode.name()
        ))
        .unwrap();
        assert_eq!(s.materials[0].layers[0].mode, mode);
    }
    let e = error(&format!(
        "{TEXTURES}\n[materials.m]\nlayers = [{{ texture = \"t\", mode = \"glow\" }}]\n"
    ));
    assert!(e.contains("glow") && e.contains("line"), "{e}");
}

#[test]
fn alpha_mode_defaults_follow_the_cutoff() {
    let s = parse(&format!(
        "{TEXTURES}\n[materials.a]\nopacity = 0.5\n[materials.b]\nalpha_cutoff = 0.7\n"
    ))
    .unwrap();
    assert_eq!(s.materials[0].alpha_mode, AlphaMode::Blend);
    assert_eq!(s.materials[1].alpha_mode, AlphaMode::Mask { cutoff: 0.7 });
    let e = error(&format!(
        "{TEXTURES}\n[materials.a]\nalpha_mode = \"blend\"\nalpha_cutoff = 0.5\n"
    ));
    assert!(e.contains("materials.a.alpha_cutoff"), "{e}");
    let e = error(&format!(
        "{TEXTURES}\n[materials.a]\nalpha_mode = \"mask\"\nalpha_cutoff = 1.5\n"
    ));
    assert!(e.contains("alpha_cutoff") && e.contains("0 to 1"), "{e}");
}

#[test]
fn projectors_are_checked() {
    let light = |extra: &str| {
        format!(
            "{TEXTURES}\n[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\nspot_direction = [0, -1, 0]\n{extra}\n"
        )
    };
    let s = parse(&light(
        "projector = { texture = \"img\", fov_y = 40, aspect = 1.5, up = [0, 0, -1] }",
    ))
    .unwrap();
    let p = s.lights[0].projector.as_ref().unwrap();
    assert_eq!(s.texture_names[p.texture], "img");
    assert_eq!((p.fov_y_deg, p.aspect), (40.0, 1.5));
    // The slide is black outside by default.
    assert_eq!(p.sampler.unwrap().wrap_u, parvo::Wrap::ClampToBorder);

    let e = error(&light("projector = { texture = \"nope\" }"));
    assert!(
        e.contains("lights[0].projector.texture") && e.contains("nope"),
        "{e}"
    );
    let e = error(&light("projector = { texture = \"img\", up = [0, -1, 0] }"));
    assert!(e.contains("projector.up"), "{e}");
    let e = error(&light("projector = { texture = \"img\", fov_y = 180 }"));
    assert!(e.contains("projector.fov_y"), "{e}");
    let e = error(&format!(
        "{TEXTURES}\n[[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nprojector = {{ texture = \"img\" }}\n"
    ));
    assert!(e.contains("only spot lights"), "{e}");
}

#[test]
fn tessellation_limits_are_refused_before_anything_is_built() {
    let e = parse(&format!(
        "{TEXTURES}\n[materials.m]\ntessellation = {{ max_triangles = 100000000000 }}\n"
    ))
    .unwrap_err();
    assert!(matches!(e, Error::Limits(_)), "{e}");
    assert!(e.to_string().contains("max_triangles"), "{e}");
    let e = error(&format!(
        "{TEXTURES}\n[materials.m]\ntessellation = {{ edge_length = 0 }}\n"
    ));
    assert!(e.contains("edge_length"), "{e}");
}

#[test]
fn shading_rules_name_the_material_and_layer_in_scene_files() {
    let s = parse(&format!(
        "shading = \"gouraud\"\n{TEXTURES}\n[materials.brick]\nlayers = [{{ texture = \"t\", mode = \"diffuse\" }}, {{ texture = \"t\", mode = \"bump\" }}]\n[[objects]]\nmaterial = \"brick\"\nplane = {{}}\n"
    ))
    .unwrap();
    let e = parvo::render(&s, &parvo::RenderOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.toml")
            && e.contains("material `brick`")
            && e.contains("layer 0")
            && e.contains("`diffuse`")
            && e.contains("gouraud-separate"),
        "{e}"
    );
}
