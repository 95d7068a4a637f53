//! Polygons to triangles: Newell's normal of a face, and ear clipping in
//! the plane of that normal (a fan where no ear is left).

use super::parse::Corner;
use crate::geometry::face_normal;
use glam::{DVec2, DVec3};

/// Newell's normal of a polygon (twice its area long; exact for planar ones).
pub(super) fn newell(cs: &[Corner], positions: &[DVec3]) -> DVec3 {
    if cs.len() == 3 {
        let [a, b, c] = [0, 1, 2].map(|k| positions[cs[k].v as usize]);
        return face_normal(a, b, c);
    }
    let mut n = DVec3::ZERO;
    for k in 0..cs.len() {
        let p = positions[cs[k].v as usize];
        let q = positions[cs[(k + 1) % cs.len()].v as usize];
        n += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

/// Triangulates a face by ear clipping in the plane of its normal, keeping
/// the corner order's orientation; a polygon with no ear left (degenerate
/// or self-intersecting) is finished as a fan. Output: corner triples.
pub(super) fn triangulate(
    cs: &[Corner],
    positions: &[DVec3],
    normal: DVec3,
    out: &mut Vec<[usize; 3]>,
) {
    out.clear();
    let n = cs.len();
    if n == 3 {
        out.push([0, 1, 2]);
        return;
    }
    // Project onto the plane of the two axes other than the normal's largest.
    let a = normal.abs();
    let (ix, iy) = if a.x >= a.y && a.x >= a.z {
        (1, 2)
    } else if a.y >= a.z {
        (2, 0)
    } else {
        (0, 1)
    };
    let sign = normal[3 - ix - iy].signum();
    let p2: Vec<DVec2> = cs
        .iter()
        .map(|c| {
            let p = positions[c.v as usize];
            DVec2::new(p[ix], p[iy])
        })
        .collect();
    let cross = |o: DVec2, a: DVec2, b: DVec2| sign * (a - o).perp_dot(b - o);
    let mut ring: Vec<usize> = (0..n).collect();
    let mut guard = 0;
    while ring.len() > 3 && guard < n * n {
        guard += 1;
        let m = ring.len();
        let mut clipped = false;
        for k in 0..m {
            let (i0, i1, i2) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            let (p, q, r) = (p2[i0], p2[i1], p2[i2]);
            if cross(p, q, r) <= 0.0 {
                continue;
            }
            let inside = ring.iter().any(|&j| {
                j != i0
                    && j != i1
                    && j != i2
                    && cross(p, q, p2[j]) >= 0.0
                    && cross(q, r, p2[j]) >= 0.0
                    && cross(r, p, p2[j]) >= 0.0
            });
            if !inside {
                out.push([i0, i1, i2]);
                ring.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    for k in 1..ring.len() - 1 {
        out.push([ring[0], ring[k], ring[k + 1]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::obj::parse::NONE;

    fn corners(n: usize) -> Vec<Corner> {
        (0..n as u32)
            .map(|v| Corner {
                v,
                vt: NONE,
                vn: NONE,
            })
            .collect()
    }

    fn area(tris: &[[usize; 3]], p: &[DVec3]) -> f64 {
        tris.iter()
            .map(|t| face_normal(p[t[0]], p[t[1]], p[t[2]]).length() / 2.0)
            .sum()
    }

    #[test]
    fn ear_clipping_keeps_a_concave_polygon_inside() {
        // An L shape (area 3) in the xz plane, counter-clockwise seen from +y.
        let p: Vec<DVec3> = [
            (2., 0.),
            (2., -1.),
            (1., -1.),
            (1., -2.),
            (0., -2.),
            (0., 0.),
        ]
        .iter()
        .map(|&(x, z)| DVec3::new(x, 0.0, z))
        .collect();
        let cs = corners(p.len());
        let n = newell(&cs, &p);
        assert!(n.y > 0.0, "{n}");
        assert!((n.length() / 2.0 - 3.0).abs() < 1e-12);
        let mut out = Vec::new();
        triangulate(&cs, &p, n, &mut out);
        assert_eq!(out.len(), 4);
        // Exact cover: the areas add up and every triangle faces +y.
        assert!((area(&out, &p) - 3.0).abs() < 1e-12);
        for t in &out {
            assert!(face_normal(p[t[0]], p[t[1]], p[t[2]]).y > 0.0, "{t:?}");
        }
    }
}
