//! Checks on an output path before any work is done: its folder exists, is
//! a folder and can be written to, the path is not a folder itself, and it
//! is not one of the inputs. A render that would fail at the end fails at
//! once, saying which folder or file.

use crate::CliError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// The folder `out` is written into (`.` for a bare file name).
fn folder_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether `a` and `b` name the same file (by their canonical paths when
/// both exist).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Refuses `out` if it is one of `inputs`.
pub fn check_not_input<'a>(
    out: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), CliError> {
    for input in inputs {
        if same_file(out, input) {
            return Err(CliError::Msg(format!(
                "{}: the output would overwrite an input ({}); choose another output file",
                out.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// Checks that `out` can be written and is none of `inputs`.
pub fn check_output<'a>(
    out: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), CliError> {
    let folder = folder_of(out);
    let err = |m: String| Err(CliError::Msg(format!("{}: {m}", out.display())));
    match std::fs::metadata(&folder) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return err(format!(
                "the output folder {} does not exist (create it first)",
                folder.display()
            ));
        }
        Err(e) => {
            return err(format!(
                "cannot use the output folder {}: {e}",
                folder.display()
            ))
        }
        Ok(m) if !m.is_dir() => {
            return err(format!(
                "the output folder {} is not a folder",
                folder.display()
            ));
        }
        Ok(_) => {}
    }
    if out.is_dir() {
        return err("is a folder: give a file name (e.g. out.png)".into());
    }
    check_not_input(out, inputs)?;
    // Writable: the atomic write creates a temporary file in the folder and
    // renames it, so try exactly that kind of create (and remove it).
    static N: AtomicU32 = AtomicU32::new(0);
    let probe = folder.join(format!(
        ".parvo-write-check-{}-{}.tmp",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => err(format!(
            "cannot write to the output folder {}: {e}",
            folder.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bare_name_is_in_the_current_folder() {
        assert_eq!(folder_of(Path::new("out.png")), PathBuf::from("."));
        assert_eq!(folder_of(Path::new("a/b/out.png")), PathBuf::from("a/b"));
    }

    #[test]
    fn a_missing_folder_is_named() {
        let out = Path::new("no-such-folder-parvo/x/out.png");
        let e = check_output(out, []).unwrap_err().to_string();
        assert!(
            e.contains("the output folder no-such-folder-parvo/x does not exist"),
            "{e}"
        );
    }
}
