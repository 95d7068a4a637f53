//! The specialised pyramid view: a [`MipPyramid`]'s levels as slices of one
//! texel format, with the sizes the filters need.

use super::formats::{Format, Lin16, Linear16, Stored, Tiles};
use super::level::Level;
use super::lod::Footprint;
use super::prefix::AreaTables;
use crate::mipmap::MipPyramid;
use crate::sampling::TexCoord2D;

/// Most levels a view holds (a side of 2^32 texels has 33).
const MAX_LEVELS: usize = 33;

/// The first `n` levels of a pyramid in format `F`.
pub(super) struct Pyramid<'a, F: Format> {
    pub(super) fmt: F,
    pub(super) levels: [Level<'a, F::S>; MAX_LEVELS],
    pub(super) n: usize,
    /// The `area` filter's tables, when the lookup uses that filter.
    pub(super) area: Option<&'a AreaTables>,
}

impl<'a> Pyramid<'a, Lin16<'a>> {
    pub(super) fn from_linear16(l16: &'a Linear16) -> Self {
        let mut levels = [Level::EMPTY; MAX_LEVELS];
        let n = l16.levels().len().min(MAX_LEVELS);
        for (d, slot) in levels[..n].iter_mut().enumerate() {
            let (_, w, h) = l16.levels()[d];
            *slot = Level::new(l16.level(d), d, w, h);
        }
        Pyramid {
            fmt: Lin16(l16),
            levels,
            n,
            area: None,
        }
    }
}

impl<'a, F: Stored> Pyramid<'a, F> {
    pub(super) fn new(texture: &'a MipPyramid, fmt: F) -> Self {
        let mut levels = [Level::EMPTY; MAX_LEVELS];
        let mut n = 0;
        let base = texture.base();
        for (d, (slot, img)) in levels.iter_mut().zip(texture.levels()).enumerate() {
            let data = F::slice(img.data());
            // Only levels that match level 0's layout; the unchecked fetches rely on it.
            let texels = img.width() as usize * img.height() as usize;
            if img.channels() != base.channels()
                || img.color_space() != base.color_space()
                || data.len() != texels * base.channels() as usize
            {
                break;
            }
            *slot = Level::new(data, d, img.width(), img.height());
            n += 1;
        }
        Pyramid {
            fmt,
            levels,
            n,
            area: None,
        }
    }
}

impl<'a> Pyramid<'a, Tiles<'a>> {
    /// The levels of a file read through the texture cache, by `fmt`'s
    /// cursor (the levels hold no samples: `fmt` fetches them).
    pub(super) fn tiled(fmt: Tiles<'a>) -> Self {
        let mut levels = [Level::EMPTY; MAX_LEVELS];
        let mut n = 0;
        for (d, (slot, (w, h))) in levels.iter_mut().zip(fmt.0.level_sizes()).enumerate() {
            *slot = Level::new(&[], d, w, h);
            n += 1;
        }
        Pyramid {
            fmt,
            levels,
            n,
            area: None,
        }
    }
}

impl<'a, F: Format> Pyramid<'a, F> {
    /// Attaches `texture`'s `area` tables (this view's pyramid), making them
    /// on first use.
    pub(super) fn attach_area(&mut self, texture: &'a MipPyramid)
    where
        F: Sync,
    {
        let tables = texture.derived_area(|| Some(self.build_area_tables()));
        self.area = tables;
    }

    /// The footprint of `tc` in texels of level 0.
    #[inline(always)]
    pub(super) fn footprint(&self, tc: &TexCoord2D) -> Footprint {
        Footprint::new(self.levels[0].fw, self.levels[0].fh, tc)
    }
}
