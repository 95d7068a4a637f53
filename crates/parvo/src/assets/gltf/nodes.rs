//! The node hierarchy: the default scene (or the first, or every root
//! node) walked with world transforms; each node's meshes, camera and light.

use super::loader::Loader;
use crate::error::Result;
use ::gltf as gl;
use glam::{DMat4, DQuat, Vec3};

impl Loader<'_> {
    /// Walks the default scene (or the first, or every root node) with the
    /// world transforms of the node hierarchy.
    pub(super) fn nodes(&mut self) -> Result<()> {
        let doc = self.doc;
        let roots: Vec<gl::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(s) => s.nodes().collect(),
            None => {
                let mut child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        child[c.index()] = true;
                    }
                }
                doc.nodes().filter(|n| !child[n.index()]).collect()
            }
        };
        let limit = doc.nodes().len();
        let mut stack: Vec<(gl::Node, DMat4, usize)> = roots
            .into_iter()
            .rev()
            .map(|n| (n, DMat4::IDENTITY, 0))
            .collect();
        let mut visits = 0usize;
        while let Some((node, parent, depth)) = stack.pop() {
            visits += 1;
            if depth > limit || visits > limit.saturating_mul(limit).max(1 << 20) {
                return Err(self.err(
                    &format!("nodes[{}]", node.index()),
                    "the node hierarchy has a cycle",
                ));
            }
            let world = parent * node_matrix(&node);
            if !world.is_finite() {
                return Err(self.err(
                    &format!("nodes[{}]", node.index()),
                    "the transform holds NaN or infinite numbers",
                ));
            }
            self.node(&node, &world)?;
            for c in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((c, world, depth + 1));
            }
        }
        Ok(())
    }

    fn node(&mut self, node: &gl::Node, world: &DMat4) -> Result<()> {
        let node_name = node
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("nodes[{}]", node.index()));
        if let Some(mesh) = node.mesh() {
            if world.determinant().abs() < 1e-300 {
                self.warn(format!(
                    "{}: nodes[{}]: a transform that flattens the mesh (scale 0); skipped",
                    self.path.display(),
                    node.index()
                ));
            } else {
                let many = mesh.primitives().len() > 1;
                for prim in mesh.primitives() {
                    let name = if many {
                        format!("{node_name}/{}", prim.index())
                    } else {
                        node_name.clone()
                    };
                    let loc = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
                    if let Some(part) = self.primitive(&prim, world, name, &loc)? {
                        self.asset.parts.push(part);
                    }
                }
            }
        }
        if let Some(cam) = node.camera() {
            self.camera(&cam, world);
        }
        if let Some(light) = node.light() {
            self.light(&light, world);
        }
        Ok(())
    }
}

/// A node's local transform: its matrix, or translation · rotation · scale
/// (a zero quaternion read as no rotation).
fn node_matrix(node: &gl::Node) -> DMat4 {
    match node.transform() {
        gl::scene::Transform::Matrix { matrix } => {
            glam::Mat4::from_cols_array_2d(&matrix).as_dmat4()
        }
        gl::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = DQuat::from_xyzw(
                rotation[0] as f64,
                rotation[1] as f64,
                rotation[2] as f64,
                rotation[3] as f64,
            );
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                Vec3::from(scale).as_dvec3(),
                q,
                Vec3::from(translation).as_dvec3(),
            )
        }
    }
}
