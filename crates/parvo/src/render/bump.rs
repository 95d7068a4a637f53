//! Normal perturbation per sample: Blinn's bump mapping (central
//! differences of the height over the footprint) and tangent-space normal
//! maps, on the interpolated tangent frames of [`super::frame`].

use super::frame::{plane_vec, Frame, F_B, F_PU, F_PV, F_T};
use super::layers::lookup_layer;
use super::plan::MaterialPlan;
use super::planes::TriCache;
use super::scratch::Batch;
use crate::material::{GreenAxis, TextureMode};
use crate::sampler::Cursors;
use crate::sampler::TexCoord2D;
use crate::shading::{SpanLighting, SPAN};
use crate::texture::{Texture, TextureEvalContext};
use glam::{DVec2, Vec3, Vec4};

/// Blinn's bump mapping and tangent-space normal maps, layer by layer, on
/// the lanes' normals `sl.n` (see docs/bump.md).
///
/// Bump: with `n̂` the unit normal and the offset surface `P' = P + h n̂`,
/// `P'_u ≈ P_u + h_u n̂`, `P'_v ≈ P_v + h_v n̂` (the `h n̂_u` terms are
/// dropped, as Blinn does), so
/// `N' = P'_u × P'_v = P_u × P_v + h_u (n̂ × P_v) + h_v (P_u × n̂)`.
/// `P_u × P_v` is replaced by `|P_u × P_v| n̂` so that smooth normals stay
/// smooth, and the perturbation's sign follows the uv orientation (mirrored
/// uvs). `h_u`, `h_v` are central differences over half the footprint
/// (at least half a texel), so bumps fade with the filtered texture.
///
/// Normal maps: `n' = normalize(m_x t + m_y b + m_z n̂)` with
/// `m = 2 c − 1` (green negated for DirectX maps, x and y scaled by the
/// layer factor as glTF's `normalTexture.scale`) and the interpolated
/// MikkTSpace `t`, `b = w n × t`.
#[allow(clippy::too_many_arguments)]
pub(super) fn perturb_normals(
    frame: &Frame,
    tris: &TriCache,
    plan: &MaterialPlan,
    b: &Batch,
    len: usize,
    ws: &[f32],
    coords: &[TexCoord2D],
    uv_base: &[DVec2],
    ctxs: &[TextureEvalContext],
    tex: &mut [Vec<Vec4>],
    sl: &mut SpanLighting,
    cursors: &Cursors,
) {
    let textures = &frame.scene.textures;
    let mut n = [Vec3::ZERO; SPAN];
    for k in 0..len {
        n[k] = Vec3::new(sl.n[0][k], sl.n[1][k], sl.n[2][k]).normalize_or_zero();
    }
    let frame_of = |k: usize| tris.frame_of(tris.get(b.ids[k]));
    for &li in &plan.perturb {
        let layer = &plan.m.layers[li];
        let texture = &textures[layer.texture];
        match layer.mode {
            TextureMode::Normal => {
                let green = if layer.green == GreenAxis::Dx {
                    -1.0
                } else {
                    1.0
                };
                for k in 0..len {
                    let Some(fr) = frame_of(k) else { continue };
                    let (x, y, w) = (b.x[k], b.y[k], ws[k]);
                    let t = plane_vec(fr, F_T, x, y, w);
                    let bt = plane_vec(fr, F_B, x, y, w);
                    let c = tex[li][k];
                    let mx = (2.0 * c.x - 1.0) * layer.factor;
                    let my = (2.0 * c.y - 1.0) * layer.factor * green;
                    let mz = 2.0 * c.z - 1.0;
                    let np = (mx * t + my * bt + mz * n[k]).normalize_or_zero();
                    if np != Vec3::ZERO {
                        n[k] = np;
                    }
                }
            }
            TextureMode::Bump => {
                // Finite-difference steps: half the footprint's extent, at
                // least half a texel of the finest level.
                let (tw, th) = match texture {
                    Texture::Image { pyramid, .. } => {
                        (pyramid.width() as f32, pyramid.height() as f32)
                    }
                    Texture::Procedural(_) => (4096.0, 4096.0),
                };
                let [a, _, c, _] = layer.uv.m;
                let [_, bb, _, d] = layer.uv.m;
                let su = (a * a + c * c).sqrt().max(1e-12);
                let sv = (bb * bb + d * d).sqrt().max(1e-12);
                let mut du = [0.0f32; SPAN];
                let mut dv = [0.0f32; SPAN];
                let mut pu = [Vec3::ZERO; SPAN];
                let mut pv = [Vec3::ZERO; SPAN];
                let mut shifted = [[TexCoord2D::default(); SPAN]; 4];
                let mut sctx = [[TextureEvalContext::default(); SPAN]; 4];
                let solid = texture.needs_context();
                for k in 0..len {
                    let tc = coords[k];
                    du[k] = (0.5 * (tc.dudx.abs() + tc.dudy.abs())).max(0.5 / (tw * su));
                    dv[k] = (0.5 * (tc.dvdx.abs() + tc.dvdy.abs())).max(0.5 / (th * sv));
                    if let Some(fr) = frame_of(k) {
                        let (x, y, w) = (b.x[k], b.y[k], ws[k]);
                        pu[k] = plane_vec(fr, F_PU, x, y, w);
                        pv[k] = plane_vec(fr, F_PV, x, y, w);
                    }
                    let steps = [
                        (du[k], 0.0, pu[k] * du[k]),
                        (-du[k], 0.0, -pu[k] * du[k]),
                        (0.0, dv[k], pv[k] * dv[k]),
                        (0.0, -dv[k], -pv[k] * dv[k]),
                    ];
                    for (j, (eu, ev, ep)) in steps.into_iter().enumerate() {
                        shifted[j][k] = TexCoord2D {
                            u: tc.u + eu,
                            v: tc.v + ev,
                            ..tc
                        };
                        if solid {
                            let mut cx = ctxs[k];
                            cx.p += ep;
                            sctx[j][k] = cx;
                        }
                    }
                }
                let mut h = [[Vec4::ZERO; SPAN]; 4];
                for j in 0..4 {
                    lookup_layer(
                        texture,
                        layer,
                        &shifted[j][..len],
                        &uv_base[..len],
                        if solid { &sctx[j][..len] } else { &ctxs[..len] },
                        &mut h[j][..len],
                        cursors,
                    );
                }
                let ch = plan.channels[li];
                for k in 0..len {
                    if frame_of(k).is_none() {
                        continue;
                    }
                    let hu = layer.factor * (ch.pick(h[0][k]) - ch.pick(h[1][k])) / (2.0 * du[k]);
                    let hv = layer.factor * (ch.pick(h[2][k]) - ch.pick(h[3][k])) / (2.0 * dv[k]);
                    let nk = n[k];
                    let cross = pu[k].cross(pv[k]);
                    let sign = if cross.dot(nk) < 0.0 { -1.0 } else { 1.0 };
                    let np =
                        cross.length() * nk + sign * (hu * nk.cross(pv[k]) + hv * pu[k].cross(nk));
                    let np = np.normalize_or_zero();
                    if np != Vec3::ZERO {
                        n[k] = np;
                    }
                }
            }
            _ => {}
        }
    }
    for k in 0..len {
        for c in 0..3 {
            sl.n[c][k] = n[k][c];
        }
    }
}
