//! Vectors, camera matrices and object transforms.
//!
//! Camera matrices are built in f64 and rounded once to f32, so they match
//! `gluLookAt` / `gluPerspective` as printed in SCENES.md to the last digit.

use glam::{DMat4, DVec3};

/// The classic `gluLookAt(eye, target, up)` view matrix (camera from world).
pub fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    // Rows s, u, -f; translation -R * eye.
    DMat4::from_cols_array(&[
        s.x,
        u.x,
        -f.x,
        0.0,
        s.y,
        u.y,
        -f.y,
        0.0,
        s.z,
        u.z,
        -f.z,
        0.0,
        -s.dot(eye),
        -u.dot(eye),
        f.dot(eye),
        1.0,
    ])
}

/// The classic `gluPerspective(fovy, aspect, near, far)` projection matrix
/// (clip from camera), `fovy` in degrees.
pub fn perspective(fovy_deg: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (fovy_deg.to_radians() / 2.0).tan();
    DMat4::from_cols_array(&[
        f / aspect,
        0.0,
        0.0,
        0.0,
        0.0,
        f,
        0.0,
        0.0,
        0.0,
        0.0,
        (far + near) / (near - far),
        -1.0,
        0.0,
        0.0,
        2.0 * far * near / (near - far),
        0.0,
    ])
}

/// An object transform: scale, then rotate about x, y, z (degrees, in that
/// order), then translate: `world_from_object = T * Rz * Ry * Rx * S`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation.
    pub translate: DVec3,
    /// Rotation angles about x, y and z in degrees, applied x first.
    pub rotate_deg: DVec3,
    /// Per-axis scale.
    pub scale: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: DVec3::ZERO,
            rotate_deg: DVec3::ZERO,
            scale: DVec3::ONE,
        }
    }
}

impl Transform {
    /// Whether this is the identity (no arithmetic needed).
    pub fn is_identity(&self) -> bool {
        *self == Transform::default()
    }

    /// `world_from_object` as a matrix (f64).
    pub fn world_from_object(&self) -> DMat4 {
        let r = self.rotate_deg;
        DMat4::from_translation(self.translate)
            * DMat4::from_rotation_z(r.z.to_radians())
            * DMat4::from_rotation_y(r.y.to_radians())
            * DMat4::from_rotation_x(r.x.to_radians())
            * DMat4::from_scale(self.scale)
    }
}

/// The tests' pseudo-random numbers: Marsaglia's xorshift64 (shifts 13, 7,
/// 17), each test mapping the raw words as it needs.
#[cfg(test)]
pub(crate) mod xorshift {
    pub(crate) struct XorShift(u64);

    impl XorShift {
        /// A generator from a nonzero seed.
        pub(crate) fn new(seed: u64) -> XorShift {
            assert_ne!(seed, 0, "xorshift needs a nonzero seed");
            XorShift(seed)
        }

        /// The next word.
        pub(crate) fn next_u64(&mut self) -> u64 {
            let mut x = self.0;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.0 = x;
            x
        }

        /// The next word below `n`, as `i64` (`n > 0`).
        pub(crate) fn below(&mut self, n: i64) -> i64 {
            (self.next_u64() % n as u64) as i64
        }

        /// The next word as an f64 in [0, 1) (its top 53 bits).
        pub(crate) fn unit_f64(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }

        /// The next word as an f32 in [0, 1) (its top 24 bits).
        pub(crate) fn unit_f32(&mut self) -> f32 {
            (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_rows(m: &DMat4, rows: [[f64; 4]; 4]) {
        for (r, row) in rows.iter().enumerate() {
            for (c, &want) in row.iter().enumerate() {
                let got = m.col(c)[r] as f32 as f64;
                assert!(
                    (got - want).abs() < 1e-6,
                    "m[{r}][{c}] = {got}, SCENES.md says {want}"
                );
            }
        }
    }

    #[test]
    fn plane_grazing_matrices_match_scenes_md() {
        let p = (-10.0f64).to_radians();
        let eye = DVec3::new(0.0, 1.0, 0.0);
        let fwd = DVec3::new(0.0, p.sin(), -p.cos());
        let v = look_at(eye, eye + fwd, DVec3::Y);
        assert_rows(
            &v,
            [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.9848078, -0.1736482, -0.9848078],
                [0.0, 0.1736482, 0.9848078, -0.1736482],
                [0.0, 0.0, 0.0, 1.0],
            ],
        );
        let pm = perspective(60.0, 1920.0 / 1080.0, 0.01, 1000.0);
        assert_rows(
            &pm,
            [
                [0.9742786, 0.0, 0.0, 0.0],
                [0.0, 1.7320508, 0.0, 0.0],
                [0.0, 0.0, -1.00002, -0.0200002],
                [0.0, 0.0, -1.0, 0.0],
            ],
        );
    }

    #[test]
    fn phong_spheres_matrices_match_scenes_md() {
        let v = look_at(
            DVec3::new(0.0, 3.0, 9.0),
            DVec3::new(0.0, 0.8, 0.0),
            DVec3::Y,
        );
        assert_rows(
            &v,
            [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.971399, -0.2374531, -0.7771192],
                [0.0, 0.2374531, 0.971399, -9.4549503],
                [0.0, 0.0, 0.0, 1.0],
            ],
        );
        let pm = perspective(45.0, 1920.0 / 1080.0, 0.1, 100.0);
        assert_rows(
            &pm,
            [
                [1.3579951, 0.0, 0.0, 0.0],
                [0.0, 2.4142136, 0.0, 0.0],
                [0.0, 0.0, -1.002002, -0.2002002],
                [0.0, 0.0, -1.0, 0.0],
            ],
        );
    }

    #[test]
    fn transform_order_is_scale_rotate_translate() {
        let t = Transform {
            translate: DVec3::new(1.0, 0.0, 0.0),
            rotate_deg: DVec3::new(0.0, 0.0, 90.0),
            scale: DVec3::new(2.0, 1.0, 1.0),
        };
        let p = t.world_from_object().transform_point3(DVec3::X);
        // scale -> (2,0,0), rotate z 90 -> (0,2,0), translate -> (1,2,0)
        assert!((p - DVec3::new(1.0, 2.0, 0.0)).length() < 1e-12);
    }
}
