//! Shadow maps: per shadowed light, depth maps of the scene's triangles
//! seen from the light, then a filtered depth comparison per shaded sample.
//!
//! - Spot lights (and projectors): one perspective map along the spot axis,
//!   wide enough for the cone (or the projector's frustum, whichever is
//!   narrower; cones wider than 80° are cut at 80°).
//! - Point lights (and spot lights without a cone): a cube of six 90° maps,
//!   the face chosen by the largest axis of `p − light`.
//! - Directional lights: one orthographic map over the bounding sphere of
//!   the scene's triangles.
//!
//! A texel holds the nearest *linear* depth from the light (distance along
//! the map's axis), the minimum over all triangles that cover its centre,
//! so the map does not depend on the order of the triangles or threads.
//!
//! The lookup compares the sample's depth `d` less the bias
//! `b = bias + slope_bias · texel(d) · tan θ` (θ between the normal and the
//! light, `tan θ` capped at 10; `texel(d)` the world size of a texel at
//! depth `d`) with the texels around it, weighted by a tent of radius
//! `pcf` texels (percentage-closer filtering). Visibility 1 is lit, 0 in
//! shadow; it scales the light's diffuse and specular terms, never its
//! ambient term.

use crate::light::{Light, LightKind, Shadow};
use crate::math::look_at;
use crate::scene::Scene;
use glam::{DMat4, DVec3, Vec3};
use rayon::prelude::*;

/// One depth map from a light.
pub(super) struct ShadowView {
    /// The light's view (looking down −z).
    view_from_world: DMat4,
    /// Orthographic (directional lights), else perspective.
    ortho: bool,
    /// Perspective: tan of the half angle; orthographic: half extent.
    scale: f64,
    near: f64,
    size: u32,
    /// Linear depth per texel, row-major, `f32::INFINITY` where empty.
    depth: Vec<f32>,
}

/// A shadowed light's maps (one, or six cube faces +x, −x, +y, −y, +z, −z).
pub(super) struct ShadowMap {
    views: Vec<ShadowView>,
    settings: Shadow,
    /// Cube maps: the light's position.
    cube: Option<DVec3>,
}

/// The bytes the shadow maps of `lights` take.
pub(super) fn shadow_bytes(lights: &[Light]) -> u64 {
    lights
        .iter()
        .filter_map(|l| {
            let s = l.shadow?;
            let faces = if cube_light(l) { 6 } else { 1 };
            Some(faces * (s.map_size as u64).pow(2) * 4)
        })
        .sum()
}

fn cube_light(l: &Light) -> bool {
    match l.kind {
        LightKind::Point { .. } => true,
        LightKind::Spot { cutoff_deg, .. } => cutoff_deg >= 180.0,
        LightKind::Directional { .. } => false,
    }
}

/// A vector not along `d`, for an up.
fn any_up(d: DVec3) -> DVec3 {
    if d.y.abs() < 0.9 {
        DVec3::Y
    } else {
        DVec3::Z
    }
}

/// The shadow maps of the scene's lights (`None` for lights without
/// shadows), rendered in parallel, one view a task.
pub(super) fn build(scene: &Scene) -> Vec<Option<ShadowMap>> {
    // No light casts shadows: no maps (and no copy of the scene's triangles).
    if scene.lights.iter().all(|l| l.shadow.is_none()) {
        return scene.lights.iter().map(|_| None).collect();
    }
    // The scene's triangles in world space, and their bounds.
    let mut tris: Vec<[DVec3; 3]> = Vec::new();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for o in &scene.objects {
        let m = &o.mesh;
        for t in &m.indices {
            let corner = |k: usize| m.positions.get(t[k] as usize).map(|p| p.as_dvec3());
            let (Some(a), Some(b), Some(c)) = (corner(0), corner(1), corner(2)) else {
                continue;
            };
            let v = [a, b, c];
            for p in &v {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            tris.push(v);
        }
    }
    let centre = if tris.is_empty() {
        DVec3::ZERO
    } else {
        (lo + hi) / 2.0
    };
    let radius = if tris.is_empty() {
        1.0
    } else {
        ((hi - lo).length() / 2.0).max(1e-6)
    };
    let mut specs: Vec<(usize, ShadowView)> = Vec::new();
    let mut maps: Vec<Option<ShadowMap>> = Vec::new();
    for (li, l) in scene.lights.iter().enumerate() {
        let Some(settings) = l.shadow else {
            maps.push(None);
            continue;
        };
        let size = settings.map_size.max(1);
        let view = |view_from_world: DMat4, ortho: bool, scale: f64, near: f64| ShadowView {
            view_from_world,
            ortho,
            scale,
            near,
            size,
            depth: Vec::new(),
        };
        let near = radius * 1e-4;
        let mut cube = None;
        match l.kind {
            LightKind::Directional { direction } => {
                let d = direction.as_dvec3().normalize_or_zero();
                let eye = centre + d * (2.0 * radius);
                specs.push((li, view(look_at(eye, centre, any_up(d)), true, radius, 0.0)));
            }
            LightKind::Spot {
                position,
                direction,
                cutoff_deg,
                ..
            } if cutoff_deg < 180.0 => {
                let eye = position.as_dvec3();
                let d = direction.as_dvec3().normalize_or_zero();
                let mut scale = (cutoff_deg.min(80.0) as f64).to_radians().tan();
                let mut up = any_up(d);
                if let Some(pr) = &l.projector {
                    // The projector's frustum, square; its own up.
                    let t = (pr.fov_y_deg as f64 / 2.0).to_radians().tan();
                    let frustum = t * (pr.aspect as f64).max(1.0);
                    scale = scale.min(frustum);
                    up = pr.up.as_dvec3();
                }
                specs.push((li, view(look_at(eye, eye + d, up), false, scale, near)));
            }
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let eye = position.as_dvec3();
                cube = Some(eye);
                for (d, up) in [
                    (DVec3::X, DVec3::NEG_Y),
                    (DVec3::NEG_X, DVec3::NEG_Y),
                    (DVec3::Y, DVec3::Z),
                    (DVec3::NEG_Y, DVec3::NEG_Z),
                    (DVec3::Z, DVec3::NEG_Y),
                    (DVec3::NEG_Z, DVec3::NEG_Y),
                ] {
                    specs.push((li, view(look_at(eye, eye + d, up), false, 1.0, near)));
                }
            }
        }
        maps.push(Some(ShadowMap {
            views: Vec::new(),
            settings,
            cube,
        }));
    }
    specs.par_iter_mut().for_each(|(_, v)| v.render(&tris));
    for (li, v) in specs {
        if let Some(m) = &mut maps[li] {
            m.views.push(v);
        }
    }
    maps
}

impl ShadowView {
    /// Map position (texels, x right and y down) and linear depth of a
    /// view-space point.
    #[inline]
    fn project(&self, q: DVec3) -> (f64, f64, f64) {
        let d = -q.z;
        let k = if self.ortho {
            1.0 / self.scale
        } else {
            1.0 / (d * self.scale)
        };
        let n = self.size as f64;
        ((q.x * k + 1.0) * 0.5 * n, (1.0 - q.y * k) * 0.5 * n, d)
    }

    /// World size of a texel at depth `d`.
    fn texel(&self, d: f64) -> f64 {
        let w = if self.ortho { 1.0 } else { d };
        2.0 * w * self.scale / self.size as f64
    }

    /// Renders the nearest depth of `tris` into the map.
    fn render(&mut self, tris: &[[DVec3; 3]]) {
        let n = self.size as usize;
        self.depth = vec![f32::INFINITY; n * n];
        let mut poly: Vec<DVec3> = Vec::with_capacity(4);
        for t in tris {
            let q = t.map(|p| self.view_from_world.transform_point3(p));
            // Clip against the near plane (d = −z ≥ near), perspective only.
            poly.clear();
            if self.ortho {
                poly.extend_from_slice(&q);
            } else {
                for i in 0..3 {
                    let (a, b) = (q[i], q[(i + 1) % 3]);
                    let (da, db) = (-a.z - self.near, -b.z - self.near);
                    if da >= 0.0 {
                        poly.push(a);
                    }
                    if (da >= 0.0) != (db >= 0.0) {
                        poly.push(a + (b - a) * (da / (da - db)));
                    }
                }
            }
            for k in 1..poly.len().saturating_sub(1) {
                let tri = [poly[0], poly[k], poly[k + 1]].map(|p| self.project(p));
                self.fill(tri);
            }
        }
    }

    /// Fills the texels whose centres the map triangle `t` (x, y, depth)
    /// covers (either winding, edges included) with the nearer depth.
    fn fill(&mut self, t: [(f64, f64, f64); 3]) {
        let n = self.size as i64;
        let area = (t[1].0 - t[0].0) * (t[2].1 - t[0].1) - (t[2].0 - t[0].0) * (t[1].1 - t[0].1);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        let x0 = (t.iter().map(|v| v.0).fold(f64::INFINITY, f64::min) - 0.5).ceil();
        let x1 = (t.iter().map(|v| v.0).fold(f64::NEG_INFINITY, f64::max) - 0.5).floor();
        let y0 = (t.iter().map(|v| v.1).fold(f64::INFINITY, f64::min) - 0.5).ceil();
        let y1 = (t.iter().map(|v| v.1).fold(f64::NEG_INFINITY, f64::max) - 0.5).floor();
        let (x0, x1) = ((x0.max(0.0)) as i64, (x1.min((n - 1) as f64)) as i64);
        let (y0, y1) = ((y0.max(0.0)) as i64, (y1.min((n - 1) as f64)) as i64);
        // Perspective: 1/d is linear on the map; orthographic: d is.
        let z = t.map(|v| if self.ortho { v.2 } else { 1.0 / v.2 });
        let inv = 1.0 / area;
        for y in y0..=y1 {
            let py = y as f64 + 0.5;
            for x in x0..=x1 {
                let px = x as f64 + 0.5;
                let e = |a: (f64, f64, f64), b: (f64, f64, f64)| {
                    ((b.0 - a.0) * (py - a.1) - (b.1 - a.1) * (px - a.0)) * inv
                };
                let (b0, b1, b2) = (e(t[1], t[2]), e(t[2], t[0]), e(t[0], t[1]));
                if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                    continue;
                }
                let zi = b0 * z[0] + b1 * z[1] + b2 * z[2];
                let d = if self.ortho { zi } else { 1.0 / zi } as f32;
                let o = &mut self.depth[(y * n + x) as usize];
                if d < *o {
                    *o = d;
                }
            }
        }
    }

    /// Filtered visibility of view-space point `q` (texel size-scaled
    /// slope `tan θ` given).
    fn visibility(&self, q: DVec3, tan: f64, s: &Shadow) -> f32 {
        let (u, v, d) = self.project(q);
        if !self.ortho && d <= self.near {
            return 1.0;
        }
        let n = self.size as f64;
        if !(u >= 0.0 && u <= n && v >= 0.0 && v <= n) {
            return 1.0;
        }
        let test = (d - s.bias as f64 - s.slope_bias as f64 * self.texel(d) * tan) as f32;
        let size = self.size as i64;
        let at = |x: i64, y: i64| {
            self.depth[(y.clamp(0, size - 1) * size + x.clamp(0, size - 1)) as usize]
        };
        let r = s.pcf as f64;
        if r < 0.5 {
            return (test <= at(u.floor() as i64, v.floor() as i64)) as u32 as f32;
        }
        let (i0, i1) = ((u - 0.5 - r).ceil() as i64, (u - 0.5 + r).floor() as i64);
        let (j0, j1) = ((v - 0.5 - r).ceil() as i64, (v - 0.5 + r).floor() as i64);
        let (mut lit, mut all) = (0.0f64, 0.0f64);
        for j in j0..=j1 {
            let wy = 1.0 - ((j as f64 + 0.5 - v).abs() / r);
            if wy <= 0.0 {
                continue;
            }
            for i in i0..=i1 {
                let wx = 1.0 - ((i as f64 + 0.5 - u).abs() / r);
                if wx <= 0.0 {
                    continue;
                }
                let w = wx * wy;
                all += w;
                if test <= at(i, j) {
                    lit += w;
                }
            }
        }
        if all > 0.0 {
            (lit / all) as f32
        } else {
            1.0
        }
    }
}

impl ShadowMap {
    /// The visibility of world point `p` with unit normal `n` from the
    /// light at `to_light` (unit, towards the light).
    pub(super) fn visibility(&self, p: Vec3, n: Vec3, to_light: Vec3) -> f32 {
        let c = n.dot(to_light).abs().max(0.1) as f64;
        let tan = (1.0 - c * c).max(0.0).sqrt() / c;
        let p = p.as_dvec3();
        let view = match self.cube {
            None => &self.views[0],
            Some(pos) => {
                let d = p - pos;
                let a = d.abs();
                let face = if a.x >= a.y && a.x >= a.z {
                    (d.x < 0.0) as usize
                } else if a.y >= a.z {
                    2 + (d.y < 0.0) as usize
                } else {
                    4 + (d.z < 0.0) as usize
                };
                &self.views[face]
            }
        };
        view.visibility(
            view.view_from_world.transform_point3(p),
            tan,
            &self.settings,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Mesh;
    use crate::scene::Object;
    use glam::Vec2;

    /// A UV sphere of radius `r` at `c` (the shape only).
    fn sphere(c: Vec3, r: f32) -> Mesh {
        let (nu, nv) = (64u32, 32u32);
        let mut m = Mesh::default();
        for j in 0..=nv {
            let th = std::f32::consts::PI * j as f32 / nv as f32;
            for i in 0..=nu {
                let ph = 2.0 * std::f32::consts::PI * i as f32 / nu as f32;
                let d = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                m.positions.push(c + r * d);
                m.normals.push(d);
                m.uvs.push(Vec2::ZERO);
            }
        }
        for j in 0..nv {
            for i in 0..nu {
                let a = j * (nu + 1) + i;
                let b = a + nu + 1;
                m.indices.push([a, b, a + 1]);
                m.indices.push([a + 1, b, b + 1]);
            }
        }
        m
    }

    fn scene_with(light: Light) -> Scene {
        let mut s = Scene::default();
        let plane = Mesh {
            positions: vec![
                Vec3::new(-4.0, 0.0, -4.0),
                Vec3::new(4.0, 0.0, -4.0),
                Vec3::new(4.0, 0.0, 4.0),
                Vec3::new(-4.0, 0.0, 4.0),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![Vec2::ZERO; 4],
            indices: vec![[0, 2, 1], [0, 3, 2]],
            ..Default::default()
        };
        for (name, mesh) in [
            ("plane", plane),
            ("ball", sphere(Vec3::new(0.0, 2.0, 0.0), 1.0)),
        ] {
            s.objects.push(Object {
                name: name.into(),
                mesh,
                material: 0,
            });
        }
        s.lights.push(light);
        s
    }

    /// Sphere of radius 1 at height 2 over the plane y = 0; a directional
    /// light straight down casts a disk of radius 1 (the sphere's silhouette;
    /// the polygon sphere's is within 0.0013 of it) centred under it.
    #[test]
    fn a_directional_light_puts_the_sphere_shadow_under_it_within_a_texel() {
        let shadow = Shadow {
            map_size: 256,
            bias: 0.01,
            slope_bias: 0.0,
            pcf: 0.0,
        };
        let s = scene_with(Light {
            kind: LightKind::Directional { direction: Vec3::Y },
            shadow: Some(shadow),
            ..Default::default()
        });
        let maps = build(&s);
        let map = maps[0].as_ref().unwrap();
        let texel = map.views[0].texel(0.0);
        // Bounds: x, z in ±4, y 0..3: the radius is √(64 + 64 + 9)/2 = 5.85.
        assert!(
            (texel - 2.0 * 5.852_349_955 / 256.0).abs() < 1e-6,
            "{texel}"
        );
        let vis = |x: f32, z: f32| map.visibility(Vec3::new(x, 0.0, z), Vec3::Y, Vec3::Y);
        for k in 0..64 {
            let a = k as f32 * std::f32::consts::TAU / 64.0;
            let (dx, dz) = (a.cos(), a.sin());
            let inside = 1.0 - 1.5 * texel as f32;
            let outside = 1.0 + 1.5 * texel as f32;
            assert_eq!(
                vis(inside * dx, inside * dz),
                0.0,
                "angle {a}: inside the disk"
            );
            assert_eq!(vis(outside * dx, outside * dz), 1.0, "angle {a}: outside");
        }
        assert_eq!(vis(0.0, 0.0), 0.0);
        assert_eq!(vis(3.0, -3.0), 1.0);
    }

    /// A point light at (0, 4, 0), 2 above the sphere's centre: the cone of
    /// rays grazing the sphere has half angle asin(1/2) = 30°, and meets
    /// the plane y = 0 at r = 4 tan 30° = 2.309.
    #[test]
    fn a_point_light_casts_the_analytic_cone_through_its_cube_map() {
        let shadow = Shadow {
            map_size: 512,
            bias: 0.01,
            slope_bias: 0.0,
            pcf: 0.0,
        };
        let s = scene_with(Light {
            kind: LightKind::Point {
                position: Vec3::new(0.0, 4.0, 0.0),
            },
            shadow: Some(shadow),
            ..Default::default()
        });
        let maps = build(&s);
        let map = maps[0].as_ref().unwrap();
        assert_eq!(map.views.len(), 6);
        let edge = 4.0 * (30f32).to_radians().tan();
        let light = Vec3::new(0.0, 4.0, 0.0);
        let vis = |x: f32, z: f32| {
            let p = Vec3::new(x, 0.0, z);
            map.visibility(p, Vec3::Y, (light - p).normalize())
        };
        // A texel of the −y face at depth 4 is 2 · 4 / 512 world units; on
        // the plane near the edge it stretches by 1/cos²(30°) = 4/3.
        let texel = 2.0 * 4.0 / 512.0 * 4.0 / 3.0;
        for k in 0..32 {
            let a = k as f32 * std::f32::consts::TAU / 32.0;
            let (dx, dz) = (a.cos(), a.sin());
            let (i, o) = (edge - 1.5 * texel, edge + 1.5 * texel);
            assert_eq!(vis(i * dx, i * dz), 0.0, "angle {a}");
            assert_eq!(vis(o * dx, o * dz), 1.0, "angle {a}");
        }
    }
}
