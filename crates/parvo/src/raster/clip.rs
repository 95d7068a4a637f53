//! Homogeneous clipping of triangles in clip space (Sutherland–Hodgman).
//!
//! Only coverage is clipped: attributes are interpolated from the original
//! triangle's homogeneous plane equations, so clipped vertices carry no
//! attributes. The planes are the near plane (`z ≥ −w`), a small positive
//! `w`, and a guard band `|x|, |y| ≤ G·w` that keeps the fixed-point screen
//! coordinates small enough for exact 64-bit edge functions.

use glam::DVec4;

/// The guard band in NDC units: coverage is clipped to `|x|, |y| ≤ GUARD·w`.
pub const GUARD: f64 = 8.0;

/// Largest polygon a triangle can become after clipping by the planes below.
pub const MAX_POLY: usize = 3 + 6;

/// Distances to the clip planes (inside ≥ 0).
#[inline]
fn plane_distances(p: DVec4) -> [f64; 6] {
    [
        p.z + p.w,
        p.w - 1e-9,
        GUARD * p.w - p.x,
        GUARD * p.w + p.x,
        GUARD * p.w - p.y,
        GUARD * p.w + p.y,
    ]
}

/// Whether `p` is inside every clip plane (as [`clip_triangle`] decides:
/// a NaN distance counts as inside). A triangle whose three vertices are
/// inside is not clipped.
#[inline]
pub fn inside(p: DVec4) -> bool {
    !plane_distances(p).iter().any(|&x| x < 0.0)
}

/// A convex polygon of clip-space points.
#[derive(Clone, Copy, Debug)]
pub struct Polygon {
    /// Vertices; only the first `len` are used.
    pub v: [DVec4; MAX_POLY],
    /// Number of vertices.
    pub len: usize,
}

/// Clips triangle `tri` against the near plane, `w > 0` and the guard band.
/// Returns `None` if nothing is left; the polygon keeps the triangle's winding.
pub fn clip_triangle(tri: &[DVec4; 3]) -> Option<Polygon> {
    let outside_any = !tri.iter().all(|p| inside(*p));
    let mut poly = Polygon {
        v: [DVec4::ZERO; MAX_POLY],
        len: 3,
    };
    poly.v[..3].copy_from_slice(tri);
    if !outside_any {
        return Some(poly);
    }
    for plane in 0..6 {
        let mut out = Polygon {
            v: [DVec4::ZERO; MAX_POLY],
            len: 0,
        };
        for i in 0..poly.len {
            let a = poly.v[i];
            let b = poly.v[(i + 1) % poly.len];
            let da = plane_distances(a)[plane];
            let db = plane_distances(b)[plane];
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                out.push(a + (b - a) * t);
            }
        }
        if out.len < 3 {
            return None;
        }
        poly = out;
    }
    Some(poly)
}

impl Polygon {
    fn push(&mut self, p: DVec4) {
        // A convex polygon clipped by one plane gains at most one vertex, so
        // MAX_POLY is never exceeded; guard anyway.
        if self.len < MAX_POLY {
            self.v[self.len] = p;
            self.len += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_triangle_is_untouched() {
        let t = [
            DVec4::new(0.0, 0.0, 0.0, 1.0),
            DVec4::new(0.5, 0.0, 0.0, 1.0),
            DVec4::new(0.0, 0.5, 0.0, 1.0),
        ];
        let p = clip_triangle(&t).unwrap();
        assert_eq!(p.len, 3);
        assert_eq!(p.v[1], t[1]);
    }

    #[test]
    fn near_plane_cut_gives_a_quad_on_the_plane() {
        // One vertex behind the near plane (z < -w).
        let t = [
            DVec4::new(0.0, 0.0, 0.5, 1.0),
            DVec4::new(0.5, 0.0, 0.5, 1.0),
            DVec4::new(0.0, 0.5, -3.0, 1.0),
        ];
        let p = clip_triangle(&t).unwrap();
        assert_eq!(p.len, 4);
        for v in &p.v[..p.len] {
            assert!(v.z + v.w >= -1e-12);
        }
        let behind = [
            DVec4::new(0.0, 0.0, -2.0, 1.0),
            DVec4::new(0.5, 0.0, -2.0, 1.0),
            DVec4::new(0.0, 0.5, -3.0, 1.0),
        ];
        assert!(clip_triangle(&behind).is_none());
    }
}
