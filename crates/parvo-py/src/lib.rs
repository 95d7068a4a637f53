//! The native half of the `parvo` Python package (`parvo._parvo`): a thin
//! layer over the parvo library. The friendly API (argument defaults,
//! broadcasting, the `Scene` builder) lives in the Python package
//! (`python/parvo/`); everything here converts NumPy arrays and Python
//! values to the library's types, calls it with the GIL released, and turns
//! [`parvo::Error`] into Python exceptions with the library's messages (the
//! CLI prints the same).
//!
//! No function here panics on any input: shapes, dtypes and names are
//! checked and reported as `ValueError`, library errors as `ValueError` or
//! `OSError`.
//!
//! What is where:
//! - `errors`: library errors as Python exceptions;
//! - `names`: the library's enums by name, and the name lists;
//! - `arrays`: NumPy arrays <-> images;
//! - `io`: reading and writing image files, PNG bytes for display;
//!   `compare`: the sRGB encoder and `parvo compare`'s metrics;
//! - `texture`: `Texture` (a mip pyramid) and its sampling API;
//!   `sampling` feeds the library's batch sampler from NumPy columns;
//! - `procedural`: baking procedural textures;
//! - `mesh`: `Mesh` from arrays; `scene`: `ResolvedScene` and loading;
//! - `pyvalue`: Python values <-> TOML values;
//!   `document`: scene documents built in Python -> scene-file text and
//!   resolved scenes; `stage`: a model on stage as a scene document;
//! - `render`: rendering a resolved scene; `run`: pools of the requested
//!   size, one a call, and work that Ctrl-C interrupts;
//! - `batch`: jobs files expanded into tasks and the files they read, one
//!   task rendered with a per-process input cache, the band writer, the
//!   manifest (`parvo.batch`'s executors).

mod arrays;
mod batch;
mod cache;
mod compare;
mod document;
mod errors;
mod io;
mod mesh;
mod names;
mod procedural;
mod pyvalue;
mod render;
mod run;
mod sampling;
mod scene;
mod stage;
mod texture;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
mod _parvo {
    #[pymodule_export]
    use super::batch::{
        finished_outputs, render_batch_task, sha256_file, PyBandWriter, PyBatchJobs, PyInputCache,
        PyManifest,
    };
    #[pymodule_export]
    use super::cache::PyTextureCache;
    #[pymodule_export]
    use super::compare::{compare_images, to_srgb8};
    #[pymodule_export]
    use super::document::{parse_toml, scene_from_doc, to_toml_text};
    #[pymodule_export]
    use super::io::{png_bytes, read_image, save_image};
    #[pymodule_export]
    use super::mesh::PyMesh;
    #[pymodule_export]
    use super::procedural::procedural;
    #[pymodule_export]
    use super::render::{render, render_stats};
    #[pymodule_export]
    use super::scene::{load_scene, scene_from_toml, PyScene};
    #[pymodule_export]
    use super::stage::stage_model;
    #[pymodule_export]
    use super::texture::{texture_from_file, texture_from_state, PyTexture};

    /// Name lists of the library's enums, so that Python never hard-codes them.
    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use super::names::names;
        use pyo3::prelude::*;
        // `PARVO_SIMD=0` selects the portable paths (bit-identical, for A/B timing).
        parvo::set_simd(std::env::var("PARVO_SIMD").map_or(true, |v| v != "0"));
        // NumPy's C API now, while importing: made lazily by the first
        // array, an import interrupted by a pending Ctrl-C would make the
        // numpy crate panic (PanicException instead of KeyboardInterrupt).
        numpy::get_array_module(m.py())?;
        let _ = numpy::PyArray1::<u8>::zeros(m.py(), 0, false);
        m.add(
            "TEXTURE_MODES",
            names(&parvo::TextureMode::ALL, parvo::TextureMode::name),
        )?;
        m.add("FILTERS", names(&parvo::Filter::ALL, parvo::Filter::name))?;
        m.add("WRAPS", names(&parvo::Wrap::ALL, parvo::Wrap::name))?;
        m.add("PROCEDURAL_KINDS", parvo::Procedural::KINDS.to_vec())?;
        m.add(
            "DEBUG_VIEWS",
            names(&parvo::DebugView::ALL, parvo::DebugView::name),
        )?;
        m.add("MANIFEST", parvo::MANIFEST)?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
