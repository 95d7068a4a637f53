//! Storage samples: decoding to linear and encoding back, per sample type.

use crate::color::{linear_to_srgb, linear_to_srgb8, srgb8_decode_table, srgb_to_linear, unorm8};
use crate::image::TexelData;
use std::sync::OnceLock;

/// The 65536 linear values of the 16-bit sRGB codes, computed in f64.
fn srgb16_decode_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=u16::MAX)
            .map(|i| {
                let c = i as f64 / 65535.0;
                (if c <= 0.04045 {
                    c / 12.92
                } else {
                    ((c + 0.055) / 1.055).powf(2.4)
                }) as f32
            })
            .collect()
    })
}

/// `1/255 * a` for each 8-bit alpha code, as `a as f32 / 255.0`.
pub(super) fn alpha8_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0f32; 256];
        for (i, v) in t.iter_mut().enumerate() {
            *v = i as f32 / 255.0;
        }
        t
    })
}

#[inline]
fn unorm16(c: f32) -> u16 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (65535.0 * c + 0.5) as u16
}

/// `Sample::slice` and `Sample::wrap` for the sample type of `TexelData::$variant`.
macro_rules! texel_data {
    ($variant:ident) => {
        fn slice(data: &TexelData) -> &[Self] {
            match data {
                TexelData::$variant(d) => d,
                _ => &[],
            }
        }
        fn wrap(v: Vec<Self>) -> TexelData {
            TexelData::$variant(v)
        }
    };
}

/// A storage sample type: decoding to linear and encoding back.
pub(super) trait Sample: Copy + Send + Sync {
    /// Linear value; `srgb` = this is a colour sample of an sRGB image.
    fn decode(self, srgb: bool) -> f32;
    /// Back to storage; integer formats clamp to [0, 1].
    fn encode(v: f32, srgb: bool) -> Self;
    /// The stored value normalised to [0, 1] (integers) or as is (float).
    fn unorm(self) -> f32;
    /// The data of an image of this type.
    fn slice(data: &TexelData) -> &[Self];
    /// Wraps samples as texel data.
    fn wrap(v: Vec<Self>) -> TexelData;
}

impl Sample for u8 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb8_decode_table()[self as usize]
        } else {
            alpha8_table()[self as usize]
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            linear_to_srgb8(v)
        } else {
            unorm8(v)
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self as f32 / 255.0
    }
    texel_data!(U8);
}

impl Sample for u16 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb16_decode_table()[self as usize]
        } else {
            self as f32 / 65535.0
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            unorm16(linear_to_srgb(v))
        } else {
            unorm16(v)
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self as f32 / 65535.0
    }
    texel_data!(U16);
}

impl Sample for f32 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb_to_linear(self)
        } else {
            self
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            linear_to_srgb(v)
        } else {
            v
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self
    }
    texel_data!(F32);
}

/// The index of the alpha sample within a texel, if any.
pub(super) fn alpha_index(channels: usize) -> Option<usize> {
    match channels {
        2 => Some(1),
        4 => Some(3),
        _ => None,
    }
}
