//! Scene objects with a shape: a primitive (plane, box, sphere, cylinder,
//! torus) or a mesh (inline, or an OBJ file's geometry), placed by the
//! object's transform.

use super::desc::{dv3, MeshDesc, ObjectDesc, ScaleDesc};
use super::resolved::Object;
use super::resolver::Resolver;
use crate::assets::AssetOptions;
use crate::error::{Error, Result};
use crate::geometry::{self, MeshData};
use crate::math::Transform;
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

impl Resolver<'_> {
    /// The object `objects[{k}]` (any shape but `file`).
    pub(super) fn object(
        &self,
        k: usize,
        o: &ObjectDesc,
        at: usize,
        mat_index: &BTreeMap<String, usize>,
        files: &mut Vec<PathBuf>,
    ) -> Result<Object> {
        let field = format!("objects[{k}]");
        let name = o.name.clone().unwrap_or_else(|| field.clone());
        self.check_one_shape(&field, at, o)?;
        let Some(material) = &o.material else {
            return Err(self.err(
                Some(at),
                &format!("{field}.material"),
                "missing: every shape but `file` needs a material",
            ));
        };
        let material = self.named_index(&field, at, "material", material, mat_index)?;
        let max_t = self.limits.max_tessellation;
        let tess = |what: &str, v: u32, min: u32| -> Result<u32> {
            if v < min || v > max_t {
                Err(if v > max_t {
                    Error::Limits(format!(
                        "{}: {field}.{what} = {v}: limited to {max_t} (raise SceneLimits::max_tessellation)",
                        self.path.display()
                    ))
                } else {
                    self.err(
                        Some(at),
                        &format!("{field}.{what}"),
                        format!("expected at least {min}"),
                    )
                })
            } else {
                Ok(v)
            }
        };
        // A radius or height of 0, below 0 or NaN is a mistake, not a shape
        // (a negative radius would turn the surface inside out).
        let positive = |what: &str, v: f64| -> Result<f64> {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(self.err(
                    Some(at),
                    &format!("{field}.{what}"),
                    format!("{v}: expected a positive number"),
                ))
            }
        };
        let data = if let Some(p) = &o.plane {
            geometry::plane(
                DVec2::new(p.size[0].0, p.size[1].0),
                DVec2::new(p.uv_repeat[0].0, p.uv_repeat[1].0),
            )
        } else if let Some(b) = &o.cuboid {
            geometry::cuboid(dv3(&b.size))
        } else if let Some(s) = &o.sphere {
            geometry::uv_sphere(
                dv3(&s.center),
                positive("sphere.radius", s.radius.0)?,
                tess("sphere.slices", s.slices, 3)?,
                tess("sphere.stacks", s.stacks, 2)?,
            )
        } else if let Some(c) = &o.cylinder {
            geometry::cylinder(
                positive("cylinder.radius", c.radius.0)?,
                positive("cylinder.height", c.height.0)?,
                tess("cylinder.slices", c.slices, 3)?,
                c.caps,
            )
        } else if let Some(t) = &o.torus {
            geometry::torus(
                positive("torus.major_radius", t.major_radius.0)?,
                positive("torus.minor_radius", t.minor_radius.0)?,
                tess("torus.slices", t.slices, 3)?,
                tess("torus.sides", t.sides, 3)?,
            )
        } else {
            let m = o.mesh.as_ref().expect("one shape");
            self.mesh(&field, at, m, files)?
        };
        data.validate().map_err(|e| self.err(Some(at), &field, e))?;
        let transform = object_transform(o);
        Ok(Object {
            name,
            mesh: data.place(&transform),
            material,
        })
    }

    /// Refuses an object with no shape or more than one.
    pub(super) fn check_one_shape(&self, field: &str, at: usize, o: &ObjectDesc) -> Result<()> {
        let shapes = o.plane.is_some() as u32
            + o.cuboid.is_some() as u32
            + o.sphere.is_some() as u32
            + o.cylinder.is_some() as u32
            + o.torus.is_some() as u32
            + o.mesh.is_some() as u32
            + o.file.is_some() as u32;
        if shapes != 1 {
            return Err(self.err(
                Some(at),
                field,
                "an object needs exactly one shape: plane, box, sphere, cylinder, torus, mesh or file",
            ));
        }
        if o.up.is_some() && o.file.is_none() {
            return Err(self.err(
                Some(at),
                &format!("{field}.up"),
                "`up` says which axis of a model file is up: only objects with `file` have one",
            ));
        }
        Ok(())
    }

    /// An inline mesh, or the geometry of its OBJ file.
    fn mesh(
        &self,
        field: &str,
        at: usize,
        m: &MeshDesc,
        files: &mut Vec<PathBuf>,
    ) -> Result<MeshData> {
        if let Some(file) = &m.file {
            if !m.positions.is_empty() || !m.indices.is_empty() {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.mesh"),
                    "give either `file` or inline `positions`/`indices`, not both",
                ));
            }
            let path = self.base.join(file);
            files.push(path.clone());
            return load_obj(&path).map_err(|e| {
                self.err(
                    Some(at),
                    &format!("{field}.mesh.file"),
                    format!("cannot load mesh `{}`: {e}", path.display()),
                )
            });
        }
        Ok(MeshData {
            positions: m.positions.iter().map(dv3).collect(),
            normals: m.normals.iter().map(dv3).collect(),
            uvs: m.uvs.iter().map(|v| DVec2::new(v[0].0, v[1].0)).collect(),
            indices: m.indices.clone(),
        })
    }
}

/// An object's `translate`, `rotate` and `scale`.
pub(super) fn object_transform(o: &ObjectDesc) -> Transform {
    let scale = match o.scale {
        None => DVec3::ONE,
        Some(ScaleDesc::Uniform(s)) => DVec3::splat(s.0),
        Some(ScaleDesc::PerAxis(v)) => dv3(&v),
    };
    Transform {
        translate: o.translate.as_ref().map_or(DVec3::ZERO, dv3),
        rotate_deg: o.rotate.as_ref().map_or(DVec3::ZERO, dv3),
        scale,
    }
}

/// Loads an OBJ file's geometry (all its parts merged, triangulated, welded;
/// parsed as docs/assets.md says, its MTL libraries not read).
fn load_obj(path: &Path) -> std::result::Result<MeshData, String> {
    if !path.is_file() {
        return Err("no such file".into());
    }
    crate::assets::load_obj_geometry(path, &AssetOptions::default()).map_err(|e| e.to_string())
}
