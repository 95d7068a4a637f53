//! `ResolvedScene`: a scene ready to render, loaded from a file or text by
//! the library's scene loader.

use crate::errors::py_err;
use parvo::{Scene, SceneLimits};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// A resolved scene, ready to render.
#[pyclass(frozen, module = "parvo._parvo", name = "ResolvedScene")]
pub(crate) struct PyScene {
    pub(crate) scene: Scene,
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
    /// The texture cache's cap the scene asks for (`[texture_cache]
    /// max_mib`), in MiB; None if it asks for none. Loading sets it on the
    /// process's cache (`TextureCache.global_cache()`).
    #[getter]
    fn texture_cache_mib(&self) -> Option<u64> {
        self.scene.texture_cache_bytes.map(|b| b >> 20)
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
    /// Not picklable (decoded textures and world-space meshes): the scene
    /// it came from is.
    fn __reduce__(&self) -> PyResult<()> {
        Err(PyTypeError::new_err(
            "cannot pickle a ResolvedScene (decoded textures, world-space meshes): \
             pickle the parvo.Scene it came from (Scene.load(path) for a file)",
        ))
    }
}

/// Loads a scene file exactly as `parvo render` does.
#[pyfunction]
pub(crate) fn load_scene(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
    let scene = py.detach(|| Scene::load(&path)).map_err(py_err)?;
    scene.apply_texture_cache();
    Ok(PyScene { scene })
}

/// Parses scene text; `path` names it in errors, relative files are
/// relative to `base_dir`.
#[pyfunction]
pub(crate) fn scene_from_toml(
    py: Python<'_>,
    text: &str,
    path: PathBuf,
    base_dir: PathBuf,
) -> PyResult<PyScene> {
    let scene = py
        .detach(|| scene_from_text(text, &path, &base_dir))
        .map_err(py_err)?;
    Ok(PyScene { scene })
}

/// Scene text parsed and resolved as scene files are, with the default
/// limits; its `[texture_cache]` cap, if any, set on the process's cache.
pub(crate) fn scene_from_text(text: &str, path: &Path, base_dir: &Path) -> parvo::Result<Scene> {
    let scene = Scene::from_toml(text, path, base_dir, &SceneLimits::default())?;
    scene.apply_texture_cache();
    Ok(scene)
}
