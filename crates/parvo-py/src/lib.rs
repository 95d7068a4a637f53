//! The native half of the `parvo` Python package (`parvo._parvo`): a thin
//! layer over the parvo library. The friendly API (argument defaults,
//! broadcasting, the `Scene` builder) lives in `python/parvo/__init__.py`;
//! everything here converts NumPy arrays and Python values to the library's
//! types, calls it with the GIL released, and turns [`parvo::Error`] into
//! Python exceptions with the library's messages (the CLI prints the same).
//!
//! No function here panics on any input: shapes, dtypes and names are
//! checked and reported as `ValueError`, library errors as `ValueError` or
//! `OSError`.

use numpy::ndarray::ArrayViewD;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use parvo::glam::{DVec2, DVec3, Vec3, Vec4};
use parvo::{
    ColorSpace, DebugView, Filter, Image, LoadOptions, MeshData, MipKernel, MipOptions, MipPyramid,
    PixelFormat, Procedural, RenderOptions, SampleFormat, Sampler, Scene, SceneLimits, TexCoord2D,
    TexelData, TextureEvalContext, Transform, Wrap,
};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

// ---------------------------------------------------------------------------
// Errors

/// A library error as the Python exception of its category, with the
/// library's message: `OSError` for files that cannot be read or written,
/// `ValueError` for everything else (parameters, scenes, limits, decoding,
/// unsupported formats).
fn py_err(e: parvo::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        parvo::Error::Io { .. } | parvo::Error::Encoding { .. } => PyOSError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

// ---------------------------------------------------------------------------
// Names

fn filter_of(name: &str) -> PyResult<Filter> {
    Filter::from_name(name).ok_or_else(|| {
        let all: Vec<&str> = Filter::ALL.iter().map(|f| f.name()).collect();
        value_err(format!(
            "filter `{name}`: expected one of {}",
            all.join(", ")
        ))
    })
}

fn wrap_of(name: &str) -> PyResult<Wrap> {
    Wrap::from_name(name).ok_or_else(|| {
        let all: Vec<&str> = Wrap::ALL.iter().map(|w| w.name()).collect();
        value_err(format!("wrap `{name}`: expected one of {}", all.join(", ")))
    })
}

fn kernel_of(name: &str) -> PyResult<MipKernel> {
    match name {
        "box" => Ok(MipKernel::Box),
        "kaiser" => Ok(MipKernel::Kaiser),
        "lanczos" => Ok(MipKernel::Lanczos),
        _ => Err(value_err(format!(
            "kernel `{name}`: expected one of box, kaiser, lanczos"
        ))),
    }
}

fn color_space_of(name: Option<&str>) -> PyResult<Option<ColorSpace>> {
    match name {
        None => Ok(None),
        Some("srgb") => Ok(Some(ColorSpace::Srgb)),
        Some("linear") => Ok(Some(ColorSpace::Linear)),
        Some(other) => Err(value_err(format!(
            "color_space `{other}`: expected srgb or linear"
        ))),
    }
}

fn color_space_name(c: ColorSpace) -> &'static str {
    match c {
        ColorSpace::Srgb => "srgb",
        ColorSpace::Linear => "linear",
    }
}

fn format_name(f: SampleFormat) -> &'static str {
    match f {
        SampleFormat::U8 => "uint8",
        SampleFormat::U16 => "uint16",
        SampleFormat::F32 => "float32",
    }
}

// ---------------------------------------------------------------------------
// Images <-> arrays

/// The sample arrays the bindings accept: (H, W) or (H, W, C), C = 1..4.
#[derive(FromPyObject)]
enum Texels<'py> {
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
fn image_from_array(a: &Texels<'_>, space: Option<ColorSpace>) -> PyResult<Image> {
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

/// The samples of `image` as an (H, W, C) array of its own dtype.
fn image_to_array<'py>(py: Python<'py>, image: &Image) -> PyResult<Bound<'py, PyAny>> {
    let shape = [
        image.height() as usize,
        image.width() as usize,
        image.channels() as usize,
    ];
    Ok(match image.data() {
        TexelData::U8(d) => PyArray1::from_slice(py, d).reshape(shape)?.into_any(),
        TexelData::U16(d) => PyArray1::from_slice(py, d).reshape(shape)?.into_any(),
        TexelData::F32(d) => PyArray1::from_slice(py, d).reshape(shape)?.into_any(),
    })
}

/// An owned image's samples as an (H, W, C) array, without a copy.
fn image_into_array<'py>(py: Python<'py>, image: Image) -> PyResult<Bound<'py, PyAny>> {
    let shape = [
        image.height() as usize,
        image.width() as usize,
        image.channels() as usize,
    ];
    Ok(match image.into_data() {
        TexelData::U8(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
        TexelData::U16(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
        TexelData::F32(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
    })
}

/// Writes an (H, W, C) array to `path` (.png or .exr) with the library's
/// rules (atomic write; float arrays are linear and become sRGB in PNG).
#[pyfunction]
#[pyo3(signature = (array, path, color_space=None))]
fn save_image(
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
fn png_bytes<'py>(py: Python<'py>, array: Texels<'py>) -> PyResult<Bound<'py, PyBytes>> {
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
fn read_image<'py>(
    py: Python<'py>,
    path: PathBuf,
    color_space: Option<&str>,
) -> PyResult<(Bound<'py, PyAny>, &'static str)> {
    let opts = LoadOptions {
        color_space: color_space_of(color_space)?,
        ..LoadOptions::default()
    };
    let image = py.detach(|| Image::open(&path, &opts)).map_err(py_err)?;
    let space = color_space_name(image.color_space());
    Ok((image_into_array(py, image)?, space))
}

// ---------------------------------------------------------------------------
// Textures and sampling

/// An image texture: level 0 and its mip pyramid, built once.
#[pyclass(frozen, module = "parvo._parvo", name = "Texture")]
struct PyTexture {
    pyramid: Arc<MipPyramid>,
}

fn mip_options(
    kernel: &str,
    wrap_u: &str,
    wrap_v: &str,
    alpha_coverage: Option<f32>,
) -> PyResult<MipOptions> {
    Ok(MipOptions {
        kernel: kernel_of(kernel)?,
        wrap: [wrap_of(wrap_u)?, wrap_of(wrap_v)?],
        alpha_coverage,
    })
}

#[pymethods]
impl PyTexture {
    /// A texture from an (H, W) or (H, W, C) array of uint8, uint16, float32
    /// or float64 samples (float64 is stored as float32).
    #[staticmethod]
    #[pyo3(signature = (array, color_space=None, kernel="box", wrap_u="repeat", wrap_v="repeat", alpha_coverage=None))]
    fn from_array(
        py: Python<'_>,
        array: Texels<'_>,
        color_space: Option<&str>,
        kernel: &str,
        wrap_u: &str,
        wrap_v: &str,
        alpha_coverage: Option<f32>,
    ) -> PyResult<PyTexture> {
        let image = image_from_array(&array, color_space_of(color_space)?)?;
        let opts = mip_options(kernel, wrap_u, wrap_v, alpha_coverage)?;
        let pyramid = py
            .detach(|| MipPyramid::build(image, &opts))
            .map_err(py_err)?;
        Ok(PyTexture {
            pyramid: Arc::new(pyramid),
        })
    }

    /// A texture from an image file (PNG, JPEG, EXR, HDR).
    #[staticmethod]
    #[pyo3(signature = (path, color_space=None, kernel="box", wrap_u="repeat", wrap_v="repeat", alpha_coverage=None))]
    fn open(
        py: Python<'_>,
        path: PathBuf,
        color_space: Option<&str>,
        kernel: &str,
        wrap_u: &str,
        wrap_v: &str,
        alpha_coverage: Option<f32>,
    ) -> PyResult<PyTexture> {
        let load = LoadOptions {
            color_space: color_space_of(color_space)?,
            ..LoadOptions::default()
        };
        let opts = mip_options(kernel, wrap_u, wrap_v, alpha_coverage)?;
        let pyramid = py
            .detach(|| MipPyramid::build(Image::open(&path, &load)?, &opts))
            .map_err(py_err)?;
        Ok(PyTexture {
            pyramid: Arc::new(pyramid),
        })
    }

    /// Width of level 0.
    #[getter]
    fn width(&self) -> u32 {
        self.pyramid.base().width()
    }

    /// Height of level 0.
    #[getter]
    fn height(&self) -> u32 {
        self.pyramid.base().height()
    }

    /// Channels per texel (1 to 4).
    #[getter]
    fn channels(&self) -> u8 {
        self.pyramid.base().channels()
    }

    /// Sample type: "uint8", "uint16" or "float32".
    #[getter]
    fn dtype(&self) -> &'static str {
        format_name(self.pyramid.base().format())
    }

    /// "srgb" or "linear".
    #[getter]
    fn color_space(&self) -> &'static str {
        color_space_name(self.pyramid.base().color_space())
    }

    /// Number of mip levels.
    #[getter]
    fn level_count(&self) -> usize {
        self.pyramid.level_count()
    }

    /// Bytes of texel storage, all levels.
    #[getter]
    fn nbytes(&self) -> usize {
        self.pyramid.byte_size()
    }

    /// Level `level` as an (h, w, C) array of the stored samples.
    #[pyo3(signature = (level=0))]
    fn to_array<'py>(&self, py: Python<'py>, level: usize) -> PyResult<Bound<'py, PyAny>> {
        let levels = self.pyramid.levels();
        let image = levels.get(level).ok_or_else(|| {
            value_err(format!(
                "level {level}: the texture has {} levels",
                levels.len()
            ))
        })?;
        image_to_array(py, image)
    }

    /// A new pyramid of level 0 built with these options, every level as an array.
    #[pyo3(signature = (kernel="box", wrap_u="repeat", wrap_v="repeat", alpha_coverage=None))]
    fn mipmap<'py>(
        &self,
        py: Python<'py>,
        kernel: &str,
        wrap_u: &str,
        wrap_v: &str,
        alpha_coverage: Option<f32>,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        let opts = mip_options(kernel, wrap_u, wrap_v, alpha_coverage)?;
        let base = self.pyramid.base().clone();
        let pyramid = py
            .detach(|| MipPyramid::build(base, &opts))
            .map_err(py_err)?;
        pyramid
            .levels()
            .iter()
            .map(|l| image_to_array(py, l))
            .collect()
    }

    /// Samples at N coordinates: each of the six arrays is 1-D float32 of
    /// length N or 1 (a length-1 array applies to every sample). Returns an
    /// (N, 4) float32 array of linear, premultiplied RGBA.
    #[pyo3(signature = (u, v, dudx, dvdx, dudy, dvdy, filter="trilinear", wrap_u="repeat", wrap_v="repeat", max_aniso=16.0, lod_bias=0.0, min_lod=0.0, max_lod=1000.0, border=(0.0, 0.0, 0.0, 0.0)))]
    #[allow(clippy::too_many_arguments)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f32>,
        v: PyReadonlyArray1<'py, f32>,
        dudx: PyReadonlyArray1<'py, f32>,
        dvdx: PyReadonlyArray1<'py, f32>,
        dudy: PyReadonlyArray1<'py, f32>,
        dvdy: PyReadonlyArray1<'py, f32>,
        filter: &str,
        wrap_u: &str,
        wrap_v: &str,
        max_aniso: f32,
        lod_bias: f32,
        min_lod: f32,
        max_lod: f32,
        border: (f32, f32, f32, f32),
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let sampler = Sampler {
            filter: filter_of(filter)?,
            wrap_u: wrap_of(wrap_u)?,
            wrap_v: wrap_of(wrap_v)?,
            border: Vec4::new(border.0, border.1, border.2, border.3),
            max_aniso,
            lod_bias,
            min_lod,
            max_lod,
        };
        let arrays = [&u, &v, &dudx, &dvdx, &dudy, &dvdy];
        let n = arrays.iter().map(|a| a.len()).max().unwrap_or(0);
        let mut cols: Vec<&[f32]> = Vec::with_capacity(6);
        for (a, name) in arrays
            .iter()
            .zip(["u", "v", "dudx", "dvdx", "dudy", "dvdy"])
        {
            let s = a
                .as_slice()
                .map_err(|_| value_err(format!("{name}: expected a contiguous array")))?;
            if s.len() != n && s.len() != 1 {
                return Err(value_err(format!(
                    "{name}: {} values, expected {n} or 1",
                    s.len()
                )));
            }
            cols.push(s);
        }
        // SAFETY: uninitialised memory of n x 4 f32s; `sample_into` writes
        // every one of them before the array is returned to Python.
        let out = unsafe { PyArray2::<f32>::new(py, [n, 4], false) };
        {
            let mut w = out.readwrite();
            let o = w
                .as_slice_mut()
                .map_err(|_| value_err("output array is not contiguous"))?;
            let pyramid = &*self.pyramid;
            py.detach(|| sample_into(pyramid, &sampler, &cols, o));
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let b = self.pyramid.base();
        format!(
            "Texture({}x{}, {} channels, {}, {}, {} levels)",
            b.width(),
            b.height(),
            b.channels(),
            format_name(b.format()),
            color_space_name(b.color_space()),
            self.pyramid.level_count()
        )
    }
}

/// Samples `n = out.len() / 4` coordinates whose columns are `cols` (each of
/// length n or 1), in batches of the library's batch API. The texels are
/// written straight into `out` when it is aligned for [`Vec4`] (NumPy's
/// allocations are), else through a buffer.
const _: () = assert!(std::mem::size_of::<Vec4>() == 16);

fn sample_into(pyramid: &MipPyramid, sampler: &Sampler, cols: &[&[f32]], out: &mut [f32]) {
    const BATCH: usize = 1024;
    let n = out.len() / 4;
    let mut coords = vec![TexCoord2D::default(); BATCH];
    let mut texels = Vec::new();
    let aligned = out.as_ptr().align_offset(std::mem::align_of::<Vec4>()) == 0;
    for start in (0..n).step_by(BATCH) {
        let len = BATCH.min(n - start);
        let c = &mut coords[..len];
        // One column at a time, so that the loops stay simple.
        let column = |k: usize| -> &[f32] {
            if cols[k].len() == 1 {
                &cols[k][..1]
            } else {
                &cols[k][start..start + len]
            }
        };
        if cols.iter().all(|col| col.len() != 1) {
            // All six are arrays: one pass, each coordinate written whole.
            let (u, v, a, b, d, e) = (
                column(0),
                column(1),
                column(2),
                column(3),
                column(4),
                column(5),
            );
            for (i, t) in c.iter_mut().enumerate() {
                *t = TexCoord2D {
                    u: u[i],
                    v: v[i],
                    dudx: a[i],
                    dvdx: b[i],
                    dudy: d[i],
                    dvdy: e[i],
                };
            }
        } else {
            macro_rules! fill {
                ($k:expr, $field:ident) => {
                    let col = column($k);
                    if col.len() == 1 {
                        c.iter_mut().for_each(|t| t.$field = col[0]);
                    } else {
                        c.iter_mut().zip(col).for_each(|(t, &x)| t.$field = x);
                    }
                };
            }
            fill!(0, u);
            fill!(1, v);
            fill!(2, dudx);
            fill!(3, dvdx);
            fill!(4, dudy);
            fill!(5, dvdy);
        }
        let o = &mut out[4 * start..4 * (start + len)];
        if aligned {
            // SAFETY: `o` holds 4 * len f32s, starts at an address aligned
            // for Vec4 (checked above; every chunk starts a multiple of 16
            // bytes after it), and glam's Vec4 is four f32s x, y, z, w
            // with no padding, so the memory is `len` valid Vec4s, borrowed
            // mutably and exclusively from `out` for this call.
            let v = unsafe { std::slice::from_raw_parts_mut(o.as_mut_ptr().cast::<Vec4>(), len) };
            sampler.sample_batch(pyramid, c, v);
        } else {
            texels.resize(len, Vec4::ZERO);
            sampler.sample_batch(pyramid, c, &mut texels[..len]);
            for (o, t) in o.chunks_exact_mut(4).zip(&texels) {
                o.copy_from_slice(&t.to_array());
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Procedural textures

/// Bakes a procedural texture over uv [0, 1]² into an N x N image as
/// `parvo texture` does: each texel evaluated at its centre with its own
/// footprint (du = dv = 1/N); solid kinds are baked as their z = 0 slice.
/// Returns the (N, N, 3) array (float32 linear, or uint8 sRGB when
/// `srgb8`) and whether the kind is solid.
#[pyfunction]
#[pyo3(signature = (kind, size, params, srgb8=false))]
fn procedural<'py>(
    py: Python<'py>,
    kind: &str,
    size: u32,
    params: &Bound<'py, PyDict>,
    srgb8: bool,
) -> PyResult<(Bound<'py, PyAny>, bool)> {
    const MAX_SIZE: u32 = 16384;
    if size == 0 || size > MAX_SIZE {
        return Err(value_err(format!(
            "procedural: size {size} is outside 1 to {MAX_SIZE}"
        )));
    }
    let texture = procedural_from(kind, params)?;
    let n = size as usize;
    let eval = |i: usize, j: usize| texture.eval(&TextureEvalContext::texel_centre(i, j, size));
    let solid = texture.is_solid();
    let shape = [n, n, 3];
    let array = if srgb8 {
        let data = py.detach(|| {
            let mut data = vec![0u8; n * n * 3];
            data.par_chunks_mut(n * 3).enumerate().for_each(|(j, row)| {
                for (i, t) in row.chunks_exact_mut(3).enumerate() {
                    let c = eval(i, j);
                    t.copy_from_slice(&[c.x, c.y, c.z].map(parvo::linear_to_srgb8));
                }
            });
            data
        });
        PyArray1::from_vec(py, data).reshape(shape)?.into_any()
    } else {
        let data = py.detach(|| {
            let mut data = vec![0f32; n * n * 3];
            data.par_chunks_mut(n * 3).enumerate().for_each(|(j, row)| {
                for (i, t) in row.chunks_exact_mut(3).enumerate() {
                    let c = eval(i, j);
                    t.copy_from_slice(&[c.x, c.y, c.z]);
                }
            });
            data
        });
        PyArray1::from_vec(py, data).reshape(shape)?.into_any()
    };
    Ok((array, solid))
}

/// A procedural texture of `kind` with `params` (the fields of the scene
/// format's `procedural` table), validated by the library.
fn procedural_from(kind: &str, params: &Bound<'_, PyDict>) -> PyResult<Procedural> {
    if !Procedural::KINDS.contains(&kind) {
        // The library's message for unknown kinds.
        return Err(match Procedural::from_settings(kind, &[]) {
            Err(e) => py_err(e),
            Ok(_) => value_err(format!("unknown procedural kind `{kind}`")),
        });
    }
    let mut table = match to_toml(params.as_any(), "params")? {
        Some(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    if table.contains_key("kind") {
        return Err(value_err(format!("procedural `{kind}`: cannot set `kind`")));
    }
    table.insert("kind".into(), toml::Value::String(kind.into()));
    Procedural::from_table(table).map_err(py_err)
}

// ---------------------------------------------------------------------------
// Python values <-> TOML

/// A Python value as TOML (`None` is left out: `Ok(None)`). Dicts become
/// tables, lists and tuples arrays, NumPy arrays and scalars go through
/// `tolist()`. `at` names the value in errors.
fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Option<toml::Value>> {
    to_toml_at(obj, at, 0)
}

/// Nesting deeper than this is refused (scene documents are a few levels deep).
const MAX_DEPTH: usize = 64;

fn to_toml_at(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<Option<toml::Value>> {
    if depth > MAX_DEPTH {
        return Err(value_err(format!(
            "{at}: nested more than {MAX_DEPTH} levels deep"
        )));
    }
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if obj.cast::<PyInt>().is_ok() {
        let i: i64 = obj
            .extract()
            .map_err(|_| value_err(format!("{at}: integer out of range")))?;
        return Ok(Some(toml::Value::Integer(i)));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Some(toml::Value::Float(f.value())));
    }
    if obj.cast::<PyString>().is_ok() {
        return Ok(Some(toml::Value::String(obj.extract::<String>()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{at}: keys must be strings")))?;
            if let Some(v) = to_toml_at(&v, &format!("{at}.{key}"), depth + 1)? {
                t.insert(key, v);
            }
        }
        return Ok(Some(toml::Value::Table(t)));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        let mut a = Vec::with_capacity(items.len());
        for (k, v) in items.iter().enumerate() {
            match to_toml_at(v, &format!("{at}[{k}]"), depth + 1)? {
                Some(v) => a.push(v),
                None => {
                    return Err(value_err(format!("{at}[{k}]: None is not a value")));
                }
            }
        }
        return Ok(Some(toml::Value::Array(a)));
    }
    if obj.hasattr("tolist")? {
        let list = obj.call_method0("tolist")?;
        if !list.is(obj) {
            return to_toml_at(&list, at, depth + 1);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{at}: cannot use a value of type {} in a scene",
        obj.get_type().name()?
    )))
}

/// A TOML value as Python (dates become strings).
fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A key as TOML: bare if it can be, else quoted.
fn toml_key(k: &str) -> String {
    let bare = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        k.to_string()
    } else {
        toml::Value::String(k.to_string()).to_string()
    }
}

/// `key = value` lines of `t`'s fields, values inline.
fn toml_fields(out: &mut String, t: &toml::Table) {
    for (k, v) in t {
        out.push_str(&format!("{} = {v}\n", toml_key(k)));
    }
}

/// A scene document as scene-file text, in the shape scene files are
/// written in: top-level values, then `[image]`-like tables,
/// `[textures.NAME]`-like tables of tables and `[[objects]]`-like arrays of
/// tables, with everything inside them inline (`sphere = { radius = 1 }`).
fn doc_text(doc: &toml::Table) -> String {
    let is_table = |v: &toml::Value| v.is_table();
    let mut out = String::new();
    let mut later = Vec::new();
    for (k, v) in doc {
        let array_of_tables =
            matches!(v, toml::Value::Array(a) if !a.is_empty() && a.iter().all(is_table));
        if v.is_table() || array_of_tables {
            later.push((k, v));
        } else {
            out.push_str(&format!("{} = {v}\n", toml_key(k)));
        }
    }
    for (k, v) in later {
        match v {
            toml::Value::Table(t) if !t.is_empty() && t.values().all(is_table) => {
                for (name, entry) in t {
                    out.push_str(&format!("\n[{}.{}]\n", toml_key(k), toml_key(name)));
                    if let toml::Value::Table(e) = entry {
                        toml_fields(&mut out, e);
                    }
                }
            }
            toml::Value::Table(t) => {
                out.push_str(&format!("\n[{}]\n", toml_key(k)));
                toml_fields(&mut out, t);
            }
            toml::Value::Array(a) => {
                for entry in a {
                    out.push_str(&format!("\n[[{}]]\n", toml_key(k)));
                    if let toml::Value::Table(e) = entry {
                        toml_fields(&mut out, e);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// The scene document `doc` (a dict in the scene format) as TOML text.
#[pyfunction]
fn to_toml_text(doc: &Bound<'_, PyDict>) -> PyResult<String> {
    match to_toml(doc.as_any(), "scene")? {
        Some(toml::Value::Table(t)) => Ok(doc_text(&t)),
        _ => Ok(String::new()),
    }
}

/// Parses TOML text to a dict (for editing a loaded scene).
#[pyfunction]
fn parse_toml<'py>(py: Python<'py>, text: &str, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let table: toml::Table = toml::from_str(text)
        .map_err(|e| value_err(format!("{}: {}", path.display(), e.message().trim())))?;
    from_toml(py, &toml::Value::Table(table))
}

// ---------------------------------------------------------------------------
// Meshes and scenes

/// A triangle mesh from arrays, in object space, validated.
#[pyclass(frozen, module = "parvo._parvo", name = "Mesh")]
struct PyMesh {
    data: Arc<MeshData>,
}

fn rows<const N: usize>(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<Vec<[f64; N]>> {
    let v = a.as_array();
    if v.ncols() != N {
        return Err(value_err(format!(
            "{name}: expected shape (n, {N}), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

#[pymethods]
impl PyMesh {
    /// positions (n, 3) float64, indices (m, 3) uint32, normals (n, 3) or
    /// None (computed from the faces), uvs (n, 2) or None (all zero).
    #[new]
    #[pyo3(signature = (positions, indices, normals=None, uvs=None))]
    fn new(
        positions: PyReadonlyArray2<'_, f64>,
        indices: PyReadonlyArray2<'_, u32>,
        normals: Option<PyReadonlyArray2<'_, f64>>,
        uvs: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<PyMesh> {
        let idx = indices.as_array();
        if idx.ncols() != 3 {
            return Err(value_err(format!(
                "indices: expected shape (m, 3), got {:?}",
                idx.shape()
            )));
        }
        let data = MeshData {
            positions: rows::<3>(&positions, "positions")?
                .into_iter()
                .map(DVec3::from_array)
                .collect(),
            normals: match &normals {
                Some(n) => rows::<3>(n, "normals")?
                    .into_iter()
                    .map(DVec3::from_array)
                    .collect(),
                None => Vec::new(),
            },
            uvs: match &uvs {
                Some(t) => rows::<2>(t, "uvs")?
                    .into_iter()
                    .map(DVec2::from_array)
                    .collect(),
                None => Vec::new(),
            },
            indices: idx.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect(),
        };
        data.validate().map_err(value_err)?;
        Ok(PyMesh {
            data: Arc::new(data),
        })
    }

    /// Number of vertices.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.data.positions.len()
    }

    /// Number of triangles.
    #[getter]
    fn triangle_count(&self) -> usize {
        self.data.indices.len()
    }
}

/// A resolved scene, ready to render.
#[pyclass(frozen, module = "parvo._parvo", name = "ResolvedScene")]
struct PyScene {
    scene: Scene,
}

#[pymethods]
impl PyScene {
    /// Image width.
    #[getter]
    fn width(&self) -> u32 {
        self.scene.image.width
    }
    /// Image height.
    #[getter]
    fn height(&self) -> u32 {
        self.scene.image.height
    }
    /// Samples per pixel.
    #[getter]
    fn spp(&self) -> u32 {
        self.scene.image.spp
    }
    /// Triangles over all objects.
    #[getter]
    fn triangle_count(&self) -> usize {
        self.scene.triangle_count()
    }
    /// Texture names.
    #[getter]
    fn texture_names(&self) -> Vec<String> {
        self.scene.texture_names.clone()
    }
    /// Material names.
    #[getter]
    fn material_names(&self) -> Vec<String> {
        self.scene.material_names.clone()
    }
    /// Object names.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.scene.objects.iter().map(|o| o.name.clone()).collect()
    }
    /// Light count.
    #[getter]
    fn light_count(&self) -> usize {
        self.scene.lights.len()
    }
    /// Files read while loading.
    #[getter]
    fn input_files(&self) -> Vec<PathBuf> {
        self.scene.input_files.clone()
    }
    /// Problems that did not stop loading (a missing model texture, ...).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scene.warnings.clone()
    }
}

/// Loads a scene file exactly as `parvo render` does.
#[pyfunction]
fn load_scene(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
    let scene = py.detach(|| Scene::load(&path)).map_err(py_err)?;
    Ok(PyScene { scene })
}

/// Parses scene text; `path` names it in errors, relative files are
/// relative to `base_dir`.
#[pyfunction]
fn scene_from_toml(
    py: Python<'_>,
    text: &str,
    path: PathBuf,
    base_dir: PathBuf,
) -> PyResult<PyScene> {
    let scene = py
        .detach(|| Scene::from_toml(text, &path, &base_dir, &SceneLimits::default()))
        .map_err(py_err)?;
    Ok(PyScene { scene })
}

/// The numbers of a TOML value that the loader has already checked.
fn toml_f64(v: Option<&toml::Value>) -> Option<f64> {
    match v? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn toml_v3(v: Option<&toml::Value>) -> Option<DVec3> {
    let a = v?.as_array()?;
    if a.len() != 3 {
        return None;
    }
    Some(DVec3::new(
        toml_f64(a.first())?,
        toml_f64(a.get(1))?,
        toml_f64(a.get(2))?,
    ))
}

/// The transform of object table `o` (translate, rotate, scale).
fn transform_of(o: &toml::Value) -> Transform {
    let scale = match o.get("scale") {
        Some(s @ (toml::Value::Float(_) | toml::Value::Integer(_))) => {
            DVec3::splat(toml_f64(Some(s)).unwrap_or(1.0))
        }
        s => toml_v3(s).unwrap_or(DVec3::ONE),
    };
    Transform {
        translate: toml_v3(o.get("translate")).unwrap_or(DVec3::ZERO),
        rotate_deg: toml_v3(o.get("rotate")).unwrap_or(DVec3::ZERO),
        scale,
    }
}

/// Resolves a scene document built in Python: the document goes through the
/// scene-file loader (all its checks and messages), then the textures made
/// from arrays and the meshes made from arrays take the place of their
/// placeholders (`textures`: (name, texture); `meshes`: (object index, mesh)).
#[pyfunction]
fn scene_from_doc(
    py: Python<'_>,
    doc: &Bound<'_, PyDict>,
    path: PathBuf,
    base_dir: PathBuf,
    textures: Vec<(String, Py<PyTexture>)>,
    meshes: Vec<(usize, String, String, Py<PyMesh>)>,
) -> PyResult<PyScene> {
    let table = match to_toml(doc.as_any(), "scene")? {
        Some(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    let text = doc_text(&table);
    let textures: Vec<(String, Arc<MipPyramid>)> = textures
        .iter()
        .map(|(n, t)| (n.clone(), t.get().pyramid.clone()))
        .collect();
    let objects: Vec<toml::Value> = table
        .get("objects")
        .and_then(|o| o.as_array())
        .cloned()
        .unwrap_or_default();
    let meshes: Vec<(String, String, Transform, Arc<MeshData>)> = meshes
        .iter()
        .map(|(k, tag, name, m)| {
            let transform = objects.get(*k).map(transform_of).unwrap_or_default();
            (tag.clone(), name.clone(), transform, m.get().data.clone())
        })
        .collect();
    let scene = py
        .detach(|| -> parvo::Result<Scene> {
            let mut scene = Scene::from_toml(&text, &path, &base_dir, &SceneLimits::default())?;
            for (name, pyramid) in &textures {
                let k = scene.texture_names.iter().position(|n| n == name);
                match k.map(|k| &mut scene.textures[k]) {
                    Some(parvo::Texture::Image { pyramid: p, .. }) => *p = pyramid.clone(),
                    _ => {
                        return Err(parvo::Error::scene(
                            &path,
                            Some(format!("textures.{name}")),
                            "the texture made from an array is missing",
                        ))
                    }
                }
            }
            // Placeholders are found by their tag names (a model object
            // before them may have become several objects).
            for (tag, name, transform, data) in &meshes {
                let Some(obj) = scene.objects.iter_mut().find(|o| &o.name == tag) else {
                    return Err(parvo::Error::scene(
                        &path,
                        Some(name.clone()),
                        "the mesh made from arrays is missing",
                    ));
                };
                obj.mesh = data.place(transform);
                obj.name = name.clone();
            }
            Ok(scene)
        })
        .map_err(py_err)?;
    Ok(PyScene { scene })
}

/// An f32 as the f64 of its shortest decimal form (0.2f32 -> 0.2, not
/// 0.20000000298...), which reads back as the same f32.
fn f32_num(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

fn v3_list(v: Vec3) -> [f64; 3] {
    v.to_array().map(f32_num)
}

/// A light as a `[[lights]]` table of the scene format.
fn light_doc<'py>(py: Python<'py>, l: &parvo::Light) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match l.kind {
        parvo::LightKind::Point { position } => {
            d.set_item("type", "point")?;
            d.set_item("position", v3_list(position))?;
        }
        parvo::LightKind::Directional { direction } => {
            d.set_item("type", "directional")?;
            d.set_item("direction", v3_list(direction))?;
        }
        parvo::LightKind::Spot {
            position,
            direction,
            cutoff_deg,
            exponent,
        } => {
            d.set_item("type", "spot")?;
            d.set_item("position", v3_list(position))?;
            d.set_item("spot_direction", v3_list(direction))?;
            d.set_item("cutoff", f32_num(cutoff_deg))?;
            d.set_item("exponent", f32_num(exponent))?;
        }
    }
    d.set_item("s_amb", v3_list(l.s_amb))?;
    d.set_item("s_diff", v3_list(l.s_diff))?;
    d.set_item("s_spec", v3_list(l.s_spec))?;
    d.set_item("kc", f32_num(l.kc))?;
    d.set_item("kl", f32_num(l.kl))?;
    d.set_item("kq", f32_num(l.kq))?;
    Ok(d)
}

/// A model (OBJ, glTF, GLB) on stage as `parvo render MODEL` puts it: the
/// camera framed on its bounding box from `view` (front, side, top, iso,
/// "AZIMUTH,ELEVATION", or "camera" = the file's first camera), the
/// three-light rig. Returns the scene document's camera, image, ambient,
/// shading and lights (the caller adds the model as a `file` object) and
/// the loader's warnings.
#[pyfunction]
#[pyo3(signature = (path, view="iso", width=640, height=480, spp=1))]
fn stage_model<'py>(
    py: Python<'py>,
    path: PathBuf,
    view: &str,
    width: u32,
    height: u32,
    spp: u32,
) -> PyResult<(Bound<'py, PyDict>, Vec<String>)> {
    let use_camera = view.trim() == "camera";
    let orbit = if use_camera {
        parvo::Orbit::ISO
    } else {
        parvo::Orbit::parse(view).ok_or_else(|| {
            value_err(format!(
                "view `{view}`: expected front, side, top, iso, camera or AZIMUTH,ELEVATION in degrees (elevation within ±90)"
            ))
        })?
    };
    let asset = py
        .detach(|| parvo::Asset::load(&path, &parvo::AssetOptions::default()))
        .map_err(py_err)?;
    let stage = parvo::StageOptions {
        orbit,
        width,
        height,
        spp,
        ..parvo::StageOptions::default()
    };
    SceneLimits::default()
        .render
        .check(&parvo::ImageSettings {
            width,
            height,
            spp,
            ..Default::default()
        })
        .map_err(py_err)?;
    let scene = if use_camera {
        let camera = asset.cameras.first().copied().ok_or_else(|| {
            value_err(format!(
                "{}: view camera: the model defines no perspective camera",
                path.display()
            ))
        })?;
        asset.scene_with_camera(camera, &stage)
    } else {
        asset.stage(&stage)
    };
    let doc = PyDict::new(py);
    let c = &scene.camera;
    let camera = PyDict::new(py);
    camera.set_item("eye", c.eye.to_array())?;
    camera.set_item("target", c.target.to_array())?;
    camera.set_item("up", c.up.to_array())?;
    camera.set_item("fov_y", c.fov_y_deg)?;
    camera.set_item("near", c.near)?;
    camera.set_item("far", c.far)?;
    doc.set_item("camera", camera)?;
    let image = PyDict::new(py);
    image.set_item("width", scene.image.width)?;
    image.set_item("height", scene.image.height)?;
    image.set_item("spp", scene.image.spp)?;
    image.set_item("background", v3_list(scene.image.background))?;
    doc.set_item("image", image)?;
    let ambient = PyDict::new(py);
    ambient.set_item("a_glob", v3_list(scene.a_glob))?;
    doc.set_item("ambient", ambient)?;
    doc.set_item("shading", scene.shading.name())?;
    doc.set_item("cull_backfaces", scene.cull_backfaces)?;
    let lights = PyList::empty(py);
    for l in &scene.lights {
        lights.append(light_doc(py, l)?)?;
    }
    doc.set_item("lights", lights)?;
    Ok((doc, asset.warnings.clone()))
}

// ---------------------------------------------------------------------------
// Rendering

/// Thread pools by size, made once (a pool costs a thread start per worker).
static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());

fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyOSError::new_err(format!("cannot start worker threads: {e}")))?;
    let p = Arc::new(p);
    pools.push((threads, p.clone()));
    Ok(p)
}

/// Renders a resolved scene. Overrides as `parvo render`'s options; the GIL
/// is released while rendering. Returns (H, W, 3): float32 linear, or uint8
/// encoded per the scene's `image.encoding` when `srgb8`.
#[pyfunction]
#[pyo3(signature = (scene, width=None, height=None, spp=None, threads=None, srgb8=false, filter=None, max_aniso=None, debug=None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyScene>,
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
    threads: Option<usize>,
    srgb8: bool,
    filter: Option<&str>,
    max_aniso: Option<f32>,
    debug: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let filter = filter.map(filter_of).transpose()?;
    if let Some(a) = max_aniso {
        if !(1.0..=1024.0).contains(&a) {
            return Err(value_err(format!("max_aniso {a}: expected 1 to 1024")));
        }
    }
    let debug = match debug {
        None => DebugView::Off,
        Some(name) => DebugView::from_name(name).ok_or_else(|| {
            let all: Vec<&str> = DebugView::ALL.iter().map(|d| d.name()).collect();
            value_err(format!(
                "debug `{name}`: expected one of {}",
                all.join(", ")
            ))
        })?,
    };
    let pool = match threads {
        None => None,
        Some(0) => return Err(value_err("threads must be at least 1")),
        Some(n) => Some(pool(n)?),
    };
    let base = &scene.get().scene;
    let changed = width.is_some_and(|w| w != base.image.width)
        || height.is_some_and(|h| h != base.image.height)
        || spp.is_some_and(|s| s != base.image.spp)
        || filter.is_some()
        || max_aniso.is_some();
    let options = RenderOptions {
        debug,
        format: if srgb8 {
            PixelFormat::U8
        } else {
            PixelFormat::F32
        },
        ..Default::default()
    };
    let rendered = py
        .detach(|| {
            let run = || -> parvo::Result<parvo::Rendered> {
                if !changed {
                    return parvo::render(base, &options);
                }
                let mut s = base.clone();
                if let Some(w) = width {
                    s.image.width = w;
                }
                if let Some(h) = height {
                    s.image.height = h;
                }
                if let Some(n) = spp {
                    s.image.spp = n;
                }
                if let Some(f) = filter {
                    s.set_filter(f);
                }
                if let Some(a) = max_aniso {
                    s.set_max_aniso(a);
                }
                parvo::render(&s, &options)
            };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        })
        .map_err(py_err)?;
    let image = rendered.image;
    let shape = [image.height() as usize, image.width() as usize, 3];
    Ok(match image.into_data() {
        TexelData::U8(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
        TexelData::F32(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
        TexelData::U16(d) => PyArray1::from_vec(py, d).reshape(shape)?.into_any(),
    })
}

/// Renders and also returns the library's timings (milliseconds) as a dict,
/// for measuring the binding's overhead.
#[pyfunction]
fn render_stats<'py>(py: Python<'py>, scene: &Bound<'py, PyScene>) -> PyResult<Bound<'py, PyDict>> {
    let s = &scene.get().scene;
    let options = RenderOptions {
        format: PixelFormat::F32,
        ..Default::default()
    };
    let r = py.detach(|| parvo::render(s, &options)).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("setup_ms", r.stats.setup_ms)?;
    d.set_item("raster_ms", r.stats.raster_ms)?;
    d.set_item("shade_ms", r.stats.shade_ms)?;
    d.set_item("render_ms", r.stats.render_ms)?;
    d.set_item("triangles", r.stats.triangles)?;
    d.set_item("tiles", r.stats.tiles)?;
    Ok(d)
}

/// The native module.
#[pymodule]
mod _parvo {
    #[pymodule_export]
    use super::{
        load_scene, parse_toml, png_bytes, procedural, read_image, render, render_stats,
        save_image, scene_from_doc, scene_from_toml, stage_model, to_toml_text, PyMesh, PyScene,
        PyTexture,
    };

    /// Name lists of the library's enums, so that Python never hard-codes them.
    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::prelude::*;
        // `PARVO_SIMD=0` selects the portable paths (bit-identical, for A/B timing).
        parvo::set_simd(std::env::var("PARVO_SIMD").map_or(true, |v| v != "0"));
        let modes: Vec<&str> = parvo::TextureMode::ALL.iter().map(|x| x.name()).collect();
        m.add("TEXTURE_MODES", modes)?;
        let filters: Vec<&str> = parvo::Filter::ALL.iter().map(|x| x.name()).collect();
        m.add("FILTERS", filters)?;
        let wraps: Vec<&str> = parvo::Wrap::ALL.iter().map(|x| x.name()).collect();
        m.add("WRAPS", wraps)?;
        m.add("PROCEDURAL_KINDS", parvo::Procedural::KINDS.to_vec())?;
        let views: Vec<&str> = parvo::DebugView::ALL.iter().map(|x| x.name()).collect();
        m.add("DEBUG_VIEWS", views)?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
