//! `/api/inspect`: one pixel's lookup. The pixel's centre is cast as a ray
//! into the scene (the nearest triangle), its texture coordinate and exact
//! derivatives come from ray differentials on that triangle's plane (uv is
//! a projective function of the pixel on a planar triangle), and the
//! layer's sampler traces the lookup ([`parvo::Sampler::trace`]). Objects
//! with displacement are displaced first, as the renderer does
//! ([`parvo::displace`] with the same view), so the ray meets the surface
//! the image shows.

use parvo::glam::{DVec2, DVec3};
use parvo::{displace, Mesh, Scene, TexCoord2D, Texture, TextureMode, View};
use serde_json::{json, Value};
use std::borrow::Cow;

/// The ray through pixel (`x`, `y`) + 1/2: origin and the direction's
/// value and derivatives per pixel in x and y (world units).
fn pixel_ray(scene: &Scene, x: f64, y: f64) -> (DVec3, [DVec3; 3]) {
    let (w, h) = (scene.image.width as f64, scene.image.height as f64);
    let cam = scene.camera;
    let inv = (cam.projection(w / h) * cam.view()).inverse();
    // On the near plane, the point is an affine function of the pixel.
    let near = |px: f64, py: f64| {
        let ndc = DVec3::new(2.0 * px / w - 1.0, 1.0 - 2.0 * py / h, -1.0);
        inv.project_point3(ndc)
    };
    let (cx, cy) = (x + 0.5, y + 0.5);
    let p = near(cx, cy);
    let d = p - cam.eye;
    (cam.eye, [d, near(cx + 1.0, cy) - p, near(cx, cy + 1.0) - p])
}

/// Each object's mesh as the renderer draws it: displaced when its
/// material has displacement layers, else its own.
fn drawn_meshes(scene: &Scene) -> Result<Vec<Cow<'_, Mesh>>, String> {
    let (w, h) = (scene.image.width, scene.image.height);
    let cam = scene.camera;
    let view = View {
        clip_from_world: cam.projection(w as f64 / h as f64) * cam.view(),
        width: w,
        height: h,
    };
    scene
        .objects
        .iter()
        .map(|o| match scene.materials.get(o.material) {
            Some(m) if m.has_layer(TextureMode::Displacement) => {
                displace(&o.mesh, m, &scene.textures, &view)
                    .map(Cow::Owned)
                    .map_err(|e| format!("object `{}`: displacement: {e}", o.name))
            }
            _ => Ok(Cow::Borrowed(&o.mesh)),
        })
        .collect()
}

/// The nearest hit: object, triangle, distance along `d`.
fn nearest_hit(meshes: &[Cow<'_, Mesh>], o: DVec3, d: DVec3) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for (oi, mesh) in meshes.iter().enumerate() {
        let pos = &mesh.positions;
        for (ti, tri) in mesh.indices.iter().enumerate() {
            let [p0, p1, p2] = tri.map(|i| pos[i as usize].as_dvec3());
            // Möller-Trumbore.
            let (e1, e2) = (p1 - p0, p2 - p0);
            let pv = d.cross(e2);
            let det = e1.dot(pv);
            if det.abs() < 1e-300 {
                continue;
            }
            let tv = o - p0;
            let b1 = tv.dot(pv) / det;
            let qv = tv.cross(e1);
            let b2 = d.dot(qv) / det;
            let t = e2.dot(qv) / det;
            if b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || t <= 1.0 {
                continue; // t <= 1: before the near plane
            }
            if best.is_none_or(|b| t < b.2) {
                best = Some((oi, ti, t));
            }
        }
    }
    best
}

/// JSON of pixel (`x`, `y`): what it sees and, for texture layer `layer`
/// (default: the first image layer) of its material, the lookup's trace.
pub fn inspect(scene: &Scene, x: u32, y: u32, layer: Option<usize>) -> Result<Value, String> {
    let (o, [d, ddx, ddy]) = pixel_ray(scene, x as f64, y as f64);
    let meshes = drawn_meshes(scene)?;
    let Some((oi, ti, _)) = nearest_hit(&meshes, o, d) else {
        return Ok(json!({ "x": x, "y": y, "hit": false }));
    };
    let obj = &scene.objects[oi];
    let mesh: &Mesh = &meshes[oi];
    let tri = mesh.indices[ti];
    let [p0, p1, p2] = tri.map(|i| mesh.positions[i as usize].as_dvec3());
    let (e1, e2) = (p1 - p0, p2 - p0);
    let n = e1.cross(e2);
    // Ray differentials: P = o + t d with t = (p0 - o).n / d.n.
    let dn = d.dot(n);
    let t = (p0 - o).dot(n) / dn;
    let hit = o + d * t;
    let dpd = |dd: DVec3| t * (dd - d * (dd.dot(n) / dn));
    let (dpdx, dpdy) = (dpd(ddx), dpd(ddy));
    // Barycentrics: P - p0 = b1 e1 + b2 e2, so b1 = ((P - p0) x e2).n / |n|^2.
    let nn = n.dot(n);
    let bary = |v: DVec3| DVec2::new(v.cross(e2).dot(n) / nn, e1.cross(v).dot(n) / nn);
    let b = bary(hit - p0);
    let (bx, by) = (bary(dpdx), bary(dpdy));
    let material = scene.materials.get(obj.material);
    let mut out = json!({
        "x": x, "y": y, "hit": true,
        "object": obj.name,
        "triangle": ti,
        "material": scene.material_names.get(obj.material),
        "position": [hit.x, hit.y, hit.z],
    });
    if mesh.uvs.len() != mesh.positions.len() {
        out["uv"] = Value::Null;
        return Ok(out);
    }
    let [t0, t1, t2] = tri.map(|i| mesh.uvs[i as usize].as_dvec2());
    let (f1, f2) = (t1 - t0, t2 - t0);
    let uv = t0 + f1 * b.x + f2 * b.y;
    let duvdx = f1 * bx.x + f2 * bx.y;
    let duvdy = f1 * by.x + f2 * by.y;
    let mesh_tc = TexCoord2D {
        u: uv.x as f32,
        v: uv.y as f32,
        dudx: duvdx.x as f32,
        dvdx: duvdx.y as f32,
        dudy: duvdy.x as f32,
        dvdy: duvdy.y as f32,
    };
    out["mesh_uv"] = tc_json(&mesh_tc);
    let Some(m) = material else {
        return Ok(out);
    };
    out["layers"] = m
        .layers
        .iter()
        .map(|l| {
            json!({
                "mode": l.mode.name(),
                "texture": scene.texture_names.get(l.texture),
                "image": matches!(scene.textures.get(l.texture), Some(Texture::Image { .. })),
            })
        })
        .collect();
    let li = match layer {
        Some(i) if i < m.layers.len() => i,
        Some(i) => {
            return Err(format!(
                "layer={i}: the material has {} layer(s)",
                m.layers.len()
            ))
        }
        None => match m
            .layers
            .iter()
            .position(|l| matches!(scene.textures.get(l.texture), Some(Texture::Image { .. })))
        {
            Some(i) => i,
            None => return Ok(out),
        },
    };
    let l = &m.layers[li];
    let tc = l.uv.apply(mesh_tc);
    out["layer"] = json!(li);
    out["uv"] = tc_json(&tc);
    if let Some(Texture::Image { pyramid, sampler }) = scene.textures.get(l.texture) {
        let s = l.sampler.unwrap_or(*sampler);
        let tr = s.trace(pyramid, tc);
        let levels: Vec<[u32; 2]> = pyramid
            .levels()
            .iter()
            .map(|i| [i.width(), i.height()])
            .collect();
        out["texture"] = json!({
            "name": scene.texture_names.get(l.texture),
            "levels": levels,
        });
        let finite = |x: f32| if x.is_finite() { json!(x) } else { Value::Null };
        out["trace"] = json!({
            "filter": tr.filter.name(),
            "max_aniso": s.max_aniso,
            "lod_bias": s.lod_bias,
            "a": tr.a, "b": tr.b,
            "major": tr.major, "minor": tr.minor,
            "anisotropy": finite(tr.anisotropy),
            "lod": tr.lod,
            "filter_probes": tr.filter_probes,
            "texels": tr.texels,
            "probes": tr.probes.iter().map(|p| json!({
                "u": p.u, "v": p.v, "level": p.level, "weight": p.weight,
            })).collect::<Vec<_>>(),
        });
    }
    Ok(out)
}

fn tc_json(tc: &TexCoord2D) -> Value {
    json!({
        "u": tc.u, "v": tc.v,
        "dudx": tc.dudx, "dvdx": tc.dvdx, "dudy": tc.dudy, "dvdy": tc.dvdy,
    })
}
