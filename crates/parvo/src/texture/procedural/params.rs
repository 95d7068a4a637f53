//! Parameter checks shared by the kinds; every error names the kind and the
//! field.

use crate::error::{Error, Result};
use crate::noise;

pub(super) fn check_finite(kind: &str, name: &str, v: &[f32]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` must be finite, got {v:?}"
        )))
    }
}

pub(super) fn check_range(kind: &str, name: &str, v: f32, lo: f32, hi: f32) -> Result<()> {
    check_finite(kind, name, &[v])?;
    if v < lo || v > hi {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` = {v} is outside [{lo}, {hi}]"
        )));
    }
    Ok(())
}

pub(super) fn check_positive(kind: &str, name: &str, v: f32) -> Result<()> {
    check_finite(kind, name, &[v])?;
    if v <= 0.0 {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `{name}` = {v} must be positive"
        )));
    }
    Ok(())
}

/// The fractal parameters shared by the noise-driven kinds.
pub(super) fn check_fractal(kind: &str, octaves: u32, lacunarity: f32, gain: f32) -> Result<()> {
    if !(1..=noise::MAX_OCTAVES).contains(&octaves) {
        return Err(Error::Parameter(format!(
            "procedural `{kind}`: `octaves` = {octaves} is outside [1, {}]",
            noise::MAX_OCTAVES
        )));
    }
    check_range(kind, "lacunarity", lacunarity, 1.0001, 16.0)?;
    check_range(kind, "gain", gain, 0.0, 1.0)
}

/// The mapping `x = scale * p + offset` of a kind: finite numbers.
pub(super) fn check_mapping(kind: &str, scale: f32, offset: &[f32; 3]) -> Result<()> {
    check_finite(kind, "scale", &[scale])?;
    check_finite(kind, "offset", offset)
}
