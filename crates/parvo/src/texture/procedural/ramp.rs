//! Colour ramps (stops with linear interpolation, and their exact box filter
//! when repeated) and the two-colour blend of the simple patterns.

use super::footprint::{interval, HUGE_FOOTPRINT};
use super::params::check_finite;
use crate::error::{Error, Result};
use glam::{Vec3, Vec4};
use std::f32::consts::TAU;

/// One stop of a [`Ramp`]: the colour at position `at`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stop {
    /// Position along the ramp.
    pub at: f32,
    /// Linear RGB.
    pub color: [f32; 3],
}

impl Stop {
    /// The stop at `at` with colour `color`.
    pub(super) const fn new(at: f32, color: [f32; 3]) -> Stop {
        Stop { at, color }
    }
}

/// A colour ramp: stops with non-decreasing positions, linear interpolation
/// in linear RGB between them, the end colours beyond the ends.
/// Deserialises from `[{ at = 0.0, color = [1, 1, 1] }, ...]`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(transparent)]
pub struct Ramp(pub Vec<Stop>);

impl Ramp {
    /// A two-stop ramp from `a` at 0 to `b` at 1.
    pub fn two(a: [f32; 3], b: [f32; 3]) -> Ramp {
        Ramp(vec![Stop::new(0.0, a), Stop::new(1.0, b)])
    }

    pub(super) fn validate(&self, kind: &str, field: &str) -> Result<()> {
        if self.0.is_empty() {
            return Err(Error::Parameter(format!(
                "procedural `{kind}`: `{field}` needs at least one stop"
            )));
        }
        for (i, s) in self.0.iter().enumerate() {
            check_finite(kind, &format!("{field}[{i}].at"), &[s.at])?;
            check_finite(kind, &format!("{field}[{i}].color"), &s.color)?;
            if i > 0 && s.at < self.0[i - 1].at {
                return Err(Error::Parameter(format!(
                    "procedural `{kind}`: `{field}` stop positions must not decrease ({} after {})",
                    s.at,
                    self.0[i - 1].at
                )));
            }
        }
        Ok(())
    }

    /// The colour at `t`.
    pub fn eval(&self, t: f32) -> Vec3 {
        Stops(&self.0).eval(t)
    }

    pub(super) fn sine_mean(&self) -> Vec3 {
        Stops(&self.0).sine_mean()
    }
}

/// A borrowed ramp (so fixed default ramps need no allocation).
#[derive(Clone, Copy)]
pub(super) struct Stops<'a>(pub(super) &'a [Stop]);

impl Stops<'_> {
    fn eval(&self, t: f32) -> Vec3 {
        let s = self.0;
        let Some(first) = s.first() else {
            return Vec3::ZERO;
        };
        if t.is_nan() || t <= first.at {
            return Vec3::from(first.color);
        }
        for w in s.windows(2) {
            if t < w[1].at {
                let f = (t - w[0].at) / (w[1].at - w[0].at);
                return Vec3::from(w[0].color).lerp(Vec3::from(w[1].color), f);
            }
        }
        Vec3::from(s[s.len() - 1].color)
    }

    /// `integral_0^t ramp(s) ds` for `t` in [0, 1] (exact: piecewise quadratic).
    fn integral(&self, t: f32) -> Vec3 {
        let s = self.0;
        let Some(first) = s.first() else {
            return Vec3::ZERO;
        };
        let last = &s[s.len() - 1];
        // Constant before the first stop and after the last.
        let mut acc = Vec3::from(first.color) * (t.min(first.at) - 0.0).max(0.0);
        for w in s.windows(2) {
            let (a, b) = (w[0].at.max(0.0), w[1].at.min(t));
            if b > a && w[1].at > w[0].at {
                let ca = self.eval(a);
                let cb = self.eval(b);
                acc += (ca + cb) * (0.5 * (b - a));
            }
        }
        acc + Vec3::from(last.color) * (t - last.at.max(0.0)).max(0.0)
    }

    /// The ramp over [0, 1) repeated with period 1, box-filtered over
    /// `[x - w/2, x + w/2]`; `w = 0` is `ramp(frac(x))`.
    pub(super) fn periodic_box(&self, x: f32, w: f32) -> Vec3 {
        if w >= HUGE_FOOTPRINT {
            return self.integral(1.0);
        }
        let Some((x0, x1)) = interval(x, w) else {
            return self.eval(x - x.floor());
        };
        let (n0, n1) = (x0.floor(), x1.floor());
        let whole = self.integral(1.0);
        ((n1 - n0) * whole + self.integral(x1 - n1) - self.integral(x0 - n0)) / (x1 - x0)
    }

    /// Mean colour of `ramp(0.5 + 0.5 sin(phi))` over a period of `phi`
    /// (midpoint rule, 32 points).
    fn sine_mean(&self) -> Vec3 {
        let mut acc = Vec3::ZERO;
        for i in 0..32 {
            let phi = (i as f32 + 0.5) * (TAU / 32.0);
            acc += self.eval(0.5 + 0.5 * phi.sin());
        }
        acc / 32.0
    }
}

/// The colour `c`, opaque.
pub(super) fn opaque(c: Vec3) -> Vec4 {
    c.extend(1.0)
}

/// A two-colour pattern: `on` over `off` with coverage `c` (opaque).
pub(super) fn two_tone(off: [f32; 3], on: [f32; 3], c: f32) -> Vec4 {
    opaque(Vec3::from(off).lerp(Vec3::from(on), c))
}
