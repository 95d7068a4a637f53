//! Tangent frames for bump and normal mapping.
//!
//! Two kinds of frame, for two techniques (see `docs/normal-maps.md`):
//!
//! - [`uv_derivatives`]: the surface derivatives `(P_u, P_v) = (dP/du,
//!   dP/dv)` with their lengths, as Blinn's bump mapping needs them
//!   (`N' = N + (h_u (N × P_v) + h_v (P_u × N)) / |N|`). Per triangle from
//!   positions and uvs, smoothed per vertex.
//! - [`mikktspace`]: MikkTSpace tangents (unit, with the bitangent's sign),
//!   the frame that Blender, Substance and glTF exporters bake normal maps
//!   in.
//!
//! Texture coordinates in parvo have v growing down the image (row 0 is
//! v = 0, as in glTF). The tangent-space normal-map convention of
//! OpenGL, Blender and glTF has +Y pointing *up* the image. [`mikktspace`]
//! therefore runs the algorithm on `(u, −v)`: its bitangent
//! `b = w · (n × t)` points up the image (along `−dP/dv`), which is the
//! axis the green channel of an OpenGL-convention map is read along — the
//! same frame as a glTF `TANGENT` attribute.

use crate::geometry::Mesh;
use glam::{DVec2, DVec3, Vec3, Vec4};

/// Per triangle and corner, the surface derivatives `[dP/du, dP/dv]`
/// (world units per texture unit; Blinn's bump mapping needs their
/// lengths).
///
/// Per triangle, with `e1 = P1 − P0`, `e2 = P2 − P0`, `(du1, dv1) = uv1 −
/// uv0`, `(du2, dv2) = uv2 − uv0` and `det = du1 dv2 − du2 dv1`:
/// `P_u = (dv2 e1 − dv1 e2) / det`, `P_v = (du1 e2 − du2 e1) / det` (the
/// 2x2 system `e = du P_u + dv P_v` solved exactly). Each corner then gets
/// the corner-angle-weighted average over the triangles that share its
/// vertex index *and have the same uv orientation* (sign of `det`), so a
/// mirror seam that shares vertices does not cancel to zero. The averages
/// are projected onto the tangent plane of the vertex normal; lengths are
/// kept (not normalised).
///
/// Never NaN: a triangle with zero uv area (or zero area) contributes
/// nothing; a corner whose average is degenerate falls back to its own
/// triangle's derivatives, then to a frame built from the normal (an
/// orthonormal pair around `n`, scaled by the square root of the
/// triangle's area) so the lookups still see a finite, tangent frame.
pub fn uv_derivatives(mesh: &Mesh) -> Vec<[[Vec3; 2]; 3]> {
    let nv = mesh.positions.len();
    let pos = |i: u32| mesh.positions[i as usize].as_dvec3();
    let uv = |i: u32| {
        mesh.uvs
            .get(i as usize)
            .map_or(DVec2::ZERO, |t| t.as_dvec2())
    };
    let normal = |i: u32| {
        mesh.normals
            .get(i as usize)
            .map_or(DVec3::ZERO, |n| n.as_dvec3())
    };

    // Per triangle: derivatives, orientation, and corner angles.
    struct Tri {
        d: Option<[DVec3; 2]>,
        positive: bool,
        angles: [f64; 3],
        area: f64,
    }
    let tris: Vec<Tri> = mesh
        .indices
        .iter()
        .map(|t| {
            let p = t.map(pos);
            let w = t.map(uv);
            let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
            let (d1, d2) = (w[1] - w[0], w[2] - w[0]);
            let det = d1.x * d2.y - d2.x * d1.y;
            // Zero uv area relative to the uv edge lengths: no derivatives.
            let scale = d1.length() * d2.length();
            let d = if det.abs() > 1e-9 * scale && scale > 0.0 {
                let pu = (e1 * d2.y - e2 * d1.y) / det;
                let pv = (e2 * d1.x - e1 * d2.x) / det;
                (pu.is_finite() && pv.is_finite()).then_some([pu, pv])
            } else {
                None
            };
            let angle = |a: DVec3, b: DVec3| {
                let (la, lb) = (a.length(), b.length());
                if la > 0.0 && lb > 0.0 {
                    (a.dot(b) / (la * lb)).clamp(-1.0, 1.0).acos()
                } else {
                    0.0
                }
            };
            Tri {
                d,
                positive: det >= 0.0,
                angles: [
                    angle(e1, e2),
                    angle(p[2] - p[1], p[0] - p[1]),
                    angle(p[0] - p[2], p[1] - p[2]),
                ],
                area: 0.5 * e1.cross(e2).length(),
            }
        })
        .collect();

    // Per vertex and orientation: weighted sums.
    let mut sums = vec![[[DVec3::ZERO; 2]; 2]; nv];
    let mut weights = vec![[0.0f64; 2]; nv];
    for (t, tri) in mesh.indices.iter().zip(&tris) {
        let Some([pu, pv]) = tri.d else { continue };
        let side = tri.positive as usize;
        for (k, &i) in t.iter().enumerate() {
            let w = tri.angles[k];
            sums[i as usize][side][0] += w * pu;
            sums[i as usize][side][1] += w * pv;
            weights[i as usize][side] += w;
        }
    }

    mesh.indices
        .iter()
        .zip(&tris)
        .map(|(t, tri)| {
            let mut out = [[Vec3::ZERO; 2]; 3];
            for (k, &i) in t.iter().enumerate() {
                let n = normal(i);
                let project = |d: [DVec3; 2]| d.map(|v| v - n * n.dot(v));
                let vi = i as usize;
                // The vertex's own orientation group; for a triangle without
                // derivatives, the heavier group.
                let side = match tri.d {
                    Some(_) => tri.positive as usize,
                    None => (weights[vi][1] >= weights[vi][0]) as usize,
                };
                let avg = (weights[vi][side] > 0.0)
                    .then(|| sums[vi][side].map(|s| s / weights[vi][side]))
                    .map(project);
                let own = tri.d.map(project);
                let frame = [avg, own]
                    .into_iter()
                    .flatten()
                    .find(is_frame)
                    .unwrap_or_else(|| normal_frame(n, tri.area.sqrt()));
                out[k] = frame.map(|v| v.as_vec3());
            }
            out
        })
        .collect()
}

/// Whether `d` spans a plane: finite and not (nearly) parallel.
fn is_frame(d: &[DVec3; 2]) -> bool {
    let c = d[0].cross(d[1]).length();
    c.is_finite() && c > 1e-12 * d[0].length() * d[1].length() && c > 0.0
}

/// An orthonormal pair `(t, b)` around the unit normal `n`, `t × b = n`
/// (Duff et al. 2017, "Building an orthonormal basis, revisited"); for a
/// zero normal, `(x, z)`.
fn orthonormal_pair(n: DVec3) -> (DVec3, DVec3) {
    let n = n.normalize_or_zero();
    if n == DVec3::ZERO {
        return (DVec3::X, DVec3::Z);
    }
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = DVec3::new(b, sign + n.y * n.y * a, -n.y);
    (t, bt)
}

/// The fallback derivatives: an orthonormal pair around `n` of length
/// `len` (1 when `len` is zero or not finite).
fn normal_frame(n: DVec3, len: f64) -> [DVec3; 2] {
    let len = if len.is_finite() && len > 0.0 {
        len
    } else {
        1.0
    };
    let (t, b) = orthonormal_pair(n);
    [t * len, b * len]
}

/// Per triangle and corner, MikkTSpace tangents: `xyz` unit and
/// perpendicular to the corner's normal, `w = ±1` with the bitangent
/// `b = w · (n × t)`. `b` points up the image (along `−dP/dv` in parvo's
/// v-down texture coordinates), as in Blender, Substance and glTF: read
/// the green channel of an OpenGL-convention map along `b`.
///
/// `mesh.tangents` (per vertex, e.g. glTF's TANGENT) is used when it has
/// one entry per vertex; otherwise the tangents are generated with the
/// `mikktspace` crate (Mikkelsen's reference algorithm) on `(u, −v)`.
/// Computed on the world-space mesh: the same as object space under
/// rotation, translation and uniform scale. Triangles the algorithm cannot
/// handle (zero area, zero uv area with no neighbours to borrow from) get
/// a finite frame around the normal; the result never holds NaN.
pub fn mikktspace(mesh: &Mesh) -> Vec<[Vec4; 3]> {
    let normal = |i: u32| mesh.normals.get(i as usize).copied().unwrap_or(Vec3::ZERO);
    let mut out: Vec<[Vec4; 3]> =
        if !mesh.tangents.is_empty() && mesh.tangents.len() == mesh.positions.len() {
            mesh.indices
                .iter()
                .map(|t| t.map(|i| mesh.tangents[i as usize]))
                .collect()
        } else {
            generate(mesh)
        };
    for (t, corners) in mesh.indices.iter().zip(out.iter_mut()) {
        for (k, &i) in t.iter().enumerate() {
            corners[k] = sanitize(corners[k], normal(i));
        }
    }
    out
}

/// Makes a tangent unit and perpendicular to `n` with `w = ±1`; a zero or
/// non-finite tangent becomes the [`orthonormal_pair`] frame.
fn sanitize(t: Vec4, n: Vec3) -> Vec4 {
    let w = if t.w < 0.0 { -1.0 } else { 1.0 };
    let n = n.as_dvec3().normalize_or_zero();
    let v = t.truncate().as_dvec3();
    let v = (v - n * n.dot(v)).normalize_or_zero();
    let v = if v == DVec3::ZERO || !v.is_finite() {
        orthonormal_pair(n).0
    } else {
        v
    };
    v.as_vec3().extend(w)
}

/// The `mikktspace` crate's view of a mesh: only triangles it can handle
/// (three distinct positions; the crate underflows when all are
/// degenerate), with v negated.
struct Geometry<'a> {
    mesh: &'a Mesh,
    faces: Vec<usize>,
    out: Vec<[Vec4; 3]>,
}

impl mikktspace::Geometry for Geometry<'_> {
    fn num_faces(&self) -> usize {
        self.faces.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        let i = self.mesh.indices[self.faces[face]][vert] as usize;
        self.mesh.positions[i].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        let i = self.mesh.indices[self.faces[face]][vert] as usize;
        self.mesh
            .normals
            .get(i)
            .copied()
            .unwrap_or(Vec3::ZERO)
            .to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let i = self.mesh.indices[self.faces[face]][vert] as usize;
        let t = self.mesh.uvs.get(i).copied().unwrap_or_default();
        [t.x, -t.y]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.out[self.faces[face]][vert] = Vec4::from_array(tangent);
    }
}

fn generate(mesh: &Mesh) -> Vec<[Vec4; 3]> {
    let faces: Vec<usize> = mesh
        .indices
        .iter()
        .enumerate()
        .filter(|(_, t)| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            a != b && b != c && a != c && (a.is_finite() && b.is_finite() && c.is_finite())
        })
        .map(|(f, _)| f)
        .collect();
    let mut g = Geometry {
        mesh,
        faces,
        // Zero: `sanitize` replaces what the algorithm does not set.
        out: vec![[Vec4::ZERO; 3]; mesh.indices.len()],
    };
    if !g.faces.is_empty() {
        // `false` only for an empty input, excluded above.
        let _ = mikktspace::generate_tangents(&mut g);
    }
    g.out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{plane, uv_sphere};
    use crate::math::Transform;
    use glam::{DVec2, Vec2};

    fn mesh(positions: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[[u32; 3]]) -> Mesh {
        let n = {
            let p: Vec<Vec3> = positions.iter().map(|&p| Vec3::from(p)).collect();
            let f = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            vec![f; p.len()]
        };
        Mesh {
            positions: positions.iter().map(|&p| p.into()).collect(),
            normals: n,
            uvs: uvs.iter().map(|&t| t.into()).collect(),
            indices: indices.to_vec(),
            tangents: vec![],
        }
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol * b.length().max(1.0)
    }

    #[test]
    fn plane_derivatives_are_the_hand_computed_ones() {
        // 4 x 2 plane, uv repeat (2, 0.5): u = (x/4 + 1/2) 2, v = (z/2 + 1/2) 0.5,
        // so dP/du = (4/2, 0, 0) = (2, 0, 0) and dP/dv = (0, 0, 2/0.5) = (0, 0, 4).
        let m = plane(DVec2::new(4.0, 2.0), DVec2::new(2.0, 0.5)).place(&Transform::default());
        let d = uv_derivatives(&m);
        assert_eq!(d.len(), 2);
        for corner in d.iter().flatten() {
            assert!(
                close(corner[0], Vec3::new(2.0, 0.0, 0.0), 1e-6),
                "{corner:?}"
            );
            assert!(
                close(corner[1], Vec3::new(0.0, 0.0, 4.0), 1e-6),
                "{corner:?}"
            );
        }
    }

    #[test]
    fn sheared_uvs_solve_the_2x2_system() {
        // P0 = 0, P1 = (1, 0, 0), P2 = (0, 1, 0); uv0 = 0, uv1 = (2, 1), uv2 = (0, 4).
        // e1 = 2 Pu + 1 Pv, e2 = 4 Pv  =>  Pv = (0, 1/4, 0), Pu = (e1 - Pv)/2 = (1/2, -1/8, 0).
        let m = mesh(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0.0, 0.0], [2.0, 1.0], [0.0, 4.0]],
            &[[0, 1, 2]],
        );
        for c in uv_derivatives(&m)[0] {
            assert!(close(c[0], Vec3::new(0.5, -0.125, 0.0), 1e-6), "{c:?}");
            assert!(close(c[1], Vec3::new(0.0, 0.25, 0.0), 1e-6), "{c:?}");
        }
    }

    #[test]
    fn degenerate_uvs_give_finite_tangent_frames() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        for uvs in [
            [[0.5, 0.5]; 3],                        // all the same
            [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]],   // collinear
            [[0.0, 0.0], [0.0, 0.0], [1e-30, 0.0]], // tiny
        ] {
            let m = mesh(&p, &uvs, &[[0, 1, 2]]);
            for c in uv_derivatives(&m)[0] {
                assert!(c[0].is_finite() && c[1].is_finite(), "{uvs:?}: {c:?}");
                let n = c[0].cross(c[1]);
                assert!(n.length() > 0.1, "{uvs:?}: frame spans the plane");
                assert!(n.normalize().dot(Vec3::Z).abs() > 0.999, "tangent plane");
            }
            for t in mikktspace(&m)[0] {
                assert!(t.is_finite(), "{uvs:?}: {t:?}");
                assert!((t.truncate().length() - 1.0).abs() < 1e-5);
                assert!(t.truncate().dot(Vec3::Z).abs() < 1e-5);
                assert!(t.w == 1.0 || t.w == -1.0);
            }
        }
        // Zero-area triangles (all positions equal): still finite.
        let m = mesh(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            &[[0, 0, 0], [1, 1, 2]],
        );
        for c in uv_derivatives(&m).iter().flatten() {
            assert!(c[0].is_finite() && c[1].is_finite());
            assert!(c[0].cross(c[1]).length() > 0.0);
        }
        assert!(mikktspace(&m).iter().flatten().all(|t| t.is_finite()));
    }

    #[test]
    fn mirrored_uvs_do_not_cancel_across_a_shared_seam() {
        // Two triangles sharing the edge 1-2 (vertices shared), uvs mirrored
        // across it: u runs +x on the left, −x on the right.
        //   0 (-1,0)   1 (0,0) top    3 (1,0)
        //              2 (0,1)
        let m = Mesh {
            positions: vec![
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            uvs: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [1, 3, 2]],
            tangents: vec![],
        };
        let d = uv_derivatives(&m);
        // Left: Pu = +x, Pv = +y; right: Pu = −x, Pv = +y, at every corner,
        // the shared ones included.
        for c in d[0] {
            assert!(close(c[0], Vec3::X, 1e-6), "{c:?}");
            assert!(close(c[1], Vec3::Y, 1e-6), "{c:?}");
        }
        for c in d[1] {
            assert!(close(c[0], Vec3::NEG_X, 1e-6), "{c:?}");
            assert!(close(c[1], Vec3::Y, 1e-6), "{c:?}");
        }
        let t = mikktspace(&m);
        for (tri, sign) in [(0, 1.0), (1, -1.0)] {
            for c in t[tri] {
                assert!(close(c.truncate(), Vec3::X * sign, 1e-5), "{tri}: {c:?}");
                // b = w n × t points up the image (−v): −y here.
                let b = c.w * Vec3::Z.cross(c.truncate());
                assert!(close(b, Vec3::NEG_Y, 1e-5), "{tri}: {c:?}");
            }
        }
    }

    #[test]
    fn mikktspace_on_the_plane_is_u_and_image_up() {
        let m = plane(DVec2::new(4.0, 2.0), DVec2::new(1.0, 1.0)).place(&Transform::default());
        for c in mikktspace(&m).iter().flatten() {
            assert!(close(c.truncate(), Vec3::X, 1e-6), "{c:?}");
            // Up the image is −v = −z.
            assert!(close(c.w * Vec3::Y.cross(c.truncate()), Vec3::NEG_Z, 1e-6));
        }
    }

    #[test]
    fn given_tangents_are_used() {
        let mut m = plane(DVec2::ONE, DVec2::ONE).place(&Transform::default());
        let t = Vec4::new(0.0, 0.0, 2.0, -1.0);
        m.tangents = vec![t; 4];
        for c in mikktspace(&m).iter().flatten() {
            assert_eq!(*c, Vec4::new(0.0, 0.0, 1.0, -1.0));
        }
    }

    #[test]
    fn sphere_frames_are_orthonormal_and_follow_the_parametrisation() {
        // uv_sphere: p = r (sin θ cos φ, cos θ, sin θ sin φ), u = φ/2π, v = θ/π,
        // so P_u = 2π r sin θ (−sin φ, 0, cos φ), P_v = π r (cos θ cos φ, −sin θ, cos θ sin φ).
        let r = 2.0;
        let (slices, stacks) = (64, 32);
        let m = uv_sphere(glam::DVec3::ZERO, r, slices, stacks).place(&Transform::default());
        let d = uv_derivatives(&m);
        let t = mikktspace(&m);
        let mut checked = 0;
        for (f, tri) in m.indices.iter().enumerate() {
            for (k, &i) in tri.iter().enumerate() {
                let n = m.normals[i as usize];
                let uv = m.uvs[i as usize].as_dvec2();
                let (th, ph) = (std::f64::consts::PI * uv.y, std::f64::consts::TAU * uv.x);
                // MikkTSpace: orthonormal everywhere, poles included.
                let tk = t[f][k];
                assert!((tk.truncate().length() - 1.0).abs() < 1e-5, "{tk:?}");
                assert!(tk.truncate().dot(n).abs() < 1e-5, "t ⟂ n: {tk:?}");
                assert!(tk.w == 1.0 || tk.w == -1.0);
                assert!(d[f][k][0].is_finite() && d[f][k][1].is_finite());
                if th.sin() < 0.2 {
                    continue; // Near the poles the smoothed frame is a fan average.
                }
                let pu = glam::DVec3::new(-ph.sin(), 0.0, ph.cos())
                    * (std::f64::consts::TAU * r * th.sin());
                let pv = glam::DVec3::new(th.cos() * ph.cos(), -th.sin(), th.cos() * ph.sin())
                    * (std::f64::consts::PI * r);
                let (pu, pv) = (pu.as_vec3(), pv.as_vec3());
                // Chords of 1/64 and 1/32 of the circle: a few per mille
                // where the average is two-sided; on the seam (u = 0 or 1,
                // triangles on one side only) half a step off, sin(π/64), and first order.
                let seam = uv.x == 0.0 || uv.x == 1.0;
                let (tol, cos) = if seam { (0.1, 0.99) } else { (1.5e-2, 0.999) };
                assert!(close(d[f][k][0], pu, tol), "P_u {:?} vs {pu:?}", d[f][k][0]);
                assert!(close(d[f][k][1], pv, tol), "P_v {:?} vs {pv:?}", d[f][k][1]);
                assert!(tk.truncate().dot(pu.normalize()) > cos, "t along P_u");
                let b = tk.w * n.cross(tk.truncate());
                assert!(b.dot(-pv.normalize()) > cos, "b up the image");
                checked += 1;
            }
        }
        assert!(checked > 10_000, "{checked}");
    }
}
