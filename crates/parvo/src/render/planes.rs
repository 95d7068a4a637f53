//! The shading planes of set-up triangles, made per tile for the triangles
//! its visibility pass finds.
//!
//! The setup keeps, per triangle that holds a sample, only what the
//! visibility pass needs (its pieces and depth plane) and where it came
//! from ([`TriRef`]). The planes of `1/w` and `attr/w`, the light sums and
//! the tangent frames (some 240 bytes a triangle, with the light sums
//! 460) are made here from the mesh, by the same arithmetic the setup would
//! have used, for the triangles a tile shows: at 1.3 M triangles a frame,
//! writing every triangle's planes into fresh pages cost more than the
//! planes themselves, and half of them (back faces, hidden ones) were never
//! read.

use super::frame::{
    Frame, TriSetup, A_N, A_P, A_U, A_V, F_B, F_PU, F_PV, F_T, L_AMB, L_DIFF, L_SPEC, NO_FRAME,
    N_ATTR, N_FRAME, N_LIT,
};
use super::plan::MaterialPlan;
use super::projector::projector_tint;
use super::store::{TriRef, CHUNK_BITS, SETUP_CHUNK};
use crate::raster::{Fragment, Homogeneous, Plane, NO_TRIANGLE};
use crate::shading::{light_sums_tinted, LightSums, ShadingMode};
use glam::{DVec2, Vec3};

/// The shading planes of the triangles one tile shows, by set-up triangle
/// id (per thread, emptied after each tile).
#[derive(Default)]
pub(super) struct TriCache {
    /// Per chunk of ids (`id >> CHUNK_BITS`), its block of `slots` plus one
    /// (0: none). A slot per id of the frame would be megabytes per
    /// thread, zeroed.
    blocks: Vec<u32>,
    /// Blocks of [`SETUP_CHUNK`] slots, per id its index in `setups` plus
    /// one (0: not held); the first `held_chunks.len()` blocks are given
    /// out.
    slots: Vec<u32>,
    /// The ids held and the chunks given blocks (in that order), to clear
    /// them.
    held: Vec<u32>,
    held_chunks: Vec<u32>,
    setups: Vec<TriSetup>,
    /// Parallel to `setups` when the shading is flat or Gouraud.
    lit: Vec<[Plane; N_LIT]>,
    /// Indexed by [`TriSetup::frame`].
    frames: Vec<[Plane; N_FRAME]>,
}

impl TriCache {
    /// The planes of set-up triangle `id` (held).
    #[inline(always)]
    pub(super) fn get(&self, id: u32) -> &TriSetup {
        &self.setups[self.slot(id) as usize - 1]
    }

    /// The slot of held id `id`.
    #[inline(always)]
    fn slot(&self, id: u32) -> u32 {
        self.slots[self.at(id)]
    }

    /// Where in `slots` the slot of `id` is (its chunk has a block).
    #[inline(always)]
    fn at(&self, id: u32) -> usize {
        let b = self.blocks[(id >> CHUNK_BITS) as usize] as usize - 1;
        b * SETUP_CHUNK + (id as usize & (SETUP_CHUNK - 1))
    }

    /// Readies the (empty) cache for a tile of `frame`: a block entry per
    /// chunk of its triangle store.
    pub(super) fn begin(&mut self, frame: &Frame) {
        let chunks = frame.store.chunk_count();
        if self.blocks.len() < chunks {
            self.blocks.resize(chunks, 0);
        }
    }

    /// The light-sum planes of set-up triangle `id` (held; flat and Gouraud
    /// shading only).
    #[inline(always)]
    pub(super) fn lit(&self, id: u32) -> &[Plane; N_LIT] {
        &self.lit[self.slot(id) as usize - 1]
    }

    /// The tangent-frame planes of a held triangle, if its material has them.
    #[inline(always)]
    pub(super) fn frame_of(&self, tri: &TriSetup) -> Option<&[Plane; N_FRAME]> {
        (tri.frame != NO_FRAME).then(|| &self.frames[tri.frame as usize])
    }

    /// Holds the planes of every triangle of the visibility buffer `ids`.
    pub(super) fn hold_ids(&mut self, frame: &Frame, ids: &[u32]) {
        let mut prev = NO_TRIANGLE;
        // Runs of one id are common: one look at the slot a run.
        let mut each = |c: &[u32], prev: &mut u32| {
            for &id in c {
                if id != *prev && id != NO_TRIANGLE {
                    self.hold(frame, id);
                }
                *prev = id;
            }
        };
        let mut chunks = ids.chunks_exact(8);
        for c in &mut chunks {
            // Eight ids of the run before them are common (large
            // triangles, the background): one comparison that vectorises.
            if c.iter().fold(0, |m, &id| m | (id ^ prev)) != 0 {
                each(c, &mut prev);
            }
        }
        each(chunks.remainder(), &mut prev);
    }

    /// Holds the planes of the triangles of `frags`.
    pub(super) fn hold_fragments(&mut self, frame: &Frame, frags: &[Fragment]) {
        let mut prev = NO_TRIANGLE;
        for f in frags {
            if f.tri != prev {
                self.hold(frame, f.tri);
            }
            prev = f.tri;
        }
    }

    /// Empties the cache (after a tile).
    pub(super) fn clear(&mut self) {
        for k in 0..self.held.len() {
            let at = self.at(self.held[k]);
            self.slots[at] = 0;
        }
        for &c in &self.held_chunks {
            self.blocks[c as usize] = 0;
        }
        self.held.clear();
        self.held_chunks.clear();
        self.setups.clear();
        self.lit.clear();
        self.frames.clear();
    }

    /// (After [`TriCache::begin`] for this frame.)
    fn hold(&mut self, frame: &Frame, id: u32) {
        let c = (id >> CHUNK_BITS) as usize;
        if self.blocks[c] == 0 {
            if self.held_chunks.len() * SETUP_CHUNK == self.slots.len() {
                self.slots.resize(self.slots.len() + SETUP_CHUNK, 0);
            }
            self.held_chunks.push(c as u32);
            self.blocks[c] = self.held_chunks.len() as u32;
        }
        let at = self.at(id);
        if self.slots[at] != 0 {
            return;
        }
        self.make(frame, frame.store.tri_ref(id));
        self.slots[at] = self.setups.len() as u32;
        self.held.push(id);
    }

    /// Pushes the planes of triangle `r` onto `setups` (and `lit`, `frames`):
    /// the setup's arithmetic as it was when the setup stored them.
    fn make(&mut self, frame: &Frame, r: TriRef) {
        let o = r.object as usize;
        let t = r.tri as usize;
        let material = frame.scene.objects[o].material;
        let plan = &frame.plans[material];
        let mesh = frame.mesh(o);
        let obj_frames = &frame.obj_frames[o];
        let mode = frame.scene.shading;
        let vi = mesh.indices[t].map(|i| i as usize);
        let p = vi.map(|i| mesh.positions[i]);
        // The vertex stage's positions, for which the setup found that
        // `Homogeneous::exists` before it kept the triangle.
        let screen = vi.map(|v| frame.store.screen(o, v));
        let hom = Homogeneous::from_screen_existing(&screen);
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let back = face.dot(frame.eye - p[0]) < 0.0;
        let flip = if back && plan.m.double_sided {
            -1.0
        } else {
            1.0
        };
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
        match mode {
            ShadingMode::Phong => {}
            ShadingMode::Gouraud | ShadingMode::GouraudSeparate => {
                let lit =
                    [0, 1, 2].map(|k| light_sums(frame, plan, p[k], n[k].normalize_or_zero()));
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
                let lit = light_sums(frame, plan, centroid, face_n);
                for c in 0..3 {
                    lp[L_AMB + c] = q.scaled(lit.amb[c] as f64);
                    lp[L_DIFF + c] = q.scaled(lit.diff[c] as f64);
                    lp[L_SPEC + c] = q.scaled(lit.spec[c] as f64);
                    attr[A_N + c] = q.scaled(face_n[c] as f64);
                }
            }
        }
        // Tangent frames
        let mut fi = NO_FRAME;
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
            fi = self.frames.len() as u32;
            self.frames.push(fr);
        }
        if mode != ShadingMode::Phong {
            self.lit.push(lp);
        }
        self.setups.push(TriSetup {
            frame: fi,
            q,
            attr,
            uv_base,
        });
    }
}

/// Per-vertex (or per-face) light sums, projector lights looked up at the
/// finest level (no footprint is known per vertex).
fn light_sums(frame: &Frame, plan: &MaterialPlan, p: Vec3, n: Vec3) -> LightSums {
    let textures = &frame.scene.textures;
    light_sums_tinted(
        &frame.lights,
        frame.a_glob,
        p,
        n,
        frame.eye,
        plan.shininess,
        |li| match &frame.lights[li].projector {
            Some(pr) => projector_tint(textures, pr, p, Vec3::ZERO, Vec3::ZERO),
            None => Vec3::ONE,
        },
    )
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
