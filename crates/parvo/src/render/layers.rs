//! The texture layers of a batch: the lookups of one layer for all lanes,
//! and per lane the layers' values (straightened, blended by their factor:
//! `x ⊗= mix(1, t, factor)`) and their products in the extended
//! Blinn-Phong total `i_tot`.

use super::plan::MaterialPlan;
use crate::material::{TextureLayer, UvTransform};
use crate::sampler::Cursors;
use crate::sampler::{TexCoord2D, Wrap};
use crate::shading::SPAN;
use crate::texture::{Texture, TextureEvalContext};
use glam::{DVec2, Vec3, Vec4};

/// `mix(1, t, f) = f t + (1 − f)`: a layer's value blended by its factor
/// (exactly `t` for `f = 1`).
#[inline(always)]
fn blend1(t: f32, f: f32) -> f32 {
    f * t + (1.0 - f)
}

/// A colour layer's value at lane `k`, straight (not premultiplied) and
/// blended by the layer's factor.
#[inline(always)]
pub(super) fn layer_color(plan: &MaterialPlan, tex: &[Vec<Vec4>], li: usize, k: usize) -> Vec3 {
    let t = tex[li][k];
    if plan.plain[li] {
        return t.truncate();
    }
    let mut rgb = t.truncate();
    if plan.straight[li] && t.w > 0.0 {
        rgb /= t.w;
    }
    let f = plan.m.layers[li].factor;
    f * rgb + Vec3::splat(1.0 - f)
}

/// A scalar layer's value at lane `k`, blended by the layer's factor.
#[inline(always)]
pub(super) fn layer_scalar(plan: &MaterialPlan, tex: &[Vec<Vec4>], li: usize, k: usize) -> f32 {
    blend1(plan.channels[li].pick(tex[li][k]), plan.m.layers[li].factor)
}

/// Looks up `layer` at the mesh's uvs `base + coords` (in two parts, see
/// [`super::interp`]; the layer's transform is applied here), with `ctxs`
/// for procedural textures and the thread's tile cursors `cursors`.
///
/// Repeat and mirrored repeat have periods dividing 2: a layer without a
/// transform samples `coords` as they are. Any other layer forms the whole
/// coordinate in f64, transforms it and, along an axis that repeats or
/// mirrors, takes the even integer below it away before rounding to f32;
/// along a clamped axis (and for procedural textures) the coordinate stays
/// whole.
pub(super) fn lookup_layer(
    texture: &Texture,
    layer: &TextureLayer,
    coords: &[TexCoord2D],
    base: &[DVec2],
    ctxs: &[TextureEvalContext],
    out: &mut [Vec4],
    cursors: &Cursors,
) {
    let len = coords.len().min(out.len()).min(base.len());
    let identity = layer.uv.is_identity();
    match texture {
        Texture::Image { pyramid, sampler } => {
            let sampler = layer.sampler.as_ref().unwrap_or(sampler);
            let periodic = [sampler.wrap_u, sampler.wrap_v]
                .map(|w| matches!(w, Wrap::Repeat | Wrap::MirroredRepeat));
            if identity && periodic == [true, true] {
                sampler.sample_batch_in(pyramid, &coords[..len], &mut out[..len], cursors);
            } else {
                let mut tmp = [TexCoord2D::default(); SPAN];
                for k in 0..len.min(SPAN) {
                    tmp[k] = layer_coord(&layer.uv, coords[k], base[k], periodic);
                }
                sampler.sample_batch_in(pyramid, &tmp[..len], &mut out[..len], cursors);
            }
        }
        Texture::Procedural(p) => {
            for k in 0..len.min(ctxs.len()) {
                let mut c = ctxs[k];
                c.uv = layer_coord(&layer.uv, coords[k], base[k], [false; 2]);
                out[k] = p.eval(&c);
            }
        }
    }
}

/// The texture coordinate of a layer with transform `t` at the mesh's uv
/// `base + c`: transformed in f64, then reduced by an even integer along
/// the axes that are `periodic` (repeat, mirrored repeat), exact for both.
/// The derivatives are `t`'s linear part applied to `c`'s.
#[inline]
pub(super) fn layer_coord(
    t: &UvTransform,
    c: TexCoord2D,
    base: DVec2,
    periodic: [bool; 2],
) -> TexCoord2D {
    let uv = base + DVec2::new(c.u as f64, c.v as f64);
    let [a, b, cc, d] = t.m.map(|x| x as f64);
    let tu = a * uv.x + b * uv.y + t.offset.x as f64;
    let tv = cc * uv.x + d * uv.y + t.offset.y as f64;
    let reduce = |x: f64, p: bool| if p { x - 2.0 * (x * 0.5).floor() } else { x };
    TexCoord2D {
        u: reduce(tu, periodic[0]) as f32,
        v: reduce(tv, periodic[1]) as f32,
        ..t.apply(c)
    }
}

/// The whole mesh uv `base + c` as one f32 coordinate (what consumers
/// without a wrap mode see), with `c`'s derivatives.
#[inline]
pub(super) fn whole_uv(c: TexCoord2D, base: DVec2) -> TexCoord2D {
    layer_coord(&UvTransform::default(), c, base, [false; 2])
}

/// `c` times the `modulate` layers at lane `k`.
#[inline(always)]
pub(super) fn modulated(plan: &MaterialPlan, tex: &[Vec<Vec4>], k: usize, c: Vec3) -> Vec3 {
    if plan.modulate.is_empty() {
        c
    } else {
        c * color_product(plan, tex, &plan.modulate, k)
    }
}

/// The product of the colour layers `list` at lane `k` (1 without any).
#[inline(always)]
pub(super) fn color_product(
    plan: &MaterialPlan,
    tex: &[Vec<Vec4>],
    list: &[usize],
    k: usize,
) -> Vec3 {
    let mut t = Vec3::ONE;
    for &li in list {
        t *= layer_color(plan, tex, li, k);
    }
    t
}

/// `i_tot = m_emi ⊗ t_e + (m_amb ⊗ t_d t_o) ⊗ A + (m_diff ⊗ t_d) ⊗ D + (m_spec ⊗ t_s) ⊗ S`
/// at lane `k`, with the maps' products `t_x` (only the diffuse one when
/// `only_diffuse`).
#[inline(always)]
pub(super) fn total(
    plan: &MaterialPlan,
    tex: &[Vec<Vec4>],
    k: usize,
    only_diffuse: bool,
    amb: Vec3,
    diff: Vec3,
    spec: Vec3,
) -> Vec3 {
    let m = &plan.m;
    let td = color_product(plan, tex, &plan.diffuse, k);
    if only_diffuse {
        m.m_emi + (m.m_amb * td) * amb + (m.m_diff * td) * diff + m.m_spec * spec
    } else {
        let mut to = 1.0;
        for &li in &plan.occlusion {
            to *= layer_scalar(plan, tex, li, k);
        }
        m.m_emi * color_product(plan, tex, &plan.emission, k)
            + (m.m_amb * td * to) * amb
            + (m.m_diff * td) * diff
            + (m.m_spec * color_product(plan, tex, &plan.specular, k)) * spec
    }
}

#[cfg(test)]
mod tests {
    use super::super::plan::{test_material, test_textures};
    use super::*;
    use crate::material::{AlphaMode, Channel, TextureMode::*};

    fn lanes(texels: &[[f32; 4]]) -> Vec<Vec<Vec4>> {
        texels.iter().map(|&t| vec![Vec4::from(t)]).collect()
    }

    #[test]
    fn layer_values_are_straightened_and_blended_by_their_factor() {
        // Texture 1 has alpha: its colour layers are straightened.
        let mut m = test_material(&[(1, Modulate), (0, Modulate), (1, Alpha), (1, Modulate)]);
        m.alpha_mode = AlphaMode::Blend;
        m.layers[0].factor = 0.5;
        m.layers[2].factor = 0.5;
        m.layers[3].factor = 0.5;
        let plan = MaterialPlan::new(&m, &test_textures(), false);
        let tex = lanes(&[
            [0.25, 0.5, 0.5, 0.5],
            [0.5, 0.5, 2.0, 1.0],
            [0.0, 0.0, 0.0, 0.25],
            [0.0; 4],
        ]);
        // (0.25, 0.5, 0.5) / 0.5 = (0.5, 1, 1); mix(1, t, 0.5) = t/2 + 1/2.
        assert_eq!(layer_color(&plan, &tex, 0, 0), Vec3::new(0.75, 1.0, 1.0));
        // A plain layer: the texel as it is.
        assert_eq!(layer_color(&plan, &tex, 1, 0), Vec3::new(0.5, 0.5, 2.0));
        // Alpha 0 is not divided by: mix(1, 0, 0.5).
        assert_eq!(layer_color(&plan, &tex, 3, 0), Vec3::splat(0.5));
        // The alpha layer reads alpha: mix(1, 0.25, 0.5).
        assert_eq!(layer_scalar(&plan, &tex, 2, 0), 0.625);
        // The modulate layers' product, times the colour.
        let product = Vec3::new(0.75 * 0.5 * 0.5, 1.0 * 0.5 * 0.5, 1.0 * 2.0 * 0.5);
        assert_eq!(color_product(&plan, &tex, &plan.modulate, 0), product);
        assert_eq!(
            modulated(&plan, &tex, 0, Vec3::splat(2.0)),
            Vec3::new(0.375, 0.5, 2.0)
        );
    }

    #[test]
    fn total_applies_each_map_to_its_term() {
        let mut m = test_material(&[(0, Diffuse), (0, Occlusion), (0, Emission), (0, Specular)]);
        m.layers[1].channel = Channel::R;
        (m.m_amb, m.m_diff, m.m_spec) = (Vec3::splat(0.5), Vec3::splat(0.25), Vec3::ONE);
        m.m_emi = Vec3::splat(0.125);
        let plan = MaterialPlan::new(&m, &test_textures(), false);
        let tex = lanes(&[
            [0.5, 1.0, 2.0, 1.0],
            [0.5, 0.0, 0.0, 1.0],
            [2.0, 2.0, 2.0, 1.0],
            [0.0, 1.0, 0.5, 1.0],
        ]);
        let (amb, diff, spec) = (Vec3::ONE, Vec3::splat(2.0), Vec3::splat(0.5));
        // m_emi t_e + (m_amb t_d t_o) A + (m_diff t_d) D + (m_spec t_s) S
        // = 0.25 + 0.25 t_d + 0.5 t_d + 0.5 t_s.
        assert_eq!(
            total(&plan, &tex, 0, false, amb, diff, spec),
            Vec3::new(0.625, 1.5, 2.0)
        );
        // Only the diffuse map: 0.125 + 0.5 t_d + 0.5 t_d + 0.5.
        assert_eq!(
            total(&plan, &tex, 0, true, amb, diff, spec),
            Vec3::new(1.125, 1.625, 2.625)
        );
    }
}
