//! The contact sheet: the whole pyramid on one image, in the classic
//! layout (level 0 on the left, the smaller levels stacked top to bottom to
//! its right). Presentation, so it lives in the CLI, not in the library.

use parvo::{Error, Image, MipPyramid, Result, TexelData};

/// The contact sheet's size and each level's top-left corner.
///
/// The sheet is `w0 + w1` wide (just `w0` for a 1-level pyramid) and as tall
/// as the taller of level 0 and the column of levels 1, 2, ...: for a
/// `2^n x 2^n` image `1.5 * 2^n x 2^n`, the column being `2^n - 1` high; for
/// a wide image the column can be the taller (8x2: 12x3).
///
/// The places are each level's top-left texel, level 0 first. Level 0 is at
/// (0, 0); levels 1, 2, ... are stacked top to bottom in a column to its
/// right, at x = width of level 0, each directly below the one before.
pub struct SheetLayout {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Each level's top-left texel, level 0 first.
    pub places: Vec<(u32, u32)>,
}

/// Level 0 at (0, 0); levels 1, 2, ... stacked top to bottom in a column
/// at x = width of level 0. Fails with [`Error::Limits`] if a side would
/// not fit in a `u32`.
pub fn sheet_layout(pyramid: &MipPyramid) -> Result<SheetLayout> {
    let too_big = || Error::Limits("contact sheet: a side exceeds 2^32 - 1 texels".into());
    let levels = pyramid.levels();
    let base = pyramid.base();
    let column_x = base.width();
    let column_w = levels.get(1).map_or(0, Image::width);
    let width = column_x.checked_add(column_w).ok_or_else(too_big)?;
    let mut places = vec![(0, 0)];
    let mut y = 0u32;
    for level in &levels[1..] {
        places.push((column_x, y));
        y = y.checked_add(level.height()).ok_or_else(too_big)?;
    }
    Ok(SheetLayout {
        width,
        height: base.height().max(y),
        places,
    })
}

/// The whole pyramid on one image, in the classic layout: level 0 on
/// the left, the smaller levels stacked top to bottom to its right
/// ([`sheet_layout`]).
///
/// The sheet has the sample format, channels and colour space of the
/// pyramid, and every level's samples are copied exactly (no
/// resampling); texels that no level covers are 0 (black, and
/// transparent where there is alpha). The sheet's size is checked
/// against [`Image::new`]'s limits before anything is allocated.
pub fn contact_sheet(pyramid: &MipPyramid) -> Result<Image> {
    let SheetLayout {
        width,
        height,
        places,
    } = sheet_layout(pyramid)?;
    let base = pyramid.base();
    let c = base.channels() as usize;
    let len = (width as u64)
        .checked_mul(height as u64)
        .and_then(|n| n.checked_mul(c as u64))
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| {
            Error::Limits(format!(
                "contact sheet of {width}x{height} texels overflows"
            ))
        })?;
    fn paste<T: Copy + Default>(
        len: usize,
        sheet_w: usize,
        c: usize,
        levels: &[Image],
        places: &[(u32, u32)],
        slice: fn(&TexelData) -> &[T],
    ) -> Vec<T> {
        let mut out = vec![T::default(); len];
        for (level, &(x0, y0)) in levels.iter().zip(places) {
            let src = slice(level.data());
            let row = level.width() as usize * c;
            for (y, src_row) in src.chunks_exact(row.max(1)).enumerate() {
                let start = ((y0 as usize + y) * sheet_w + x0 as usize) * c;
                out[start..start + row].copy_from_slice(src_row);
            }
        }
        out
    }
    let (w, levels) = (width as usize, pyramid.levels());
    let data = match base.data() {
        TexelData::U8(_) => TexelData::U8(paste(len, w, c, levels, &places, |d| match d {
            TexelData::U8(d) => d,
            _ => &[],
        })),
        TexelData::U16(_) => TexelData::U16(paste(len, w, c, levels, &places, |d| match d {
            TexelData::U16(d) => d,
            _ => &[],
        })),
        TexelData::F32(_) => TexelData::F32(paste(len, w, c, levels, &places, |d| match d {
            TexelData::F32(d) => d,
            _ => &[],
        })),
    };
    Image::new(width, height, base.channels(), base.color_space(), data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use parvo::{ColorSpace, MipOptions, SampleFormat};

    /// Level d holds the value 10 d + (x + 3 y) / 100 in channel 0 and
    /// d / 10 in channel 1 (float, so every value survives exactly).
    fn tagged_pyramid(sizes: &[(u32, u32)], channels: u8) -> MipPyramid {
        let levels = sizes
            .iter()
            .enumerate()
            .map(|(d, &(w, h))| {
                Image::from_fn(
                    w,
                    h,
                    channels,
                    SampleFormat::F32,
                    ColorSpace::Linear,
                    |x, y| {
                        let v = 10.0 * d as f32 + (x + 3 * y) as f32 / 100.0;
                        [v, d as f32 / 10.0, 0.5, 1.0]
                    },
                )
                .unwrap()
            })
            .collect();
        MipPyramid::from_levels(levels).unwrap()
    }

    #[test]
    fn an_8x8_sheet_is_12x8_with_each_level_in_its_place() {
        let sizes = MipPyramid::level_sizes(8, 8);
        assert_eq!(sizes, [(8, 8), (4, 4), (2, 2), (1, 1)]);
        let p = tagged_pyramid(&sizes, 2);
        let SheetLayout {
            width: w,
            height: h,
            places,
        } = sheet_layout(&p).unwrap();
        // By hand: 8 + 4 wide; the column is 4 + 2 + 1 = 7 high, level 0 is 8.
        assert_eq!((w, h), (12, 8));
        assert_eq!(places, [(0, 0), (8, 0), (8, 4), (8, 6)]);
        let sheet = contact_sheet(&p).unwrap();
        assert_eq!(
            (sheet.width(), sheet.height(), sheet.channels()),
            (12, 8, 2)
        );
        assert_eq!(sheet.format(), SampleFormat::F32);
        assert_eq!(sheet.color_space(), ColorSpace::Linear);
        let TexelData::F32(d) = sheet.data() else {
            panic!("float sheet expected")
        };
        let at = |x: usize, y: usize, k: usize| d[(y * 12 + x) * 2 + k];
        // Every texel of every level, at its place.
        for (level, &(x0, y0)) in p.levels().iter().zip(&places) {
            let TexelData::F32(src) = level.data() else {
                unreachable!()
            };
            for y in 0..level.height() as usize {
                for x in 0..level.width() as usize {
                    for k in 0..2 {
                        let want = src[(y * level.width() as usize + x) * 2 + k];
                        assert_eq!(at(x0 as usize + x, y0 as usize + y, k), want);
                    }
                }
            }
        }
        // Spot values computed by hand: level 1 texel (3, 2) = 10 + 9/100,
        // level 2 texel (1, 1) = 20 + 4/100, the 1x1 level = 30.
        assert_eq!(at(11, 2, 0), 10.0 + 9.0 / 100.0);
        assert_eq!(at(9, 5, 0), 20.0 + 4.0 / 100.0);
        assert_eq!((at(8, 6, 0), at(8, 6, 1)), (30.0, 0.3));
        // Uncovered texels are 0: right of the 1x1 level, and the last row
        // of the column.
        for (x, y) in [(9, 6), (11, 6), (8, 7), (11, 7)] {
            assert_eq!((at(x, y, 0), at(x, y, 1)), (0.0, 0.0), "({x}, {y})");
        }
    }

    #[test]
    fn a_wide_pyramid_makes_the_column_taller_than_level_0() {
        // 8x2 -> 4x1 -> 2x1 -> 1x1: the column is 3 high, level 0 only 2.
        let p = tagged_pyramid(&MipPyramid::level_sizes(8, 2), 1);
        let SheetLayout {
            width: w,
            height: h,
            places,
        } = sheet_layout(&p).unwrap();
        assert_eq!((w, h), (12, 3));
        assert_eq!(places, [(0, 0), (8, 0), (8, 1), (8, 2)]);
        let sheet = contact_sheet(&p).unwrap();
        let TexelData::F32(d) = sheet.data() else {
            panic!("float sheet expected")
        };
        assert_eq!(d.len(), 12 * 3);
        assert_eq!(d[0], 0.0); // level 0 (0, 0)
        assert_eq!(d[7 + 12], (7 + 3) as f32 / 100.0); // level 0 (7, 1)
        assert_eq!(d[2 * 12], 0.0); // below level 0: uncovered
        assert_eq!(d[11], 10.0 + 3.0 / 100.0); // level 1 (3, 0)
        assert_eq!(d[9 + 12], 20.0 + 1.0 / 100.0); // level 2 (1, 0)
        assert_eq!(d[8 + 2 * 12], 30.0); // level 3
    }

    #[test]
    fn a_built_8bit_pyramid_keeps_its_codes_and_a_single_level_is_itself() {
        let img = Image::from_fn(6, 4, 3, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
            [x as f32 / 5.0, y as f32 / 3.0, 0.25, 1.0]
        })
        .unwrap();
        let p = MipPyramid::build(img.clone(), &MipOptions::default()).unwrap();
        // 6x4 -> 3x2 -> 1x1: 9 wide, max(4, 2 + 1) high.
        let sheet = contact_sheet(&p).unwrap();
        assert_eq!((sheet.width(), sheet.height()), (9, 4));
        assert_eq!(sheet.color_space(), ColorSpace::Srgb);
        let (TexelData::U8(d), TexelData::U8(l1), TexelData::U8(l2)) =
            (sheet.data(), p.levels()[1].data(), p.levels()[2].data())
        else {
            panic!("8-bit sheet expected")
        };
        for y in 0..2 {
            assert_eq!(&d[(y * 9 + 6) * 3..(y * 9 + 9) * 3], &l1[y * 9..y * 9 + 9]);
        }
        assert_eq!(&d[(2 * 9 + 6) * 3..(2 * 9 + 7) * 3], &l2[..]);
        assert_eq!(&d[(3 * 9 + 6) * 3..(3 * 9 + 9) * 3], &[0u8; 9]);
        let single = contact_sheet(&MipPyramid::single(img.clone())).unwrap();
        assert_eq!(single, img);
    }
}
