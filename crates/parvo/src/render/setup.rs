//! The vertex stage and triangle setup: displacement, tangent frames,
//! every vertex transformed and snapped once, clipping and snapping, then
//! per triangle that holds a sample the screen-space planes of `1/w` and
//! `attr/w` (and of the light sums for flat and Gouraud shading), and the
//! binning into tiles.

use super::frame::{
    TriSetup, A_N, A_P, A_U, A_V, F_B, F_PU, F_PV, F_T, L_AMB, L_DIFF, L_SPEC, NO_FRAME, N_ATTR,
    N_FRAME, N_LIT,
};
use super::plan::MaterialPlan;
use super::projector::projector_tint;
use crate::displace::{displace, View};
use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::light::PreparedLight;
use crate::raster::{self, Bins, Homogeneous, Plane, RasterTri};
use crate::scene::Scene;
use crate::shading::{light_sums_tinted, LightSums, ShadingMode};
use crate::tangent::{mikktspace, uv_derivatives};
use crate::texture::Texture;
use glam::{DMat4, DVec2, DVec3, DVec4, Vec3, Vec4};
use rayon::prelude::*;

const SETUP_CHUNK: usize = 1024;

/// The set-up triangles of a frame, binned into tiles.
pub(super) struct Triangles {
    pub(super) setups: Vec<TriSetup>,
    pub(super) lit: Vec<[Plane; N_LIT]>,
    pub(super) frames: Vec<[Plane; N_FRAME]>,
    pub(super) depth_planes: Vec<Plane>,
    /// Opaque triangles.
    pub(super) raster: Vec<RasterTri>,
    pub(super) bins: Bins,
    /// Transparent and cut-out triangles.
    pub(super) raster_t: Vec<RasterTri>,
    pub(super) bins_t: Bins,
    /// Scene triangles that snapped to something (degenerate, culled and
    /// clipped-away ones skipped), set up or not: those whose pieces hold
    /// no sample of the frame are counted but not kept.
    pub(super) snapped: usize,
    /// Whether a transparent or cut-out triangle snapped to something
    /// (the A-buffer is then needed, whether or not it holds a sample).
    pub(super) any_transparent: bool,
}

/// The vertex stage and triangle setup of `scene` seen through
/// `clip_from_world` from `eye`: displacement, tangent frames, every vertex
/// transformed once, then the planes of the triangles that hold one of the
/// samples `offsets` (of each pixel) in parallel chunks (concatenated in
/// order), split into opaque and transparent ones and binned.
pub(super) fn setup(
    scene: &Scene,
    plans: &[MaterialPlan],
    lights: &[PreparedLight],
    clip_from_world: DMat4,
    eye: Vec3,
    offsets: &[[i64; 2]],
) -> Result<Triangles> {
    let (width, height) = (scene.image.width, scene.image.height);

    // Displacement: tessellate and move the geometry first
    let dview = View {
        clip_from_world,
        width,
        height,
    };
    let displaced: Vec<Option<Mesh>> = scene
        .objects
        .par_iter()
        .map(|o| {
            let plan = &plans[o.material];
            if !plan.displace {
                return Ok(None);
            }
            displace(&o.mesh, &plan.m, &scene.textures, &dview)
                .map(Some)
                .map_err(|e| match e {
                    Error::Limits(m) => Error::Limits(format!("object `{}`: {m}", o.name)),
                    e => e,
                })
        })
        .collect::<Result<_>>()?;
    let meshes: Vec<&Mesh> = scene
        .objects
        .iter()
        .zip(&displaced)
        .map(|(o, d)| d.as_ref().unwrap_or(&o.mesh))
        .collect();

    // Tangent frames for the objects whose material perturbs normals
    let shading = scene.shading;
    let obj_frames: Vec<ObjectFrames> = scene
        .objects
        .par_iter()
        .zip(meshes.par_iter())
        .map(|(o, mesh)| {
            let plan = &plans[o.material];
            let phong = shading == ShadingMode::Phong;
            ObjectFrames {
                bump: (phong && plan.has_bump).then(|| uv_derivatives(mesh)),
                mikk: (phong && plan.has_normal_map).then(|| mikktspace(mesh)),
            }
        })
        .collect();

    // The vertex stage: each vertex transformed and snapped once, however
    // many triangles share it (written in parallel, first touch included).
    let post: Vec<Vec<PostVertex>> = meshes
        .iter()
        .map(|mesh| {
            mesh.positions
                .par_iter()
                .map(|p| PostVertex::new(clip_from_world, *p, width, height))
                .collect()
        })
        .collect();

    // Triangle setup, in parallel chunks, concatenated in order
    let ctx = SetupCtx {
        clip_from_world,
        width,
        height,
        offsets,
        cull: scene.cull_backfaces,
        mode: shading,
        lights,
        textures: &scene.textures,
        plans,
        eye,
        a_glob: scene.a_glob,
    };
    let work: Vec<(usize, usize, usize)> = meshes
        .iter()
        .enumerate()
        .flat_map(|(o, mesh)| {
            let n = mesh.indices.len();
            (0..n.div_ceil(SETUP_CHUNK))
                .map(move |c| (o, c * SETUP_CHUNK, ((c + 1) * SETUP_CHUNK).min(n)))
        })
        .collect();
    let chunks: Vec<SetupChunk> = work
        .par_iter()
        .map(|&(o, a, b)| {
            let obj = &scene.objects[o];
            let mesh = (meshes[o], post[o].as_slice());
            setup_chunk(&ctx, mesh, obj.material, &obj_frames[o], a, b)
        })
        .collect();
    drop(post);
    let snapped = chunks.iter().map(|c| c.snapped).sum();
    let any_transparent = chunks
        .iter()
        .any(|c| c.snapped > 0 && plans[c.material].transparent);
    // Each chunk's rasters split into opaque and transparent ones (in
    // order), then every array concatenated in order, written in parallel
    // straight into its exact-size result (growing these by doubling
    // copied every triangle's setup several times into fresh pages, and a
    // serial copy left one core faulting them in alone).
    let split: Vec<(Vec<RasterTri>, Vec<RasterTri>)> = chunks
        .par_iter()
        .map(|c| {
            let transparent =
                |t: &RasterTri| plans[c.setups[t.tri as usize].material as usize].transparent;
            c.rasters.iter().partition(|t| !transparent(t))
        })
        .collect();
    let base = starts(&chunks, |c| c.setups.len());
    let fbase = starts(&chunks, |c| c.frames.len());
    let setups = concat_par(
        &chunks,
        |c| &c.setups,
        |k, s| {
            let mut s = *s;
            if s.frame != NO_FRAME {
                s.frame += fbase[k] as u32;
            }
            s
        },
    );
    let lit = concat_par(&chunks, |c| &c.lit, |_, l| *l);
    let frames = concat_par(&chunks, |c| &c.frames, |_, f| *f);
    let depth_planes = concat_par(&chunks, |c| &c.depth, |_, d| *d);
    let rebase = |k: usize, t: &RasterTri| {
        let mut t = *t;
        t.tri += base[k] as u32;
        t
    };
    let raster = concat_par(&split, |s| &s.0, rebase);
    let raster_t = concat_par(&split, |s| &s.1, rebase);
    drop(split);
    drop(chunks);
    let bins = Bins::new(&raster, width, height);
    let bins_t = Bins::new(&raster_t, width, height);
    Ok(Triangles {
        setups,
        lit,
        frames,
        depth_planes,
        raster,
        bins,
        raster_t,
        bins_t,
        snapped,
        any_transparent,
    })
}

/// Where each of `parts` starts in their concatenation, `len` long each.
fn starts<P>(parts: &[P], len: impl Fn(&P) -> usize) -> Vec<usize> {
    parts
        .iter()
        .scan(0, |n, p| {
            let s = *n;
            *n += len(p);
            Some(s)
        })
        .collect()
}

/// The `part(p)` of every element of `parts` concatenated in order, each
/// element through `f(its part's index, element)`, written in parallel
/// straight into the result (rayon's indexed collect: no second copy).
fn concat_par<P: Sync, T: Sync, U: Send>(
    parts: &[P],
    part: impl Fn(&P) -> &Vec<T> + Sync,
    f: impl Fn(usize, &T) -> U + Sync,
) -> Vec<U> {
    let starts = starts(parts, |p| part(p).len());
    let n = parts
        .last()
        .map_or(0, |p| starts[parts.len() - 1] + part(p).len());
    (0..n)
        .into_par_iter()
        .map(|i| {
            // The last part starting at or before i (empty parts share
            // their start with the next one, which comes after them).
            let k = starts.partition_point(|&s| s <= i) - 1;
            f(k, &part(&parts[k])[i - starts[k]])
        })
        .collect()
}

/// Per-corner tangent frames of one object (only what its material needs).
struct ObjectFrames {
    bump: Option<Vec<[[Vec3; 2]; 3]>>,
    mikk: Option<Vec<[Vec4; 3]>>,
}

/// A vertex after the vertex stage, 32 bytes: what every triangle that
/// uses it needs (the clip-space position itself is made again for the few
/// triangles that are clipped or set up).
#[derive(Clone, Copy, Debug)]
struct PostVertex {
    /// [`Homogeneous::screen`] of the clip-space position.
    screen: DVec3,
    /// [`raster::snap`] of the clip-space position if the vertex is inside
    /// every clip plane and that fits in `i32`, else [`OUTSIDE`].
    snap: [i32; 2],
}

/// The [`PostVertex::snap`] of a vertex outside a clip plane (the
/// triangles that use it are clipped).
const OUTSIDE: [i32; 2] = [i32::MIN; 2];

/// The clip-space position of world-space point `p`.
#[inline]
fn clip_of(clip_from_world: DMat4, p: Vec3) -> DVec4 {
    clip_from_world * DVec4::new(p.x as f64, p.y as f64, p.z as f64, 1.0)
}

impl PostVertex {
    fn new(clip_from_world: DMat4, p: Vec3, width: u32, height: u32) -> PostVertex {
        let clip = clip_of(clip_from_world, p);
        let mut snap = OUTSIDE;
        if raster::clip::inside(clip) {
            let s = raster::snap(clip, width, height);
            if let (Ok(x), Ok(y)) = (i32::try_from(s[0]), i32::try_from(s[1])) {
                snap = [x, y];
            }
        }
        PostVertex {
            screen: Homogeneous::screen(clip, width, height),
            snap,
        }
    }
}

struct SetupCtx<'a> {
    clip_from_world: DMat4,
    width: u32,
    height: u32,
    /// The sample positions of a pixel.
    offsets: &'a [[i64; 2]],
    cull: bool,
    mode: ShadingMode,
    lights: &'a [PreparedLight],
    textures: &'a [Texture],
    plans: &'a [MaterialPlan],
    eye: Vec3,
    a_glob: Vec3,
}

impl SetupCtx<'_> {
    /// Per-vertex (or per-face) light sums, projector lights looked up at
    /// the finest level (no footprint is known per vertex).
    fn lit(&self, plan: &MaterialPlan, p: Vec3, n: Vec3) -> LightSums {
        light_sums_tinted(
            self.lights,
            self.a_glob,
            p,
            n,
            self.eye,
            plan.shininess,
            |li| match &self.lights[li].projector {
                Some(pr) => projector_tint(self.textures, pr, p, Vec3::ZERO, Vec3::ZERO),
                None => Vec3::ONE,
            },
        )
    }
}

/// The even integer at or below the smallest of `t` (0 if any is not
/// finite): the part of a triangle's uvs that its planes leave out.
fn even_floor(t: [f32; 3]) -> f64 {
    let m = t[0].min(t[1]).min(t[2]) as f64;
    if t.iter().all(|t| t.is_finite()) {
        2.0 * (m * 0.5).floor()
    } else {
        0.0
    }
}

struct SetupChunk {
    material: usize,
    /// Triangles that snapped to something (see [`Triangles::snapped`]).
    snapped: usize,
    setups: Vec<TriSetup>,
    lit: Vec<[Plane; N_LIT]>,
    frames: Vec<[Plane; N_FRAME]>,
    depth: Vec<Plane>,
    rasters: Vec<RasterTri>,
}

/// Sets up triangles `a..b` of `mesh` (with its vertices after the vertex
/// stage): those that snap to pieces holding a sample of the frame.
fn setup_chunk(
    ctx: &SetupCtx,
    (mesh, post): (&Mesh, &[PostVertex]),
    material: usize,
    obj_frames: &ObjectFrames,
    a: usize,
    b: usize,
) -> SetupChunk {
    let plan = &ctx.plans[material];
    let mut out = SetupChunk {
        material,
        snapped: 0,
        // Room for every triangle: pages never written are never faulted
        // in, and growing by doubling would copy the setups.
        setups: Vec::with_capacity(b - a),
        lit: Vec::new(),
        frames: Vec::new(),
        depth: Vec::with_capacity(b - a),
        rasters: Vec::with_capacity(b - a),
    };
    let per_vertex_light = matches!(
        ctx.mode,
        ShadingMode::Gouraud | ShadingMode::GouraudSeparate
    );
    let double_sided = plan.m.double_sided;
    let cull = ctx.cull || plan.m.cull_backfaces;
    let mut pieces = Vec::with_capacity(raster::clip::MAX_POLY);
    for (t, idx) in mesh.indices[a..b].iter().enumerate() {
        let t = a + t;
        let vi = idx.map(|i| i as usize);
        let pv = vi.map(|i| post[i]);
        let p = vi.map(|i| mesh.positions[i]);
        // Snapped pieces: one for a triangle inside every clip plane (its
        // snapped vertices from the vertex stage), a fan if it is clipped.
        pieces.clear();
        let mut clip = None;
        if pv.iter().all(|v| v.snap != OUTSIDE) {
            let s = pv.map(|v| v.snap.map(i64::from));
            pieces.extend(RasterTri::new(s, cull, 0));
        } else {
            let c = p.map(|p| clip_of(ctx.clip_from_world, p));
            if let Some(poly) = raster::clip::clip_triangle(&c) {
                raster::snap_polygon(&poly, ctx.width, ctx.height, cull, 0, &mut pieces);
            }
            clip = Some(c);
        }
        if pieces.is_empty() {
            continue;
        }
        // Degenerate in world space, or no homogeneous setup: skip.
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let screen = pv.map(|v| v.screen);
        if face.length_squared() == 0.0 || !Homogeneous::exists(&screen) {
            continue;
        }
        out.snapped += 1;
        // Pieces that hold no sample are never drawn: neither they nor
        // their triangle are kept (the ids of the others keep their order).
        pieces.retain(|r| r.boxes_a_sample(ctx.offsets, ctx.width, ctx.height));
        if pieces.is_empty() {
            continue;
        }
        let Some(hom) = Homogeneous::from_screen(&screen) else {
            continue;
        };
        let clip = clip.unwrap_or_else(|| p.map(|p| clip_of(ctx.clip_from_world, p)));
        let id = out.setups.len() as u32;
        out.rasters
            .extend(pieces.iter().map(|r| RasterTri { tri: id, ..*r }));
        let back = face.dot(ctx.eye - p[0]) < 0.0;
        let flip = if back && double_sided { -1.0 } else { 1.0 };
        let n = vi.map(|i| mesh.normals[i] * flip);
        let uv = vi.map(|i| mesh.uvs[i]);
        let f = |g: &dyn Fn(usize) -> f32| hom.plane([g(0) as f64, g(1) as f64, g(2) as f64]);
        let mut attr = [Plane::default(); N_ATTR];
        // The uv planes hold uv minus an even integer of the triangle
        // (interp.rs: texture coordinates in two parts).
        let uv_base = DVec2::new(even_floor(uv.map(|t| t.x)), even_floor(uv.map(|t| t.y)));
        attr[A_U] = hom.plane(uv.map(|t| t.x as f64 - uv_base.x));
        attr[A_V] = hom.plane(uv.map(|t| t.y as f64 - uv_base.y));
        for c in 0..3 {
            attr[A_P + c] = f(&|k| p[k][c]);
            attr[A_N + c] = f(&|k| n[k][c]);
        }
        let q = hom.q();
        let mut lp = [Plane::default(); N_LIT];
        match ctx.mode {
            ShadingMode::Phong => {}
            _ if per_vertex_light => {
                let lit = [0, 1, 2].map(|k| ctx.lit(plan, p[k], n[k].normalize_or_zero()));
                for c in 0..3 {
                    lp[L_AMB + c] = f(&|k| lit[k].amb[c]);
                    lp[L_DIFF + c] = f(&|k| lit[k].diff[c]);
                    lp[L_SPEC + c] = f(&|k| lit[k].spec[c]);
                }
            }
            _ => {
                // Flat: the face normal, lit at the centroid.
                let face_n = face.normalize_or_zero() * flip;
                let centroid = (p[0] + p[1] + p[2]) / 3.0;
                let lit = ctx.lit(plan, centroid, face_n);
                for c in 0..3 {
                    lp[L_AMB + c] = q.scaled(lit.amb[c] as f64);
                    lp[L_DIFF + c] = q.scaled(lit.diff[c] as f64);
                    lp[L_SPEC + c] = q.scaled(lit.spec[c] as f64);
                    attr[A_N + c] = q.scaled(face_n[c] as f64);
                }
            }
        }
        // Tangent frames
        let mut frame = NO_FRAME;
        if obj_frames.bump.is_some() || obj_frames.mikk.is_some() {
            let mut fr = [Plane::default(); N_FRAME];
            if let Some(d) = &obj_frames.bump {
                let d = &d[t];
                for c in 0..3 {
                    fr[F_PU + c] = f(&|k| d[k][0][c]);
                    fr[F_PV + c] = f(&|k| d[k][1][c]);
                }
            }
            if let Some(m) = &obj_frames.mikk {
                let m = &m[t];
                let tb = [0, 1, 2].map(|k| {
                    let tv = m[k].truncate();
                    (tv, m[k].w * n[k].cross(tv))
                });
                for c in 0..3 {
                    fr[F_T + c] = f(&|k| tb[k].0[c]);
                    fr[F_B + c] = f(&|k| tb[k].1[c]);
                }
            }
            frame = out.frames.len() as u32;
            out.frames.push(fr);
        }
        // Window depth z_ndc/2 + 1/2 is linear in screen space.
        let zn = hom.plane([clip[0].z, clip[1].z, clip[2].z]);
        out.depth.push(Plane {
            a: 0.5 * zn.a,
            b: 0.5 * zn.b,
            c: 0.5 * zn.c + 0.5,
        });
        if ctx.mode != ShadingMode::Phong {
            out.lit.push(lp);
        }
        out.setups.push(TriSetup {
            material: material as u32,
            frame,
            q,
            attr,
            uv_base,
        });
    }
    out
}
