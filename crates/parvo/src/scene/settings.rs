//! The render settings a caller puts over a scene's own (`parvo render
//! --width ... --filter ...`, a jobs file's settings, the bindings'
//! `render(width=...)`, the explorer's request): one place that applies
//! them, so that every front end overrides the same way.

use super::resolved::Scene;
use crate::sampling::Filter;
use glam::Vec3;

/// A background over the scene's own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// Alpha holds coverage.
    Transparent,
    /// An opaque linear RGB colour.
    Color([f32; 3]),
}

/// Settings over a scene's: `None` (and `false`) keeps the scene's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderSettings {
    /// Image width.
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// The filter of every texture.
    pub filter: Option<Filter>,
    /// The maximum anisotropy of every texture.
    pub max_aniso: Option<f32>,
    /// The background.
    pub background: Option<Background>,
    /// Back faces are not drawn (`false` leaves the scene's choice).
    pub cull_backfaces: bool,
}

impl RenderSettings {
    /// Puts the settings given over `scene`'s. The values are not checked
    /// here: the renderer's limits (`RenderLimits::check`) and the
    /// callers' parsers do that.
    pub fn apply(&self, scene: &mut Scene) {
        if let Some(w) = self.width {
            scene.image.width = w;
        }
        if let Some(h) = self.height {
            scene.image.height = h;
        }
        if let Some(n) = self.spp {
            scene.image.spp = n;
        }
        scene.cull_backfaces |= self.cull_backfaces;
        match self.background {
            Some(Background::Transparent) => scene.image.transparent = true,
            Some(Background::Color(c)) => {
                scene.image.transparent = false;
                scene.image.background = Vec3::from(c);
            }
            None => {}
        }
        if let Some(f) = self.filter {
            scene.set_filter(f);
        }
        if let Some(a) = self.max_aniso {
            scene.set_max_aniso(a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::ImageSettings;
    use crate::sampling::Sampler;
    use crate::texture::Texture;

    fn scene() -> Scene {
        let mut s = Scene {
            image: ImageSettings {
                width: 64,
                height: 48,
                spp: 2,
                background: Vec3::splat(0.5),
                transparent: true,
                ..Default::default()
            },
            cull_backfaces: true,
            ..Default::default()
        };
        let img = crate::Image::new(
            1,
            1,
            1,
            crate::ColorSpace::Linear,
            crate::TexelData::U8(vec![7]),
        )
        .unwrap();
        let pyramid = crate::MipPyramid::build(img, &crate::MipOptions::default()).unwrap();
        s.textures.push(Texture::Image {
            pyramid: std::sync::Arc::new(pyramid),
            sampler: Sampler::default(),
        });
        s
    }

    fn sampler(s: &Scene) -> Sampler {
        match &s.textures[0] {
            Texture::Image { sampler, .. } => *sampler,
            _ => unreachable!(),
        }
    }

    #[test]
    fn nothing_given_keeps_the_scene() {
        let mut s = scene();
        RenderSettings::default().apply(&mut s);
        let orig = scene();
        assert_eq!(s.image, orig.image);
        assert!(s.cull_backfaces);
        assert_eq!(sampler(&s), sampler(&orig));
    }

    #[test]
    fn every_setting_given_is_applied() {
        let mut s = scene();
        s.cull_backfaces = false;
        RenderSettings {
            width: Some(8),
            height: Some(6),
            spp: Some(4),
            filter: Some(Filter::Nearest),
            max_aniso: Some(3.0),
            background: Some(Background::Color([0.1, 0.2, 0.3])),
            cull_backfaces: true,
        }
        .apply(&mut s);
        let i = &s.image;
        assert_eq!((i.width, i.height, i.spp), (8, 6, 4));
        assert_eq!(
            (i.transparent, i.background),
            (false, Vec3::new(0.1, 0.2, 0.3))
        );
        assert!(s.cull_backfaces);
        let sm = sampler(&s);
        assert_eq!((sm.filter, sm.max_aniso), (Filter::Nearest, 3.0));
        RenderSettings {
            background: Some(Background::Transparent),
            ..Default::default()
        }
        .apply(&mut s);
        assert!(s.image.transparent);
        assert_eq!(
            s.image.background,
            Vec3::new(0.1, 0.2, 0.3),
            "the colour stays"
        );
    }
}
