//! Sampling settings: the value types that say how a texture is read: wrap
//! modes, filters, a texture coordinate with its derivatives, and the
//! sampler's settings.
//!
//! A leaf that both the pyramid (wrap modes for its kernels' taps) and the
//! sampler import; it imports neither. The sampler re-exports its types.

use glam::Vec4;

/// What happens outside [0, 1] along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Tile the texture (GL_REPEAT).
    #[default]
    Repeat,
    /// Tile with every other copy mirrored (GL_MIRRORED_REPEAT).
    MirroredRepeat,
    /// Repeat the edge texels (GL_CLAMP_TO_EDGE).
    ClampToEdge,
    /// Outside is the sampler's border colour (GL_CLAMP_TO_BORDER).
    ClampToBorder,
}

/// The texture filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The nearest texel of level 0 (GL_NEAREST).
    Nearest,
    /// Bilinear on level 0, no mip-maps (GL_LINEAR).
    Bilinear,
    /// Bilinear on the two levels around GL's level of detail log2(rho),
    /// rho = the length of the footprint's longer edge vector, blended
    /// (GL_LINEAR_MIPMAP_LINEAR).
    #[default]
    Trilinear,
    /// Footprint assembly: several trilinear probes along the footprint's major axis.
    Fpa,
    /// Elliptical weighted average (Heckbert 1989) with a Gaussian filter.
    Ewa,
    /// The box-weighted integral of the bilinear texture over the
    /// footprint parallelogram, from per-line prefix sums.
    Area,
}

impl Filter {
    /// All filters, cheapest first.
    pub const ALL: [Filter; 6] = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
        Filter::Ewa,
        Filter::Area,
    ];

    /// The filter's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
            Filter::Fpa => "fpa",
            Filter::Ewa => "ewa",
            Filter::Area => "area",
        }
    }

    /// The filter called `name` (see [`Filter::name`]).
    pub fn from_name(name: &str) -> Option<Filter> {
        Filter::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether the filter reads mip levels (and so needs a pyramid).
    pub fn uses_mipmaps(self) -> bool {
        matches!(
            self,
            Filter::Trilinear | Filter::Fpa | Filter::Ewa | Filter::Area
        )
    }
}

impl Wrap {
    /// All wrap modes.
    pub const ALL: [Wrap; 4] = [
        Wrap::Repeat,
        Wrap::MirroredRepeat,
        Wrap::ClampToEdge,
        Wrap::ClampToBorder,
    ];

    /// The mode's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::MirroredRepeat => "mirror",
            Wrap::ClampToEdge => "clamp",
            Wrap::ClampToBorder => "border",
        }
    }

    /// The mode called `name` (see [`Wrap::name`]).
    pub fn from_name(name: &str) -> Option<Wrap> {
        Wrap::ALL.into_iter().find(|w| w.name() == name)
    }

    /// Wraps texel index `i` into `0..n`, or `None` outside a clamp-to-border axis.
    #[inline(always)]
    pub fn texel_index(self, i: i32, n: i32) -> Option<i32> {
        match self {
            Wrap::Repeat => Some(if n & (n - 1) == 0 {
                i & (n - 1)
            } else {
                i.rem_euclid(n)
            }),
            Wrap::MirroredRepeat => {
                let k = (i as i64).rem_euclid(2 * n as i64) as i32;
                Some(if k < n { k } else { 2 * n - 1 - k })
            }
            Wrap::ClampToEdge => Some(i.clamp(0, n - 1)),
            Wrap::ClampToBorder => (0..n).contains(&i).then_some(i),
        }
    }
}

/// A texture coordinate with its screen-space derivatives, in normalised
/// texture units (u, v in [0, 1] over the texture).
///
/// `repr(C)`: six f32 in this order, so that eight of them are six AVX
/// registers ([`coords8`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C)]
pub struct TexCoord2D {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
    /// du/dx.
    pub dudx: f32,
    /// dv/dx.
    pub dvdx: f32,
    /// du/dy.
    pub dudy: f32,
    /// dv/dy.
    pub dvdy: f32,
}

impl TexCoord2D {
    /// A coordinate with no footprint (magnification everywhere).
    pub fn point(u: f32, v: f32) -> TexCoord2D {
        TexCoord2D {
            u,
            v,
            ..Default::default()
        }
    }
}

/// Eight [`TexCoord2D`]s as six AVX registers, one field each (`u`, `v`,
/// `dudx`, `dvdx`, `dudy`, `dvdy`, lane `j` from coordinate `j`), and back:
/// a transposition by shuffles, instead of 48 single loads or stores
/// between the interpolation, which makes the fields in registers, and the
/// sampler, which uses them so.
#[cfg(target_arch = "x86_64")]
pub(crate) mod coords8 {
    use super::TexCoord2D;
    use std::arch::x86_64::*;

    /// The fields of `c` (see the module).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn load(c: &[TexCoord2D; 8]) -> [__m256; 6] {
        let p = c.as_ptr() as *const f32;
        // SAFETY: eight `repr(C)` coordinates are 48 contiguous f32.
        let x: [__m256; 6] = std::array::from_fn(|i| unsafe { _mm256_loadu_ps(p.add(8 * i)) });
        // Per 128-bit half (coordinates 0..4 below, 4..8 above), the 64-bit
        // pairs (u, v), (dudx, dvdx), (dudy, dvdy) of four coordinates, in
        // memory order: o0 = [uv0 ab0], o1 = [cd0 uv1], o2 = [ab1 cd1],
        // o3 = [uv2 ab2], o4 = [cd2 uv3], o5 = [ab3 cd3].
        let o: [__m256d; 6] = std::array::from_fn(|i| {
            let (a, b) = (x[i / 2], x[3 + i / 2]);
            _mm256_castps_pd(if i % 2 == 0 {
                _mm256_permute2f128_ps::<0x20>(a, b)
            } else {
                _mm256_permute2f128_ps::<0x31>(a, b)
            })
        });
        let uv_l = _mm256_shuffle_pd::<0b1010>(o[0], o[1]);
        let ab_l = _mm256_shuffle_pd::<0b0101>(o[0], o[2]);
        let cd_l = _mm256_shuffle_pd::<0b1010>(o[1], o[2]);
        let uv_h = _mm256_shuffle_pd::<0b1010>(o[3], o[4]);
        let ab_h = _mm256_shuffle_pd::<0b0101>(o[3], o[5]);
        let cd_h = _mm256_shuffle_pd::<0b1010>(o[4], o[5]);
        let even = |l: __m256d, h: __m256d| {
            _mm256_shuffle_ps::<0b10_00_10_00>(_mm256_castpd_ps(l), _mm256_castpd_ps(h))
        };
        let odd = |l: __m256d, h: __m256d| {
            _mm256_shuffle_ps::<0b11_01_11_01>(_mm256_castpd_ps(l), _mm256_castpd_ps(h))
        };
        [
            even(uv_l, uv_h),
            odd(uv_l, uv_h),
            even(ab_l, ab_h),
            odd(ab_l, ab_h),
            even(cd_l, cd_h),
            odd(cd_l, cd_h),
        ]
    }

    /// Writes the fields `f` (see the module) to `dst[0..8]`.
    ///
    /// # Safety
    /// `dst` must be valid for writing eight coordinates.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn store(dst: *mut TexCoord2D, f: [__m256; 6]) {
        let pair = |a: __m256, b: __m256, hi: bool| {
            _mm256_castps_pd(if hi {
                _mm256_unpackhi_ps(a, b)
            } else {
                _mm256_unpacklo_ps(a, b)
            })
        };
        // Per half: uv_l = [uv0 uv1], uv_h = [uv2 uv3], likewise ab, cd.
        let (uv_l, uv_h) = (pair(f[0], f[1], false), pair(f[0], f[1], true));
        let (ab_l, ab_h) = (pair(f[2], f[3], false), pair(f[2], f[3], true));
        let (cd_l, cd_h) = (pair(f[4], f[5], false), pair(f[4], f[5], true));
        let o = [
            _mm256_unpacklo_pd(uv_l, ab_l),
            _mm256_shuffle_pd::<0b1010>(cd_l, uv_l),
            _mm256_unpackhi_pd(ab_l, cd_l),
            _mm256_unpacklo_pd(uv_h, ab_h),
            _mm256_shuffle_pd::<0b1010>(cd_h, uv_h),
            _mm256_unpackhi_pd(ab_h, cd_h),
        ]
        .map(|x| _mm256_castpd_ps(x));
        let p = dst as *mut f32;
        for i in 0..3 {
            let (a, b) = (o[2 * i], o[2 * i + 1]);
            // SAFETY: the caller's promise; eight `repr(C)` coordinates are
            // 48 contiguous f32.
            unsafe {
                _mm256_storeu_ps(p.add(8 * i), _mm256_permute2f128_ps::<0x20>(a, b));
                _mm256_storeu_ps(p.add(24 + 8 * i), _mm256_permute2f128_ps::<0x31>(a, b));
            }
        }
    }
}

/// How a texture is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// The filter.
    pub filter: Filter,
    /// Wrap mode along u.
    pub wrap_u: Wrap,
    /// Wrap mode along v.
    pub wrap_v: Wrap,
    /// Colour outside the texture for [`Wrap::ClampToBorder`] (linear, straight alpha).
    pub border: Vec4,
    /// Maximum anisotropy for `fpa` and `ewa` (the probe count / axis ratio cap), at least 1.
    pub max_aniso: f32,
    /// Added to the computed level of detail.
    pub lod_bias: f32,
    /// Lowest level of detail used.
    pub min_lod: f32,
    /// Highest level of detail used.
    pub max_lod: f32,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            filter: Filter::Trilinear,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            border: Vec4::ZERO,
            max_aniso: 16.0,
            lod_bias: 0.0,
            min_lod: 0.0,
            max_lod: 1000.0,
        }
    }
}

impl Sampler {
    /// A sampler with `filter` and otherwise default settings.
    pub fn new(filter: Filter) -> Sampler {
        Sampler {
            filter,
            ..Default::default()
        }
    }

    /// The same sampler with wrap mode `wrap` on both axes.
    pub fn with_wrap(mut self, wrap: Wrap) -> Sampler {
        self.wrap_u = wrap;
        self.wrap_v = wrap;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_coordinates_transpose_to_registers_and_back() {
        if !is_x86_feature_detected!("avx2") {
            return;
        }
        use std::arch::x86_64::*;
        // Every field of every coordinate distinct: 10 j + field.
        let c: [TexCoord2D; 8] = std::array::from_fn(|j| {
            let f = |k: usize| (10 * j + k) as f32;
            TexCoord2D {
                u: f(0),
                v: f(1),
                dudx: f(2),
                dvdx: f(3),
                dudy: f(4),
                dvdy: f(5),
            }
        });
        // SAFETY: the CPU has AVX2; `back` holds eight coordinates.
        let (regs, back) = unsafe {
            let regs = coords8::load(&c);
            let mut back = [TexCoord2D::default(); 8];
            coords8::store(back.as_mut_ptr(), regs);
            (regs, back)
        };
        for (k, r) in regs.iter().enumerate() {
            let mut lanes = [0.0f32; 8];
            // SAFETY: `lanes` holds eight floats.
            unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), *r) };
            let want: [f32; 8] = std::array::from_fn(|j| (10 * j + k) as f32);
            assert_eq!(lanes, want, "field {k}");
        }
        assert_eq!(back, c);
    }

    #[test]
    fn wrap_indices_on_a_3_texel_axis() {
        let n = 3;
        let r: Vec<_> = (-4..7).map(|i| Wrap::Repeat.texel_index(i, n)).collect();
        assert_eq!(r, [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0].map(Some));
        let m: Vec<_> = (-4..7)
            .map(|i| Wrap::MirroredRepeat.texel_index(i, n))
            .collect();
        // ... 2 1 0 | 0 1 2 | 2 1 0 | 0 ...
        assert_eq!(m, [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0].map(Some));
        let c: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToEdge.texel_index(i, n))
            .collect();
        assert_eq!(c, [0, 0, 0, 1, 2, 2, 2].map(Some));
        let b: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToBorder.texel_index(i, n))
            .collect();
        assert_eq!(b, [None, None, Some(0), Some(1), Some(2), None, None]);
        // Power-of-two fast path agrees with the general rule.
        for i in -20..20 {
            assert_eq!(Wrap::Repeat.texel_index(i, 4), Some(i.rem_euclid(4)));
        }
    }
}
