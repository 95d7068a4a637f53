//! Where the bytes come from: the GLB container (a JSON chunk and an
//! optional BIN chunk), the buffers of the document, base64 data URIs and
//! percent-encoded file names next to the model.

use super::loader::Loader;
use crate::assets::files::read_file;
use crate::error::{Error, Result};
use ::gltf as gl;
use std::path::Path;

fn read_u32(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Splits a GLB into its JSON chunk and optional BIN chunk.
pub(super) fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let bad = |m: String| Error::decoding(path, format!("GLB: {m}"));
    if bytes.len() < 20 {
        return Err(bad(format!(
            "{} bytes: too short for a header",
            bytes.len()
        )));
    }
    let version = read_u32(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(bad(format!("version {version}: only glTF 2 is supported")));
    }
    let length = read_u32(bytes, 8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(bad(format!(
            "the header says {length} bytes, the file holds {} (truncated)",
            bytes.len()
        )));
    }
    let bytes = &bytes[..length];
    let chunk = |at: usize| -> Result<Option<(u32, &'a [u8], usize)>> {
        if at + 8 > bytes.len() {
            return Ok(None);
        }
        let len = read_u32(bytes, at).unwrap_or(0) as usize;
        let kind = read_u32(bytes, at + 4).unwrap_or(0);
        let end = (at + 8).checked_add(len).filter(|&e| e <= bytes.len());
        let Some(end) = end else {
            return Err(bad(format!(
                "the chunk at byte {at} claims {len} bytes, past the end of the file"
            )));
        };
        Ok(Some((kind, &bytes[at + 8..end], end.next_multiple_of(4))))
    };
    let Some((kind, json, next)) = chunk(12)? else {
        return Err(bad("no JSON chunk".into()));
    };
    if kind != 0x4E4F_534A {
        return Err(bad(format!(
            "the first chunk has type {kind:#x}, expected JSON"
        )));
    }
    let bin = match chunk(next)? {
        Some((0x004E_4942, data, _)) => Some(data),
        _ => None,
    };
    Ok((json, bin))
}

/// Standard or URL-safe base64, padding and whitespace tolerated.
fn base64_decode(s: &str) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut acc = 0u32;
    let mut bits = 0;
    for (k, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return Err(format!("invalid base64 character at {k}")),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

pub(super) fn percent_decode(s: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut k = 0;
    while k < b.len() {
        if b[k] == b'%' && k + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[k + 1]), hex(b[k + 2])) {
                out.push(h * 16 + l);
                k += 3;
                continue;
            }
        }
        out.push(b[k]);
        k += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

impl Loader<'_> {
    /// Reads every buffer of the document (the GLB's `blob`, a data URI or
    /// a file), checking each holds its `byteLength`.
    pub(super) fn read_buffers(&mut self, blob: Option<&[u8]>) -> Result<()> {
        let doc = self.doc;
        for b in doc.buffers() {
            let loc = format!("buffers[{}]", b.index());
            let data = match b.source() {
                gl::buffer::Source::Bin => blob.map(<[u8]>::to_vec).ok_or_else(|| {
                    self.err(
                        &loc,
                        "refers to the GLB binary chunk, but the file has none",
                    )
                })?,
                gl::buffer::Source::Uri(uri) => self.uri_bytes(uri, &loc)?,
            };
            if data.len() < b.length() {
                return Err(self.err(
                    &loc,
                    format!(
                        "holds {} bytes, but its byteLength is {} (truncated)",
                        data.len(),
                        b.length()
                    ),
                ));
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    /// The bytes of a data URI, or of a file relative to the model.
    pub(super) fn uri_bytes(&mut self, uri: &str, loc: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((_, data)) = rest.split_once(";base64,") else {
                return Err(self.err(loc, "only base64 data URIs are supported"));
            };
            return base64_decode(data).map_err(|e| self.err(loc, format!("data URI: {e}")));
        }
        if uri.contains("://") {
            return Err(self.err(
                loc,
                format!("`{uri}`: only files next to the model and data URIs are read"),
            ));
        }
        let file = self.dir.join(percent_decode(uri));
        self.asset.input_files.push(file.clone());
        read_file(&file, self.options.max_file_bytes)
            .map_err(|e| self.err(loc, format!("cannot read `{}`: {e}", file.display())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trip_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert!(base64_decode("T*Q=").is_err());
        assert_eq!(percent_decode("my%20file.bin"), "my file.bin");
        assert_eq!(percent_decode("100%"), "100%");
    }

    #[test]
    fn glb_container_errors_name_the_problem() {
        let p = Path::new("x.glb");
        let e = split_glb(p, b"glTF").unwrap_err().to_string();
        assert!(e.contains("x.glb") && e.contains("too short"), "{e}");
        let mut b = b"glTF".to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&1000u32.to_le_bytes());
        b.extend_from_slice(&[0; 12]);
        let e = split_glb(p, &b).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
