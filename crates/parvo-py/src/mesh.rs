//! `Mesh`: a triangle mesh from NumPy arrays, in object space, validated.

use crate::errors::value_err;
use numpy::{PyArrayMethods, PyReadonlyArray2};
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

/// An (n, N) array of `n` rows.
fn array2<'py, T: numpy::Element + Copy, const N: usize>(
    py: Python<'py>,
    rows: impl Iterator<Item = [T; N]>,
    n: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<T> = rows.flatten().collect();
    Ok(numpy::PyArray1::from_vec(py, flat)
        .reshape([n, N])?
        .into_any())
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

    /// Pickling: the arrays it was made from (normals and uvs None when
    /// they were not given).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let py = slf.py();
        let d = &slf.get().data;
        let positions = array2(
            py,
            d.positions.iter().map(|p| p.to_array()),
            d.positions.len(),
        )?;
        let indices = array2(py, d.indices.iter().copied(), d.indices.len())?;
        let normals = if d.normals.is_empty() {
            None
        } else {
            Some(array2(
                py,
                d.normals.iter().map(|p| p.to_array()),
                d.normals.len(),
            )?)
        };
        let uvs = if d.uvs.is_empty() {
            None
        } else {
            Some(array2(py, d.uvs.iter().map(|p| p.to_array()), d.uvs.len())?)
        };
        let args = (positions, indices, normals, uvs)
            .into_pyobject(py)?
            .into_any();
        Ok((slf.get_type().into_any(), args))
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
