//! Images and textures of the document: each image decoded once per colour
//! space (sRGB for colour, linear for data), each (image, colour space,
//! sampler, alpha coverage) made a texture once; the glTF sampler mapped to
//! parvo's wrap modes and filter.

use super::buffers::percent_decode;
use super::loader::Loader;
use crate::assets::files::file_name;
use crate::assets::texture::{image_texture, texture_load_options};
use crate::error::Result;
use crate::image::Image;
use crate::sampler::{Filter, Wrap};
use ::gltf as gl;
use std::path::{Path, PathBuf};

impl Loader<'_> {
    /// The image of `images[index]` decoded (once per colour space), or
    /// `None` with a warning naming it.
    pub(super) fn image(&mut self, index: usize, linear: bool) -> Option<Image> {
        if let Some(i) = self.images.get(&(index, linear)) {
            return i.clone();
        }
        let img = self.doc.images().nth(index).expect("validated index");
        let loc = format!("images[{index}]");
        let label = match img.source() {
            gl::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                format!("{loc} (`{}`)", percent_decode(uri))
            }
            _ => img.name().map_or(loc.clone(), |n| format!("{loc} (`{n}`)")),
        };
        let bytes: Result<Vec<u8>> = match img.source() {
            gl::image::Source::View { view, .. } => {
                self.view_bytes(&view, &loc).map(<[u8]>::to_vec)
            }
            gl::image::Source::Uri { uri, .. } => self.uri_bytes(uri, &loc),
        };
        let opts = texture_load_options(linear, self.options.max_texture_bytes);
        let name = PathBuf::from(format!("{}: {label}", self.path.display()));
        let result = bytes.and_then(|b| Image::decode(&b, &name, &opts));
        let out = match result {
            Ok(i) => Some(i),
            Err(e) => {
                self.warn(format!(
                    "{}: texture {label} cannot be loaded ({e}); the material renders without it",
                    self.path.display()
                ));
                None
            }
        };
        self.images.insert((index, linear), out.clone());
        out
    }

    pub(super) fn sampler_of(tex: &gl::Texture) -> ([Wrap; 2], Filter) {
        use gl::texture::{MagFilter, MinFilter, WrappingMode};
        let s = tex.sampler();
        let wrap = |w: WrappingMode| match w {
            WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            WrappingMode::Repeat => Wrap::Repeat,
        };
        let filter = match (s.min_filter(), s.mag_filter()) {
            (Some(MinFilter::Nearest), _) | (None, Some(MagFilter::Nearest)) => Filter::Nearest,
            (Some(MinFilter::Linear), _) => Filter::Bilinear,
            _ => Filter::Trilinear,
        };
        ([wrap(s.wrap_s()), wrap(s.wrap_t())], filter)
    }

    /// A texture of the scene for `tex`, decoded as colour or data.
    pub(super) fn texture(
        &mut self,
        tex: &gl::Texture,
        linear: bool,
        coverage: Option<f32>,
    ) -> Option<usize> {
        let (wrap, filter) = Self::sampler_of(tex);
        let image = tex.source().index();
        let code = |w: Wrap| w as u8;
        let key = (
            image,
            linear,
            [code(wrap[0]), code(wrap[1]), filter as u8],
            coverage.map_or(u32::MAX, f32::to_bits),
        );
        if let Some(&t) = self.textures.get(&key) {
            return t;
        }
        let out = self.image(image, linear).and_then(|img| {
            match image_texture(img, wrap, filter, coverage) {
                Ok(t) => Some(t),
                Err(e) => {
                    self.warn(format!("{}: images[{image}]: {e}", self.path.display()));
                    None
                }
            }
        });
        let out = out.map(|t| {
            let img = self.doc.images().nth(image).expect("validated index");
            let name = img
                .name()
                .map(str::to_string)
                .unwrap_or_else(|| match img.source() {
                    gl::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                        file_name(Path::new(&percent_decode(uri)))
                    }
                    _ => format!("images[{image}]"),
                });
            self.asset.textures.push(t);
            self.asset.texture_names.push(if linear {
                format!("{name} (linear)")
            } else {
                name
            });
            self.asset.textures.len() - 1
        });
        self.textures.insert(key, out);
        out
    }
}
