//! NumPy arrays <-> the library's images: the sample arrays the bindings
//! accept, their shapes, and images back as arrays.

use crate::errors::{py_err, value_err};
use numpy::ndarray::ArrayViewD;
use numpy::{Element, PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use parvo::{ColorSpace, Image, LoadOptions, SampleFormat, TexelData};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;

/// The sample arrays the bindings accept: (H, W) or (H, W, C), C = 1..4.
#[derive(FromPyObject)]
pub(crate) enum Texels<'py> {
    U8(PyReadonlyArrayDyn<'py, u8>),
    U16(PyReadonlyArrayDyn<'py, u16>),
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyReadonlyArrayDyn<'py, f64>),
}

/// The samples of `a` in row-major order (copied; any strides); a
/// `MemoryError` if the copy cannot be allocated.
fn samples<T: Copy, U>(a: ArrayViewD<'_, T>, f: impl Fn(T) -> U) -> PyResult<Vec<U>> {
    let mut v = Vec::new();
    v.try_reserve_exact(a.len()).map_err(|_| {
        PyMemoryError::new_err(format!(
            "cannot allocate {} MiB for the texels",
            (a.len() * std::mem::size_of::<U>()) >> 20
        ))
    })?;
    match a.as_slice() {
        Some(s) => v.extend(s.iter().map(|&x| f(x))),
        None => v.extend(a.iter().map(|&x| f(x))),
    }
    Ok(v)
}

/// The largest array accepted as an image, in bytes of stored samples: the
/// limit of image files ([`LoadOptions::DEFAULT_MAX_BYTES`], 4 GiB).
const MAX_BYTES: u64 = LoadOptions::DEFAULT_MAX_BYTES;

/// Refuses an image array over [`MAX_BYTES`], before anything is allocated.
fn check_size(shape: &[usize], bytes_per_sample: usize) -> PyResult<()> {
    let bytes = shape
        .iter()
        .try_fold(bytes_per_sample as u64, |a, &n| a.checked_mul(n as u64))
        .unwrap_or(u64::MAX);
    if bytes > MAX_BYTES {
        return Err(value_err(format!(
            "limit exceeded: an image array of shape {shape:?} needs {} MiB, more than the \
             limit of {} MiB of image files",
            bytes >> 20,
            MAX_BYTES >> 20
        )));
    }
    Ok(())
}

/// Refuses NaN and infinite samples, naming the first one's index.
fn check_finite<T: Copy + Into<f64>>(a: &ArrayViewD<'_, T>, what: &str) -> PyResult<()> {
    let bad = match a.as_slice() {
        Some(s) => s.iter().position(|&x| !x.into().is_finite()),
        None => a.iter().position(|&x| !x.into().is_finite()),
    };
    if let Some(k) = bad {
        // The index of the k-th sample in row-major order.
        let mut index = vec![0usize; a.ndim()];
        let mut rest = k;
        for (i, &n) in a.shape().iter().enumerate().rev() {
            index[i] = rest % n;
            rest /= n;
        }
        let v: f64 = a[index.as_slice()].into();
        return Err(value_err(format!(
            "{what}: sample {index:?} is {v}: expected finite numbers (no NaN or infinity)"
        )));
    }
    Ok(())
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
/// Shapes, sizes and (for float arrays) finite samples are checked before
/// the copy is made.
pub(crate) fn image_from_array(a: &Texels<'_>, space: Option<ColorSpace>) -> PyResult<Image> {
    let shape = match a {
        Texels::U8(a) => a.shape().to_vec(),
        Texels::U16(a) => a.shape().to_vec(),
        Texels::F32(a) => a.shape().to_vec(),
        Texels::F64(a) => a.shape().to_vec(),
    };
    let (h, w, c) = image_shape(&shape)?;
    let what = "array";
    let data = match a {
        Texels::U8(a) => {
            check_size(&shape, 1)?;
            TexelData::U8(samples(a.as_array(), |x| x)?)
        }
        Texels::U16(a) => {
            check_size(&shape, 2)?;
            TexelData::U16(samples(a.as_array(), |x| x)?)
        }
        Texels::F32(a) => {
            check_size(&shape, 4)?;
            check_finite(&a.as_array(), what)?;
            TexelData::F32(samples(a.as_array(), |x| x)?)
        }
        Texels::F64(a) => {
            check_size(&shape, 4)?;
            check_finite(&a.as_array(), what)?;
            let d = samples(a.as_array(), |x| x as f32)?;
            // Finite float64 values beyond float32's range become infinite.
            if let Some(k) = d.iter().position(|x| !x.is_finite()) {
                return Err(value_err(format!(
                    "{what}: sample {k} (row-major) is beyond the float32 range"
                )));
            }
            TexelData::F32(d)
        }
    };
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
