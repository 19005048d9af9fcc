//! An environment built on the GPU from a caller's own equirectangular image, recorded
//! into the caller's command buffer (issue #10, item 2): level 0 copied from the image
//! (`shaders/pass/env_build_copy.comp`), the mip chain (`env_downsample.comp`, as
//! [`GpuEnvMap::upload`] builds it) and the bilinear-footprint sampling table
//! (`env_build_table.comp`, the GPU twin of [`super::EnvSampling::build_bilinear`],
//! its alias tables included).
//!
//! The result is a [`GpuEnvironment`] without the `split` strategy's lights and
//! without the `prefiltered` strategy's data (both are built on the CPU from the
//! texels): `grid`, `mc`, `fis`, `fis_aniso`, `fis_shared` and `mis` read exactly what
//! it holds; `split` runs as `fis` on the map (as it does for a map without bright
//! regions); `prefiltered` is refused with an error naming what it lacks.
//!
//! # Synchronization
//!
//! [`EnvBuilder::record`] records, when the image changed
//! ([`EnvBuilder::mark_changed`], and before the first build): a barrier moving the
//! caller's image from its declared layout to `GENERAL` (from `ALL_COMMANDS` /
//! `MEMORY_WRITE`, whatever wrote it) and waiting for earlier compute reads of the
//! built data (the frames recorded before it on the same queue, which may still be in
//! flight: queue order and this barrier keep their reads before the rewrite); the copy;
//! the image back to its final layout; the chain and the table, with barriers between
//! dependent dispatches and one making everything visible to the shading that follows.

use super::gpu::{GpuEnvMap, GpuEnvironment, DOWNSAMPLE_SHADER, FORMAT};
use crate::gpu::{GpuEnvBuild, GpuEnvDownsample, GpuEnvTableHeader};
use crate::shader::kernel::{groups_2d, load_pipeline};
use crate::shader::Variant;
use crate::vk::{
    raw, Binding, BindingKind, Buffer, ComputePipeline, Context, Image, MemoryLocation, Sampler,
    TargetImage,
};
use crate::{Error, Result};

/// The shader copying the caller's image into level 0.
pub const COPY_SHADER: &str = "pass/env_build_copy.comp";
/// The shader building the sampling table.
pub const TABLE_SHADER: &str = "pass/env_build_table.comp";

/// Formats a caller's environment image may have.
pub const IMAGE_FORMATS: [raw::Format; 2] = [
    raw::Format::R32G32B32A32_SFLOAT,
    raw::Format::R16G16B16A16_SFLOAT,
];

/// Usage a caller's environment image needs: burnish reads it through a sampled view.
pub const IMAGE_USAGE: raw::ImageUsageFlags = raw::ImageUsageFlags::SAMPLED;

const COPY_BINDINGS: [BindingKind; 3] = [
    BindingKind::SampledImage,
    BindingKind::Sampler,
    BindingKind::StorageImage,
];
const TABLE_BINDINGS: [BindingKind; 2] = [BindingKind::StorageImage, BindingKind::StorageBuffer];
const DOWNSAMPLE_BINDINGS: [BindingKind; 2] =
    [BindingKind::StorageImage, BindingKind::StorageImage];

/// A caller's equirectangular environment image (row 0 at the top, the
/// [`super`] convention), as [`EnvBuilder::record`] is to read it. burnish never frees
/// it; it must stay alive until the submission of the build completes.
/// Its fields as for any [`TargetImage`]: `layout` must not be `UNDEFINED` (the texels
/// are read), the view's level 0 is the image's level 0, and level 0 of layer 0 is read.
pub type EnvImage = TargetImage;

impl EnvImage {
    /// Checks format, extent, usage and layouts against a `width`×`height` builder.
    pub fn check_environment(&self, width: u32, height: u32) -> Result<()> {
        let bad = |what: String| {
            Err(Error::InvalidArgument(format!(
                "caller.environment: {what}"
            )))
        };
        if !IMAGE_FORMATS.contains(&self.format) {
            return bad(format!(
                "format {:?}, burnish reads {:?} or {:?}",
                self.format, IMAGE_FORMATS[0], IMAGE_FORMATS[1]
            ));
        }
        if (self.extent.width, self.extent.height) != (width, height) {
            return bad(format!(
                "extent {}x{}, the environment was set up for {width}x{height}",
                self.extent.width, self.extent.height
            ));
        }
        if !self.usage.contains(IMAGE_USAGE) {
            return bad(format!(
                "usage {:?} lacks {:?}",
                self.usage,
                IMAGE_USAGE & !self.usage
            ));
        }
        if self.image == raw::Image::null() || self.view == raw::ImageView::null() {
            return bad("null image or view".into());
        }
        let undefined = [
            raw::ImageLayout::UNDEFINED,
            raw::ImageLayout::PREINITIALIZED,
        ];
        if undefined.contains(&self.layout) {
            return bad(format!(
                "arrives in {:?}, but its texels are read",
                self.layout
            ));
        }
        if undefined.contains(&self.final_layout) {
            return bad(format!(
                "cannot be left in {:?}: give the layout the next pass reads it in",
                self.final_layout
            ));
        }
        Ok(())
    }
}

/// Builds and holds a [`GpuEnvironment`] made from a caller's image (see the module
/// docs). Destroy it with [`EnvBuilder::destroy`].
pub struct EnvBuilder {
    env: GpuEnvironment,
    copy: ComputePipeline,
    downsample: ComputePipeline,
    table: ComputePipeline,
    /// Whether the next [`EnvBuilder::record`] rebuilds.
    stale: bool,
}

impl EnvBuilder {
    /// Allocates the map (full mip chain) and table for a `width`×`height` image and
    /// creates the build's pipelines. Records nothing; the first
    /// [`EnvBuilder::record`] builds.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<EnvBuilder> {
        super::gpu::check_linear_filtering(ctx)?;
        if width == 0 || height == 0 {
            return Err(Error::InvalidArgument(format!(
                "caller.environment: zero extent {width}x{height}"
            )));
        }
        let levels = Image::full_mip_count(width, height);
        let floats = super::sampling::table_floats(width, height);
        let table_bytes = std::mem::size_of::<GpuEnvTableHeader>() as u64 + 4 * floats;
        // Each step owns what it created until the builder does; a failure destroys
        // the finished steps in reverse order.
        let image = Image::new_2d_mipped(ctx, width, height, FORMAT, levels, "caller env map")?;
        let sampler = match Sampler::equirect(ctx, "caller env map sampler") {
            Ok(s) => s,
            Err(e) => {
                image.destroy(ctx);
                return Err(e);
            }
        };
        let map = GpuEnvMap {
            image,
            sampler,
            levels,
            size: (width, height),
        };
        let sampling = match Buffer::new(
            ctx,
            table_bytes,
            raw::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuOnly,
            "caller env sampling table",
        ) {
            Ok(b) => b,
            Err(e) => {
                map.destroy(ctx);
                return Err(e);
            }
        };
        let env = GpuEnvironment {
            map,
            sampling,
            prefiltered: None,
            split: None,
        };
        let push = std::mem::size_of::<GpuEnvBuild>() as u32;
        let downsample_push = std::mem::size_of::<GpuEnvDownsample>() as u32;
        let v = Variant::default();
        let copy = match load_pipeline(ctx, COPY_SHADER, &v, &COPY_BINDINGS, push) {
            Ok(p) => p,
            Err(e) => {
                env.destroy(ctx);
                return Err(e);
            }
        };
        let downsample = match load_pipeline(
            ctx,
            DOWNSAMPLE_SHADER,
            &v,
            &DOWNSAMPLE_BINDINGS,
            downsample_push,
        ) {
            Ok(p) => p,
            Err(e) => {
                copy.destroy(ctx);
                env.destroy(ctx);
                return Err(e);
            }
        };
        let table = match load_pipeline(ctx, TABLE_SHADER, &v, &TABLE_BINDINGS, push) {
            Ok(p) => p,
            Err(e) => {
                downsample.destroy(ctx);
                copy.destroy(ctx);
                env.destroy(ctx);
                return Err(e);
            }
        };
        Ok(EnvBuilder {
            env,
            copy,
            downsample,
            table,
            stale: true,
        })
    }

    /// The built environment (valid in work submitted after a [`EnvBuilder::record`]
    /// that built it).
    pub fn environment(&self) -> &GpuEnvironment {
        &self.env
    }

    /// The level-0 extent.
    pub fn size(&self) -> (u32, u32) {
        self.env.map.size
    }

    /// Tells the builder the caller's image changed: the next [`EnvBuilder::record`]
    /// rebuilds.
    pub fn mark_changed(&mut self) {
        self.stale = true;
    }

    /// Whether the next [`EnvBuilder::record`] rebuilds.
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// Checks `src` and, if the image changed since the last build, records the build
    /// into `cmd` (see the module docs); otherwise records only the move of `src` to
    /// its final layout, if that differs. Returns whether it built.
    pub fn record(
        &mut self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        src: &EnvImage,
    ) -> Result<bool> {
        let (w, h) = self.size();
        src.check_environment(w, h)?;
        if !self.stale {
            if src.layout != src.final_layout {
                image_barrier(ctx, cmd, src, src.layout, src.final_layout, false);
            }
            return Ok(false);
        }
        let caller = Image::borrowed(src.image, src.view, src.format, w, h, "caller.environment");
        image_barrier(ctx, cmd, src, src.layout, raw::ImageLayout::GENERAL, true);
        let map = &self.env.map.image;
        let push = GpuEnvBuild {
            width: w,
            height: h,
            stage: 0,
            pad0: 0,
        };
        self.copy.dispatch(
            ctx,
            cmd,
            &[
                Binding::SampledImage(&caller),
                Binding::Sampler(&self.env.map.sampler),
                Binding::ImageLevel(map, 0),
            ],
            bytemuck::bytes_of(&push),
            groups_2d(w, h),
        )?;
        image_barrier(
            ctx,
            cmd,
            src,
            raw::ImageLayout::GENERAL,
            src.final_layout,
            false,
        );
        ctx.compute_barrier(cmd);
        for level in 1..map.mip_levels() {
            let (src_width, src_height) = map.level_extent(level - 1)?;
            let (dst_width, dst_height) = map.level_extent(level)?;
            let p = GpuEnvDownsample {
                src_width,
                src_height,
                dst_width,
                dst_height,
            };
            self.downsample.dispatch(
                ctx,
                cmd,
                &[
                    Binding::ImageLevel(map, level - 1),
                    Binding::ImageLevel(map, level),
                ],
                bytemuck::bytes_of(&p),
                groups_2d(dst_width, dst_height),
            )?;
            // Level k is the source of level k + 1.
            ctx.compute_barrier(cmd);
        }
        for stage in 0..2u32 {
            let p = GpuEnvBuild { stage, ..push };
            let groups = if stage == 0 { h.div_ceil(64) } else { 1 };
            self.table.dispatch(
                ctx,
                cmd,
                &[
                    Binding::ImageLevel(map, 0),
                    Binding::Buffer(&self.env.sampling),
                ],
                bytemuck::bytes_of(&p),
                [groups, 1, 1],
            )?;
            // Stage 1 reads the row sums of stage 0; the shading reads both.
            ctx.compute_barrier(cmd);
        }
        self.stale = false;
        Ok(true)
    }

    /// Destroys the pipelines and the environment (reverse creation order). The GPU
    /// must be done with them.
    pub fn destroy(self, ctx: &Context) {
        self.table.destroy(ctx);
        self.downsample.destroy(ctx);
        self.copy.destroy(ctx);
        self.env.destroy(ctx);
    }
}

/// Records the barrier moving the caller's environment image from `old` to `new`:
/// `into_burnish` waits for whatever the caller did (and for earlier compute reads of
/// the built data, in the same barrier's stages) before burnish's compute reads;
/// otherwise burnish's reads complete before anything the caller does next.
fn image_barrier(
    ctx: &Context,
    cmd: raw::CommandBuffer,
    src: &EnvImage,
    old: raw::ImageLayout,
    new: raw::ImageLayout,
    into_burnish: bool,
) {
    let (src_stage, dst_stage, src_access, dst_access) = if into_burnish {
        (
            raw::PipelineStageFlags::ALL_COMMANDS,
            raw::PipelineStageFlags::COMPUTE_SHADER,
            raw::AccessFlags::MEMORY_WRITE,
            raw::AccessFlags::SHADER_READ | raw::AccessFlags::SHADER_WRITE,
        )
    } else {
        (
            raw::PipelineStageFlags::COMPUTE_SHADER,
            raw::PipelineStageFlags::ALL_COMMANDS,
            raw::AccessFlags::empty(),
            raw::AccessFlags::MEMORY_READ | raw::AccessFlags::MEMORY_WRITE,
        )
    };
    let barrier = raw::ImageMemoryBarrier::default()
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
        .image(src.image)
        .subresource_range(raw::ImageSubresourceRange {
            aspect_mask: raw::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        });
    // SAFETY: `cmd` is recording (the contract of `record`); the image is the caller's
    // live image, in the layout it declared (or the one the previous barrier left).
    unsafe {
        ctx.device().cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            raw::DependencyFlags::empty(),
            &[],
            &[],
            &[barrier],
        );
    }
}
