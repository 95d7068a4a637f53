//! Transparency: the A-buffer. The fragments of transparent and cut-out
//! triangles are shaded a batch at a time, then composited per sample front
//! to back over the opaque colour, in an order fixed by depth and triangle
//! (not by the order the triangles come in).
//!
//! # Bounded memory: depth peeling
//!
//! A pass keeps at most [`RenderLimits::max_fragments`] fragments per
//! sample: the nearest ones by (depth, triangle). When a sample had more,
//! the tile's transparent triangles are rasterized again for the fragments
//! behind the last one kept, and so on. Each pass continues the same
//! front-to-back sum, so the result is the unbounded A-buffer's to the bit
//! (only slower where more layers than the cap stack up).
//!
//! [`RenderLimits::max_fragments`]: crate::RenderLimits::max_fragments

use super::frame::Frame;
use super::scratch::Scratch;
use super::shade::shade_batch;
use crate::raster::{self, fragment_key, Fragment, Rect};
use crate::shading::SPAN;
use glam::{Vec3, Vec4};

/// Bytes of A-buffer scratch per sample and allowed fragment: the kept
/// fragment, its shaded colour and its place in the order.
pub(super) const BYTES_PER_FRAGMENT: u64 = (std::mem::size_of::<Fragment>() + 16 + 4) as u64;

/// One pass of the bounded A-buffer of tile `rect` at sample offset
/// `offset` into `s.frags`: the nearest `cap` fragments per sample behind
/// `s.after` (all samples start at 0). Sets `s.after` to the last key kept
/// where a sample may have more, and to `u64::MAX` where it has no more;
/// returns whether any sample may have more.
pub(super) fn peel(
    frame: &Frame,
    rect: Rect,
    bin: &[u32],
    offset: [i64; 2],
    s: &mut Scratch,
) -> bool {
    let n = rect.width() as usize * rect.height() as usize;
    let cap = frame.max_fragments;
    s.slots.resize(
        n * cap,
        Fragment {
            at: 0,
            z: 0.0,
            tri: 0,
        },
    );
    s.counts.resize(n, 0);
    raster::rasterize_fragments_peel(
        rect,
        &frame.store,
        bin,
        offset,
        &s.depth[..n],
        &s.after[..n],
        cap,
        &mut s.slots[..n * cap],
        &mut s.counts[..n],
    );
    s.frags.clear();
    let mut more = false;
    for at in 0..n {
        let c = s.counts[at] as usize;
        let mine = &s.slots[at * cap..at * cap + c];
        s.frags.extend_from_slice(mine);
        if c == cap {
            more = true;
            s.after[at] = mine
                .iter()
                .map(|f| fragment_key(f.z, f.tri))
                .max()
                .unwrap_or(0);
        } else {
            s.after[at] = u64::MAX;
        }
    }
    more
}

/// Shades the fragments `s.frags` of transparent and cut-out triangles (one
/// peeling pass), then adds them to the front-to-back sums `s.front` per
/// sample: `c = Σ_i T_i α_i c_i`, `T_i = Π_{j<i} (1 − α_j)` (see
/// [`resolve`] for the opaque colour behind). Fragments are ordered by
/// depth (then triangle), so the result does not depend on the order the
/// triangles come in.
pub(super) fn shade_fragments(frame: &Frame, rect: Rect, sx: f64, sy: f64, s: &mut Scratch) {
    let tw = rect.width();
    // Shade in (material, triangle, sample) order, a batch at a time.
    s.frags
        .sort_unstable_by_key(|f| (frame.store.material(f.tri), f.tri, f.at));
    let nf = s.frags.len();
    s.frag_rgba.resize(nf, Vec4::ZERO);
    let mut i = 0;
    while i < nf {
        let mat = frame.store.material(s.frags[i].tri);
        let mut j = i;
        {
            let b = &mut *s.batch;
            while j < nf && j - i < SPAN && frame.store.material(s.frags[j].tri) == mat {
                let f = s.frags[j];
                let k = j - i;
                b.ids[k] = f.tri;
                b.x[k] = (rect.x0 + f.at % tw) as f64 + sx;
                b.y[k] = (rect.y0 + f.at / tw) as f64 + sy;
                j += 1;
            }
            b.len = j - i;
            b.row = false;
        }
        shade_batch(frame, mat, s);
        s.frag_rgba[i..j].copy_from_slice(&s.batch.out[..j - i]);
        i = j;
    }
    composite(&s.frags, &s.frag_rgba, &mut s.order, &mut s.front);
}

/// Adds each sample's fragments `frags` (shaded colour and coverage `rgba`,
/// parallel to `frags`) front to back to the sums `front` (colour so far,
/// and transmittance `T` in `w`), indexed by [`Fragment::at`]; `order` is
/// scratch space.
fn composite(frags: &[Fragment], rgba: &[Vec4], order: &mut Vec<u32>, front: &mut [Vec4]) {
    let nf = frags.len();
    order.clear();
    order.extend(0..nf as u32);
    order.sort_unstable_by_key(|&k| {
        let f = &frags[k as usize];
        (f.at, f.z.to_bits(), f.tri)
    });
    let mut g = 0;
    while g < nf {
        let at = frags[order[g] as usize].at;
        let f = &mut front[at as usize];
        let mut c = f.truncate();
        let mut transmit = f.w;
        while g < nf && frags[order[g] as usize].at == at {
            let rgba = rgba[order[g] as usize];
            let a = rgba.w.clamp(0.0, 1.0);
            c += (transmit * a) * rgba.truncate();
            transmit *= 1.0 - a;
            g += 1;
        }
        *f = c.extend(transmit);
    }
}

/// The sums `front` over the opaque colours `color` behind them:
/// `c + T c_opaque`; when `alpha` (the coverage behind, parallel to
/// `color`) is not empty, it is composited the same way,
/// `a = (1 − T) + T a_opaque`.
pub(super) fn resolve(front: &[Vec4], color: &mut [Vec3], alpha: &mut [f32]) {
    for (k, (f, o)) in front.iter().zip(color.iter_mut()).enumerate() {
        let (c, transmit) = (f.truncate(), f.w);
        *o = c + transmit * *o;
        if let Some(a) = alpha.get_mut(k) {
            *a = (1.0 - transmit) + transmit * *a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frag(at: u32, z: f32, tri: u32) -> Fragment {
        Fragment { at, z, tri }
    }

    /// Composites `list` (fragment, straight colour and coverage) over
    /// three samples of opaque blue.
    fn run(list: &[(Fragment, Vec4)]) -> Vec<Vec3> {
        let frags: Vec<Fragment> = list.iter().map(|f| f.0).collect();
        let rgba: Vec<Vec4> = list.iter().map(|f| f.1).collect();
        let mut color = vec![Vec3::Z; 3];
        let mut front = vec![Vec4::W; 3];
        composite(&frags, &rgba, &mut Vec::new(), &mut front);
        resolve(&front, &mut color, &mut []);
        color
    }

    #[test]
    fn fragments_composite_front_to_back_in_any_input_order() {
        let list = [
            // Sample 0: red at half coverage in front of green at half.
            (frag(0, 0.5, 2), Vec4::new(0.0, 1.0, 0.0, 0.5)),
            (frag(0, 0.25, 5), Vec4::new(1.0, 0.0, 0.0, 0.5)),
            // Sample 1: equal depths, the lower triangle id in front; both
            // opaque (coverage above 1 counts as 1).
            (frag(1, 0.5, 7), Vec4::new(0.0, 0.0, 0.0, 1.0)),
            (frag(1, 0.5, 3), Vec4::new(1.0, 1.0, 1.0, 1.5)),
        ];
        // Sample 0: 0.5 red + 0.5 · 0.5 green + 0.25 blue.
        let want = [
            Vec3::new(0.5, 0.25, 0.25),
            Vec3::ONE,
            // Sample 2 has no fragments.
            Vec3::Z,
        ];
        // Every order of the input gives the same bits.
        let mut perm = [0usize, 1, 2, 3];
        for _ in 0..24 {
            let shuffled: Vec<_> = perm.iter().map(|&i| list[i]).collect();
            assert_eq!(run(&shuffled), want, "input order {perm:?}");
            next_permutation(&mut perm);
        }
    }

    /// The next permutation in lexicographic order (wrapping to the first).
    fn next_permutation(p: &mut [usize]) {
        let Some(i) = (0..p.len() - 1).rev().find(|&i| p[i] < p[i + 1]) else {
            p.reverse();
            return;
        };
        let j = (i + 1..p.len()).rev().find(|&j| p[j] > p[i]).unwrap();
        p.swap(i, j);
        p[i + 1..].reverse();
    }
}
