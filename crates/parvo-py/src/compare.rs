//! The sRGB encoder and the comparison metrics of `parvo compare` over
//! NumPy arrays.

use crate::arrays::{image_from_array, vec_to_array, Texels};
use crate::errors::{py_err, value_err};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use parvo::{HeatmapOptions, Mask, Rgb8View, SsimWindow};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Linear float samples to 8-bit sRGB codes with the library's exact
/// encoder (the bytes of PNG output); with `alpha`, the last sample along
/// the last axis is alpha, stored linearly (`unorm8`), as PNG output does.
#[pyfunction]
#[pyo3(signature = (array, alpha=false))]
pub(crate) fn to_srgb8<'py>(
    py: Python<'py>,
    array: PyReadonlyArrayDyn<'py, f32>,
    alpha: bool,
) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
    let shape = array.shape().to_vec();
    let c = if alpha {
        *shape
            .last()
            .ok_or_else(|| value_err("alpha needs an axis of channels"))?
    } else {
        1
    };
    let a = array.as_array();
    let encode = |(i, &v): (usize, &f32)| {
        if alpha && i % c == c - 1 {
            parvo::unorm8(v)
        } else {
            parvo::linear_to_srgb8(v)
        }
    };
    let bytes: Vec<u8> = match a.as_slice() {
        Some(s) => py.detach(|| s.iter().enumerate().map(encode).collect()),
        None => a.iter().enumerate().map(encode).collect(),
    };
    Ok(numpy::PyArray1::from_vec(py, bytes)
        .reshape(shape)?
        .into_any()
        .cast_into::<PyArrayDyn<u8>>()?)
}

/// The metrics of `parvo compare` (PSNR in sRGB and linear, MSEs, the
/// largest error, SSIM with `window`) of two image arrays of one size, and
/// the error heat map (H, W, 3) uint8, as a dict. Arrays are taken as
/// image files are (float: linear, encoded to sRGB exactly).
#[pyfunction]
#[pyo3(signature = (a, b, window="gaussian11"))]
pub(crate) fn compare_images<'py>(
    py: Python<'py>,
    a: Texels<'py>,
    b: Texels<'py>,
    window: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let window = match window {
        "gaussian11" => SsimWindow::Gaussian11,
        "box8" => SsimWindow::Box8,
        _ => {
            return Err(value_err(format!(
                "window `{window}`: expected gaussian11 or box8"
            )))
        }
    };
    let (ia, ib) = (image_from_array(&a, None)?, image_from_array(&b, None)?);
    let (w, h) = (ia.width(), ia.height());
    if (w, h) != (ib.width(), ib.height()) {
        return Err(value_err(format!(
            "compare: image sizes differ: {w}x{h} and {}x{}",
            ib.width(),
            ib.height()
        )));
    }
    let (cmp, map) = py
        .detach(|| -> parvo::Result<_> {
            let (da, db) = (parvo::image_to_rgb8(&ia), parvo::image_to_rgb8(&ib));
            let va = Rgb8View::new(w, h, 3, &da)?;
            let vb = Rgb8View::new(w, h, 3, &db)?;
            let cmp = parvo::compare(&va, &vb, &Mask::All, window)?;
            let map = parvo::error_heatmap(&va, &vb, &Mask::All, &HeatmapOptions::default())?;
            Ok((cmp, map))
        })
        .map_err(py_err)?;
    let (map, scale) = map;
    let d = PyDict::new(py);
    let s = &cmp.stats;
    d.set_item("psnr_srgb", s.psnr_srgb)?;
    d.set_item("psnr_linear", s.psnr_linear)?;
    d.set_item("mse_srgb", s.mse_srgb)?;
    d.set_item("mse_linear", s.mse_linear)?;
    d.set_item("max_error", s.max_error)?;
    d.set_item("pixels", s.pixels)?;
    d.set_item("differing", s.differing)?;
    d.set_item("ssim", cmp.ssim)?;
    d.set_item("heat_scale", scale)?;
    let shape = [map.height() as usize, map.width() as usize, 3];
    let bytes = match map.into_data() {
        parvo::TexelData::U8(v) => v,
        _ => return Err(value_err("the heat map is 8-bit")),
    };
    d.set_item("heatmap", vec_to_array(py, bytes, shape)?)?;
    Ok(d)
}
