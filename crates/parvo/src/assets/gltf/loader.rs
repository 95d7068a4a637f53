//! The state of one glTF load: the document, its buffers, the asset being
//! filled, the caches (images, textures, materials decoded once) and the
//! warnings said once each.

use crate::assets::asset::{Asset, AssetOptions};
use crate::error::Error;
use crate::image::Image;
use ::gltf as gl;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

pub(super) struct Loader<'a> {
    pub(super) path: &'a Path,
    pub(super) dir: PathBuf,
    pub(super) options: &'a AssetOptions,
    pub(super) doc: &'a gl::Document,
    pub(super) buffers: Vec<Vec<u8>>,
    pub(super) asset: Asset,
    pub(super) images: HashMap<(usize, bool), Option<Image>>,
    pub(super) textures: HashMap<(usize, bool, [u8; 3], u32), Option<usize>>,
    pub(super) materials: HashMap<Option<usize>, usize>,
    pub(super) warned: HashSet<String>,
    pub(super) triangles: usize,
}

impl<'a> Loader<'a> {
    /// A loader for `doc`, read from `path`, with nothing loaded yet.
    pub(super) fn new(path: &'a Path, options: &'a AssetOptions, doc: &'a gl::Document) -> Self {
        Loader {
            path,
            dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            options,
            doc,
            buffers: Vec::new(),
            asset: Asset {
                input_files: vec![path.to_path_buf()],
                ..Asset::default()
            },
            images: HashMap::new(),
            textures: HashMap::new(),
            materials: HashMap::new(),
            warned: HashSet::new(),
            triangles: 0,
        }
    }
}

impl Loader<'_> {
    /// An error naming the file and the glTF element (`meshes[0].primitives[1]`).
    pub(super) fn err(&self, location: &str, message: impl Into<String>) -> Error {
        Error::scene(self.path, Some(location.to_string()), message)
    }

    /// Adds a warning to the asset, once per message.
    pub(super) fn warn(&mut self, message: String) {
        if self.warned.insert(message.clone()) {
            self.asset.warnings.push(message);
        }
    }
}
