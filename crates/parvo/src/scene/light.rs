//! Scene lights: point, directional and spot lights with their
//! attenuation, and the texture a spot light may project.

use super::desc::{filter_of, fv3, wrap_of, LightDesc, LightType, WrapName, F, V3};
use super::resolver::Resolver;
use crate::error::Result;
use crate::light::{Light, LightKind, Projector, Shadow};
use crate::texture::Texture;
use glam::Vec3;
use std::collections::BTreeMap;

impl Resolver<'_> {
    /// The shadow settings of `lights[{k}]` (`field`), checked.
    fn shadow(&self, field: &str, at: usize, l: &LightDesc) -> Result<Option<Shadow>> {
        let given = l.shadow_map_size.is_some()
            || l.shadow_bias.is_some()
            || l.shadow_slope_bias.is_some()
            || l.shadow_pcf.is_some();
        if !l.shadows {
            if given {
                return Err(self.err(
                    Some(at),
                    &format!("{field}.shadows"),
                    "shadow_map_size, shadow_bias, shadow_slope_bias and shadow_pcf need `shadows = true`",
                ));
            }
            return Ok(None);
        }
        let d = Shadow::default();
        let map_size = l.shadow_map_size.unwrap_or(d.map_size);
        if !(16..=8192).contains(&map_size) {
            return Err(self.err(
                Some(at),
                &format!("{field}.shadow_map_size"),
                "expected 16 to 8192 texels",
            ));
        }
        let ranged = |v: Option<F>, def: f32, name: &str, hi: f64| -> Result<f32> {
            match v {
                None => Ok(def),
                Some(F(x)) if (0.0..=hi).contains(&x) => Ok(x as f32),
                Some(_) => Err(self.err(
                    Some(at),
                    &format!("{field}.{name}"),
                    format!("expected 0 to {hi}"),
                )),
            }
        };
        Ok(Some(Shadow {
            map_size,
            bias: ranged(l.shadow_bias, d.bias, "shadow_bias", 1e6)?,
            slope_bias: ranged(
                l.shadow_slope_bias,
                d.slope_bias,
                "shadow_slope_bias",
                100.0,
            )?,
            pcf: ranged(l.shadow_pcf, d.pcf, "shadow_pcf", 8.0)?,
        }))
    }

    /// The light `lights[{k}]`; a projector names a texture of `tex_index`.
    pub(super) fn light(
        &self,
        k: usize,
        l: &LightDesc,
        at: usize,
        tex_index: &BTreeMap<String, usize>,
        textures: &[Texture],
    ) -> Result<Light> {
        let field = format!("lights[{k}]");
        let need = |v: &Option<V3>, what: &str| -> Result<Vec3> {
            v.as_ref().map(fv3).ok_or_else(|| {
                self.err(
                    Some(at),
                    &format!("{field}.{what}"),
                    format!("a {:?} light needs `{what}`", l.kind).to_lowercase(),
                )
            })
        };
        let kind = match l.kind {
            LightType::Point => LightKind::Point {
                position: need(&l.position, "position")?,
            },
            LightType::Directional => LightKind::Directional {
                direction: need(&l.direction, "direction")?,
            },
            LightType::Spot => LightKind::Spot {
                position: need(&l.position, "position")?,
                direction: need(&l.spot_direction, "spot_direction")?,
                cutoff_deg: l.cutoff.0 as f32,
                exponent: l.exponent.0 as f32,
            },
        };
        if let LightKind::Directional { direction } | LightKind::Spot { direction, .. } = kind {
            if direction.length_squared() == 0.0 {
                return Err(self.err(Some(at), &field, "direction must not be zero"));
            }
        }
        if !(0.0..=90.0).contains(&l.cutoff.0) && l.cutoff.0 != 180.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.cutoff"),
                "expected 0 to 90 degrees, or 180 (no cone)",
            ));
        }
        if l.kc.0 < 0.0 || l.kl.0 < 0.0 || l.kq.0 < 0.0 || l.kc.0 + l.kl.0 + l.kq.0 <= 0.0 {
            return Err(self.err(
                Some(at),
                &format!("{field}.kc"),
                "attenuation kc, kl, kq must be ≥ 0 and not all 0",
            ));
        }
        let projector = match &l.projector {
            None => None,
            Some(p) => {
                let pf = format!("{field}.projector");
                if l.kind != LightType::Spot {
                    return Err(self.err(Some(at), &pf, "only spot lights can project a texture"));
                }
                let texture = self.named_index(&pf, at, "texture", &p.texture, tex_index)?;
                if !(p.fov_y.0 > 0.0 && p.fov_y.0 < 180.0) {
                    return Err(self.err(
                        Some(at),
                        &format!("{pf}.fov_y"),
                        "expected degrees in (0, 180)",
                    ));
                }
                if p.aspect.0 <= 0.0 {
                    return Err(self.err(Some(at), &format!("{pf}.aspect"), "expected > 0"));
                }
                let up = fv3(&p.up);
                let dir = need(&l.spot_direction, "spot_direction")?;
                if up.cross(dir).length_squared()
                    <= 1e-12 * up.length_squared() * dir.length_squared()
                {
                    return Err(self.err(
                        Some(at),
                        &format!("{pf}.up"),
                        "up must not be zero or along the spot direction",
                    ));
                }
                let sampler = textures[texture].clone().sampler_mut().map(|s| {
                    let mut s = *s;
                    if let Some(f) = p.filter {
                        s.filter = filter_of(f);
                    }
                    // Outside the slide the light is off.
                    s.wrap_u = wrap_of(p.wrap.unwrap_or(WrapName::Border));
                    s.wrap_v = s.wrap_u;
                    s.border = glam::Vec4::ZERO;
                    s
                });
                Some(Projector {
                    texture,
                    fov_y_deg: p.fov_y.0 as f32,
                    aspect: p.aspect.0 as f32,
                    up,
                    sampler,
                })
            }
        };
        let shadow = self.shadow(&field, at, l)?;
        Ok(Light {
            projector,
            shadow,
            kind,
            s_amb: fv3(&l.s_amb),
            s_diff: fv3(&l.s_diff),
            s_spec: fv3(&l.s_spec),
            kc: l.kc.0 as f32,
            kl: l.kl.0 as f32,
            kq: l.kq.0 as f32,
        })
    }
}
