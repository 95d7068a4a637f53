//! The `area` filter's nodes (`area_rep`): the parallelogram as the Simpson
//! sum walks it, a chunk's nodes and their positions, shared by the
//! portable passes (`area_rep`) and the AVX2 ones (`area_simd`).

/// Nodes a chunk holds (a start and 2 per span).
pub(super) const CHUNK: usize = 64;

/// The parallelogram as `chords` walks it: the lowest vertex (lo_x, lo_y),
/// the heights ha, hb of edges a and b, their slopes ra, rb (x per y), and
/// their x extents xa, xb; lines of n texels, `count` of them.
#[derive(Clone, Copy)]
pub(super) struct Geometry {
    pub(super) lo_x: f32,
    pub(super) lo_y: f32,
    pub(super) ha: f32,
    pub(super) hb: f32,
    pub(super) ra: f32,
    pub(super) rb: f32,
    pub(super) xa: f32,
    pub(super) xb: f32,
    pub(super) n: i32,
    pub(super) count: i32,
}

impl Geometry {
    /// The chord at height yr above the lowest vertex (as `area`'s, but
    /// where x1 and x2 are zeros of both signs or not numbers).
    #[inline(always)]
    pub(super) fn chord(&self, yr: f32) -> (f32, f32) {
        let x1 = if yr < self.ha {
            yr * self.ra
        } else {
            self.xa + (yr - self.ha) * self.rb
        };
        let x2 = if yr < self.hb {
            yr * self.rb
        } else {
            self.xb + (yr - self.hb) * self.ra
        };
        // min and max by one comparison (what the AVX2 path does).
        let (lo, hi) = if x2 < x1 { (x2, x1) } else { (x1, x2) };
        (self.lo_x + lo, self.lo_x + hi)
    }
}

/// A chunk's nodes: height above the lowest vertex, and the line below for
/// the nodes on a line (`on`), whose blend is that line alone.
pub(super) struct Nodes {
    pub(super) yr: [f32; CHUNK],
    pub(super) line: [i32; CHUNK],
    pub(super) on: [i32; CHUNK],
    pub(super) len: usize,
}

/// The nodes' positions, one entry a node: cell offsets of the two lines
/// blended (`la`, `lb`, lines times n + 1), the blend's fraction `bf`, the
/// chord's length, and its ends (texels a, b, fractions f and f^2 / 2),
/// twice the periods between them.
pub(super) struct Ends {
    pub(super) la: [u32; CHUNK],
    pub(super) lb: [u32; CHUNK],
    pub(super) bf: [f32; CHUNK],
    pub(super) len: [f32; CHUNK],
    pub(super) a0: [u32; CHUNK],
    pub(super) b0: [u32; CHUNK],
    pub(super) f0: [f32; CHUNK],
    pub(super) g0: [f32; CHUNK],
    pub(super) a1: [u32; CHUNK],
    pub(super) b1: [u32; CHUNK],
    pub(super) f1: [f32; CHUNK],
    pub(super) g1: [f32; CHUNK],
    pub(super) periods2: [i32; CHUNK],
}

impl Ends {
    pub(super) fn new() -> Ends {
        Ends {
            la: [0; CHUNK],
            lb: [0; CHUNK],
            bf: [0.0; CHUNK],
            len: [0.0; CHUNK],
            a0: [0; CHUNK],
            b0: [0; CHUNK],
            f0: [0.0; CHUNK],
            g0: [0.0; CHUNK],
            a1: [0; CHUNK],
            b1: [0; CHUNK],
            f1: [0.0; CHUNK],
            g1: [0.0; CHUNK],
            periods2: [0; CHUNK],
        }
    }
}
