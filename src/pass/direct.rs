//! Direct lighting from point and directional lights (`shaders/pass/direct.comp`):
//! L = f(wi, wo) · E · cos θi, E = I / r² for a point light of intensity I (W/sr),
//! the light's irradiance for a directional light.

use super::{groups_2d, load_pipeline_from, SceneTables, ShaderSource};
use crate::gbuffer::GBuffer;
use crate::gpu::GpuView;
use crate::vk::{raw, Binding, BindingKind, ComputePipeline, Context, Image};
use crate::Result;

/// The shader file of this pass.
pub const SHADER: &str = "pass/direct.comp";

pub(crate) const BINDINGS: [BindingKind; 7] = [
    BindingKind::StorageImage,  // G-buffer position
    BindingKind::StorageImage,  // normal
    BindingKind::StorageImage,  // tangent
    BindingKind::StorageImage,  // material id
    BindingKind::StorageImage,  // output radiance, RGBA32F
    BindingKind::StorageBuffer, // materials
    BindingKind::StorageBuffer, // lights
];

/// The direct-lighting pipeline.
pub struct DirectPass {
    pipeline: ComputePipeline,
}

impl DirectPass {
    /// Builds the pass from naga's compile of its default variant.
    pub fn new(ctx: &Context) -> Result<DirectPass> {
        Self::from_source(ctx, &ShaderSource::Naga(Default::default()))
    }

    /// Builds the pass from a given shader source.
    pub fn from_source(ctx: &Context, source: &ShaderSource) -> Result<DirectPass> {
        let push = std::mem::size_of::<GpuView>() as u32;
        let pipeline = load_pipeline_from(ctx, SHADER, source, &BINDINGS, push)?;
        Ok(DirectPass { pipeline })
    }

    /// Time it took the driver to create the pipeline.
    pub fn creation_time(&self) -> std::time::Duration {
        self.pipeline.creation_time()
    }

    /// Records the pass: shades `gbuffer` into `output` (RGBA32F, same size).
    pub fn record(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        gbuffer: &GBuffer,
        tables: &SceneTables,
        view: &GpuView,
        output: &Image,
    ) -> Result<()> {
        record_with(&self.pipeline, ctx, cmd, gbuffer, tables, view, output)
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

/// Push-constant size of the pass.
pub(crate) const PUSH_SIZE: u32 = std::mem::size_of::<GpuView>() as u32;

/// Records the pass with a pipeline built elsewhere (e.g. a specialized variant from
/// a variant cache); `view.write_unshaded` matters only to a specialized variant.
pub(crate) fn record_with(
    pipeline: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    gbuffer: &GBuffer,
    tables: &SceneTables,
    view: &GpuView,
    output: &Image,
) -> Result<()> {
    let mut bindings = super::shading_bindings(gbuffer, tables, output);
    bindings.push(Binding::Buffer(&tables.lights));
    pipeline.dispatch(
        ctx,
        cmd,
        &bindings,
        bytemuck::bytes_of(view),
        groups_2d(gbuffer.width(), gbuffer.height()),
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
                        Light::Point { .. } => {
                            let d = v3(g.position) - pos;
                            let r2 = d.length_squared();
                            if r2 < 1e-12 {
                                return None;
                            }
                            (d / r2.sqrt(), v3(g.color) / r2)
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
