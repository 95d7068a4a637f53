//! Baking procedural textures into arrays, as `parvo texture` does.

use crate::arrays::vec_to_array;
use crate::errors::{py_err, value_err};
use crate::pyvalue::to_toml_table;
use parvo::{Procedural, TextureEvalContext};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// Bakes a procedural texture over uv [0, 1]² into an N x N image as
/// `parvo texture` does: each texel evaluated at its centre with its own
/// footprint (du = dv = 1/N); solid kinds are baked as their z = 0 slice.
/// Returns the (N, N, 3) array (float32 linear, or uint8 sRGB when
/// `srgb8`) and whether the kind is solid.
#[pyfunction]
#[pyo3(signature = (kind, size, params, srgb8=false))]
pub(crate) fn procedural<'py>(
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
    let eval = |i: usize, j: usize| {
        let c = texture.eval(&TextureEvalContext::texel_centre(i, j, size));
        [c.x, c.y, c.z]
    };
    let solid = texture.is_solid();
    let shape = [n, n, 3];
    let array = if srgb8 {
        let data = py.detach(|| bake(n, eval, parvo::linear_to_srgb8));
        vec_to_array(py, data, shape)?
    } else {
        let data = py.detach(|| bake(n, eval, |x| x));
        vec_to_array(py, data, shape)?
    };
    Ok((array, solid))
}

/// The RGB `eval(i, j)` of every texel (i, j) of an n x n image, each
/// value as `encode` makes it, rows in parallel.
fn bake<T: Copy + Default + Send>(
    n: usize,
    eval: impl Fn(usize, usize) -> [f32; 3] + Sync,
    encode: impl Fn(f32) -> T + Sync,
) -> Vec<T> {
    let mut data = vec![T::default(); n * n * 3];
    data.par_chunks_mut(n * 3).enumerate().for_each(|(j, row)| {
        for (i, t) in row.chunks_exact_mut(3).enumerate() {
            t.copy_from_slice(&eval(i, j).map(&encode));
        }
    });
    data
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
    let mut table = to_toml_table(params, "params")?;
    if table.contains_key("kind") {
        return Err(value_err(format!("procedural `{kind}`: cannot set `kind`")));
    }
    table.insert("kind".into(), toml::Value::String(kind.into()));
    Procedural::from_table(table).map_err(py_err)
}
