//! Rendering a resolved scene to an array, with the CLI's overrides, on a
//! pool of the requested size.

use crate::arrays::image_into_array;
use crate::errors::{py_err, value_err};
use crate::names::{debug_view_of, filter_of};
use crate::run::{interruptible, on_pool, Pool};
use crate::scene::PyScene;
use parvo::{PixelFormat, RenderOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::AtomicBool;

/// Renders of fewer samples than this run on the calling thread; larger
/// ones on a thread of their own, interruptible by Ctrl-C.
const SMALL_RENDER: u64 = 1 << 16;

/// Renders a resolved scene. Overrides as `parvo render`'s options; the GIL
/// is released while rendering. Returns (H, W, 3): float32 linear, or uint8
/// encoded per the scene's `image.encoding` when `srgb8`.
#[pyfunction]
#[pyo3(signature = (scene, width=None, height=None, spp=None, threads=None, srgb8=false, filter=None, max_aniso=None, debug=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render<'py>(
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
    let debug = debug_view_of(debug)?;
    let pool = match threads {
        None => None,
        Some(0) => return Err(value_err("threads must be at least 1")),
        Some(n) => Some(Pool::take(n)?),
    };
    let base = &scene.get().scene;
    let changed = width.is_some_and(|w| w != base.image.width)
        || height.is_some_and(|h| h != base.image.height)
        || spp.is_some_and(|s| s != base.image.spp)
        || filter.is_some()
        || max_aniso.is_some();
    let format = if srgb8 {
        PixelFormat::U8
    } else {
        PixelFormat::F32
    };
    let work = |cancel: &AtomicBool| {
        let options = RenderOptions {
            debug,
            format,
            cancel: Some(cancel),
            ..Default::default()
        };
        let run = || -> parvo::Result<parvo::Rendered> {
            if !changed {
                return parvo::render(base, &options);
            }
            let mut s = base.clone();
            parvo::RenderSettings {
                width,
                height,
                spp,
                filter,
                max_aniso,
                ..Default::default()
            }
            .apply(&mut s);
            parvo::render(&s, &options)
        };
        on_pool(pool.as_ref(), run)
    };
    let samples = u64::from(width.unwrap_or(base.image.width))
        * u64::from(height.unwrap_or(base.image.height))
        * u64::from(spp.unwrap_or(base.image.spp));
    let rendered = if samples < SMALL_RENDER {
        // A few milliseconds at most: no thread of its own (its start
        // would be most of the call's cost), Ctrl-C is seen at the end.
        let never = AtomicBool::new(false);
        py.detach(|| work(&never))
    } else {
        interruptible(py, work)?
    }
    .map_err(py_err)?;
    // The rendered image is RGB: (H, W, 3).
    image_into_array(py, rendered.image)
}

/// Renders and also returns the library's timings (milliseconds) as a dict,
/// for measuring the binding's overhead.
#[pyfunction]
pub(crate) fn render_stats<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyScene>,
) -> PyResult<Bound<'py, PyDict>> {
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
    d.set_item("coverage", r.stats.coverage)?;
    Ok(d)
}
