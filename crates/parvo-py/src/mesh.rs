//! `Mesh`: a triangle mesh from NumPy arrays, in object space, validated.

use crate::errors::value_err;
use numpy::PyReadonlyArray2;
use parvo::glam::{DVec2, DVec3};
use parvo::MeshData;
use pyo3::prelude::*;
use std::sync::Arc;

/// A triangle mesh from arrays, in object space, validated.
#[pyclass(frozen, module = "parvo._parvo", name = "Mesh")]
pub(crate) struct PyMesh {
    pub(crate) data: Arc<MeshData>,
}

/// The rows of an (n, N) array, each as the point `point` makes of it.
fn rows<const N: usize, P>(
    a: &PyReadonlyArray2<'_, f64>,
    name: &str,
    point: fn([f64; N]) -> P,
) -> PyResult<Vec<P>> {
    let v = a.as_array();
    if v.ncols() != N {
        return Err(value_err(format!(
            "{name}: expected shape (n, {N}), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| point(std::array::from_fn(|k| r[k])))
        .collect())
}

/// The rows of an optional array (none: empty).
fn rows_or_none<const N: usize, P>(
    a: &Option<PyReadonlyArray2<'_, f64>>,
    name: &str,
    point: fn([f64; N]) -> P,
) -> PyResult<Vec<P>> {
    match a {
        Some(a) => rows(a, name, point),
        None => Ok(Vec::new()),
    }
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
            positions: rows(&positions, "positions", DVec3::from_array)?,
            normals: rows_or_none(&normals, "normals", DVec3::from_array)?,
            uvs: rows_or_none(&uvs, "uvs", DVec2::from_array)?,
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
