//! Image files from Python: reading, writing, and PNG bytes for display.

use crate::arrays::{image_from_array, image_into_array, Texels};
use crate::errors::{py_err, value_err};
use crate::names::{color_space_name, color_space_of, load_options};
use parvo::{Image, TexelData};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

/// Writes an (H, W, C) array to `path` (.png or .exr) with the library's
/// rules (atomic write; float arrays are linear and become sRGB in PNG).
#[pyfunction]
#[pyo3(signature = (array, path, color_space=None))]
pub(crate) fn save_image(
    py: Python<'_>,
    array: Texels<'_>,
    path: PathBuf,
    color_space: Option<&str>,
) -> PyResult<()> {
    let image = image_from_array(&array, color_space_of(color_space)?)?;
    py.detach(|| image.save(&path)).map_err(py_err)
}

/// PNG bytes of an (H, W, C) array for display: 8-bit samples as they are,
/// float samples as linear colour encoded to sRGB (exact 8-bit encoder),
/// 16-bit samples rounded to 8 bit.
#[pyfunction]
pub(crate) fn png_bytes<'py>(py: Python<'py>, array: Texels<'py>) -> PyResult<Bound<'py, PyBytes>> {
    let image = image_from_array(&array, None)?;
    let c = image.channels() as usize;
    let is_alpha = |k: usize| (c == 2 && k == 1) || (c == 4 && k == 3);
    let bytes: Vec<u8> = match image.data() {
        TexelData::U8(d) => d.clone(),
        TexelData::U16(d) => d
            .iter()
            .map(|&v| ((v as u32 * 255 + 32767) / 65535) as u8)
            .collect(),
        TexelData::F32(d) => d
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if is_alpha(i % c) {
                    parvo::unorm8(v)
                } else {
                    parvo::linear_to_srgb8(v)
                }
            })
            .collect(),
    };
    let color = match c {
        1 => image::ExtendedColorType::L8,
        2 => image::ExtendedColorType::La8,
        3 => image::ExtendedColorType::Rgb8,
        _ => image::ExtendedColorType::Rgba8,
    };
    let mut out = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&bytes, image.width(), image.height(), color)
            .map_err(|e| value_err(format!("cannot encode PNG: {e}")))?;
    }
    Ok(PyBytes::new(py, &out))
}

/// Decodes `path` (PNG, JPEG, EXR, HDR) to an (H, W, C) array of the file's
/// sample type, and its colour space.
#[pyfunction]
#[pyo3(signature = (path, color_space=None))]
pub(crate) fn read_image<'py>(
    py: Python<'py>,
    path: PathBuf,
    color_space: Option<&str>,
) -> PyResult<(Bound<'py, PyAny>, &'static str)> {
    let opts = load_options(color_space)?;
    let image = py.detach(|| Image::open(&path, &opts)).map_err(py_err)?;
    let space = color_space_name(image.color_space());
    Ok((image_into_array(py, image)?, space))
}
