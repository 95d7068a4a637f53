//! Scene textures: an image file, a procedural texture or a generated
//! pattern (checker, grid, bricks), with its sampler and mip pyramid.

use super::desc::{filter_of, wrap_of, ColorSpaceName, PatternDesc, PatternKind, TextureDesc, V3};
use super::resolver::Resolver;
use crate::color::{linear_to_srgb8, ColorSpace};
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::io::LoadOptions;
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampler::Sampler;
use crate::texture::Texture;
use std::path::PathBuf;
use std::sync::Arc;

impl Resolver<'_> {
    /// The texture `textures.{name}`; the files read are added to `files`.
    pub(super) fn texture(
        &self,
        name: &str,
        t: &TextureDesc,
        at: usize,
        files: &mut Vec<PathBuf>,
    ) -> Result<Texture> {
        let field = format!("textures.{name}");
        let sources =
            t.file.is_some() as u32 + t.procedural.is_some() as u32 + t.pattern.is_some() as u32;
        if sources != 1 {
            return Err(self.err(
                Some(at),
                &field,
                "a texture needs exactly one of `file`, `procedural` or `pattern`",
            ));
        }
        if let Some(p) = &t.procedural {
            p.validate()
                .map_err(|e| self.err(Some(at), &format!("{field}.procedural"), e.to_string()))?;
            return Ok(Texture::Procedural(p.clone()));
        }
        let wrap_u = wrap_of(t.wrap_u.or(t.wrap).unwrap_or_default());
        let wrap_v = wrap_of(t.wrap_v.or(t.wrap).unwrap_or_default());
        let max_aniso = t.max_aniso.map_or(16.0, |v| v.0);
        if !(1.0..=1024.0).contains(&max_aniso) {
            return Err(self.err(
                Some(at),
                &format!("{field}.max_aniso"),
                "expected 1 to 1024",
            ));
        }
        let sampler = Sampler {
            filter: filter_of(t.filter),
            wrap_u,
            wrap_v,
            max_aniso: max_aniso as f32,
            lod_bias: t.lod_bias.map_or(0.0, |v| v.0 as f32),
            ..Sampler::default()
        };
        let mip = MipOptions {
            wrap: [wrap_u, wrap_v],
            ..MipOptions::default()
        };
        let pyramid = if let Some(file) = &t.file {
            let path = self.base.join(file);
            let cs = match t.color_space {
                ColorSpaceName::Srgb => ColorSpace::Srgb,
                ColorSpaceName::Linear => ColorSpace::Linear,
            };
            let opts = LoadOptions {
                color_space: Some(cs),
                max_bytes: self.limits.max_texture_bytes,
            };
            // A UDIM set's files are its tiles, listed when it is opened.
            let udim = file.contains(crate::tiled::UDIM_TOKEN);
            if !udim {
                files.push(path.clone());
            }
            // A tiled, mip-mapped OpenEXR file (`parvo maketx`) brings its
            // levels; `<UDIM>` in the name opens a UDIM set.
            let opened = MipPyramid::open_cached(&path, &opts, &mip, crate::TextureCache::global())
                .map_err(|e| match e {
                    Error::Limits(m) => Error::Limits(format!(
                        "{}: {field}: {m}; in a scene the limit is SceneLimits::max_texture_bytes",
                        self.path.display()
                    )),
                    e => self.err(
                        Some(at),
                        &format!("{field}.file"),
                        format!("cannot load texture `{}`: {e}", path.display()),
                    ),
                })?;
            if udim {
                files.extend(opened.source_files());
            }
            opened
        } else {
            let p = t.pattern.as_ref().expect("one source");
            MipPyramid::build(self.pattern(&field, at, p)?, &mip)
                .map_err(|e| self.err(Some(at), &field, e.to_string()))?
        };
        pyramid.prepare_sampling();
        Ok(Texture::Image {
            pyramid: Arc::new(pyramid),
            sampler,
        })
    }

    fn pattern(&self, field: &str, at: usize, p: &PatternDesc) -> Result<Image> {
        let n = p.size;
        if n == 0 || n > self.limits.max_pattern_size {
            return Err(Error::Limits(format!(
                "{}: {field}.pattern.size = {n}: expected 1 to {} (SceneLimits::max_pattern_size)",
                self.path.display(),
                self.limits.max_pattern_size
            )));
        }
        if p.cells == 0 || p.cells > n {
            return Err(self.err(
                Some(at),
                &format!("{field}.pattern.cells"),
                format!("expected 1 to size ({n})"),
            ));
        }
        let enc = |c: &V3| [0, 1, 2].map(|k| linear_to_srgb8(c[k].0 as f32));
        let (a, b, l) = (enc(&p.color_a), enc(&p.color_b), enc(&p.line_color));
        let cell = (n / p.cells).max(1);
        let mut data = Vec::with_capacity(n as usize * n as usize * 3);
        for j in 0..n {
            for i in 0..n {
                let (ci, cj) = (i / cell, j / cell);
                let c = match p.kind {
                    PatternKind::Checker => {
                        if (ci + cj) % 2 == 0 {
                            a
                        } else {
                            b
                        }
                    }
                    PatternKind::Grid => {
                        if i % cell < p.line || j % cell < p.line {
                            l
                        } else if (ci + cj) % 2 == 0 {
                            a
                        } else {
                            b
                        }
                    }
                    PatternKind::Bricks => {
                        // Rows of bricks twice as wide as high, every other row shifted.
                        let bh = cell / 2;
                        let row = j / bh.max(1);
                        let shift = if row % 2 == 1 { cell / 2 } else { 0 };
                        let x = (i + shift) % cell;
                        if j % bh.max(1) < p.line || x < p.line {
                            l
                        } else if (row + (i + shift) / cell).is_multiple_of(3) {
                            b
                        } else {
                            a
                        }
                    }
                };
                data.extend_from_slice(&c);
            }
        }
        Image::new(n, n, 3, ColorSpace::Srgb, TexelData::U8(data))
    }
}
