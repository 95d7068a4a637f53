//! The files a batch reads: what an executor ships to workers that do not
//! share the driver's file system, and where a worker finds its copy.

use super::jobs::Jobs;
use super::paths::absolute_normal;
use super::task::{load, Loaded, TaskInput};
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::path::PathBuf;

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
