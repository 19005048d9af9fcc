//! Direct lighting from point and directional lights (`shaders/pass/direct.comp`):
//! L = f(wi, wo) · E · cos θi, E = I / r² for a point light of intensity I (W/sr),
//! the light's irradiance for a directional light.

use super::tiles::TileBins;
use super::{Coverage, SceneTables};
use crate::gbuffer::GBuffer;
use crate::gpu::GpuView;
use crate::vk::{raw, Binding, BindingKind, ComputePipeline, Context, Image};
use crate::Result;

/// The shader file of this pass.
pub const SHADER: &str = "pass/direct.comp";

/// The shading slots 0–6, then the lights and the factored BRDF's table, then the
/// per-pixel material images at 12–13 ([`super::with_pixel_slots`]).
pub(crate) const BINDINGS: [BindingKind; 14] =
    super::with_pixel_slots(super::shading_layout::<9>(&[
        BindingKind::StorageBuffer, // 7: lights
        BindingKind::StorageBuffer, // 8: factor table (src/brdf/factorized.rs)
    ]));

/// Push-constant size of the pass.
pub(crate) const PUSH_SIZE: u32 = std::mem::size_of::<GpuView>() as u32;

/// Records the pass with `pipeline` (a variant of [`SHADER`], as a variant cache
/// holds them): shades the pixels of `gbuffer` that `coverage` names into `output`
/// (RGBA32F, same size), adding to what is there when `view.accumulate` is 1.
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_with(
    pipeline: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    gbuffer: &GBuffer,
    tables: &SceneTables,
    tiles: &TileBins,
    view: &GpuView,
    output: &Image,
    coverage: Coverage<'_>,
) -> Result<()> {
    // An array, not a Vec: recording a frame allocates nothing (tests/embed.rs).
    let [p, n, t, m, o, mats, bins] = super::shading_slots(gbuffer, tables, tiles, output);
    let [base, mra] = super::pixel_slots(gbuffer, tables);
    // Slots 9–11: placeholders (with_pixel_slots).
    let unused = Binding::Buffer(&tables.factor);
    let bindings = [
        p,
        n,
        t,
        m,
        o,
        mats,
        bins,
        Binding::Buffer(&tables.lights),
        Binding::Buffer(&tables.factor),
        unused,
        unused,
        unused,
        base,
        mra,
    ];
    super::dispatch_shading(
        pipeline,
        ctx,
        cmd,
        &bindings,
        bytemuck::bytes_of(view),
        (gbuffer.width(), gbuffer.height()),
        coverage,
    )
}

/// The f64 CPU reference of this pass: shades a host G-buffer exactly as
/// `direct.comp` does (same invalid-pixel rules), in double precision.
/// Returns rgb radiance per pixel; background pixels are 0.
pub fn reference(
    materials: &[crate::brdf::Material],
    lights: &[crate::scene::Light],
    view: &GpuView,
    gbuffer: &crate::gbuffer::CpuGBuffer,
) -> Vec<glam::DVec3> {
    use crate::brdf::frame::Frame;
    use crate::gbuffer::BACKGROUND_ID;
    use crate::scene::Light;
    use glam::{DVec3, DVec4};

    let v3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let eye = view.eye;
    (0..gbuffer.material.len())
        .map(|i| {
            let id = gbuffer.material[i];
            if id == BACKGROUND_ID {
                return DVec3::ZERO;
            }
            let Some(material) = materials.get(id as usize) else {
                return DVec3::new(1.0, 0.0, 1.0);
            };
            let material = crate::brdf::Material {
                kind: material.kind,
                params: material.params.rounded_to_f32(),
            };
            let pos = v3(gbuffer.position[i]);
            let t = gbuffer.tangent[i];
            let tangent = DVec4::new(t[0] as f64, t[1] as f64, t[2] as f64, t[3] as f64);
            let Some(frame) = Frame::new(v3(gbuffer.normal[i]), tangent) else {
                return DVec3::ZERO;
            };
            if !pos.is_finite() {
                return DVec3::ZERO;
            }
            let wo_world = if eye[3] > 0.5 {
                (v3(eye) - pos).normalize()
            } else {
                v3(eye)
            };
            let wo = frame.to_local(wo_world);
            lights
                .iter()
                .filter_map(|light| {
                    // Lights and materials are uploaded as f32: use exactly what the GPU sees.
                    let g = light.to_gpu();
                    let (wi_world, e) = match light {
                        Light::Point { .. } | Light::Spot { .. } => {
                            let d = v3(g.position) - pos;
                            let r2 = d.length_squared();
                            if r2 < 1e-12 {
                                return None;
                            }
                            let wi = d / r2.sqrt();
                            // KHR_lights_punctual's cone: a = clamp(cos θ · scale +
                            // offset, 0, 1), intensity · a², θ from the axis to −wi.
                            let cone = if g.kind == 2 {
                                let cos = -wi.dot(v3(g.spot));
                                let a =
                                    (cos * g.spot[3] as f64 + g.spot_offset as f64).clamp(0.0, 1.0);
                                a * a
                            } else {
                                1.0
                            };
                            (wi, v3(g.color) * cone / r2)
                        }
                        Light::Directional { .. } => (v3(g.position), v3(g.color)),
                    };
                    let wi = frame.to_local(wi_world);
                    (wi.z > 0.0).then(|| material.eval(wi, wo) * e * wi.z)
                })
                .sum()
        })
        .collect()
}
