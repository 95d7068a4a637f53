//! The band writer: a PNG written row band by row band into a temporary
//! file beside the output, renamed over it once the last row is in. The
//! writer holds one band at a time, never the frame.

use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The temporary file, remembering the first write error: the PNG
/// encoder writes its last chunk when dropped, where errors are lost.
struct Checked {
    file: std::fs::File,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl Write for Checked {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.file.write(buf);
        if let Err(e) = &r {
            let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert(std::io::Error::new(e.kind(), e.to_string()));
        }
        r
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// A buffer the encoder can own (its stream writer wants a `'static`
/// writer).
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut v = self.0.lock().unwrap_or_else(|p| p.into_inner());
        v.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The batch's PNG encoder: one set of settings for the band writer and
/// [`BandWriter::encode`], so both give the same bytes.
fn encoder<'a, W: Write>(w: W, width: u32, height: u32, channels: u8) -> png::Encoder<'a, W> {
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(if channels == 4 {
        png::ColorType::Rgba
    } else {
        png::ColorType::Rgb
    });
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(crate::PngCompression::Balanced.png());
    enc.set_filter(png::Filter::Adaptive);
    enc
}

/// An 8-bit RGB or RGBA PNG being written in row bands, top to bottom.
///
/// Every output of a batch goes through it, banded or not, so a frame
/// rendered in bands and the same frame rendered whole give the same file,
/// byte for byte. Dropped before [`BandWriter::finish`], it removes its
/// temporary file and the output is not touched.
pub struct BandWriter {
    path: PathBuf,
    tmp: PathBuf,
    width: u32,
    height: u32,
    channels: u8,
    rows: u32,
    stream: Option<png::StreamWriter<'static, Checked>>,
    file: std::fs::File,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl BandWriter {
    /// Starts `path`: `width x height` pixels of `channels` (3 or 4) 8-bit
    /// samples.
    pub fn create(path: &Path, width: u32, height: u32, channels: u8) -> Result<BandWriter> {
        if !(channels == 3 || channels == 4) || width == 0 || height == 0 {
            return Err(Error::Parameter(format!(
                "{}: a band writer takes a non-empty RGB or RGBA image",
                path.display()
            )));
        }
        let tmp = crate::io::temp_path(path)?;
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io(path, e))?;
        let error = Arc::new(Mutex::new(None));
        let checked = Checked {
            file: file.try_clone().map_err(|e| Error::io(path, e))?,
            error: error.clone(),
        };
        let mut w = BandWriter {
            path: path.to_path_buf(),
            tmp,
            width,
            height,
            channels,
            rows: 0,
            stream: None,
            file,
            error,
        };
        let stream = encoder(checked, width, height, channels)
            .write_header()
            .and_then(|h| h.into_stream_writer())
            .map_err(|e| w.encoding(e))?;
        w.stream = Some(stream);
        Ok(w)
    }

    /// The PNG file the band writer makes of `image` as one band (an 8-bit
    /// RGB or RGBA image), in memory: the same bytes, for executors that
    /// encode a whole frame on a worker and write it elsewhere.
    pub fn encode(image: &Image) -> Result<Vec<u8>> {
        let name = Path::new("<frame>");
        let TexelData::U8(data) = image.data() else {
            return Err(Error::Parameter(
                "a band writer takes an 8-bit image".into(),
            ));
        };
        let (w, h, c) = (image.width(), image.height(), image.channels());
        if !(c == 3 || c == 4) || w == 0 || h == 0 {
            return Err(Error::Parameter(
                "a band writer takes a non-empty RGB or RGBA image".into(),
            ));
        }
        // The band writer's path (an owned stream writer), into memory.
        let out = Shared::default();
        let mut stream = encoder(out.clone(), w, h, c)
            .write_header()
            .and_then(|h| h.into_stream_writer())
            .map_err(|e| Error::encoding(name, e.to_string()))?;
        stream
            .write_all(data)
            .map_err(|e| Error::encoding(name, e.to_string()))?;
        // `finish` writes the image data's end, the drop the end chunk.
        stream
            .finish()
            .map_err(|e| Error::encoding(name, e.to_string()))?;
        let bytes = std::mem::take(&mut *out.0.lock().unwrap_or_else(|p| p.into_inner()));
        Ok(bytes)
    }

    /// Rows written so far.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// The image's width.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// The image's height.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel (3 or 4).
    pub fn channels(&self) -> u8 {
        self.channels
    }

    fn encoding(&self, e: impl std::fmt::Display) -> Error {
        Error::encoding(&self.path, e.to_string())
    }

    /// Appends the next band: an 8-bit image as wide as the output with the
    /// output's channels.
    pub fn write_band(&mut self, band: &Image) -> Result<()> {
        let TexelData::U8(data) = band.data() else {
            return Err(Error::Parameter(format!(
                "{}: a band must be 8-bit",
                self.path.display()
            )));
        };
        if band.width() != self.width
            || band.channels() != self.channels
            || self.rows + band.height() > self.height
        {
            return Err(Error::Parameter(format!(
                "{}: a {}x{} band of {} channels does not fit rows {}.. of the {}x{} image of {} channels",
                self.path.display(),
                band.width(),
                band.height(),
                band.channels(),
                self.rows,
                self.width,
                self.height,
                self.channels
            )));
        }
        let stream = self.stream.as_mut().expect("the stream lives until finish");
        let r = stream.write_all(data);
        r.map_err(|e| Error::io(&self.path, e))?;
        self.rows += band.height();
        Ok(())
    }

    /// Ends the PNG and renames it over the output; an error if rows are
    /// missing.
    pub fn finish(mut self) -> Result<()> {
        if self.rows != self.height {
            return Err(Error::Parameter(format!(
                "{}: {} of {} rows written",
                self.path.display(),
                self.rows,
                self.height
            )));
        }
        let stream = self.stream.take().expect("the stream lives until finish");
        // `finish` writes the image data's end; dropping the stream then
        // writes the end chunk.
        stream.finish().map_err(|e| self.encoding(e))?;
        if let Some(e) = self.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(Error::io(&self.path, e));
        }
        self.file
            .sync_all()
            .and_then(|()| std::fs::rename(&self.tmp, &self.path))
            .map_err(|e| Error::io(&self.path, e))?;
        self.tmp = PathBuf::new();
        Ok(())
    }
}

impl Drop for BandWriter {
    fn drop(&mut self) {
        // Unfinished (an error, or a cancelled batch): no partial output.
        drop(self.stream.take());
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ColorSpace;

    fn band(w: u32, h: u32, v: u8) -> Image {
        Image::new(
            w,
            h,
            3,
            ColorSpace::Srgb,
            TexelData::U8(vec![v; (w * h * 3) as usize]),
        )
        .unwrap()
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("parvo-band-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn bands_make_the_image_and_the_file_appears_when_complete() {
        let d = dir("ok");
        let out = d.join("a.png");
        let mut w = BandWriter::create(&out, 5, 3, 3).unwrap();
        w.write_band(&band(5, 1, 10)).unwrap();
        assert!(!out.exists(), "not before the last row");
        w.write_band(&band(5, 2, 200)).unwrap();
        w.finish().unwrap();
        let img = Image::open(&out, &Default::default()).unwrap();
        let TexelData::U8(px) = img.data() else {
            panic!("8-bit")
        };
        assert_eq!((img.width(), img.height()), (5, 3));
        assert_eq!(px[..15], [10; 15]);
        assert_eq!(px[15..], [200; 30]);
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            1,
            "no temporary file left"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn encode_gives_the_band_writers_bytes() {
        let d = dir("encode");
        let out = d.join("a.png");
        let mut data = Vec::new();
        for i in 0..(7 * 5 * 4) {
            data.push((i * 37 % 251) as u8);
        }
        let img = Image::new(7, 5, 4, ColorSpace::Srgb, TexelData::U8(data.clone())).unwrap();
        let mut w = BandWriter::create(&out, 7, 5, 4).unwrap();
        for (y0, y1) in [(0, 2), (2, 5)] {
            let rows = data[y0 * 28..y1 * 28].to_vec();
            let band = Image::new(
                7,
                (y1 - y0) as u32,
                4,
                ColorSpace::Srgb,
                TexelData::U8(rows),
            );
            w.write_band(&band.unwrap()).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(
            BandWriter::encode(&img).unwrap(),
            std::fs::read(&out).unwrap()
        );
        let float = Image::new(2, 2, 3, ColorSpace::Linear, TexelData::F32(vec![0.0; 12]));
        assert!(BandWriter::encode(&float.unwrap()).is_err(), "8-bit only");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_wrong_band_or_missing_rows_leave_no_file() {
        let d = dir("bad");
        let out = d.join("a.png");
        let mut w = BandWriter::create(&out, 5, 3, 3).unwrap();
        assert!(w.write_band(&band(4, 1, 0)).is_err(), "too narrow");
        assert!(w.write_band(&band(5, 4, 0)).is_err(), "too many rows");
        w.write_band(&band(5, 2, 0)).unwrap();
        let e = w.finish().unwrap_err().to_string();
        assert!(e.contains("2 of 3 rows"), "{e}");
        let w = BandWriter::create(&out, 5, 3, 3).unwrap();
        drop(w);
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            0,
            "nothing left behind"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}
