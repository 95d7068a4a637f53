//! NumPy arrays <-> the library's images: the sample arrays the bindings
//! accept, their shapes, and images back as arrays.

use crate::errors::{py_err, value_err};
use numpy::ndarray::ArrayViewD;
use numpy::{Element, PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use parvo::{ColorSpace, Image, SampleFormat, TexelData};
use pyo3::prelude::*;

/// The sample arrays the bindings accept: (H, W) or (H, W, C), C = 1..4.
#[derive(FromPyObject)]
pub(crate) enum Texels<'py> {
    U8(PyReadonlyArrayDyn<'py, u8>),
    U16(PyReadonlyArrayDyn<'py, u16>),
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyReadonlyArrayDyn<'py, f64>),
}

/// The samples of `a` in row-major order (copied; any strides).
fn samples<T: Copy>(a: ArrayViewD<'_, T>) -> Vec<T> {
    match a.as_slice() {
        Some(s) => s.to_vec(),
        None => a.iter().copied().collect(),
    }
}

/// (height, width, channels) of an image-shaped array.
fn image_shape(shape: &[usize]) -> PyResult<(u32, u32, u8)> {
    let (h, w, c) = match *shape {
        [h, w] => (h, w, 1),
        [h, w, c] => (h, w, c),
        _ => {
            return Err(value_err(format!(
                "an image array has shape (H, W) or (H, W, C), got {shape:?}"
            )))
        }
    };
    if !(1..=4).contains(&c) {
        return Err(value_err(format!(
            "an image array has 1 to 4 channels, got shape {shape:?}"
        )));
    }
    if h == 0 || w == 0 {
        return Err(value_err(format!(
            "image size {w}x{h}: both sides must be at least 1"
        )));
    }
    let side =
        |n: usize| u32::try_from(n).map_err(|_| value_err(format!("image side {n} is too large")));
    Ok((side(h)?, side(w)?, c as u8))
}

/// An image from an array; `space = None` follows the file rule (integer
/// samples are sRGB, float samples linear).
pub(crate) fn image_from_array(a: &Texels<'_>, space: Option<ColorSpace>) -> PyResult<Image> {
    let (shape, data) = match a {
        Texels::U8(a) => (a.shape().to_vec(), TexelData::U8(samples(a.as_array()))),
        Texels::U16(a) => (a.shape().to_vec(), TexelData::U16(samples(a.as_array()))),
        Texels::F32(a) => (a.shape().to_vec(), TexelData::F32(samples(a.as_array()))),
        Texels::F64(a) => (
            a.shape().to_vec(),
            TexelData::F32(a.as_array().iter().map(|&v| v as f32).collect()),
        ),
    };
    let (h, w, c) = image_shape(&shape)?;
    let space = space.unwrap_or(match data.format() {
        SampleFormat::F32 => ColorSpace::Linear,
        _ => ColorSpace::Srgb,
    });
    Image::new(w, h, c, space, data).map_err(py_err)
}

/// (H, W, C): the shape of `image`'s arrays.
fn shape_of(image: &Image) -> [usize; 3] {
    [
        image.height() as usize,
        image.width() as usize,
        image.channels() as usize,
    ]
}

/// A 1-D array as an array of `shape` (a view of the same samples).
fn shaped<'py, T: Element>(
    flat: Bound<'py, PyArray1<T>>,
    shape: [usize; 3],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(flat.reshape(shape)?.into_any())
}

/// Row-major samples as an array of `shape`, without a copy.
pub(crate) fn vec_to_array<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: [usize; 3],
) -> PyResult<Bound<'py, PyAny>> {
    shaped(PyArray1::from_vec(py, data), shape)
}

/// The samples of `image` as an (H, W, C) array of its own dtype.
pub(crate) fn image_to_array<'py>(py: Python<'py>, image: &Image) -> PyResult<Bound<'py, PyAny>> {
    let shape = shape_of(image);
    match image.data() {
        TexelData::U8(d) => shaped(PyArray1::from_slice(py, d), shape),
        TexelData::U16(d) => shaped(PyArray1::from_slice(py, d), shape),
        TexelData::F32(d) => shaped(PyArray1::from_slice(py, d), shape),
    }
}

/// An owned image's samples as an (H, W, C) array, without a copy.
pub(crate) fn image_into_array(py: Python<'_>, image: Image) -> PyResult<Bound<'_, PyAny>> {
    let shape = shape_of(&image);
    match image.into_data() {
        TexelData::U8(d) => vec_to_array(py, d, shape),
        TexelData::U16(d) => vec_to_array(py, d, shape),
        TexelData::F32(d) => vec_to_array(py, d, shape),
    }
}
