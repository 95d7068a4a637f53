//! The view and edge lengths in the tessellation's unit: pixels of the view
//! (screen space) or world units.

use crate::error::{Error, Result};
use crate::material::{LengthSpace, Tessellation};
use glam::{DMat4, DVec3, DVec4, Vec3};

/// The view, for screen-space edge lengths.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// `clip_from_world`.
    pub clip_from_world: DMat4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// Edge lengths in the tessellation's unit (pixels or world units).
pub(super) struct Measure {
    space: LengthSpace,
    clip_from_world: DMat4,
    half_size: [f64; 2],
    /// Pixels per world unit at unit distance (perspective); 0 for an
    /// orthographic view.
    focal: f64,
    /// The centre of projection, if the view is a perspective one.
    eye: Option<DVec3>,
}

impl Measure {
    pub(super) fn new(tess: &Tessellation, view: &View) -> Result<Measure> {
        let m = view.clip_from_world;
        if tess.space == LengthSpace::Screen {
            if view.width == 0 || view.height == 0 {
                return Err(Error::Parameter(format!(
                    "displacement in screen space needs an image size, got {}x{}",
                    view.width, view.height
                )));
            }
            if !m.is_finite() || m.determinant() == 0.0 {
                return Err(Error::Parameter(
                    "displacement in screen space needs an invertible, finite clip_from_world"
                        .into(),
                ));
            }
        }
        let half_size = [view.width as f64 / 2.0, view.height as f64 / 2.0];
        let row = |r: usize| m.row(r).truncate().length();
        let focal = if row(3) > 0.0 {
            (row(0) * half_size[0]).max(row(1) * half_size[1]) / row(3)
        } else {
            0.0
        };
        // The eye is the point with clip (0, 0, *, 0).
        let h = m.inverse() * DVec4::Z;
        let eye = (focal > 0.0 && h.w.abs() > 1e-300)
            .then(|| h.truncate() / h.w)
            .filter(|e| e.is_finite());
        Ok(Measure {
            space: tess.space,
            clip_from_world: m,
            half_size,
            focal,
            eye,
        })
    }

    /// Tessellation units (pixels or 1) per world unit at `p`, for the
    /// footprint: in screen space the view's scale at `p`'s depth
    /// (`focal / depth`), or at its distance from the eye when it is
    /// behind.
    pub(super) fn px_per_unit(&self, p: Vec3) -> f64 {
        if self.space == LengthSpace::World {
            return 1.0;
        }
        let p = p.as_dvec3();
        let m = self.clip_from_world;
        let c = m * p.extend(1.0);
        let row = |r: usize| m.row(r).truncate().length();
        let numer = (row(0) * self.half_size[0]).max(row(1) * self.half_size[1]);
        if c.w > 0.0 {
            numer / c.w
        } else {
            match self.eye {
                Some(eye) => self.focal / (p - eye).length(),
                None => f64::INFINITY,
            }
        }
    }

    /// The length of edge `a`-`b`. In screen space: in pixels, when both
    /// ends are in front of the eye, the largest rate of the projected
    /// point along the edge (the length on screen if the whole edge were
    /// as stretched as its nearest end), at most twice the
    /// bound `focal · |b − a| / max(d, |b − a|)` (d = the eye's distance to
    /// the edge), and that bound alone when an end is behind the eye, so
    /// edges near or behind the eye stay finite.
    pub(super) fn length(&self, a: Vec3, b: Vec3) -> f64 {
        let (a, b) = (a.as_dvec3(), b.as_dvec3());
        let world = (b - a).length();
        if self.space == LengthSpace::World {
            return world;
        }
        let ca = self.clip_from_world * a.extend(1.0);
        let cb = self.clip_from_world * b.extend(1.0);
        let bound = self.eye.map(|eye| {
            let d = b - a;
            let t = if world > 0.0 {
                ((eye - a).dot(d) / d.dot(d)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist = (a + t * d - eye).length();
            self.focal * world / dist.max(world).max(f64::MIN_POSITIVE)
        });
        if ca.w > 0.0 && cb.w > 0.0 {
            // Perspective stretches the segments unevenly: count them by the
            // largest rate |d px / dt| along the edge, which is at an end.
            let dc = self.clip_from_world * (b - a).extend(0.0);
            let rate = |c: DVec4| {
                let d =
                    (dc.truncate().truncate() * c.w - c.truncate().truncate() * dc.w) / (c.w * c.w);
                (d * glam::DVec2::from(self.half_size)).length()
            };
            let projected = rate(ca).max(rate(cb));
            match bound {
                Some(b) => projected.min(2.0 * b),
                None => projected,
            }
        } else {
            bound.unwrap_or(0.0)
        }
    }
}
