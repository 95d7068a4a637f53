//! Files of the loaders: reading with a size limit, names for messages.

use crate::error::{Error, Result};
use std::path::Path;

/// The file name of `path` for texture names and messages.
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads a whole file, refusing files larger than `max_bytes` before reading.
pub(super) fn read_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file"),
        ));
    }
    if meta.len() > max_bytes {
        return Err(Error::Limits(format!(
            "{}: {} bytes, more than the limit of {max_bytes} bytes (AssetOptions::max_file_bytes)",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}
