//! The analytic G-buffer generator (`shaders/pass/gbuffer_analytic.comp`): one ray
//! per pixel centre against spheres, squares and discs, no rasterization error.

use super::GBuffer;
use crate::gpu::{GpuCamera, GpuPrimitive};
use crate::scene::Scene;
use crate::shader::kernel::{groups_2d, load_pipeline};
use crate::shader::Variant;
use crate::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline, Context};
use crate::Result;

/// The shader file of this pass.
pub const SHADER: &str = "pass/gbuffer_analytic.comp";

pub(crate) const BINDINGS: [BindingKind; 5] = [
    BindingKind::StorageImage,
    BindingKind::StorageImage,
    BindingKind::StorageImage,
    BindingKind::StorageImage,
    BindingKind::StorageBuffer,
];

/// The generator's pipeline.
pub struct AnalyticGBufferPass {
    pipeline: ComputePipeline,
}

/// A scene's primitives uploaded for the generator.
pub struct AnalyticGeometry {
    primitives: Buffer,
    camera: GpuCamera,
}

impl AnalyticGeometry {
    /// Uploads the primitives and camera of `scene`.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<AnalyticGeometry> {
        let prims: Vec<GpuPrimitive> = scene.primitives.iter().map(|p| p.to_gpu()).collect();
        let primitives = Buffer::from_slice(
            ctx,
            &prims,
            raw::BufferUsageFlags::STORAGE_BUFFER,
            "analytic.primitives",
        )?;
        let camera = scene
            .camera
            .to_gpu(scene.width, scene.height, prims.len() as u32);
        Ok(AnalyticGeometry { primitives, camera })
    }

    /// Frees the primitive buffer.
    pub fn destroy(self, ctx: &Context) {
        self.primitives.destroy(ctx);
    }
}

impl AnalyticGBufferPass {
    /// Compiles the generator.
    pub fn new(ctx: &Context) -> Result<AnalyticGBufferPass> {
        let push = std::mem::size_of::<GpuCamera>() as u32;
        let pipeline = load_pipeline(ctx, SHADER, &Variant::default(), &BINDINGS, push)?;
        Ok(AnalyticGBufferPass { pipeline })
    }

    /// Records the generation of `geometry` into `gbuffer`.
    pub fn record(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        geometry: &AnalyticGeometry,
        gbuffer: &GBuffer,
    ) -> Result<()> {
        record_with(&self.pipeline, ctx, cmd, geometry, gbuffer)
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

/// Push-constant size of the generator.
pub(crate) const PUSH_SIZE: u32 = std::mem::size_of::<GpuCamera>() as u32;

/// Records the generator with a pipeline built elsewhere (e.g. a variant cache).
pub(crate) fn record_with(
    pipeline: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    geometry: &AnalyticGeometry,
    gbuffer: &GBuffer,
) -> Result<()> {
    {
        let bindings = [
            Binding::Image(&gbuffer.position),
            Binding::Image(&gbuffer.normal),
            Binding::Image(&gbuffer.tangent),
            Binding::Image(&gbuffer.material),
            Binding::Buffer(&geometry.primitives),
        ];
        pipeline.dispatch(
            ctx,
            cmd,
            &bindings,
            bytemuck::bytes_of(&geometry.camera),
            groups_2d(gbuffer.width(), gbuffer.height()),
        )
    }
}
