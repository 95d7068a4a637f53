//! The plane_grazing mask and bands of SCENES.md, computed from the scene
//! file's camera and plane, and mask parsing.

use parvo::{Band, Mask, Scene};
use std::path::Path;
use std::sync::Arc;

/// The coverage mask of `scenes/bench/plane_grazing.toml`: its camera and
/// its triangles.
fn plane_grazing(band: Option<Band>) -> Mask {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bench/plane_grazing.toml");
    let scene = Scene::load(&path).unwrap();
    Mask::Covered {
        name: "plane_grazing".into(),
        coverage: Arc::new(scene.coverage()),
        band,
    }
}

#[test]
fn plane_grazing_mask_at_1080p_matches_scenes_md() {
    let m = plane_grazing(None).resolve(1920, 1080).unwrap();
    assert_eq!(m.count(), 1_334_400);
    assert_eq!(m.row_span(), Some((385, 1079)));
    // Every masked row is full (the side edges enter above row 385).
    assert_eq!(1_334_400, (1079 - 385 + 1) * 1920);
    assert!(!m.contains(0, 384) && !m.contains(960, 384));
    assert!(m.contains(0, 385) && m.contains(1919, 1079));
}

#[test]
fn plane_grazing_bands_at_1080p() {
    let expect = [
        (Band::Far, 385, 453),
        (Band::Mid, 454, 647),
        (Band::Near, 648, 1079),
    ];
    let mut total = 0;
    for (band, first, last) in expect {
        let m = plane_grazing(Some(band)).resolve(1920, 1080).unwrap();
        assert_eq!(m.row_span(), Some((first, last)), "{band:?}");
        assert_eq!(m.count(), (last - first + 1) as u64 * 1920, "{band:?}");
        total += m.count();
    }
    assert_eq!(total, 1_334_400);
}

#[test]
fn plane_grazing_mask_with_partial_rows() {
    // A very wide image: the side edges x = +-100 cut the first masked rows.
    // Figures from the peers' numpy implementation (common.py,
    // PlaneGrazing.full_coverage_mask) at the same size.
    let m = plane_grazing(None).resolve(4000, 300).unwrap();
    assert_eq!(m.count(), 740_086);
    assert_eq!(m.row_span(), Some((107, 299)));
    let row = |y| (0..4000).filter(|&x| m.contains(x, y)).count();
    assert_eq!((row(107), row(108), row(109)), (552, 750, 946));
    // Symmetric about the centre column.
    for y in [107, 150, 299] {
        for x in 0..2000 {
            assert_eq!(m.contains(x, y), m.contains(3999 - x, y), "({x}, {y})");
        }
    }
}

#[test]
fn plane_grazing_mask_other_sizes() {
    // Same source as above.
    for (w, h, count, first) in [
        (640, 480, 197_760, 171),
        (64, 36, 1_472, 13),
        (7, 1000, 4_501, 357),
    ] {
        let m = plane_grazing(None).resolve(w, h).unwrap();
        assert_eq!(m.count(), count, "{w}x{h}");
        assert_eq!(m.row_span(), Some((first, h - 1)), "{w}x{h}");
    }
    // One pixel straddles the horizon: nothing is entirely on the plane.
    let m = plane_grazing(None).resolve(1, 1).unwrap();
    assert_eq!(m.count(), 0);
    assert_eq!(m.row_span(), None);
}

#[test]
fn rows_mask_matches_plane_grazing_at_1080p() {
    let rows = Mask::Rows(385, 1079).resolve(1920, 1080).unwrap();
    let plane = plane_grazing(None).resolve(1920, 1080).unwrap();
    assert_eq!(rows, plane);
}

#[test]
fn masks_parse_and_print() {
    for s in ["all", "rows:385..1079"] {
        let m: Mask = s.parse().unwrap();
        assert_eq!(m.to_string(), s);
    }
    assert_eq!("rows:3..=7".parse::<Mask>().unwrap(), Mask::Rows(3, 7));
    assert_eq!(plane_grazing(None).to_string(), "plane_grazing");
    assert_eq!(
        plane_grazing(Some(Band::Mid)).to_string(),
        "plane_grazing:mid"
    );
    assert_eq!(
        Mask::split_band("plane_grazing:near"),
        ("plane_grazing", Some(Band::Near))
    );
    assert_eq!(Mask::split_band("scene:a.toml"), ("scene:a.toml", None));
    assert_eq!(
        Mask::split_band("scene:a.toml:far"),
        ("scene:a.toml", Some(Band::Far))
    );
    for bad in [
        "",
        "some",
        "rows:",
        "rows:5",
        "rows:7..3",
        "rows:a..b",
        "plane_grazing",
    ] {
        assert!(bad.parse::<Mask>().is_err(), "{bad:?}");
    }
}

#[test]
fn zero_size_mask_is_an_error() {
    assert!(Mask::All.resolve(0, 10).is_err());
}
