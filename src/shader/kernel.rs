//! Generic helpers of compute kernels: workgroup counts and pipeline loading from a
//! shader and a variant. Below every layer that dispatches (`env`, `gbuffer`, `pass`).

use crate::shader::{self, Variant};
use crate::vk::{BindingKind, ComputePipeline, Context};
use crate::Result;

/// Workgroup edge of the 2-D passes (`local_size_x = local_size_y = 8`).
pub const TILE: u32 = 8;

/// Workgroup counts covering a `width` × `height` image with 8×8 groups.
pub fn groups_2d(width: u32, height: u32) -> [u32; 3] {
    [width.div_ceil(TILE), height.div_ceil(TILE), 1]
}

/// Where a pass's SPIR-V comes from.
#[derive(Clone, Debug)]
pub enum ShaderSource<'a> {
    /// Compile `shaders/<pass>` with naga, resolving this variant's constants.
    Naga(Variant),
    /// Use these SPIR-V words as they are (e.g. a glslang build, for cross-checks).
    Spirv(&'a [u32]),
}

/// Compiles a pass with naga and creates its pipeline.
pub(crate) fn load_pipeline(
    ctx: &Context,
    pass: &str,
    variant: &Variant,
    bindings: &[BindingKind],
    push_constant_size: u32,
) -> Result<ComputePipeline> {
    load_pipeline_from(
        ctx,
        pass,
        &ShaderSource::Naga(variant.clone()),
        bindings,
        push_constant_size,
    )
}

/// Creates a pass's pipeline from the given source.
pub(crate) fn load_pipeline_from(
    ctx: &Context,
    pass: &str,
    source: &ShaderSource,
    bindings: &[BindingKind],
    push_constant_size: u32,
) -> Result<ComputePipeline> {
    let compiled;
    let words = match source {
        ShaderSource::Naga(variant) => {
            compiled = shader::compile(pass, variant)?;
            &compiled[..]
        }
        ShaderSource::Spirv(words) => words,
    };
    ComputePipeline::new(
        ctx,
        pass,
        words,
        shader::compile::ENTRY,
        bindings,
        push_constant_size,
        &[],
    )
}
