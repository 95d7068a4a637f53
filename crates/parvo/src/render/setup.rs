//! The vertex stage and triangle setup: displacement, tangent frames,
//! every vertex transformed and snapped once, clipping and snapping, then
//! per triangle that holds a sample its pieces, its depth plane and where
//! it came from (its shading planes are made per tile, [`super::planes`]),
//! and the binning into tiles, kept in the chunks that set them up
//! ([`super::store`]).

use super::frame::ObjectFrames;
use super::plan::MaterialPlan;
use super::store::{
    clip_of, clip_z, post_vertices, Chunk, PostVertex, TriStore, MAX_CHUNKS, OUTSIDE, SETUP_CHUNK,
};
use crate::displace::{displace, View};
use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::raster::{self, Bins, Homogeneous, Plane, RasterTri, TILE_SIZE};
use crate::scene::Scene;
use crate::shading::ShadingMode;
use crate::tangent::{mikktspace, uv_derivatives};
use glam::DMat4;
use rayon::prelude::*;

/// The set-up triangles of a frame, binned into tiles.
pub(super) struct Triangles {
    /// The set-up triangles: where each came from, its material, its
    /// pieces and window depth plane.
    pub(super) store: TriStore,
    /// Opaque triangles' pieces.
    pub(super) bins: Bins,
    /// Transparent and cut-out triangles' pieces.
    pub(super) bins_t: Bins,
    /// Scene triangles that snapped to something (degenerate, culled and
    /// clipped-away ones skipped), set up or not: those whose pieces hold
    /// no sample of the frame are counted but not kept.
    pub(super) snapped: usize,
    /// Whether a transparent or cut-out triangle snapped to something
    /// (the A-buffer is then needed, whether or not it holds a sample).
    pub(super) any_transparent: bool,
    /// Per object, its displaced mesh if its material displaces.
    pub(super) displaced: Vec<Option<Mesh>>,
    /// Per object, the tangent frames its material needs.
    pub(super) obj_frames: Vec<ObjectFrames>,
}

/// The vertex stage and triangle setup of `scene` seen through
/// `clip_from_world`: displacement, tangent frames, every vertex
/// transformed once, then the pieces and depth planes of the triangles that
/// hold one of the samples `offsets` (of each pixel) in parallel chunks,
/// each binned; the frame's bins, opaque and transparent, gathered from
/// them.
pub(super) fn setup(
    scene: &Scene,
    plans: &[MaterialPlan],
    clip_from_world: DMat4,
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
        .map(|mesh| post_vertices(clip_from_world, &mesh.positions, width, height))
        .collect();

    // Triangle setup, in parallel chunks
    let ctx = SetupCtx {
        clip_from_world,
        width,
        height,
        offsets,
        cull: scene.cull_backfaces,
        plans,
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
    if work.len() > MAX_CHUNKS {
        return Err(Error::Limits(format!(
            "the scene has {} triangles in {} setup chunks: the renderer takes at most {MAX_CHUNKS} \
             chunks of {SETUP_CHUNK}",
            meshes.iter().map(|m| m.indices.len()).sum::<usize>(),
            work.len()
        )));
    }
    let (tiles_x, tiles_y) = (width.div_ceil(TILE_SIZE), height.div_ceil(TILE_SIZE));
    let chunks: Vec<Chunk> = work
        .par_iter()
        .enumerate()
        .map(|(index, &(o, a, b))| {
            let obj = &scene.objects[o];
            let mesh = (meshes[o], post[o].as_slice());
            let mut chunk = setup_chunk(&ctx, mesh, index, o, obj.material, a, b);
            chunk.bin(index, tiles_x, tiles_y);
            chunk
        })
        .collect();
    drop(meshes);
    let snapped = chunks.iter().map(|c| c.snapped).sum();
    let any_transparent = chunks.iter().any(|c| c.snapped > 0 && c.transparent);
    let store = TriStore::new(chunks, post);
    let (bins, bins_t) = rayon::join(
        || store.bins(false, width, height),
        || store.bins(true, width, height),
    );
    Ok(Triangles {
        store,
        bins,
        bins_t,
        snapped,
        any_transparent,
        displaced,
        obj_frames,
    })
}

struct SetupCtx<'a> {
    clip_from_world: DMat4,
    width: u32,
    height: u32,
    /// The sample positions of a pixel.
    offsets: &'a [[i64; 2]],
    cull: bool,
    plans: &'a [MaterialPlan],
}

/// Sets up triangles `a..b` of `mesh` (with its vertices after the vertex
/// stage), object `object`'s, as chunk `index` of the frame: those that
/// snap to pieces holding a sample of the frame.
fn setup_chunk(
    ctx: &SetupCtx,
    (mesh, post): (&Mesh, &[PostVertex]),
    index: usize,
    object: usize,
    material: usize,
    a: usize,
    b: usize,
) -> Chunk {
    let plan = &ctx.plans[material];
    let mut out = Chunk::new(object, material, plan.transparent, b - a);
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
        let hom = Homogeneous::from_screen_existing(&screen);
        let z = match clip {
            Some(c) => c.map(|c| c.z),
            None => p.map(|p| clip_z(ctx.clip_from_world, p)),
        };
        let id = out.next_id(index);
        out.rasters
            .extend(pieces.iter().map(|r| RasterTri { tri: id, ..*r }));
        // Window depth z_ndc/2 + 1/2 is linear in screen space.
        let zn = hom.plane(z);
        out.depth.push(Plane {
            a: 0.5 * zn.a,
            b: 0.5 * zn.b,
            c: 0.5 * zn.c + 0.5,
        });
        out.tris.push(t as u32);
    }
    out
}
