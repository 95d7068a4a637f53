//! Python values <-> TOML values: scene documents and procedural parameters
//! built in Python go to the library's scene-format loader as TOML.

use crate::errors::value_err;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A Python value as TOML (`None` is left out: `Ok(None)`). Dicts become
/// tables, lists and tuples arrays, NumPy arrays and scalars go through
/// `tolist()`. `at` names the value in errors.
fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Option<toml::Value>> {
    to_toml_at(obj, at, 0)
}

/// A dict as a TOML table (see [`to_toml`]).
pub(crate) fn to_toml_table(dict: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    Ok(match to_toml(dict.as_any(), at)? {
        Some(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    })
}

/// Nesting deeper than this is refused (scene documents are a few levels deep).
const MAX_DEPTH: usize = 64;

fn to_toml_at(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<Option<toml::Value>> {
    if depth > MAX_DEPTH {
        return Err(value_err(format!(
            "{at}: nested more than {MAX_DEPTH} levels deep"
        )));
    }
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if obj.cast::<PyInt>().is_ok() {
        let i: i64 = obj
            .extract()
            .map_err(|_| value_err(format!("{at}: integer out of range")))?;
        return Ok(Some(toml::Value::Integer(i)));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Some(toml::Value::Float(f.value())));
    }
    if obj.cast::<PyString>().is_ok() {
        return Ok(Some(toml::Value::String(obj.extract::<String>()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{at}: keys must be strings")))?;
            if let Some(v) = to_toml_at(&v, &format!("{at}.{key}"), depth + 1)? {
                t.insert(key, v);
            }
        }
        return Ok(Some(toml::Value::Table(t)));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        let mut a = Vec::with_capacity(items.len());
        for (k, v) in items.iter().enumerate() {
            match to_toml_at(v, &format!("{at}[{k}]"), depth + 1)? {
                Some(v) => a.push(v),
                None => {
                    return Err(value_err(format!("{at}[{k}]: None is not a value")));
                }
            }
        }
        return Ok(Some(toml::Value::Array(a)));
    }
    if obj.hasattr("tolist")? {
        let list = obj.call_method0("tolist")?;
        if !list.is(obj) {
            return to_toml_at(&list, at, depth + 1);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{at}: cannot use a value of type {} in a scene",
        obj.get_type().name()?
    )))
}

/// A TOML value as Python (dates become strings).
pub(crate) fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}
