//! `Texture`: an image texture (level 0 and its mip pyramid, built once,
//! or a tiled, mip-mapped file read through a texture cache) and its
//! sampling API.

use crate::arrays::{image_from_array, image_to_array, Texels};
use crate::cache::PyTextureCache;
use crate::errors::{py_err, value_err};
use crate::names::{
    color_space_name, color_space_of, filter_of, format_name, kernel_name, kernel_of, load_options,
    wrap_of,
};
use crate::run::{on_pool, Pool};
use crate::sampling::{columns, sample_into, sample_par};
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray1};
use parvo::glam::Vec4;
use parvo::{Image, MipOptions, MipPyramid, Sampler};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// An image texture: level 0 and its mip pyramid, built once.
#[pyclass(frozen, module = "parvo._parvo", name = "Texture")]
pub(crate) struct PyTexture {
    pub(crate) pyramid: Arc<MipPyramid>,
    /// How the pyramid was built (kept for pickling: level 0 and these
    /// options rebuild the same pyramid).
    options: MipOptions,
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

/// The pyramid of the image that `image` makes, built with the GIL released.
fn build(
    py: Python<'_>,
    opts: &MipOptions,
    image: impl Send + FnOnce() -> parvo::Result<Image>,
) -> PyResult<MipPyramid> {
    py.detach(|| MipPyramid::build(image()?, opts))
        .map_err(py_err)
}

impl PyTexture {
    fn from_pyramid(pyramid: MipPyramid, options: MipOptions) -> PyTexture {
        PyTexture {
            pyramid: Arc::new(pyramid),
            options,
        }
    }
}

/// Refuses a sampler setting that is NaN or out of its range, naming it.
fn check_setting(name: &str, v: f32, range: std::ops::RangeInclusive<f32>) -> PyResult<f32> {
    if range.contains(&v) {
        Ok(v)
    } else {
        Err(value_err(format!(
            "{name} {v}: expected {} to {}",
            range.start(),
            range.end()
        )))
    }
}

/// Below this many samples, `sample` runs on the calling thread only.
const PARALLEL_SAMPLES: usize = 1 << 15;

/// Rebuilds a pickled texture: level 0 and the options its pyramid was
/// built with (the same pyramid, the build being deterministic).
#[pyfunction]
#[pyo3(signature = (array, color_space, kernel, wrap_u, wrap_v, alpha_coverage))]
pub(crate) fn texture_from_state(
    py: Python<'_>,
    array: Texels<'_>,
    color_space: &str,
    kernel: &str,
    wrap_u: &str,
    wrap_v: &str,
    alpha_coverage: Option<f32>,
) -> PyResult<PyTexture> {
    PyTexture::from_array(
        py,
        array,
        Some(color_space),
        kernel,
        wrap_u,
        wrap_v,
        alpha_coverage,
    )
}

/// Reopens a pickled texture read through a texture cache: its file,
/// through the process's cache.
#[pyfunction]
pub(crate) fn texture_from_file(py: Python<'_>, path: PathBuf) -> PyResult<PyTexture> {
    PyTexture::open(py, path, None, "box", "repeat", "repeat", None, None)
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
        build(py, &opts, || Ok(image)).map(|p| PyTexture::from_pyramid(p, opts))
    }

    /// A texture from an image file (PNG, JPEG, EXR, HDR). A tiled,
    /// mip-mapped OpenEXR file (`parvo maketx`, OpenImageIO's maketx) keeps
    /// its stored levels and is read tile by tile through `cache` (None: the
    /// process's, `TextureCache.global_cache()`); any other image is
    /// decoded and its pyramid built with the options.
    #[staticmethod]
    #[pyo3(signature = (path, color_space=None, kernel="box", wrap_u="repeat", wrap_v="repeat", alpha_coverage=None, cache=None))]
    #[allow(clippy::too_many_arguments)]
    fn open(
        py: Python<'_>,
        path: PathBuf,
        color_space: Option<&str>,
        kernel: &str,
        wrap_u: &str,
        wrap_v: &str,
        alpha_coverage: Option<f32>,
        cache: Option<&PyTextureCache>,
    ) -> PyResult<PyTexture> {
        let load = load_options(color_space)?;
        let opts = mip_options(kernel, wrap_u, wrap_v, alpha_coverage)?;
        let cache = cache.map_or_else(
            || parvo::TextureCache::global().clone(),
            |c| c.cache.clone(),
        );
        py.detach(|| MipPyramid::open_cached(&path, &load, &opts, &cache))
            .map_err(py_err)
            .map(|p| PyTexture::from_pyramid(p, opts))
    }

    /// Whether the texture is read tile by tile through a texture cache.
    #[getter]
    fn is_cached(&self) -> bool {
        self.pyramid.is_cached()
    }

    /// Width of level 0.
    #[getter]
    fn width(&self) -> u32 {
        self.pyramid.width()
    }

    /// Height of level 0.
    #[getter]
    fn height(&self) -> u32 {
        self.pyramid.height()
    }

    /// Channels per texel (1 to 4).
    #[getter]
    fn channels(&self) -> u8 {
        self.pyramid.channels()
    }

    /// Sample type: "uint8", "uint16" or "float32".
    #[getter]
    fn dtype(&self) -> &'static str {
        format_name(self.pyramid.format())
    }

    /// "srgb" or "linear".
    #[getter]
    fn color_space(&self) -> &'static str {
        color_space_name(self.pyramid.color_space())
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

    /// Level `level` as an (h, w, C) array of the stored samples (a cached
    /// texture reads all its levels whole, once, outside the cache).
    #[pyo3(signature = (level=0))]
    fn to_array<'py>(&self, py: Python<'py>, level: usize) -> PyResult<Bound<'py, PyAny>> {
        let levels = py.detach(|| self.pyramid.try_levels()).map_err(py_err)?;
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
        let base = py.detach(|| self.pyramid.try_levels()).map_err(py_err)?[0].clone();
        let pyramid = build(py, &opts, || Ok(base))?;
        pyramid
            .levels()
            .iter()
            .map(|l| image_to_array(py, l))
            .collect()
    }

    /// Samples at N coordinates: each of the six arrays is 1-D float32 of
    /// length N or 1 (a length-1 array applies to every sample). Returns an
    /// (N, 4) float32 array of linear, premultiplied RGBA. `threads`: that
    /// many workers (None: all cores); the result does not depend on it.
    #[pyo3(signature = (u, v, dudx, dvdx, dudy, dvdy, filter="trilinear", wrap_u="repeat", wrap_v="repeat", max_aniso=16.0, lod_bias=0.0, min_lod=0.0, max_lod=1000.0, border=(0.0, 0.0, 0.0, 0.0), threads=None))]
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
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let border = Vec4::new(border.0, border.1, border.2, border.3);
        if !border.is_finite() {
            return Err(value_err(format!(
                "border {:?}: expected finite numbers",
                border.to_array()
            )));
        }
        let max_lod = check_setting("max_lod", max_lod, 0.0..=f32::MAX)?;
        let sampler = Sampler {
            filter: filter_of(filter)?,
            wrap_u: wrap_of(wrap_u)?,
            wrap_v: wrap_of(wrap_v)?,
            border,
            max_aniso: check_setting("max_aniso", max_aniso, 1.0..=1024.0)?,
            lod_bias: check_setting("lod_bias", lod_bias, -f32::MAX..=f32::MAX)?,
            min_lod: check_setting("min_lod", min_lod, 0.0..=max_lod)?,
            max_lod,
        };
        let pool = match threads {
            None => None,
            Some(0) => return Err(value_err("threads must be at least 1")),
            Some(n) => Some(Pool::take(n)?),
        };
        let (n, cols) = columns([&u, &v, &dudx, &dvdx, &dudy, &dvdy])?;
        // SAFETY: uninitialised memory of n x 4 f32s; `sample_into` writes
        // every one of them before the array is returned to Python.
        let out = unsafe { PyArray2::<f32>::new(py, [n, 4], false) };
        {
            let mut w = out.readwrite();
            let o = w
                .as_slice_mut()
                .map_err(|_| value_err("output array is not contiguous"))?;
            let pyramid = &*self.pyramid;
            let single = n < PARALLEL_SAMPLES || threads == Some(1);
            py.detach(|| {
                if single {
                    sample_into(pyramid, &sampler, &cols, 0, o)
                } else {
                    on_pool(pool.as_ref(), || {
                        sample_par(pyramid, &sampler, &cols, o, PARALLEL_SAMPLES)
                    })
                }
            });
        }
        // A tile of a cached texture that could not be read was sampled as zero.
        if let Some(e) = self.pyramid.take_error() {
            return Err(py_err(e));
        }
        Ok(out)
    }

    /// How the pyramid was built: (kernel, wrap_u, wrap_v, alpha_coverage).
    #[getter]
    fn build_options(&self) -> (&'static str, &'static str, &'static str, Option<f32>) {
        let o = &self.options;
        (
            kernel_name(o.kernel),
            o.wrap[0].name(),
            o.wrap[1].name(),
            o.alpha_coverage,
        )
    }

    /// Pickling: level 0, its colour space and the build options; a cached
    /// texture, its file (reopened through the process's cache).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let py = slf.py();
        let t = slf.get();
        if let Some(path) = t.pyramid.cached_path() {
            let f = py.import("parvo._parvo")?.getattr("texture_from_file")?;
            let args = (path.to_path_buf(),).into_pyobject(py)?.into_any();
            return Ok((f, args));
        }
        let (kernel, wu, wv, cov) = t.build_options();
        let f = py.import("parvo._parvo")?.getattr("texture_from_state")?;
        let args = (
            image_to_array(py, t.pyramid.base())?,
            color_space_name(t.pyramid.base().color_space()),
            kernel,
            wu,
            wv,
            cov,
        )
            .into_pyobject(py)?
            .into_any();
        Ok((f, args))
    }

    fn __repr__(&self) -> String {
        let p = &*self.pyramid;
        format!(
            "Texture({}x{}, {} channels, {}, {}, {} levels{})",
            p.width(),
            p.height(),
            p.channels(),
            format_name(p.format()),
            color_space_name(p.color_space()),
            p.level_count(),
            if p.is_cached() { ", cached" } else { "" }
        )
    }
}
