//! A model on a stage: a camera framed on its bounding box from a named or
//! given direction, and a three-light studio rig. (The staged scene,
//! `Asset::stage`, is built by the scene module.)

use crate::camera::Camera;
use crate::light::{Light, LightKind};
use glam::{DVec3, Vec3};

/// Where the camera sits around the model: `azimuth` about +y from the
/// front (+z, the glTF front; 90° = the right side, +x), `elevation` above
/// the horizon (90° = straight down from +y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Degrees about +y, from +z towards +x.
    pub azimuth_deg: f64,
    /// Degrees above the xz plane, −90 to 90.
    pub elevation_deg: f64,
}

impl Orbit {
    /// From the front (+z).
    pub const FRONT: Orbit = Orbit::at(0.0, 0.0);
    /// From the right side (+x).
    pub const SIDE: Orbit = Orbit::at(90.0, 0.0);
    /// From above (+y), the front at the bottom of the image.
    pub const TOP: Orbit = Orbit::at(0.0, 90.0);
    /// The isometric view: azimuth 45°, elevation atan(1/√2) ≈ 35.26°.
    pub const ISO: Orbit = Orbit::at(45.0, 35.264_389_682_754_654);

    /// The orbit at `azimuth_deg`, `elevation_deg`.
    const fn at(azimuth_deg: f64, elevation_deg: f64) -> Orbit {
        Orbit {
            azimuth_deg,
            elevation_deg,
        }
    }

    /// `front`, `side`, `top`, `iso`, or `AZIMUTH,ELEVATION` in degrees
    /// (elevation within ±90).
    pub fn parse(s: &str) -> Option<Orbit> {
        match s.trim() {
            "front" => Some(Orbit::FRONT),
            "side" => Some(Orbit::SIDE),
            "top" => Some(Orbit::TOP),
            "iso" => Some(Orbit::ISO),
            other => {
                let (a, e) = other.split_once(',')?;
                let a: f64 = a.trim().parse().ok()?;
                let e: f64 = e.trim().parse().ok()?;
                (a.is_finite() && (-90.0..=90.0).contains(&e)).then_some(Orbit::at(a, e))
            }
        }
    }

    /// Unit vector from the model towards the camera.
    pub fn eye_direction(&self) -> DVec3 {
        let (sa, ca) = self.azimuth_deg.to_radians().sin_cos();
        let (se, ce) = self.elevation_deg.to_radians().sin_cos();
        DVec3::new(ce * sa, se, ce * ca)
    }

    /// The camera's up: the derivative of the eye direction by elevation,
    /// so it is defined straight from above too.
    pub fn up(&self) -> DVec3 {
        let (sa, ca) = self.azimuth_deg.to_radians().sin_cos();
        let (se, ce) = self.elevation_deg.to_radians().sin_cos();
        DVec3::new(-se * sa, ce, -se * ca)
    }
}

/// How a model is put on stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageOptions {
    /// Camera direction.
    pub orbit: Orbit,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f64,
    /// Space around the box: 1 = its corners touch the frame.
    pub margin: f64,
    /// Background (linear RGB).
    pub background: Vec3,
    /// Samples per pixel.
    pub spp: u32,
}

impl Default for StageOptions {
    fn default() -> Self {
        StageOptions {
            orbit: Orbit::ISO,
            width: 640,
            height: 480,
            fov_y_deg: 35.0,
            margin: 1.1,
            background: Vec3::splat(0.05),
            spp: 1,
        }
    }
}

/// Cameras looking at the centre of `bounds` from each orbit, all at one
/// distance: the smallest at which all eight corners of the box lie inside
/// the frame (times `margin`) from every orbit, so a turntable does not
/// breathe. Near and far planes enclose the box.
pub fn orbit_cameras(
    bounds: [DVec3; 2],
    orbits: &[Orbit],
    fov_y_deg: f64,
    aspect: f64,
    margin: f64,
) -> Vec<Camera> {
    let centre = (bounds[0] + bounds[1]) / 2.0;
    let half = (bounds[1] - bounds[0]) / 2.0;
    let radius = half.length().max(1e-9 * centre.length()).max(1e-30);
    let ty = (fov_y_deg.to_radians() / 2.0).tan();
    let tx = ty * aspect;
    let mut dist: f64 = 0.0;
    for o in orbits {
        let back = o.eye_direction();
        let up = o.up();
        let right = up.cross(back);
        for k in 0..8 {
            let q = DVec3::new(
                if k & 1 == 0 { -half.x } else { half.x },
                if k & 2 == 0 { -half.y } else { half.y },
                if k & 4 == 0 { -half.z } else { half.z },
            );
            // Depth of the corner in front of an eye at centre + d·back is d − q·back.
            let z = q.dot(back);
            dist = dist
                .max(q.dot(right).abs() * margin / tx + z)
                .max(q.dot(up).abs() * margin / ty + z);
        }
    }
    // Never inside the box's bounding sphere.
    let dist = dist.max(radius * 1.05);
    orbits
        .iter()
        .map(|o| Camera {
            eye: centre + o.eye_direction() * dist,
            target: centre,
            up: o.up(),
            fov_y_deg,
            near: ((dist - radius) * 0.5).max(dist * 1e-4),
            far: (dist + radius) * 1.5,
        })
        .collect()
}

/// A three-light studio rig attached to `camera`: directional key light
/// from the upper left (0.8), fill light from the right (0.3), rim light
/// from behind and above (0.5); white, no ambient part.
pub fn light_rig(camera: &Camera) -> Vec<Light> {
    let back = (camera.eye - camera.target).normalize();
    let right = camera.up.cross(back).normalize();
    let up = back.cross(right);
    let dir = |r: f64, u: f64, b: f64| (right * r + up * u + back * b).normalize().as_vec3();
    [
        (dir(-1.0, 1.0, 1.3), 0.8),
        (dir(1.3, 0.2, 1.0), 0.3),
        (dir(0.4, 1.0, -1.2), 0.5),
    ]
    .into_iter()
    .map(|(direction, s)| Light {
        kind: LightKind::Directional { direction },
        s_amb: Vec3::ZERO,
        s_diff: Vec3::splat(s),
        s_spec: Vec3::splat(s),
        ..Light::default()
    })
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_orbits_look_along_the_axes() {
        let e = |o: Orbit| o.eye_direction();
        assert!((e(Orbit::FRONT) - DVec3::Z).length() < 1e-12);
        assert!((e(Orbit::SIDE) - DVec3::X).length() < 1e-12);
        assert!((e(Orbit::TOP) - DVec3::Y).length() < 1e-12);
        // Top view: the front (+z) at the bottom of the image, so up is −z.
        assert!((Orbit::TOP.up() - DVec3::NEG_Z).length() < 1e-12);
        let iso = e(Orbit::ISO);
        assert!((iso - DVec3::ONE.normalize()).length() < 1e-9);
        assert_eq!(
            Orbit::parse("30, -10"),
            Some(Orbit {
                azimuth_deg: 30.0,
                elevation_deg: -10.0
            })
        );
        assert_eq!(Orbit::parse("10,95"), None);
        assert_eq!(Orbit::parse("nan,0"), None);
        assert_eq!(Orbit::parse("diagonal"), None);
    }

    #[test]
    fn framing_touches_the_frame_with_margin_one() {
        // A unit cube seen from the front with a 90° field, square image:
        // the front face (z = +1/2) must span exactly the frame, so
        // tan(45°) = 0.5 / (d − 0.5) → d = 1.
        let b = [DVec3::splat(-0.5), DVec3::splat(0.5)];
        let c = orbit_cameras(b, &[Orbit::FRONT], 90.0, 1.0, 1.0)[0];
        assert!(
            (c.eye - DVec3::new(0.0, 0.0, 1.0)).length() < 1e-12,
            "{c:?}"
        );
        assert!(c.near < 0.5 && c.far > 1.5);
        // Two orbits share the larger distance.
        let cs = orbit_cameras(b, &[Orbit::FRONT, Orbit::ISO], 90.0, 1.0, 1.0);
        let d0 = (cs[0].eye - cs[0].target).length();
        let d1 = (cs[1].eye - cs[1].target).length();
        assert!((d0 - d1).abs() < 1e-12 && d0 > 1.0);
    }
}
