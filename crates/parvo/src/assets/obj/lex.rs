//! The line grammar shared by OBJ and MTL: logical lines (`\`
//! continuations joined, `#` comments removed), the keyword and the rest,
//! finite numbers, and errors naming the file and the line.

use crate::error::{Error, Result};
use std::path::Path;

/// An error at `line` of the file at `path`.
pub(super) fn scene_err(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::scene(path, Some(format!("line {line}")), message)
}

/// Finite numbers from `tokens`, at least `min` of them.
pub(super) fn numbers(
    path: &Path,
    line: usize,
    what: &str,
    tokens: &[&str],
    min: usize,
) -> Result<Vec<f64>> {
    let mut out = Vec::with_capacity(tokens.len());
    for t in tokens {
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => out.push(v),
            Ok(v) => {
                return Err(scene_err(
                    path,
                    line,
                    format!("{what}: expected finite numbers, found {v}"),
                ))
            }
            Err(_) => {
                return Err(scene_err(
                    path,
                    line,
                    format!("{what}: expected a number, found `{t}`"),
                ))
            }
        }
    }
    if out.len() < min {
        return Err(scene_err(
            path,
            line,
            format!(
                "{what}: expected at least {min} numbers, found {}",
                out.len()
            ),
        ));
    }
    Ok(out)
}

/// Logical lines (with `\` continuations joined), numbered from 1, comments removed.
pub(super) fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut pending = String::new();
    let mut pending_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let raw = raw.split('#').next().unwrap_or("");
        if pending.is_empty() {
            pending_line = k + 1;
        }
        if let Some(stripped) = raw.trim_end().strip_suffix('\\') {
            pending.push_str(stripped);
            pending.push(' ');
            continue;
        }
        pending.push_str(raw);
        out.push((pending_line, std::mem::take(&mut pending)));
    }
    if !pending.is_empty() {
        out.push((pending_line, pending));
    }
    out
}

/// The keyword and the rest of the line (trimmed).
pub(super) fn split_keyword(line: &str) -> Option<(&str, &str)> {
    let line = line.trim();
    if line.is_empty() {
        return None;
    }
    Some(match line.find(char::is_whitespace) {
        Some(i) => (&line[..i], line[i..].trim()),
        None => (line, ""),
    })
}
