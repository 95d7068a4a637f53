//! Where the samples of a pixel sit: stratified positions in fixed point,
//! the same for every pixel (the box filter averages them).

use crate::raster::SUBPIXEL;

/// Sample positions inside a pixel in fixed point (0..256 per axis):
/// a `n x n` grid when `spp = n²`, else a rank-1 lattice (stratified in
/// both axes). With one sample, or `n` odd, one sits at the pixel centre.
pub fn sample_offsets(spp: u32) -> Vec<[i64; 2]> {
    let to_fixed = |f: f64| ((f * SUBPIXEL as f64).round() as i64).clamp(0, SUBPIXEL - 1);
    let n = (spp as f64).sqrt().round() as u32;
    if n * n == spp {
        let mut v = Vec::with_capacity(spp as usize);
        for sy in 0..n {
            for sx in 0..n {
                v.push([
                    to_fixed((sx as f64 + 0.5) / n as f64),
                    to_fixed((sy as f64 + 0.5) / n as f64),
                ]);
            }
        }
        v
    } else {
        // Generator near spp/φ, coprime with spp.
        let gcd = |mut a: u32, mut b: u32| {
            while b != 0 {
                (a, b) = (b, a % b);
            }
            a
        };
        let mut g = ((spp as f64) / 1.618_033_988_75).round().max(1.0) as u32;
        while gcd(g, spp) != 1 {
            g += 1;
        }
        (0..spp)
            .map(|k| {
                [
                    to_fixed((k as f64 + 0.5) / spp as f64),
                    to_fixed(((k * g % spp) as f64 + 0.5) / spp as f64),
                ]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_counts_are_grids() {
        assert_eq!(sample_offsets(1), [[128, 128]]);
        assert_eq!(
            sample_offsets(4),
            [[64, 64], [192, 64], [64, 192], [192, 192]]
        );
        // (k + 1/2) / 3 * 256 = 42.67, 128, 213.33, rounded.
        let nine = sample_offsets(9);
        assert_eq!(nine[..3], [[43, 43], [128, 43], [213, 43]]);
        assert_eq!(nine[4], [128, 128]);
        assert_eq!(nine[8], [213, 213]);
    }

    #[test]
    fn other_counts_are_rank_1_lattices() {
        // spp 2: generator round(2 / φ) = 1.
        assert_eq!(sample_offsets(2), [[64, 64], [192, 192]]);
        // spp 3: generator round(3 / φ) = 2, rows 0, 2, 1.
        assert_eq!(sample_offsets(3), [[43, 43], [128, 213], [213, 128]]);
        // spp 5: generator round(5 / φ) = 3, rows 0, 3, 1, 4, 2;
        // (k + 1/2) / 5 * 256 = 25.6, 76.8, 128, 179.2, 230.4.
        assert_eq!(
            sample_offsets(5),
            [[26, 26], [77, 179], [128, 77], [179, 230], [230, 128]]
        );
    }

    #[test]
    fn lattices_are_stratified_in_both_axes() {
        for spp in [2u32, 3, 5, 6, 7, 8, 10, 12, 15, 24] {
            let v = sample_offsets(spp);
            assert_eq!(v.len(), spp as usize);
            for axis in 0..2 {
                let mut strata: Vec<i64> = v.iter().map(|o| o[axis] * spp as i64 / 256).collect();
                strata.sort_unstable();
                let want: Vec<i64> = (0..spp as i64).collect();
                assert_eq!(strata, want, "spp {spp}, axis {axis}");
            }
        }
    }
}
