//! `TextureCache`: the texture cache that tiled, mip-mapped texture files
//! (`parvo maketx`) are read through, tile by tile, within a memory cap.

use crate::errors::value_err;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A texture cache with a memory cap in MiB. `TextureCache.global_cache()`
/// is the one scenes and `Texture.open` use unless given another.
#[pyclass(frozen, module = "parvo._parvo", name = "TextureCache")]
pub(crate) struct PyTextureCache {
    pub(crate) cache: parvo::TextureCache,
}

/// A cap in MiB as bytes (finite, 0 to 2^40 MiB).
fn cap_bytes(max_mib: f64) -> PyResult<u64> {
    if max_mib.is_finite() && (0.0..=(1u64 << 40) as f64).contains(&max_mib) {
        Ok((max_mib * (1u64 << 20) as f64) as u64)
    } else {
        Err(value_err(format!(
            "max_mib {max_mib}: expected a size in MiB from 0 to 2^40"
        )))
    }
}

#[pymethods]
impl PyTextureCache {
    /// A new cache holding at most `max_mib` MiB of decoded tiles.
    #[new]
    #[pyo3(signature = (max_mib=1024.0))]
    fn new(max_mib: f64) -> PyResult<PyTextureCache> {
        Ok(PyTextureCache {
            cache: parvo::TextureCache::new(cap_bytes(max_mib)?),
        })
    }

    /// The process's cache (scenes, models, and `Texture.open` without `cache`).
    #[staticmethod]
    fn global_cache() -> PyTextureCache {
        PyTextureCache {
            cache: parvo::TextureCache::global().clone(),
        }
    }

    /// The memory cap in MiB.
    #[getter]
    fn max_mib(&self) -> f64 {
        self.cache.capacity() as f64 / (1u64 << 20) as f64
    }

    /// Changes the cap (tiles over a lower cap are evicted on the next load).
    #[setter]
    fn set_max_mib(&self, max_mib: f64) -> PyResult<()> {
        self.cache.set_capacity(cap_bytes(max_mib)?);
        Ok(())
    }

    /// The statistics: a dict of `capacity_bytes`, `hits`, `misses`,
    /// `tiles_read`, `bytes_read`, `evictions`, `resident_bytes`,
    /// `peak_resident_bytes`, and `files` (a list of dicts: `path`, `tiles`,
    /// `hits`, `misses`, `tiles_read`, `bytes_read`, `resident_bytes`).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.cache.stats();
        let d = PyDict::new(py);
        d.set_item("capacity_bytes", s.capacity_bytes)?;
        d.set_item("hits", s.hits)?;
        d.set_item("misses", s.misses)?;
        d.set_item("tiles_read", s.tiles_read)?;
        d.set_item("bytes_read", s.bytes_read)?;
        d.set_item("evictions", s.evictions)?;
        d.set_item("resident_bytes", s.resident_bytes)?;
        d.set_item("peak_resident_bytes", s.peak_resident_bytes)?;
        let files = PyList::empty(py);
        for f in &s.files {
            let fd = PyDict::new(py);
            fd.set_item("path", f.path.display().to_string())?;
            fd.set_item("tiles", f.tiles)?;
            fd.set_item("hits", f.hits)?;
            fd.set_item("misses", f.misses)?;
            fd.set_item("tiles_read", f.tiles_read)?;
            fd.set_item("bytes_read", f.bytes_read)?;
            fd.set_item("resident_bytes", f.resident_bytes)?;
            files.append(fd)?;
        }
        d.set_item("files", files)?;
        Ok(d)
    }

    /// Sets the counters back to zero (resident tiles stay).
    fn reset_stats(&self) {
        self.cache.reset_stats();
    }

    fn __repr__(&self) -> String {
        let s = self.cache.stats();
        format!(
            "TextureCache(max_mib={}, resident_mib={:.1}, files={})",
            self.max_mib(),
            s.resident_bytes as f64 / (1u64 << 20) as f64,
            s.files.len()
        )
    }
}
