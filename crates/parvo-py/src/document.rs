//! The scene-document bridge: a scene built in Python is a document (dicts
//! in the scene format) that becomes scene-file text, goes through the
//! library's scene loader (all its checks and messages), and then takes the
//! textures and meshes made from arrays in place of their placeholders.

use crate::errors::{py_err, value_err};
use crate::mesh::PyMesh;
use crate::pyvalue::{from_toml, to_toml_table};
use crate::scene::{scene_from_text, PyScene};
use crate::texture::PyTexture;
use parvo::glam::DVec3;
use parvo::{MeshData, MipPyramid, Scene, Transform};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// The numbers of a TOML value that the loader has already checked.
fn toml_f64(v: Option<&toml::Value>) -> Option<f64> {
    match v? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn toml_v3(v: Option<&toml::Value>) -> Option<DVec3> {
    let a = v?.as_array()?;
    if a.len() != 3 {
        return None;
    }
    Some(DVec3::new(
        toml_f64(a.first())?,
        toml_f64(a.get(1))?,
        toml_f64(a.get(2))?,
    ))
}

/// The transform of object table `o` (translate, rotate, scale).
fn transform_of(o: &toml::Value) -> Transform {
    let scale = match o.get("scale") {
        Some(s @ (toml::Value::Float(_) | toml::Value::Integer(_))) => {
            DVec3::splat(toml_f64(Some(s)).unwrap_or(1.0))
        }
        s => toml_v3(s).unwrap_or(DVec3::ONE),
    };
    Transform {
        translate: toml_v3(o.get("translate")).unwrap_or(DVec3::ZERO),
        rotate_deg: toml_v3(o.get("rotate")).unwrap_or(DVec3::ZERO),
        scale,
    }
}

/// Resolves a scene document built in Python: the document goes through the
/// scene-file loader (all its checks and messages), then the textures made
/// from arrays and the meshes made from arrays take the place of their
/// placeholders (`textures`: (name, texture); `meshes`: (object index, mesh)).
#[pyfunction]
pub(crate) fn scene_from_doc(
    py: Python<'_>,
    doc: &Bound<'_, PyDict>,
    path: PathBuf,
    base_dir: PathBuf,
    textures: Vec<(String, Py<PyTexture>)>,
    meshes: Vec<(usize, String, String, Py<PyMesh>)>,
) -> PyResult<PyScene> {
    let table = to_toml_table(doc, "scene")?;
    let text = doc_text(&table);
    let textures: Vec<(String, Arc<MipPyramid>)> = textures
        .iter()
        .map(|(n, t)| (n.clone(), t.get().pyramid.clone()))
        .collect();
    let objects: Vec<toml::Value> = table
        .get("objects")
        .and_then(|o| o.as_array())
        .cloned()
        .unwrap_or_default();
    let meshes: Vec<(String, String, Transform, Arc<MeshData>)> = meshes
        .iter()
        .map(|(k, tag, name, m)| {
            let transform = objects.get(*k).map(transform_of).unwrap_or_default();
            (tag.clone(), name.clone(), transform, m.get().data.clone())
        })
        .collect();
    let scene = py
        .detach(|| -> parvo::Result<Scene> {
            let mut scene = scene_from_text(&text, &path, &base_dir)?;
            for (name, pyramid) in &textures {
                let k = scene.texture_names.iter().position(|n| n == name);
                match k.map(|k| &mut scene.textures[k]) {
                    Some(parvo::Texture::Image { pyramid: p, .. }) => *p = pyramid.clone(),
                    _ => {
                        return Err(parvo::Error::scene(
                            &path,
                            Some(format!("textures.{name}")),
                            "the texture made from an array is missing",
                        ))
                    }
                }
            }
            // Placeholders are found by their tag names (a model object
            // before them may have become several objects).
            for (tag, name, transform, data) in &meshes {
                let Some(obj) = scene.objects.iter_mut().find(|o| &o.name == tag) else {
                    return Err(parvo::Error::scene(
                        &path,
                        Some(name.clone()),
                        "the mesh made from arrays is missing",
                    ));
                };
                obj.mesh = data.place(transform);
                obj.name = name.clone();
            }
            Ok(scene)
        })
        .map_err(py_err)?;
    Ok(PyScene { scene })
}

/// A key as TOML: bare if it can be, else quoted.
fn toml_key(k: &str) -> String {
    let bare = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        k.to_string()
    } else {
        toml::Value::String(k.to_string()).to_string()
    }
}

/// A `key = value` line, the value inline.
fn toml_field(out: &mut String, k: &str, v: &toml::Value) {
    out.push_str(&format!("{} = {v}\n", toml_key(k)));
}

/// `key = value` lines of the fields of `table` (nothing if it is not a table).
fn toml_fields(out: &mut String, table: &toml::Value) {
    if let toml::Value::Table(t) = table {
        for (k, v) in t {
            toml_field(out, k, v);
        }
    }
}

/// A scene document as scene-file text, in the shape scene files are
/// written in: top-level values, then `[image]`-like tables,
/// `[textures.NAME]`-like tables of tables and `[[objects]]`-like arrays of
/// tables, with everything inside them inline (`sphere = { radius = 1 }`).
fn doc_text(doc: &toml::Table) -> String {
    let is_table = |v: &toml::Value| v.is_table();
    let mut out = String::new();
    let mut later = Vec::new();
    for (k, v) in doc {
        let array_of_tables =
            matches!(v, toml::Value::Array(a) if !a.is_empty() && a.iter().all(is_table));
        if v.is_table() || array_of_tables {
            later.push((k, v));
        } else {
            toml_field(&mut out, k, v);
        }
    }
    for (k, v) in later {
        match v {
            toml::Value::Table(t) if !t.is_empty() && t.values().all(is_table) => {
                for (name, entry) in t {
                    out.push_str(&format!("\n[{}.{}]\n", toml_key(k), toml_key(name)));
                    toml_fields(&mut out, entry);
                }
            }
            toml::Value::Table(_) => {
                out.push_str(&format!("\n[{}]\n", toml_key(k)));
                toml_fields(&mut out, v);
            }
            toml::Value::Array(a) => {
                for entry in a {
                    out.push_str(&format!("\n[[{}]]\n", toml_key(k)));
                    toml_fields(&mut out, entry);
                }
            }
            _ => {}
        }
    }
    out
}

/// The scene document `doc` (a dict in the scene format) as TOML text.
#[pyfunction]
pub(crate) fn to_toml_text(doc: &Bound<'_, PyDict>) -> PyResult<String> {
    Ok(doc_text(&to_toml_table(doc, "scene")?))
}

/// Parses TOML text to a dict (for editing a loaded scene).
#[pyfunction]
pub(crate) fn parse_toml<'py>(
    py: Python<'py>,
    text: &str,
    path: PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let table: toml::Table = toml::from_str(text)
        .map_err(|e| value_err(format!("{}: {}", path.display(), e.message().trim())))?;
    from_toml(py, &toml::Value::Table(table))
}
