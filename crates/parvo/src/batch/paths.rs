//! Where a batch's input files are: their key in a shipped copy, and
//! where a worker looks for them under the copy's folder.

use std::path::{Component, Path, PathBuf};

/// `path` made absolute (from this process's folder), `.` and `..`
/// resolved by name, not through links: the key of a file in a shipped
/// copy, the same however the jobs, scenes and models spell it.
pub fn absolute_normal(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// Where `path` is looked for under `root`: `root` followed by the
/// components of `path` made absolute, `..` kept (never above `root`). The
/// copies of the files are at their [`absolute_normal`] paths; a `..` is
/// then resolved by the file system under `root`, as it was on the
/// driver, so the folder before it must exist there (the worker makes the
/// jobs' folder), and error messages name the file as the driver's did.
pub(super) fn under_root(root: &Path, path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = root.to_path_buf();
    let mut depth = 0usize;
    for c in abs.components() {
        match c {
            Component::Normal(n) => {
                out.push(n);
                depth += 1;
            }
            Component::ParentDir if depth > 0 => {
                out.push("..");
                depth -= 1;
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_normal_resolves_dots_by_name() {
        assert_eq!(
            absolute_normal(Path::new("/a/./b/../c/d.png")),
            PathBuf::from("/a/c/d.png")
        );
        assert_eq!(absolute_normal(Path::new("/../x")), PathBuf::from("/x"));
        let here = std::env::current_dir().unwrap();
        assert_eq!(absolute_normal(Path::new("x/../y")), here.join("y"));
        assert_eq!(
            under_root(Path::new("/tmp/r"), Path::new("/a/./b/../c.glb")),
            PathBuf::from("/tmp/r/a/b/../c.glb")
        );
        // Never above the root.
        assert_eq!(
            under_root(Path::new("/tmp/r"), Path::new("/../a/../../x")),
            PathBuf::from("/tmp/r/a/../x")
        );
    }
}
