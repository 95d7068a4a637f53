//! Batch rendering from Python (the executors of `parvo.batch`): a jobs
//! file expanded by the library into tasks (plain dicts for the driver),
//! the files it reads (shipped to Ray workers), one task rendered with a
//! per-process input cache, the library's band writer, which stitches a
//! tiled frame's bands into its PNG, and the library's manifest.

use crate::errors::{py_err, value_err};
use crate::run::{on_pool, Pool};
use parvo::{
    render_task, BandWriter, ColorSpace, Image, InputCache, Jobs, Manifest, ManifestLine,
    OutputDone, OutputFailed, RenderOptions, TaskInput,
};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A jobs file expanded into tasks. Pickles as its text, path, folder and
/// root (unpickling expands it again).
#[pyclass(frozen, module = "parvo._parvo", name = "BatchJobs")]
pub(crate) struct PyBatchJobs {
    jobs: Jobs,
    text: String,
    base_dir: PathBuf,
    root: Option<PathBuf>,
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
                root: None,
            })
        })
        .map_err(py_err)
    }

    /// Expands jobs text; `path` names it in errors, inputs are relative to
    /// `base_dir`. With `root`, every input is read from its copy under
    /// that folder (`parvo::Jobs::from_toml_under`: `/a/b.glb` from
    /// `ROOT/a/b.glb`; `base_dir` absolute).
    #[staticmethod]
    #[pyo3(signature = (text, path, base_dir, root=None))]
    fn from_toml(
        py: Python<'_>,
        text: String,
        path: PathBuf,
        base_dir: PathBuf,
        root: Option<PathBuf>,
    ) -> PyResult<PyBatchJobs> {
        py.detach(|| match &root {
            Some(r) => Jobs::from_toml_under(&text, &path, &base_dir, r),
            None => Jobs::from_toml(&text, &path, &base_dir),
        })
        .map_err(py_err)
        .map(|jobs| PyBatchJobs {
            jobs,
            text,
            base_dir,
            root,
        })
    }

    /// Every file the tasks read (`parvo::Jobs::input_files`: the models
    /// and scenes and the files they name), absolute, sorted, each once.
    /// Loads each input once to find out, the GIL released.
    fn input_files(&self, py: Python<'_>) -> Vec<String> {
        py.detach(|| self.jobs.input_files())
            .into_iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect()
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
    /// The folder inputs are read under (`from_toml`'s `root`), or None.
    #[getter]
    fn root(&self) -> Option<PathBuf> {
        self.root.clone()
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
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (String, PathBuf, PathBuf, Option<PathBuf>),
    )> {
        let me = slf.get();
        let ctor = slf.getattr("from_toml")?;
        Ok((
            ctor,
            (
                me.text.clone(),
                me.jobs.path.clone(),
                me.base_dir.clone(),
                me.root.clone(),
            ),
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
/// band, `frame` (the frame's width and height), `render_ms` and `input`
/// (the model or scene file read: under the jobs' root if they have one).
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
    d.set_item("input", &task.input_path)?;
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

/// The library's manifest (`parvo::Manifest`): `manifest.jsonl` open for
/// appending, its lines formatted as `parvo batch` writes them.
#[pyclass(frozen, module = "parvo._parvo", name = "Manifest")]
pub(crate) struct PyManifest {
    manifest: Manifest,
}

impl PyManifest {
    fn put(&self, py: Python<'_>, line: ManifestLine) -> PyResult<String> {
        py.detach(|| self.manifest.write(&line)).map_err(py_err)?;
        Ok(line.to_json())
    }
}

#[pymethods]
impl PyManifest {
    /// Opens `path` for appending (created if missing; a last line cut
    /// short by a killed run is ended first).
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<PyManifest> {
        let manifest = py.detach(|| Manifest::append(&path)).map_err(py_err)?;
        Ok(PyManifest { manifest })
    }

    /// The manifest's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.manifest.path().to_path_buf()
    }

    /// Appends the line of a finished output; returns its text (no newline).
    #[pyo3(signature = (*, id, output, tasks, sha256, size, width, height, render_ms, node, attempt))]
    #[allow(clippy::too_many_arguments)]
    fn ok(
        &self,
        py: Python<'_>,
        id: String,
        output: String,
        tasks: Vec<String>,
        sha256: String,
        size: u64,
        width: u32,
        height: u32,
        render_ms: f64,
        node: String,
        attempt: u32,
    ) -> PyResult<String> {
        let line = ManifestLine::Done(OutputDone {
            id,
            output,
            tasks,
            sha256,
            size,
            width,
            height,
            render_ms,
            node,
            attempt,
        });
        self.put(py, line)
    }

    /// Appends the line of a failed output; returns its text (no newline).
    #[pyo3(signature = (*, id, output, error, node, attempt))]
    fn failed(
        &self,
        py: Python<'_>,
        id: String,
        output: String,
        error: String,
        node: String,
        attempt: u32,
    ) -> PyResult<String> {
        let line = ManifestLine::Failed(OutputFailed {
            id,
            output,
            error,
            node,
            attempt,
        });
        self.put(py, line)
    }
}

/// `resume`: the outputs (and their sha256) whose last line in the
/// manifest is `ok` and whose file in `out_dir` has that sha256
/// (`parvo::finished_outputs`).
#[pyfunction]
pub(crate) fn finished_outputs(
    py: Python<'_>,
    manifest: PathBuf,
    out_dir: PathBuf,
) -> HashMap<String, String> {
    py.detach(|| parvo::finished_outputs(&manifest, &out_dir))
}

/// The sha256 (lower-case hex) and size of a file, read in pieces.
#[pyfunction]
pub(crate) fn sha256_file(py: Python<'_>, path: PathBuf) -> PyResult<(String, u64)> {
    py.detach(|| parvo::sha256_file(&path)).map_err(py_err)
}
