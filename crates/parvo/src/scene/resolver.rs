//! The context of one scene file being resolved ([`Resolver`]): its text,
//! path, folder and limits; errors that name the line, column and field;
//! the look-up of named textures and materials.

use super::limits::SceneLimits;
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// "line L, column C" of byte offset `at`, with the line's text.
pub(crate) fn location(text: &str, at: usize) -> String {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    let line_text = text[line_start..].lines().next().unwrap_or("").trim();
    format!("line {line}, column {col} (`{line_text}`)")
}

/// One scene file being resolved.
pub(super) struct Resolver<'a> {
    /// The scene text (for line and column of errors).
    pub(super) text: &'a str,
    /// The scene file, named in errors.
    pub(super) path: &'a Path,
    /// The folder relative file references are resolved against.
    pub(super) base: &'a Path,
    pub(super) limits: &'a SceneLimits,
}

impl Resolver<'_> {
    /// An error at `field`, with the line and column of the table starting
    /// at byte `span_start` when known.
    pub(super) fn err(
        &self,
        span_start: Option<usize>,
        field: &str,
        message: impl Into<String>,
    ) -> Error {
        let loc = match span_start {
            Some(s) => format!("{}: {field}", location(self.text, s)),
            None => field.to_string(),
        };
        Error::scene(self.path, Some(loc), message)
    }

    /// The index of the `kind` (`"material"`, `"texture"`) named `name` in
    /// `index`; the error, at `{field}.{kind}`, lists the names there are.
    pub(super) fn named_index(
        &self,
        field: &str,
        at: usize,
        kind: &str,
        name: &str,
        index: &BTreeMap<String, usize>,
    ) -> Result<usize> {
        index.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = index.keys().map(String::as_str).collect();
            self.err(
                Some(at),
                &format!("{field}.{kind}"),
                format!("no {kind} named `{name}` ({kind}s: {})", known.join(", ")),
            )
        })
    }
}
