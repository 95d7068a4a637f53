//! A model file on stage as `parvo render MODEL` puts it, as the parts of a
//! scene document (camera, image, ambient, shading, lights).

use crate::errors::{py_err, value_err};
use parvo::glam::Vec3;
use parvo::SceneLimits;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// An f32 as the f64 of its shortest decimal form (0.2f32 -> 0.2, not
/// 0.20000000298...), which reads back as the same f32.
fn f32_num(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

fn v3_list(v: Vec3) -> [f64; 3] {
    v.to_array().map(f32_num)
}

/// A light as a `[[lights]]` table of the scene format.
fn light_doc<'py>(py: Python<'py>, l: &parvo::Light) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match l.kind {
        parvo::LightKind::Point { position } => {
            d.set_item("type", "point")?;
            d.set_item("position", v3_list(position))?;
        }
        parvo::LightKind::Directional { direction } => {
            d.set_item("type", "directional")?;
            d.set_item("direction", v3_list(direction))?;
        }
        parvo::LightKind::Spot {
            position,
            direction,
            cutoff_deg,
            exponent,
        } => {
            d.set_item("type", "spot")?;
            d.set_item("position", v3_list(position))?;
            d.set_item("spot_direction", v3_list(direction))?;
            d.set_item("cutoff", f32_num(cutoff_deg))?;
            d.set_item("exponent", f32_num(exponent))?;
        }
    }
    d.set_item("s_amb", v3_list(l.s_amb))?;
    d.set_item("s_diff", v3_list(l.s_diff))?;
    d.set_item("s_spec", v3_list(l.s_spec))?;
    d.set_item("kc", f32_num(l.kc))?;
    d.set_item("kl", f32_num(l.kl))?;
    d.set_item("kq", f32_num(l.kq))?;
    Ok(d)
}

/// A model (OBJ, glTF, GLB) on stage as `parvo render MODEL` puts it: the
/// camera framed on its bounding box from `view` (front, side, top, iso,
/// "AZIMUTH,ELEVATION", or "camera" = the file's first camera), the
/// three-light rig. Returns the scene document's camera, image, ambient,
/// shading and lights (the caller adds the model as a `file` object) and
/// the loader's warnings.
#[pyfunction]
#[pyo3(signature = (path, view="iso", width=640, height=480, spp=1))]
pub(crate) fn stage_model<'py>(
    py: Python<'py>,
    path: PathBuf,
    view: &str,
    width: u32,
    height: u32,
    spp: u32,
) -> PyResult<(Bound<'py, PyDict>, Vec<String>)> {
    let use_camera = view.trim() == "camera";
    let orbit = if use_camera {
        parvo::Orbit::ISO
    } else {
        parvo::Orbit::parse(view).ok_or_else(|| {
            value_err(format!(
                "view `{view}`: expected front, side, top, iso, camera or AZIMUTH,ELEVATION in degrees (elevation within ±90)"
            ))
        })?
    };
    let asset = py
        .detach(|| parvo::Asset::load(&path, &parvo::AssetOptions::default()))
        .map_err(py_err)?;
    let stage = parvo::StageOptions {
        orbit,
        width,
        height,
        spp,
        ..parvo::StageOptions::default()
    };
    SceneLimits::default()
        .render
        .check(&parvo::ImageSettings {
            width,
            height,
            spp,
            ..Default::default()
        })
        .map_err(py_err)?;
    let scene = if use_camera {
        let camera = asset.cameras.first().copied().ok_or_else(|| {
            value_err(format!(
                "{}: view camera: the model defines no perspective camera",
                path.display()
            ))
        })?;
        asset.scene_with_camera(camera, &stage)
    } else {
        asset.stage(&stage)
    };
    let doc = PyDict::new(py);
    let c = &scene.camera;
    let camera = PyDict::new(py);
    camera.set_item("eye", c.eye.to_array())?;
    camera.set_item("target", c.target.to_array())?;
    camera.set_item("up", c.up.to_array())?;
    camera.set_item("fov_y", c.fov_y_deg)?;
    camera.set_item("near", c.near)?;
    camera.set_item("far", c.far)?;
    doc.set_item("camera", camera)?;
    let image = PyDict::new(py);
    image.set_item("width", scene.image.width)?;
    image.set_item("height", scene.image.height)?;
    image.set_item("spp", scene.image.spp)?;
    image.set_item("background", v3_list(scene.image.background))?;
    doc.set_item("image", image)?;
    let ambient = PyDict::new(py);
    ambient.set_item("a_glob", v3_list(scene.a_glob))?;
    doc.set_item("ambient", ambient)?;
    doc.set_item("shading", scene.shading.name())?;
    doc.set_item("cull_backfaces", scene.cull_backfaces)?;
    let lights = PyList::empty(py);
    for l in &scene.lights {
        lights.append(light_doc(py, l)?)?;
    }
    doc.set_item("lights", lights)?;
    Ok((doc, asset.warnings.clone()))
}
