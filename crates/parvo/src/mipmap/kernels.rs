//! The reduction kernels along one axis: the lecture's box (with the
//! polyphase rule for odd sides), Kaiser and Lanczos-3 windowed sincs, and
//! the wrap rule for taps beyond the border.

use crate::sampling::Wrap;

/// The reduction kernel used to build each level from the one above.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MipKernel {
    /// The lecture's 2x2 box (3-tap box on odd sizes).
    #[default]
    Box,
    /// A Kaiser-windowed sinc: sharper than the box.
    Kaiser,
    /// Lanczos-3: sharper still, may ring.
    Lanczos,
}

/// For each output texel of a range of outputs, `n` (input, weight) pairs,
/// flattened. The inputs are positions in `sources`, the sorted input
/// indices that the range reads, so that a caller decodes just those: the
/// tables and the decoded inputs of a range are as long as the range, never
/// as long as the side of the image.
pub(super) struct Taps {
    n: usize,
    first: u32,
    index: Vec<u32>,
    weight: Vec<f32>,
    sources: Vec<u32>,
}

impl Taps {
    /// The taps of every output (`n_in` inputs to `n_out` outputs).
    #[cfg(test)]
    pub(super) fn new(kernel: MipKernel, n_in: u32, n_out: u32, wrap: Wrap) -> Taps {
        Taps::range(kernel, n_in, n_out, wrap, 0..n_out)
    }

    /// The taps of the outputs `outputs` (a range within `0..n_out`).
    pub(super) fn range(
        kernel: MipKernel,
        n_in: u32,
        n_out: u32,
        wrap: Wrap,
        outputs: std::ops::Range<u32>,
    ) -> Taps {
        let (n, index, weight) = if n_in == 1 || n_in == n_out {
            (1, outputs.clone().collect(), vec![1.0; outputs.len()])
        } else {
            match kernel {
                MipKernel::Box => Taps::box_filter(n_in, n_out, outputs.clone()),
                MipKernel::Kaiser => {
                    Taps::windowed_sinc(n_in, n_out, wrap, kaiser, outputs.clone())
                }
                MipKernel::Lanczos => {
                    Taps::windowed_sinc(n_in, n_out, wrap, lanczos3, outputs.clone())
                }
            }
        };
        // The inputs read, sorted and once each; the taps point into them.
        let mut sources = index.clone();
        sources.sort_unstable();
        sources.dedup();
        let contiguous =
            sources.last().map_or(0, |&l| l + 1 - sources[0]) as usize == sources.len();
        let index = index
            .iter()
            .map(|j| {
                if contiguous {
                    j - sources[0]
                } else {
                    sources.binary_search(j).expect("a listed input") as u32
                }
            })
            .collect();
        Taps {
            n,
            first: outputs.start,
            index,
            weight,
            sources,
        }
    }

    /// Even: (2i, 2i+1) with 1/2 each. Odd 2m+1: (2i, 2i+1, 2i+2) with
    /// ((m - i), m, (i + 1)) / (2m + 1).
    fn box_filter(
        n_in: u32,
        n_out: u32,
        outputs: std::ops::Range<u32>,
    ) -> (usize, Vec<u32>, Vec<f32>) {
        if n_in.is_multiple_of(2) {
            debug_assert_eq!(n_out, n_in / 2);
            return (
                2,
                (2 * outputs.start..2 * outputs.end).collect(),
                vec![0.5; 2 * outputs.len()],
            );
        }
        let m = n_in / 2;
        debug_assert_eq!(n_out, m);
        let d = (2 * m + 1) as f32;
        let mut index = Vec::with_capacity(3 * outputs.len());
        let mut weight = Vec::with_capacity(3 * outputs.len());
        for i in outputs {
            index.extend_from_slice(&[2 * i, 2 * i + 1, 2 * i + 2]);
            weight.extend_from_slice(&[(m - i) as f32 / d, m as f32 / d, (i + 1) as f32 / d]);
        }
        (3, index, weight)
    }

    /// The taps of each output, padded with zero weights to the longest
    /// list of the range (a padded tap adds 0 · v to a sum of finite
    /// values: no change, so the result does not depend on the range).
    fn windowed_sinc(
        n_in: u32,
        n_out: u32,
        wrap: Wrap,
        k: fn(f64) -> f64,
        outputs: std::ops::Range<u32>,
    ) -> (usize, Vec<u32>, Vec<f32>) {
        let s = n_in as f64 / n_out as f64;
        let support = SINC_RADIUS * s;
        let lists: Vec<Vec<(u32, f64)>> = outputs
            .clone()
            .map(|i| {
                let centre = (i as f64 + 0.5) * s - 0.5;
                let lo = (centre - support).floor() as i64;
                let hi = (centre + support).ceil() as i64;
                let mut taps: Vec<(u32, f64)> = (lo..=hi)
                    .map(|j| (wrap_index(j, n_in, wrap), k((j as f64 - centre) / s)))
                    .filter(|&(_, w)| w != 0.0)
                    .collect();
                let sum: f64 = taps.iter().map(|t| t.1).sum();
                for t in &mut taps {
                    t.1 /= sum;
                }
                taps
            })
            .collect();
        let n = lists.iter().map(Vec::len).max().unwrap_or(1);
        let mut index = Vec::with_capacity(n * outputs.len());
        let mut weight = Vec::with_capacity(n * outputs.len());
        for list in &lists {
            for t in 0..n {
                let (j, w) = list.get(t).copied().unwrap_or((list[0].0, 0.0));
                index.push(j);
                weight.push(w as f32);
            }
        }
        (n, index, weight)
    }

    /// The taps of output `i` (of the range): positions in [`Taps::sources`]
    /// and weights.
    #[inline]
    pub(super) fn of(&self, i: usize) -> (&[u32], &[f32]) {
        let i = i - self.first as usize;
        let r = i * self.n..(i + 1) * self.n;
        (&self.index[r.clone()], &self.weight[r])
    }

    /// The inputs that the range reads, sorted.
    pub(super) fn sources(&self) -> &[u32] {
        &self.sources
    }

    /// Whether [`Taps::sources`] is a run of consecutive inputs.
    pub(super) fn contiguous(&self) -> bool {
        self.sources
            .last()
            .is_none_or(|&l| (l + 1 - self.sources[0]) as usize == self.sources.len())
    }
}

/// Half-width of the windowed sincs, in output texels.
const SINC_RADIUS: f64 = 3.0;
/// Kaiser window parameter (NVIDIA Texture Tools' default).
const KAISER_ALPHA: f64 = 4.0;

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

fn lanczos3(x: f64) -> f64 {
    if x.abs() >= SINC_RADIUS {
        0.0
    } else {
        sinc(x) * sinc(x / SINC_RADIUS)
    }
}

/// Modified Bessel function of the first kind, order 0 (power series).
fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term) = (1.0, 1.0);
    let q = x * x / 4.0;
    for k in 1..64 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

fn kaiser(x: f64) -> f64 {
    let t = x / SINC_RADIUS;
    if t.abs() >= 1.0 {
        0.0
    } else {
        sinc(x) * bessel_i0(KAISER_ALPHA * (1.0 - t * t).sqrt()) / bessel_i0(KAISER_ALPHA)
    }
}

/// An index beyond [0, n) mapped back by the wrap mode (clamp-to-border as
/// clamp-to-edge).
fn wrap_index(j: i64, n: u32, wrap: Wrap) -> u32 {
    let n = n as i64;
    (match wrap {
        Wrap::Repeat => j.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let k = j.rem_euclid(2 * n);
            if k < n {
                k
            } else {
                2 * n - 1 - k
            }
        }
        Wrap::ClampToEdge | Wrap::ClampToBorder => j.clamp(0, n - 1),
    }) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_taps_for_odd_sizes_use_every_texel_equally() {
        let taps = Taps::new(MipKernel::Box, 7, 3, Wrap::Repeat);
        let mut total = [0.0f32; 7];
        for i in 0..3 {
            let (index, weight) = taps.of(i);
            assert!((weight.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            for (&j, &w) in index.iter().zip(weight) {
                total[taps.sources()[j as usize] as usize] += w;
            }
        }
        for t in total {
            assert!((t - 3.0 / 7.0).abs() < 1e-6, "{total:?}");
        }
    }

    #[test]
    fn sinc_taps_are_normalised_and_wrap() {
        for kernel in [MipKernel::Kaiser, MipKernel::Lanczos] {
            for wrap in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
                for (n_in, n_out) in [(16, 8), (9, 4), (3, 1), (2, 1)] {
                    let taps = Taps::new(kernel, n_in, n_out, wrap);
                    for i in 0..n_out as usize {
                        let (index, weight) = taps.of(i);
                        assert!((weight.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                        assert!(index.iter().all(|&j| taps.sources()[j as usize] < n_in));
                    }
                }
            }
        }
        assert_eq!(wrap_index(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap_index(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(wrap_index(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(wrap_index(9, 4, Wrap::MirroredRepeat), 1);
        assert_eq!(wrap_index(-5, 4, Wrap::ClampToEdge), 0);
        assert_eq!(wrap_index(7, 4, Wrap::ClampToBorder), 3);
    }

    #[test]
    fn kaiser_and_lanczos_are_one_at_zero_and_zero_at_integers() {
        for k in [kaiser as fn(f64) -> f64, lanczos3] {
            assert!((k(0.0) - 1.0).abs() < 1e-12);
            for x in [1.0, 2.0, -1.0, -2.0, 3.0, 4.0] {
                assert!(k(x).abs() < 1e-12, "{x}");
            }
        }
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_4).abs() < 1e-12);
    }
}
