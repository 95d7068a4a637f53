//! Batch rendering from Python (the executors of `parvo.batch`): a jobs
//! file expanded by the library into tasks (plain dicts for the driver),
//! one task rendered with a per-process input cache, and the library's
//! band writer, which stitches a tiled frame's bands into its PNG.

use crate::errors::{py_err, value_err};
use crate::run::{on_pool, Pool};
use parvo::{
    render_task, BandWriter, ColorSpace, Image, InputCache, Jobs, RenderOptions, TaskInput,
};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A jobs file expanded into tasks. Pickles as its text, path and folder
/// (unpickling expands it again).
#[pyclass(frozen, module = "parvo._parvo", name = "BatchJobs")]
pub(crate) struct PyBatchJobs {
    jobs: Jobs,
    text: String,
    base_dir: PathBuf,
}

#[pymethods]
impl PyBatchJobs {
    /// Reads and expands a jobs file (inputs relative to its folder); the
    /// library's error, naming the file, line and column, as `ValueError`
    /// (`OSError` if it cannot be read).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyBatchJobs> {
        py.detach(|| -> parvo::Result<PyBatchJobs> {
            let jobs = Jobs::load(&path)?;
            // Jobs::load checked the size and the encoding.
            let text = std::fs::read_to_string(&path).map_err(|e| parvo::Error::io(&path, e))?;
            let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
            Ok(PyBatchJobs {
                jobs,
                text,
                base_dir,
            })
        })
        .map_err(py_err)
    }

    /// Expands jobs text; `path` names it in errors, inputs are relative to
    /// `base_dir`.
    #[staticmethod]
    fn from_toml(
        py: Python<'_>,
        text: String,
        path: PathBuf,
        base_dir: PathBuf,
    ) -> PyResult<PyBatchJobs> {
        py.detach(|| Jobs::from_toml(&text, &path, &base_dir))
            .map_err(py_err)
            .map(|jobs| PyBatchJobs {
                jobs,
                text,
                base_dir,
            })
    }

    /// The jobs file's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.jobs.path.clone()
    }
    /// The jobs text.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }
    /// The folder inputs are relative to.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.base_dir.clone()
    }
    /// `threads` of `[defaults]`.
    #[getter]
    fn threads(&self) -> Option<u32> {
        self.jobs.threads
    }
    /// Tasks.
    fn __len__(&self) -> usize {
        self.jobs.tasks.len()
    }
    /// The tasks in order, as dicts: `index`, `id`, `output`, `band` (from
    /// 0), `bands`, `input` (the model or scene file), `kind` ("model" or
    /// "scene"), `job` (the entry, from 0), `line`.
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (i, t) in self.jobs.tasks.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("index", i)?;
            d.set_item("id", &t.id)?;
            d.set_item("output", &t.output)?;
            d.set_item("band", t.band)?;
            d.set_item("bands", t.bands)?;
            d.set_item("input", &t.input_path)?;
            let kind = match t.input {
                TaskInput::Scene => "scene",
                TaskInput::Model { .. } => "model",
            };
            d.set_item("kind", kind)?;
            d.set_item("job", t.job)?;
            d.set_item("line", t.line)?;
            list.append(d)?;
        }
        Ok(list)
    }
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, PathBuf, PathBuf))> {
        let me = slf.get();
        let ctor = slf.getattr("from_toml")?;
        Ok((
            ctor,
            (me.text.clone(), me.jobs.path.clone(), me.base_dir.clone()),
        ))
    }
}

/// The inputs (models, scenes) of a process's tasks, each loaded once
/// (`parvo::InputCache`); thread-safe.
#[pyclass(frozen, module = "parvo._parvo", name = "InputCache")]
pub(crate) struct PyInputCache {
    cache: InputCache,
}

#[pymethods]
impl PyInputCache {
    /// A cache of the last `capacity` inputs (at least 1).
    #[new]
    #[pyo3(signature = (capacity=16))]
    fn new(capacity: usize) -> PyInputCache {
        PyInputCache {
            cache: InputCache::with_capacity(capacity),
        }
    }
    /// Loads (or failed loads) so far.
    #[getter]
    fn loads(&self) -> usize {
        self.cache.loads()
    }
}

/// Renders task `index` of `jobs` with the inputs of `cache`, the GIL
/// released, on a pool of `threads` (default: all cores). Returns a dict:
/// `data` (bytes: with `encode` and a whole frame, its PNG file as the
/// band writer writes it; else the band's 8-bit rows, top to bottom),
/// `png` (whether `data` is a PNG), `width`, `rows`, `channels` of the
/// band, `frame` (the frame's width and height) and `render_ms`.
#[pyfunction]
#[pyo3(signature = (jobs, index, cache, encode=true, threads=None))]
pub(crate) fn render_batch_task<'py>(
    py: Python<'py>,
    jobs: &Bound<'py, PyBatchJobs>,
    index: usize,
    cache: &Bound<'py, PyInputCache>,
    encode: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let jobs = jobs.get();
    let task = jobs.jobs.tasks.get(index).ok_or_else(|| {
        value_err(format!(
            "task {index}: the jobs have {} tasks",
            jobs.jobs.tasks.len()
        ))
    })?;
    let pool = match threads {
        None => None,
        Some(0) => return Err(value_err("threads must be at least 1")),
        Some(n) => Some(Pool::take(n)?),
    };
    let cache = &cache.get().cache;
    let (data, png, width, rows, channels, frame, render_ms) = py
        .detach(|| -> parvo::Result<_> {
            let r = on_pool(pool.as_ref(), || {
                render_task(task, cache, &RenderOptions::default())
            })?;
            let img = r.rendered.image;
            let (w, h, c) = (img.width(), img.height(), img.channels());
            let png = encode && task.bands == 1;
            let data = if png {
                BandWriter::encode(&img)?
            } else {
                match img.into_data() {
                    parvo::TexelData::U8(d) => d,
                    _ => return Err(parvo::Error::Parameter("a task renders 8-bit".into())),
                }
            };
            Ok((data, png, w, h, c, r.frame, r.rendered.stats.render_ms))
        })
        .map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("data", PyBytes::new(py, &data))?;
    d.set_item("png", png)?;
    d.set_item("width", width)?;
    d.set_item("rows", rows)?;
    d.set_item("channels", channels)?;
    d.set_item("frame", (frame[0], frame[1]))?;
    d.set_item("render_ms", render_ms)?;
    Ok(d)
}

/// The library's band writer (`parvo::BandWriter`): a PNG written band by
/// band into a temporary file beside `path`, renamed over it by `finish`;
/// `close` (or the writer's end unfinished) removes the temporary file.
#[pyclass(frozen, module = "parvo._parvo", name = "BandWriter")]
pub(crate) struct PyBandWriter {
    path: PathBuf,
    writer: Mutex<Option<BandWriter>>,
}

impl PyBandWriter {
    fn with<T>(&self, f: impl FnOnce(&mut Option<BandWriter>) -> PyResult<T>) -> PyResult<T> {
        let mut g = self.writer.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut g)
    }

    fn closed(&self) -> PyErr {
        PyRuntimeError::new_err(format!(
            "{}: the band writer is finished or closed",
            self.path.display()
        ))
    }
}

#[pymethods]
impl PyBandWriter {
    /// Starts `path`: `width x height` pixels of `channels` (3 or 4).
    #[new]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        width: u32,
        height: u32,
        channels: u8,
    ) -> PyResult<PyBandWriter> {
        let w = py
            .detach(|| BandWriter::create(&path, width, height, channels))
            .map_err(py_err)?;
        Ok(PyBandWriter {
            path,
            writer: Mutex::new(Some(w)),
        })
    }

    /// Rows written so far.
    #[getter]
    fn rows(&self) -> PyResult<u32> {
        self.with(|w| Ok(w.as_ref().map_or(0, BandWriter::rows)))
    }

    /// Appends the next band: `rows` rows of 8-bit samples, as wide as the
    /// image, with its channels.
    fn write_band(&self, py: Python<'_>, data: &[u8], rows: u32) -> PyResult<()> {
        py.detach(|| {
            let mut g = self.writer.lock().unwrap_or_else(|e| e.into_inner());
            let w = g.as_mut().ok_or_else(|| self.closed())?;
            let (width, c) = (w.width(), w.channels());
            if rows == 0 || data.len() != rows as usize * width as usize * c as usize {
                return Err(value_err(format!(
                    "{}: {} bytes are not {rows} rows of {width} pixels of {c} samples",
                    self.path.display(),
                    data.len()
                )));
            }
            let band = Image::new(
                width,
                rows,
                c,
                ColorSpace::Srgb,
                parvo::TexelData::U8(data.to_vec()),
            )
            .map_err(py_err)?;
            w.write_band(&band).map_err(py_err)
        })
    }

    /// Ends the PNG and renames it over the output (an error if rows are
    /// missing; the temporary file is removed then).
    fn finish(&self, py: Python<'_>) -> PyResult<()> {
        let w = self.with(|w| w.take().ok_or_else(|| self.closed()))?;
        py.detach(|| w.finish()).map_err(py_err)
    }

    /// Abandons the output: the temporary file is removed, the output is
    /// not touched. Nothing happens after `finish` or `close`.
    fn close(&self) -> PyResult<()> {
        let w = self.with(|w| Ok(w.take()))?;
        drop(w);
        Ok(())
    }
}
