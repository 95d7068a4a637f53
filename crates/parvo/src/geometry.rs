//! Triangle meshes and the primitives of the scene format (plane, box, UV
//! sphere, cylinder, torus), tessellated in f64 and rounded once to f32.

use crate::math::Transform;
use glam::{DVec2, DVec3, Vec2, Vec3, Vec4};
use std::f64::consts::PI;

/// A triangle mesh in f64, as generated or parsed, before it is placed in the world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Vertex normals (empty: computed from the faces when placed).
    pub normals: Vec<DVec3>,
    /// Vertex texture coordinates (empty: all zero).
    pub uvs: Vec<DVec2>,
    /// Triangles as vertex indices, counter-clockwise seen from the front.
    pub indices: Vec<[u32; 3]>,
}

/// A triangle mesh in world space, ready to render: one normal and one uv per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// World positions.
    pub positions: Vec<Vec3>,
    /// World normals (unit length).
    pub normals: Vec<Vec3>,
    /// Texture coordinates.
    pub uvs: Vec<Vec2>,
    /// Triangles (every index is in range).
    pub indices: Vec<[u32; 3]>,
    /// Per-vertex tangents for normal mapping (xyz unit, w = ±1 the
    /// bitangent's sign, `b = w · n × t`), as glTF's TANGENT attribute.
    /// Empty: computed with MikkTSpace when a material needs them.
    pub tangents: Vec<Vec4>,
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }
}

impl MeshData {
    /// Checks that every index is in range and that normals/uvs, if given,
    /// have one entry per vertex. Returns a message naming the problem.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if !self.normals.is_empty() && self.normals.len() != n {
            return Err(format!(
                "{} normals for {n} positions: expected one per vertex",
                self.normals.len()
            ));
        }
        if !self.uvs.is_empty() && self.uvs.len() != n {
            return Err(format!(
                "{} uvs for {n} positions: expected one per vertex",
                self.uvs.len()
            ));
        }
        for (t, tri) in self.indices.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(format!(
                    "triangle {t} uses vertex {i}, but there are only {n} vertices"
                ));
            }
        }
        let finite = self.positions.iter().all(|p| p.is_finite())
            && self.normals.iter().all(|p| p.is_finite())
            && self.uvs.iter().all(|p| p.is_finite());
        if !finite {
            return Err("mesh holds NaN or infinite numbers".into());
        }
        Ok(())
    }

    /// Places the mesh in the world: positions by `world_from_object`,
    /// normals by its inverse transpose (renormalised). Missing normals are
    /// computed as area-weighted averages of the face normals.
    pub fn place(&self, transform: &Transform) -> Mesh {
        let m = transform.world_from_object();
        let identity = transform.is_identity();
        let normal_m = m.inverse().transpose();
        let positions: Vec<DVec3> = if identity {
            self.positions.clone()
        } else {
            self.positions
                .iter()
                .map(|&p| m.transform_point3(p))
                .collect()
        };
        let normals: Vec<DVec3> = if self.normals.is_empty() {
            smooth_normals(&positions, &self.indices)
        } else if identity {
            self.normals.clone()
        } else {
            self.normals
                .iter()
                .map(|&n| normal_m.transform_vector3(n).normalize_or_zero())
                .collect()
        };
        let uvs = if self.uvs.is_empty() {
            vec![Vec2::ZERO; positions.len()]
        } else {
            self.uvs.iter().map(|uv| uv.as_vec2()).collect()
        };
        Mesh {
            positions: positions.iter().map(|p| p.as_vec3()).collect(),
            normals: normals.iter().map(|n| n.as_vec3()).collect(),
            uvs,
            indices: self.indices.clone(),
            tangents: Vec::new(),
        }
    }
}

/// The normal of triangle (a, b, c), counter-clockwise, twice its area long.
#[inline]
pub(crate) fn face_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

fn smooth_normals(positions: &[DVec3], indices: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in indices {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let f = face_normal(a, b, c);
        for &i in t {
            n[i as usize] += f;
        }
    }
    n.iter().map(|v| v.normalize_or_zero()).collect()
}

/// A plane at y = 0, `size.x` along x and `size.y` along z, centred at the
/// origin, normal +y. Vertices (−x, −z), (−x, +z), (+x, +z), (+x, −z),
/// triangles (0, 1, 2), (0, 2, 3); u = (x/size.x + 1/2) · repeat.x,
/// v = (z/size.y + 1/2) · repeat.y.
pub fn plane(size: DVec2, repeat: DVec2) -> MeshData {
    let (hx, hz) = (size.x / 2.0, size.y / 2.0);
    let corners = [(-hx, -hz), (-hx, hz), (hx, hz), (hx, -hz)];
    MeshData {
        positions: corners
            .iter()
            .map(|&(x, z)| DVec3::new(x, 0.0, z))
            .collect(),
        normals: vec![DVec3::Y; 4],
        uvs: corners
            .iter()
            .map(|&(x, z)| DVec2::new((x + hx) / size.x * repeat.x, (z + hz) / size.y * repeat.y))
            .collect(),
        indices: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// An axis-aligned box centred at the origin; 24 vertices (flat faces),
/// each face with uvs over [0, 1]².
pub fn cuboid(size: DVec3) -> MeshData {
    let h = size / 2.0;
    let mut m = MeshData::default();
    // (normal, u axis, v axis) per face; corner = n + (2u-1) ua + (2v-1) va.
    let faces = [
        (DVec3::X, DVec3::NEG_Z, DVec3::NEG_Y),
        (DVec3::NEG_X, DVec3::Z, DVec3::NEG_Y),
        (DVec3::Y, DVec3::X, DVec3::Z),
        (DVec3::NEG_Y, DVec3::X, DVec3::NEG_Z),
        (DVec3::Z, DVec3::X, DVec3::NEG_Y),
        (DVec3::NEG_Z, DVec3::NEG_X, DVec3::NEG_Y),
    ];
    for (n, ua, va) in faces {
        let base = m.positions.len() as u32;
        for (u, v) in [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)] {
            let p = n + (2.0 * u - 1.0) * ua + (2.0 * v - 1.0) * va;
            m.positions.push(p * h);
            m.normals.push(n);
            m.uvs.push(DVec2::new(u, v));
        }
        // Counter-clockwise seen from outside along n.
        let ccw = (ua).cross(va).dot(n) < 0.0;
        if ccw {
            m.indices.push([base, base + 1, base + 2]);
            m.indices.push([base, base + 2, base + 3]);
        } else {
            m.indices.push([base, base + 2, base + 1]);
            m.indices.push([base, base + 3, base + 2]);
        }
    }
    m
}

/// The UV sphere of SCENES.md: vertex (i, j), i = 0..=stacks, j = 0..=slices
/// (seam duplicated), θ = π i/stacks, φ = 2π j/slices,
/// n = (sin θ cos φ, cos θ, sin θ sin φ), p = centre + r n,
/// uv = (j/slices, i/stacks). Quad (i, j) gives (a, a+1, b) and
/// (a+1, b+1, b) with a = (slices+1) i + j, b = a + slices + 1; the first is
/// dropped on the top row and the second on the bottom row (poles).
pub fn uv_sphere(centre: DVec3, radius: f64, slices: u32, stacks: u32) -> MeshData {
    let mut m = MeshData::default();
    for i in 0..=stacks {
        let th = PI * i as f64 / stacks as f64;
        for j in 0..=slices {
            let ph = 2.0 * PI * j as f64 / slices as f64;
            let n = DVec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
            m.positions.push(centre + radius * n);
            m.normals.push(n);
            m.uvs.push(DVec2::new(
                j as f64 / slices as f64,
                i as f64 / stacks as f64,
            ));
        }
    }
    for i in 0..stacks {
        for j in 0..slices {
            let a = i * (slices + 1) + j;
            let b = a + slices + 1;
            if i != 0 {
                m.indices.push([a, a + 1, b]);
            }
            if i != stacks - 1 {
                m.indices.push([a + 1, b + 1, b]);
            }
        }
    }
    m
}

/// A cylinder around the y axis from y = −height/2 to +height/2; the side
/// has u = φ/2π, v = y from 0 (bottom) to 1 (top); caps (optional) are discs
/// with planar uvs.
pub fn cylinder(radius: f64, height: f64, slices: u32, caps: bool) -> MeshData {
    let mut m = MeshData::default();
    let h = height / 2.0;
    for k in 0..=1u32 {
        for j in 0..=slices {
            let ph = 2.0 * PI * j as f64 / slices as f64;
            let n = DVec3::new(ph.cos(), 0.0, -ph.sin());
            let y = if k == 0 { -h } else { h };
            m.positions.push(DVec3::new(radius * n.x, y, radius * n.z));
            m.normals.push(n);
            m.uvs.push(DVec2::new(j as f64 / slices as f64, k as f64));
        }
    }
    for j in 0..slices {
        let a = j;
        let b = j + slices + 1;
        m.indices.push([a, a + 1, b + 1]);
        m.indices.push([a, b + 1, b]);
    }
    if caps {
        for (y, n) in [(-h, DVec3::NEG_Y), (h, DVec3::Y)] {
            let centre = m.positions.len() as u32;
            m.positions.push(DVec3::new(0.0, y, 0.0));
            m.normals.push(n);
            m.uvs.push(DVec2::splat(0.5));
            for j in 0..=slices {
                let ph = 2.0 * PI * j as f64 / slices as f64;
                let (c, s) = (ph.cos(), -ph.sin());
                m.positions.push(DVec3::new(radius * c, y, radius * s));
                m.normals.push(n);
                m.uvs.push(DVec2::new(0.5 + 0.5 * c, 0.5 + 0.5 * s));
            }
            for j in 0..slices {
                let (p, q) = (centre + 1 + j, centre + 2 + j);
                if n.y > 0.0 {
                    m.indices.push([centre, p, q]);
                } else {
                    m.indices.push([centre, q, p]);
                }
            }
        }
    }
    m
}

/// A torus around the y axis: `major` radius of the ring, `minor` radius of
/// the tube; u runs around the ring, v around the tube.
pub fn torus(major: f64, minor: f64, slices: u32, sides: u32) -> MeshData {
    let mut m = MeshData::default();
    for j in 0..=slices {
        let ph = 2.0 * PI * j as f64 / slices as f64;
        let dir = DVec3::new(ph.cos(), 0.0, -ph.sin());
        for i in 0..=sides {
            let th = 2.0 * PI * i as f64 / sides as f64;
            let n = dir * th.cos() + DVec3::Y * th.sin();
            m.positions.push(dir * major + n * minor);
            m.normals.push(n);
            m.uvs.push(DVec2::new(
                j as f64 / slices as f64,
                i as f64 / sides as f64,
            ));
        }
    }
    let row = sides + 1;
    for j in 0..slices {
        for i in 0..sides {
            let a = j * row + i;
            let b = a + row;
            m.indices.push([a, b, b + 1]);
            m.indices.push([a, b + 1, a + 1]);
        }
    }
    m
}

/// An icosphere: the icosahedron with each face split into 4^`subdivisions`
/// triangles, projected on the sphere. Every vertex is shared by all its
/// triangles (a closed, watertight mesh: each edge belongs to exactly two
/// triangles), normal = the unit direction from the centre, uv = the
/// spherical mapping of [`uv_sphere`] (`u = φ/2π`, `v = θ/π`). Because the
/// vertices are shared, the uvs wrap across the seam at φ = 0: use it with
/// solid textures, or for closed-surface tests such as displacement
/// watertightness.
// Used by the displacement tests; a primitive for scenes to come.
#[cfg_attr(not(test), allow(dead_code))]
pub fn icosphere(centre: DVec3, radius: f64, subdivisions: u32) -> MeshData {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut dirs: Vec<DVec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut split = |a: u32, b: u32, dirs: &mut Vec<DVec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                dirs.push((dirs[a as usize] + dirs[b as usize]).normalize());
                (dirs.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = split(a, b, &mut dirs);
            let bc = split(b, c, &mut dirs);
            let ca = split(c, a, &mut dirs);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    MeshData {
        positions: dirs.iter().map(|&n| centre + radius * n).collect(),
        normals: dirs.clone(),
        uvs: dirs
            .iter()
            .map(|n| {
                let phi = n.z.atan2(n.x).rem_euclid(2.0 * PI);
                DVec2::new(phi / (2.0 * PI), n.y.clamp(-1.0, 1.0).acos() / PI)
            })
            .collect(),
        indices: faces,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_has_the_scenes_md_triangle_count() {
        let s = uv_sphere(DVec3::ZERO, 1.0, 64, 32);
        assert_eq!(s.positions.len(), 33 * 65);
        assert_eq!(s.indices.len(), 3968);
        // First triangle of row 1 is (a, a+1, b) with a = 65.
        assert_eq!(s.indices[64], [65, 66, 130]);
        assert_eq!(s.indices[0], [1, 66, 65]);
    }

    #[test]
    fn primitives_face_outwards() {
        for (name, m) in [
            ("box", cuboid(DVec3::ONE)),
            ("sphere", uv_sphere(DVec3::ZERO, 1.0, 16, 8)),
            ("cylinder", cylinder(1.0, 2.0, 16, true)),
            ("torus", torus(2.0, 0.5, 16, 8)),
        ] {
            m.validate().unwrap();
            for t in &m.indices {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let f = face_normal(a, b, c);
                if f.length() < 1e-12 {
                    continue;
                }
                let n =
                    m.normals[t[0] as usize] + m.normals[t[1] as usize] + m.normals[t[2] as usize];
                assert!(f.dot(n) > 0.0, "{name}: triangle {t:?} faces inwards");
            }
        }
    }

    #[test]
    fn plane_uvs_follow_the_formula() {
        let p = plane(DVec2::splat(200.0), DVec2::splat(100.0));
        assert_eq!(p.positions[1], DVec3::new(-100.0, 0.0, 100.0));
        assert_eq!(p.uvs[1], DVec2::new(0.0, 100.0));
        assert_eq!(p.uvs[3], DVec2::new(100.0, 0.0));
    }
}
