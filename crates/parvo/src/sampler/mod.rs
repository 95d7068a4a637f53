//! Texture sampling: wrap modes, level of detail, and the five filters
//! (nearest, bilinear, trilinear, footprint assembly, EWA, area).
//!
//! Conventions are OpenGL's (SCENES.md): texel (i, j) of an `n x m` level has
//! its centre at ((i + 0.5)/n, (j + 0.5)/m); row 0 is v = 0. All filtering
//! happens in linear space on premultiplied alpha; results are premultiplied.
//!
//! The footprint of a pixel is the parallelogram spanned by the two columns
//! of the Jacobian, a = (du/dx, dv/dx) and b = (du/dy, dv/dy), measured in
//! texels of level 0.
//!
//! - `trilinear`: GL's level of detail, rho = max(|a|, |b|), the length of
//!   the longer of the footprint's two edge vectors (not the lecture's
//!   square bounding region of the footprint, whose side lies between
//!   rho/sqrt(2) and 2 rho); level lambda = log2(rho) (+ bias, clamped),
//!   bilinear on levels floor(lambda) and floor(lambda) + 1, blended by the
//!   fraction. lambda <= 0 is magnification: bilinear on level 0.
//! - `fpa` (footprint assembly, Schilling et al. 1996): the parallelogram is
//!   covered by N = min(ceil(major / minor), max_aniso) square trilinear
//!   probes spaced evenly along its principal axis (the major eigenvector
//!   of J J^T); major is the parallelogram's extent along that axis
//!   (|a.e| + |b.e|), minor its area over major. Each probe's level is
//!   chosen from the probe's own square, log2(max(major / N, minor)); the
//!   N probes are bilinear on level floor(lod) and on the next, blended by
//!   the fraction.
//! - `ewa` (Heckbert 1989): a Gaussian over the elliptical footprint. Its
//!   covariance is the target filter's: the pixel's box mapped through the
//!   Jacobian (J diag(1/12, 1/12) J^T, so it matches a box pixel filter in
//!   its second moment) plus the bilinear reconstruction (1/6 texel^2 per
//!   axis); the axis ratio is capped at `max_aniso` by widening the minor
//!   axis. It is evaluated on the texels of one level, the nearest to the
//!   one where the minor standard deviation is 0.6 texel; on level d the
//!   variance the level's box prefilter already applied ((1 - 4^-d)/12) is
//!   subtracted, with a floor of 1/4 texel^2 so that the grid resolves the
//!   Gaussian. Weights are exp(-Q/2) - exp(-2), cut off at two standard
//!   deviations (Q = 4) where they reach zero, from a table; the covariance
//!   is widened by 1/0.5443 so that the truncated weights keep the target's
//!   second moment.
//!   Footprints smaller than a texel (major variance < 1/4) are
//!   magnification: bilinear.
//! - `area`: the exact box integral of the bilinear texture over the
//!   parallelogram, line by line from per-line prefix sums, on the level
//!   where the footprint is two texels thick (see `area`).
//!
//! # Where is what
//!
//! - here: the public face ([`Sampler::sample`], the batch API) and the
//!   dispatch to a texel format, once per call;
//! - `formats`: texel formats and the 16-bit linear copy that 8-bit colour
//!   textures are filtered from (`Linear16`);
//! - `level`: one level as the filters see it; `view`: a pyramid's levels
//!   in one format;
//! - `tiles`: a texture read through the texture cache, tile by tile;
//! - `lod`: footprints, levels of detail, [`LookupInfo`];
//! - `prefix`: the `area` filter's prefix tables;
//! - `taps`: one texel after wrapping, nearest and bilinear;
//! - `trilinear`, `fpa`, `ewa`, `area`: one filter each (`area_rep`: the
//!   `area` filter's chords on exact cells with repeat, `area_simd` their
//!   positions in AVX2, `area_nodes` the nodes both read);
//! - `simd`: the AVX2 path for 8-bit RGB(A) textures and cached tiles
//!   (`simd_tiles` reads the tiles, `lanes` holds the lane helpers);
//!   `ewa_simd`: EWA's, on 8-bit RGB(A) textures.
//!
//! The settings ([`Wrap`], [`Filter`], [`TexCoord2D`], [`Sampler`]) live in
//! `crate::sampling`, which the pyramid imports too; they are re-exported here.

mod area;
mod area_nodes;
mod area_rep;
#[cfg(target_arch = "x86_64")]
mod area_simd;
mod ewa;
#[cfg(target_arch = "x86_64")]
mod ewa_simd;
mod formats;
mod fpa;
#[cfg(target_arch = "x86_64")]
mod lanes;
mod level;
mod lod;
mod prefix;
#[cfg(target_arch = "x86_64")]
mod simd;
#[cfg(target_arch = "x86_64")]
mod simd_tiles;
mod taps;
mod tiles;
mod trace;
mod trilinear;
mod view;

pub use crate::sampling::{Filter, Sampler, TexCoord2D, Wrap};
pub use lod::LookupInfo;
pub use tiles::Cursors;
pub use trace::{LookupTrace, TraceProbe};

use crate::mipmap::MipPyramid;
use formats::{Format, Wide, U8};
use glam::Vec4;
use lod::Footprint;
use view::Pyramid;

impl Sampler {
    /// Samples `texture` at `tc`: linear RGBA with premultiplied alpha.
    pub fn sample(&self, texture: &MipPyramid, tc: TexCoord2D) -> Vec4 {
        let mut out = [Vec4::ZERO];
        self.sample_batch(texture, &[tc], &mut out);
        out[0]
    }

    /// Samples many coordinates in one call: `out[i] = sample(texture, coords[i])`
    /// for `i < min(coords.len(), out.len())`. The texel format is dispatched
    /// once per call, so batches are much faster than single samples.
    ///
    /// On x86-64 CPUs with AVX2, 8-bit RGB and RGBA textures are filtered
    /// (trilinear, fpa) eight taps at a time, and EWA's texels eight at a
    /// time; the results are bit-identical to the portable path's.
    pub fn sample_batch(&self, texture: &MipPyramid, coords: &[TexCoord2D], out: &mut [Vec4]) {
        self.sample_batch_with(texture, coords, out, true, None);
    }

    /// [`Sampler::sample_batch`], with the tile cursors of `cursors` for
    /// textures read through the texture cache: batches that share one
    /// [`Cursors`] find the tiles the earlier ones looked up (the renderer
    /// passes one per thread and screen tile). Same results as without.
    pub fn sample_batch_in(
        &self,
        texture: &MipPyramid,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        cursors: &Cursors,
    ) {
        self.sample_batch_with(texture, coords, out, true, Some(cursors));
    }

    /// [`Sampler::sample_batch`], with the SIMD path allowed or not.
    fn sample_batch_with(
        &self,
        texture: &MipPyramid,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        simd: bool,
        cursors: Option<&Cursors>,
    ) {
        if let Some(set) = udim_set(texture) {
            return set.sample_batch(self, coords, out);
        }
        let s = self.sanitized();
        dispatch(texture, s.filter == Filter::Area, cursors, |pyr| {
            pyr.sample_batch(&s, coords, out, simd)
        });
    }

    /// Like [`Sampler::sample`], also telling which level and how many probes were used.
    pub fn sample_with_info(&self, texture: &MipPyramid, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        if let Some(set) = udim_set(texture) {
            return match set.locate(self, tc) {
                Ok((tile, inner, local)) => inner.sample_with_info(tile, local),
                Err(colour) => (colour, LookupInfo::default()),
            };
        }
        let mut res = (Vec4::ZERO, LookupInfo::default());
        let s = self.sanitized();
        dispatch(texture, s.filter == Filter::Area, None, |pyr| {
            res = pyr.sample(&s, tc)
        });
        res
    }

    /// The level of detail trilinear filtering uses for `tc` on `texture`
    /// (before clamping to the pyramid's levels; <= 0 means magnification).
    pub fn trilinear_lod(&self, texture: &MipPyramid, tc: TexCoord2D) -> f32 {
        let fp = Footprint::new(texture.width() as f32, texture.height() as f32, &tc);
        fp.square_lod(&self.sanitized())
    }
}

/// The UDIM set `texture` is, if it is one.
fn udim_set(texture: &MipPyramid) -> Option<&crate::tiled::UdimSet> {
    texture
        .external()
        .and_then(|e| e.as_any().downcast_ref::<crate::tiled::UdimSet>())
}

/// Calls `f` with a [`Pyramid`] view of `texture` specialised to its texel
/// format, with the `area` filter's tables if `area`; a texture read
/// through the cache by a cursor of `cursors`, or of this call's.
fn dispatch(
    texture: &MipPyramid,
    area: bool,
    cursors: Option<&Cursors>,
    f: impl FnOnce(&dyn SampleOne),
) {
    use crate::color::ColorSpace::{Linear, Srgb};
    use crate::image::SampleFormat;
    // A pyramid read through the texture cache: its tiles, by a cursor of
    // this call's (the `area` filter's tables need whole levels: they are
    // read once, see `MipPyramid::levels`, and sampled like any float level).
    let tiled = texture
        .external()
        .and_then(|e| e.as_any().downcast_ref::<crate::tiled::TiledSource>());
    if let (Some(source), false) = (tiled, area) {
        let sample = |cursor: &tiles::TileCursor| f(&Pyramid::tiled(formats::Tiles(cursor)));
        return match cursors {
            Some(c) => c.with(&source.file, sample),
            None => sample(&tiles::TileCursor::new(&source.file)),
        };
    }
    let base = texture.base();
    let srgb = base.color_space() == Srgb;
    macro_rules! go {
        ($fmt:expr) => {{
            let mut p = Pyramid::new(texture, $fmt);
            if area {
                p.attach_area(texture);
            }
            f(&p)
        }};
    }
    if let Some(l16) = texture.linear16() {
        let mut p = Pyramid::from_linear16(l16);
        if area {
            p.attach_area(texture);
        }
        return f(&p);
    }
    match (base.format(), base.channels(), base.color_space()) {
        (SampleFormat::U8, 1, Srgb) => go!(U8::<1, true>::new()),
        (SampleFormat::U8, 2, Srgb) => go!(U8::<2, true>::new()),
        (SampleFormat::U8, 3, Srgb) => go!(U8::<3, true>::new()),
        (SampleFormat::U8, 4, Srgb) => go!(U8::<4, true>::new()),
        (SampleFormat::U8, 1, Linear) => go!(U8::<1, false>::new()),
        (SampleFormat::U8, 2, Linear) => go!(U8::<2, false>::new()),
        (SampleFormat::U8, 3, Linear) => go!(U8::<3, false>::new()),
        (SampleFormat::U8, _, Linear) => go!(U8::<4, false>::new()),
        (SampleFormat::U16, 1, _) if srgb => go!(Wide::<u16, 1, true>::NEW),
        (SampleFormat::U16, 2, _) if srgb => go!(Wide::<u16, 2, true>::NEW),
        (SampleFormat::U16, 3, _) if srgb => go!(Wide::<u16, 3, true>::NEW),
        (SampleFormat::U16, _, _) if srgb => go!(Wide::<u16, 4, true>::NEW),
        (SampleFormat::U16, 1, _) => go!(Wide::<u16, 1, false>::NEW),
        (SampleFormat::U16, 2, _) => go!(Wide::<u16, 2, false>::NEW),
        (SampleFormat::U16, 3, _) => go!(Wide::<u16, 3, false>::NEW),
        (SampleFormat::U16, _, _) => go!(Wide::<u16, 4, false>::NEW),
        (SampleFormat::F32, 1, _) if srgb => go!(Wide::<f32, 1, true>::NEW),
        (SampleFormat::F32, 2, _) if srgb => go!(Wide::<f32, 2, true>::NEW),
        (SampleFormat::F32, 3, _) if srgb => go!(Wide::<f32, 3, true>::NEW),
        (SampleFormat::F32, _, _) if srgb => go!(Wide::<f32, 4, true>::NEW),
        (SampleFormat::F32, 1, _) => go!(Wide::<f32, 1, false>::NEW),
        (SampleFormat::F32, 2, _) => go!(Wide::<f32, 2, false>::NEW),
        (SampleFormat::F32, 3, _) => go!(Wide::<f32, 3, false>::NEW),
        (SampleFormat::F32, _, _) => go!(Wide::<f32, 4, false>::NEW),
        (SampleFormat::U8, _, Srgb) => go!(U8::<4, true>::new()),
    }
}

/// Object-safe face of [`Pyramid`], so that `dispatch` can hand out any specialisation.
trait SampleOne {
    fn sample(&self, sampler: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo);
    fn sample_batch(&self, sampler: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4], simd: bool);
}

impl<F: Format> SampleOne for Pyramid<'_, F> {
    fn sample_batch(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4], simd: bool) {
        self.sample_batch_stored(s, coords, out, simd);
        if F::SCALE != 1.0 {
            let len = coords.len().min(out.len());
            for o in &mut out[..len] {
                *o *= 1.0 / F::SCALE;
            }
        }
    }

    fn sample(&self, s: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        let (c, info) = if s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat {
            self.one::<true>(s, tc)
        } else {
            self.one::<false>(s, tc)
        };
        (c * (1.0 / F::SCALE), info)
    }
}

impl<F: Format> Pyramid<'_, F> {
    /// The sampler's border colour, premultiplied, in stored units.
    fn border(s: &Sampler) -> Vec4 {
        let b = s.border;
        Vec4::new(b.x * b.w, b.y * b.w, b.z * b.w, b.w) * F::SCALE
    }

    /// [`SampleOne::sample_batch`] in stored units.
    fn sample_batch_stored(
        &self,
        s: &Sampler,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        simd: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if simd && self.sample_batch_simd(s, coords, out) {
            return;
        }
        if s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat {
            self.batch::<true>(s, coords, out, simd)
        } else {
            self.batch::<false>(s, coords, out, simd)
        }
    }

    /// The AVX2 path, if it handles this format and filter (see `simd`).
    #[cfg(target_arch = "x86_64")]
    fn sample_batch_simd(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4]) -> bool {
        if s.filter == Filter::Ewa {
            return self.ewa_batch_simd(s, coords, out);
        }
        if let Some(cursor) = self.fmt.tiles() {
            return simd::sample_tiles(cursor, s, Self::border(s), coords, out);
        }
        let Some(l16) = self.fmt.linear16() else {
            return false;
        };
        let levels = &l16.levels()[..self.n];
        simd::sample_lin16(l16.texels(), levels, s, Self::border(s), coords, out)
    }

    /// The portable batch path.
    fn batch<const REP: bool>(
        &self,
        s: &Sampler,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        simd: bool,
    ) {
        // One loop per filter, so that each inlines its own path.
        let border = Self::border(s);
        let pairs = out.iter_mut().zip(coords.iter().map(sanitize));
        match s.filter {
            Filter::Nearest => pairs.for_each(|(o, tc)| *o = self.nearest(s, border, tc.u, tc.v)),
            Filter::Bilinear => {
                pairs.for_each(|(o, tc)| *o = self.bilinear::<REP>(0, s, border, tc.u, tc.v))
            }
            Filter::Trilinear => pairs.for_each(|(o, tc)| {
                let lod = self.footprint(&tc).square_lod(s);
                *o = self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v)
            }),
            Filter::Fpa => pairs
                .for_each(|(o, tc)| *o = self.fpa::<REP>(&self.footprint(&tc), s, border, &tc).0),
            Filter::Ewa => pairs
                .for_each(|(o, tc)| *o = self.ewa::<REP>(&self.footprint(&tc), s, border, &tc).0),
            Filter::Area => {
                // The area filter's AVX2 path is within its lookups.
                let mut scratch = area_rep::Scratch::new(simd);
                pairs.for_each(|(o, tc)| {
                    *o = self
                        .area::<REP>(&self.footprint(&tc), s, border, &tc, &mut scratch)
                        .0
                })
            }
        }
    }

    /// One lookup, with what it used.
    #[inline]
    fn one<const REP: bool>(&self, s: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        let tc = sanitize(&tc);
        let border = Self::border(s);
        let one = LookupInfo {
            lod: 0.0,
            probes: 1.0,
        };
        match s.filter {
            Filter::Nearest => (self.nearest(s, border, tc.u, tc.v), one),
            Filter::Bilinear => (self.bilinear::<REP>(0, s, border, tc.u, tc.v), one),
            Filter::Trilinear => self.trilinear::<REP>(s, border, &tc),
            Filter::Fpa => self.fpa::<REP>(&self.footprint(&tc), s, border, &tc),
            Filter::Ewa => self.ewa::<REP>(&self.footprint(&tc), s, border, &tc),
            Filter::Area => area_rep::with_scratch(|scratch| {
                self.area::<REP>(&self.footprint(&tc), s, border, &tc, scratch)
            }),
        }
    }
}

/// Non-finite coordinates sample at 0; non-finite derivatives count as 0
/// (all four: magnification), for every filter.
#[inline(always)]
fn sanitize(tc: &TexCoord2D) -> TexCoord2D {
    let f = |x: f32| if x.is_finite() { x } else { 0.0 };
    TexCoord2D {
        u: f(tc.u),
        v: f(tc.v),
        dudx: f(tc.dudx),
        dvdx: f(tc.dvdx),
        dudy: f(tc.dudy),
        dvdy: f(tc.dvdy),
    }
}

#[cfg(test)]
mod tests;
