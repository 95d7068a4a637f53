//! The files a batch reads: what an executor ships to workers that do not
//! share the driver's file system, and where a worker finds its copy.

use super::jobs::Jobs;
use super::task::{load, Loaded, TaskInput};
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

impl Jobs {
    /// Every file the tasks read: each distinct model or scene, and the
    /// files its loader read (textures, MTL libraries, glTF buffers and
    /// images, meshes and models of a scene), as absolute paths with `.`
    /// and `..` resolved by name; sorted, each once.
    ///
    /// The inputs are loaded to find out (in parallel, one at a time
    /// each, not kept): the loaders are the only complete list of what a
    /// file refers to. An input that fails to load brings itself only; its
    /// tasks fail on the worker with the same message. A missing texture
    /// that a model only warns about is not listed (it is missing on the
    /// worker too).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut seen = BTreeSet::new();
        let firsts: Vec<_> = self
            .tasks
            .iter()
            .filter(|t| seen.insert((&t.input_path, matches!(t.input, TaskInput::Scene))))
            .collect();
        let lists: Vec<Vec<PathBuf>> = firsts
            .par_iter()
            .map(|t| match load(t) {
                Ok(Loaded::Scene(s)) => s.input_files.clone(),
                Ok(Loaded::Model(a)) => a.input_files.clone(),
                Err(_) => Vec::new(),
            })
            .collect();
        let mut files = BTreeSet::new();
        for (t, list) in firsts.iter().zip(lists) {
            files.insert(absolute_normal(&t.input_path));
            files.extend(list.iter().map(|p| absolute_normal(p)));
        }
        files.into_iter().collect()
    }
}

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
