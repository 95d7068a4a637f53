//! Image files: PNG, JPEG, OpenEXR and Radiance HDR in, PNG and OpenEXR out.
//!
//! Loading keeps the file's channels (1 to 4) and sample type (8-bit, 16-bit
//! or float) so an RGBA8 texture costs 4 bytes a texel. The colour space
//! follows one default rule, which [`LoadOptions::color_space`] overrides:
//! integer images (8 and 16 bit) are sRGB, float images (EXR, HDR) linear.
//!
//! The size is checked against [`LoadOptions::max_bytes`] from the header,
//! before anything is allocated. Writing is atomic: the file is written
//! under a temporary name in the same folder, then renamed.

use crate::color::{linear_to_srgb8, srgb8_to_linear, srgb_to_linear, unorm8, ColorSpace};
use crate::error::{Error, Result};
use crate::image::{Image, SampleFormat, TexelData};
use image::codecs::png::{CompressionType, FilterType};
use image::{ColorType, DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, ImageError};
use std::io::{BufReader, Cursor, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// How hard PNG output is compressed (`parvo render --png-compression`,
/// [`Image::save_with`]): the same pixels, a trade of encoding time for file
/// size, the levels of the `png` crate's encoder (through `image`), with
/// adaptive row filters; `Fast` is what [`Image::save`] writes (and
/// [`PngCompression::default`]). (No uncompressed level: at 1080p writing
/// the 6 MB took longer than `Fast`'s encoding, docs/performance.md.)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PngCompression {
    /// `png`'s fast deflate (fdeflate), the default.
    #[default]
    Fast,
    /// `png`'s balanced level (zlib-style deflate; `parvo batch`'s level).
    Balanced,
    /// `png`'s high level: the smallest files, the slowest.
    Best,
}

impl PngCompression {
    /// Every level, by its name.
    pub const ALL: [PngCompression; 3] = [
        PngCompression::Fast,
        PngCompression::Balanced,
        PngCompression::Best,
    ];

    /// `fast`, `balanced` or `best`.
    pub fn name(self) -> &'static str {
        match self {
            PngCompression::Fast => "fast",
            PngCompression::Balanced => "balanced",
            PngCompression::Best => "best",
        }
    }

    /// The level of a name (as [`PngCompression::name`] gives it).
    pub fn from_name(name: &str) -> Option<PngCompression> {
        PngCompression::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The `png` crate's level (what `image` maps [`PngCompression::codec`]
    /// to), for the encoders that use `png` directly.
    pub(crate) fn png(self) -> png::Compression {
        match self {
            PngCompression::Fast => png::Compression::Fast,
            PngCompression::Balanced => png::Compression::Balanced,
            PngCompression::Best => png::Compression::High,
        }
    }

    fn codec(self) -> CompressionType {
        match self {
            PngCompression::Fast => CompressionType::Fast,
            PngCompression::Balanced => CompressionType::Default,
            PngCompression::Best => CompressionType::Best,
        }
    }
}

/// How an image file is loaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// The colour space of the samples; `None` = the default rule (8-bit and
    /// 16-bit integer images are sRGB, float images are linear). Set
    /// `Some(ColorSpace::Linear)` for data textures (heights, normals, masks).
    pub color_space: Option<ColorSpace>,
    /// Largest decoded size accepted, in bytes (width x height x channels x
    /// bytes per sample). Checked from the header, before allocating.
    pub max_bytes: u64,
}

impl LoadOptions {
    /// The default limit on the decoded size: 4 GiB.
    pub const DEFAULT_MAX_BYTES: u64 = 4 << 30;
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            color_space: None,
            max_bytes: LoadOptions::DEFAULT_MAX_BYTES,
        }
    }
}

/// What an image file holds, read from its header only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageInfo {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels per texel (1 to 4).
    pub channels: u8,
    /// The sample format the image is stored in once loaded.
    pub format: SampleFormat,
    /// The colour space after the default rule or the override.
    pub color_space: ColorSpace,
}

impl ImageInfo {
    /// Bytes of the decoded level 0.
    pub fn byte_size(&self) -> u64 {
        self.width as u64 * self.height as u64 * self.channels as u64 * self.format.bytes() as u64
    }
}

/// An open decoder with the facts read from its header.
struct Header<'a> {
    decoder: Box<dyn ImageDecoder + 'a>,
    info: ImageInfo,
    /// A JPEG: its texels are decoded by [`decode_jpeg`], not by `image`.
    jpeg: bool,
}

fn decoding(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::decoding(path, e.to_string())
}

/// Maps an `image` error met while reading `path` to ours. Truncated files
/// surface as I/O errors from the decoders: they are decoding errors here.
fn read_error(path: &Path, e: ImageError) -> Error {
    match e {
        ImageError::Limits(l) => Error::Limits(format!("{}: {l}", path.display())),
        ImageError::IoError(io) => decoding(path, format!("truncated or unreadable data: {io}")),
        ImageError::Unsupported(u) => decoding(path, format!("unsupported format: {u}")),
        other => decoding(path, other),
    }
}

fn open_header(path: &Path, options: &LoadOptions) -> Result<Header<'static>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut reader = image::ImageReader::new(BufReader::new(file));
    if let Ok(format) = image::ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    // Content wins over the extension.
    let reader = reader
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?;
    reader_header(reader, path, options)
}

fn reader_header<'a, R: std::io::BufRead + std::io::Seek + 'a>(
    mut reader: image::ImageReader<R>,
    path: &Path,
    options: &LoadOptions,
) -> Result<Header<'a>> {
    if reader.format().is_none() {
        return Err(decoding(
            path,
            "unknown image format (expected PNG, JPEG, OpenEXR or Radiance HDR)",
        ));
    }
    // Only the header is read here; the real limit is set below, once the
    // size is known and checked.
    reader.no_limits();
    let jpeg = reader.format() == Some(image::ImageFormat::Jpeg);
    let decoder = reader.into_decoder().map_err(|e| read_error(path, e))?;
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 {
        return Err(decoding(
            path,
            format!("image size {width}x{height}: both sides must be at least 1"),
        ));
    }
    let color_type = decoder.color_type();
    let channels = color_type.channel_count();
    let format = match color_type.bytes_per_pixel() / channels {
        1 => SampleFormat::U8,
        2 => SampleFormat::U16,
        _ => SampleFormat::F32,
    };
    let default_space = match format {
        SampleFormat::F32 => ColorSpace::Linear,
        _ => ColorSpace::Srgb,
    };
    let info = ImageInfo {
        width,
        height,
        channels,
        format,
        color_space: options.color_space.unwrap_or(default_space),
    };
    Ok(Header {
        decoder: Box::new(decoder),
        info,
        jpeg,
    })
}

fn check_limit(path: &Path, info: &ImageInfo, max_bytes: u64) -> Result<()> {
    let bytes = info.byte_size();
    if bytes > max_bytes {
        return Err(Error::Limits(format!(
            "{}: a {}x{} image with {} channels of {} bytes needs {bytes} bytes, more than the \
             limit of {max_bytes} bytes (raise it: `parvo render --max-texture-mib`, \
             `parvo mipmap` and `parvo normalmap` --max-bytes, LoadOptions::max_bytes)",
            path.display(),
            info.width,
            info.height,
            info.channels,
            info.format.bytes(),
        )));
    }
    Ok(())
}

impl Image {
    /// Reads an image file's size, channels and sample format from its header,
    /// without decoding the texels.
    pub fn probe(path: &Path, options: &LoadOptions) -> Result<ImageInfo> {
        Ok(open_header(path, options)?.info)
    }

    /// Loads a PNG, JPEG, OpenEXR or Radiance HDR file.
    ///
    /// Channels and sample type are kept (grey, grey + alpha, RGB, RGBA; 8 or
    /// 16 bit, or float); the colour space follows [`LoadOptions`]. Errors:
    /// [`Error::Io`] if the file cannot be opened, [`Error::Limits`] if the
    /// decoded size exceeds `options.max_bytes` (checked before allocating),
    /// [`Error::Decoding`] for unknown formats, empty, truncated or corrupt
    /// files. Every error names the file.
    pub fn open(path: &Path, options: &LoadOptions) -> Result<Image> {
        let header = open_header(path, options)?;
        if header.jpeg {
            // The JPEG path decodes from memory (as `image` does too).
            drop(header);
            let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
            return Image::decode(&bytes, path, options);
        }
        decode_header(header, path, options, None)
    }

    /// Decodes an image held in memory (a glTF buffer view or data URI),
    /// with the same rules and errors as [`Image::open`]; `name` stands for
    /// the file in errors (e.g. `model.glb: images[2]`). The format is
    /// recognised from the content.
    pub fn decode(bytes: &[u8], name: &Path, options: &LoadOptions) -> Result<Image> {
        let reader = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| Error::io(name, e))?;
        let header = reader_header(reader, name, options)?;
        let jpeg = header.jpeg.then_some(bytes);
        decode_header(header, name, options, jpeg)
    }
}

fn decode_header(
    header: Header<'_>,
    path: &Path,
    options: &LoadOptions,
    jpeg: Option<&[u8]>,
) -> Result<Image> {
    let Header {
        mut decoder, info, ..
    } = header;
    check_limit(path, &info, options.max_bytes)?;
    if let Some(bytes) = jpeg {
        drop(decoder);
        let data = TexelData::U8(decode_jpeg(bytes, &info, path)?);
        let space = options.color_space.unwrap_or(ColorSpace::Srgb);
        return Image::new(info.width, info.height, info.channels, space, data)
            .map_err(|e| decoding(path, e));
    }
    // Decoders may need working memory beside the output (EXR, JPEG).
    let mut limits = image::Limits::no_limits();
    limits.max_alloc = Some(options.max_bytes.saturating_mul(2).saturating_add(64 << 20));
    decoder
        .set_limits(limits)
        .map_err(|e| read_error(path, e))?;
    let dynamic = DynamicImage::from_decoder(decoder).map_err(|e| read_error(path, e))?;
    let (width, height) = (dynamic.width(), dynamic.height());
    if (width, height) != (info.width, info.height) {
        return Err(decoding(path, "decoded size differs from the header"));
    }
    let (channels, data) = match dynamic {
        DynamicImage::ImageLuma8(b) => (1, TexelData::U8(b.into_raw())),
        DynamicImage::ImageLumaA8(b) => (2, TexelData::U8(b.into_raw())),
        DynamicImage::ImageRgb8(b) => (3, TexelData::U8(b.into_raw())),
        DynamicImage::ImageRgba8(b) => (4, TexelData::U8(b.into_raw())),
        DynamicImage::ImageLuma16(b) => (1, TexelData::U16(b.into_raw())),
        DynamicImage::ImageLumaA16(b) => (2, TexelData::U16(b.into_raw())),
        DynamicImage::ImageRgb16(b) => (3, TexelData::U16(b.into_raw())),
        DynamicImage::ImageRgba16(b) => (4, TexelData::U16(b.into_raw())),
        DynamicImage::ImageRgb32F(b) => (3, TexelData::F32(b.into_raw())),
        other => (4, TexelData::F32(other.into_rgba32f().into_raw())),
    };
    let space = options.color_space.unwrap_or(match data.format() {
        SampleFormat::F32 => ColorSpace::Linear,
        _ => ColorSpace::Srgb,
    });
    Image::new(width, height, channels, space, data).map_err(|e| decoding(path, e))
}

/// Decodes a JPEG's texels with zune-jpeg (the decoder `image` uses) in
/// strict mode, so that a scan which ends early (a truncated file) or holds
/// an undecodable code (corrupt data) is an error instead of a picture whose
/// lower part is grey. `info` is the header as `image` read it; the output
/// has its channels (grey, grey + alpha, RGB or RGBA; CMYK and YCCK become
/// RGB, as with `image`).
///
/// The scan data must be followed by the end-of-image marker
/// ([`jpeg_has_end_marker`]): a truncated file has none. Strict mode also
/// refuses some header quirks that real files have (fill bytes between two
/// header segments); such a file is decoded leniently. See
/// docs/robustness.md.
fn decode_jpeg(bytes: &[u8], info: &ImageInfo, path: &Path) -> Result<Vec<u8>> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace as Out;
    use zune_core::options::DecoderOptions;
    use zune_jpeg::JpegDecoder;
    let out = match info.channels {
        1 => Out::Luma,
        2 => Out::LumaA,
        3 => Out::RGB,
        _ => Out::RGBA,
    };
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(out)
        .set_max_width(usize::MAX)
        .set_max_height(usize::MAX);
    // A scan cut in its last few bytes can still decode in strict mode
    // (the bit reader pads the final code with zeros), so the marker is
    // required in both modes.
    if !jpeg_has_end_marker(bytes) {
        return Err(decoding(
            path,
            "truncated JPEG: the scan data is not followed by an end-of-image marker",
        ));
    }
    // zune-jpeg 0.5.15 multiplies a corrupt file's DC prediction by its
    // quantisation value in i32 unchecked (`bitstream.rs:400`, found by the
    // `image_decode` fuzz target): with overflow checks on (debug and test
    // builds) that panics, in release it wraps. A panic inside the decoder
    // is a decoding error here, never a crash.
    let decode = || {
        let mut strict =
            JpegDecoder::new_with_options(ZCursor::new(bytes), options.set_strict_mode(true));
        if strict.decode_headers().is_ok() {
            strict.decode()
        } else {
            JpegDecoder::new_with_options(ZCursor::new(bytes), options.set_strict_mode(false))
                .decode()
        }
    };
    let texels = std::panic::catch_unwind(std::panic::AssertUnwindSafe(decode))
        .map_err(|_| decoding(path, "corrupt JPEG data: the decoder failed on it"))?
        .map_err(|e| jpeg_error(path, e))?;
    let expected = info.width as usize * info.height as usize * info.channels as usize;
    if texels.len() != expected {
        return Err(decoding(path, "decoded size differs from the header"));
    }
    Ok(texels)
}

/// A zune-jpeg error in words, naming the file.
fn jpeg_error(path: &Path, e: zune_jpeg::errors::DecodeErrors) -> Error {
    use zune_jpeg::errors::DecodeErrors as E;
    let what = match e {
        E::Format(m) | E::HuffmanDecode(m) | E::MCUError(m) => m,
        E::FormatStatic(m) => m.to_string(),
        E::SosError(m) => format!("start of scan: {m}"),
        E::SofError(m) => format!("start of frame: {m}"),
        E::DqtError(m) => format!("quantisation table: {m}"),
        E::ExhaustedData => "the data ends early".to_string(),
        E::IoErrors(io) => format!("the data ends early ({io:?})"),
        other => format!("{other:?}"),
    };
    decoding(path, format!("corrupt or truncated JPEG data: {what}"))
}

/// Whether a JPEG stream holds an end-of-image marker (`FF D9`) after its
/// first start-of-scan: the header segments are walked by their lengths (so
/// bytes inside an EXIF thumbnail do not count), then the rest is searched.
/// Inside scan data a `FF` byte is always followed by `00` or a restart
/// marker, so `FF D9` there is the real end.
fn jpeg_has_end_marker(bytes: &[u8]) -> bool {
    let mut at = 2; // after SOI
    loop {
        while bytes.get(at) == Some(&0xFF) && bytes.get(at + 1) == Some(&0xFF) {
            at += 1; // fill bytes
        }
        let (Some(&0xFF), Some(&marker)) = (bytes.get(at), bytes.get(at + 1)) else {
            // A stray byte between segments: look for the next marker.
            match bytes
                .get(at + 1..)
                .and_then(|b| b.iter().position(|&x| x == 0xFF))
            {
                Some(i) => {
                    at += 1 + i;
                    continue;
                }
                None => return false,
            }
        };
        match marker {
            0xD9 => return false, // end before any scan
            0xDA => break,
            0x01 | 0xD0..=0xD8 => at += 2,
            _ => {
                let (Some(&hi), Some(&lo)) = (bytes.get(at + 2), bytes.get(at + 3)) else {
                    return false;
                };
                at += 2 + (usize::from(hi) << 8 | usize::from(lo));
            }
        }
    }
    bytes[at..].windows(2).any(|w| w == [0xFF, 0xD9])
}

impl Image {
    /// Writes the image; the format follows the extension: `.png` or `.exr`.
    ///
    /// - PNG: 8-bit and 16-bit images are written as they are (same channels,
    ///   same codes; PNG stores no colour space, so a linear data texture must
    ///   be loaded back with [`LoadOptions::color_space`]). Float images are
    ///   written as 8 bit in the PNG convention, sRGB: a linear float image's
    ///   colour is encoded with [`linear_to_srgb8`] (so loading the PNG with
    ///   the default rule gives back the same linear colours to 8-bit
    ///   precision), an sRGB float image's values are rounded with
    ///   [`unorm8`]; alpha is always rounded with `unorm8`.
    /// - EXR: float, always linear RGB or RGBA (grey is written as RGB, grey +
    ///   alpha as RGBA). Integer and sRGB images are converted to linear float.
    ///
    /// The file appears atomically (a temporary file in the same folder is
    /// renamed over it). Errors: [`Error::Io`] naming the path if the folder
    /// cannot be written, [`Error::Unsupported`] for other extensions.
    pub fn save(&self, path: &Path) -> Result<()> {
        self.save_with(path, PngCompression::default())
    }

    /// As [`Image::save`], a PNG compressed as `png` says (EXR files are
    /// written as by `save`).
    pub fn save_with(&self, path: &Path, png: PngCompression) -> Result<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let bytes = match ext.as_deref() {
            Some("png") => self.encode_png(path, png)?,
            Some("exr") => self.encode_exr(path)?,
            _ => {
                return Err(Error::Unsupported(format!(
                    "{}: cannot write this format (use .png or .exr)",
                    path.display()
                )))
            }
        };
        write_atomically(path, &bytes)
    }

    fn encode_png(&self, path: &Path, png: PngCompression) -> Result<Vec<u8>> {
        let c = self.channels();
        let (buf, color): (Vec<u8>, ExtendedColorType) = match self.data() {
            TexelData::U8(d) => (d.clone(), extended(c, 8)),
            TexelData::U16(d) => (
                d.iter().flat_map(|v| v.to_ne_bytes()).collect(),
                extended(c, 16),
            ),
            TexelData::F32(d) => {
                let linear = self.color_space() == ColorSpace::Linear;
                let alpha = alpha_index(c);
                let buf = d
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        if linear && Some(i % c as usize) != alpha {
                            linear_to_srgb8(v)
                        } else {
                            unorm8(v)
                        }
                    })
                    .collect();
                (buf, extended(c, 8))
            }
        };
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new_with_quality(
            &mut out,
            png.codec(),
            FilterType::Adaptive,
        )
        .write_image(&buf, self.width(), self.height(), color)
        .map_err(|e| Error::encoding(path, e.to_string()))?;
        Ok(out)
    }

    fn encode_exr(&self, path: &Path) -> Result<Vec<u8>> {
        let c = self.channels() as usize;
        let out_c = if self.has_alpha() { 4 } else { 3 };
        let alpha = alpha_index(self.channels());
        let srgb = self.color_space() == ColorSpace::Srgb;
        let n = self.width() as usize * self.height() as usize;
        let mut samples = Vec::with_capacity(n * out_c);
        for t in 0..n {
            let mut s = [0.0f32; 4];
            for (k, v) in s.iter_mut().enumerate().take(c) {
                let i = t * c + k;
                let is_alpha = Some(k) == alpha;
                *v = match self.data() {
                    TexelData::U8(d) if srgb && !is_alpha => srgb8_to_linear(d[i]),
                    TexelData::U8(d) => d[i] as f32 / 255.0,
                    TexelData::U16(d) if srgb && !is_alpha => srgb_to_linear(d[i] as f32 / 65535.0),
                    TexelData::U16(d) => d[i] as f32 / 65535.0,
                    TexelData::F32(d) if srgb && !is_alpha => srgb_to_linear(d[i]),
                    TexelData::F32(d) => d[i],
                };
            }
            let rgba = match c {
                1 => [s[0], s[0], s[0], 1.0],
                2 => [s[0], s[0], s[0], s[1]],
                _ => s,
            };
            samples.extend_from_slice(&rgba[..out_c]);
        }
        let buf: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
        let color = if out_c == 4 {
            ExtendedColorType::Rgba32F
        } else {
            ExtendedColorType::Rgb32F
        };
        let mut out = Cursor::new(Vec::new());
        image::codecs::openexr::OpenExrEncoder::new(&mut out)
            .write_image(&buf, self.width(), self.height(), color)
            .map_err(|e| Error::encoding(path, e.to_string()))?;
        Ok(out.into_inner())
    }
}

/// The index of the alpha sample within a texel, if any.
fn alpha_index(channels: u8) -> Option<usize> {
    match channels {
        2 => Some(1),
        4 => Some(3),
        _ => None,
    }
}

fn extended(channels: u8, bits: u8) -> ExtendedColorType {
    let ct = match (channels, bits) {
        (1, 8) => ColorType::L8,
        (2, 8) => ColorType::La8,
        (3, 8) => ColorType::Rgb8,
        (4, 8) => ColorType::Rgba8,
        (1, _) => ColorType::L16,
        (2, _) => ColorType::La16,
        (3, _) => ColorType::Rgb16,
        _ => ColorType::Rgba16,
    };
    ct.into()
}

/// A temporary file's name beside `path` (hidden, unique in this process:
/// `.NAME.PID-N.tmp`), to be renamed over `path` once complete.
pub(crate) fn temp_path(path: &Path) -> Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| Error::Parameter(format!("{}: not a file path", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".{}-{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    Ok(path.with_file_name(tmp_name))
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path)?;
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}
