//! Compute pipelines whose single descriptor set (set 0) is a push-descriptor set, so a
//! dispatch needs no descriptor pools or set allocation: the bindings are recorded
//! straight into the command buffer.

use std::ffi::CString;
use std::time::{Duration, Instant};

use ash::vk;

use super::{Buffer, Context, Image, Sampler};
use crate::error::VkResultExt;
use crate::{Error, Result};

/// Most bindings a pipeline may have (its descriptor writes are recorded from fixed-size
/// arrays of this length).
pub const MAX_BINDINGS: usize = 16;

/// What kind of resource a binding slot of a [`ComputePipeline`] holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// A `buffer` block (std430), bound as `VK_DESCRIPTOR_TYPE_STORAGE_BUFFER`.
    StorageBuffer,
    /// A `uniform` block (std140), bound as `VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER`.
    UniformBuffer,
    /// An `image2D` etc., bound as `VK_DESCRIPTOR_TYPE_STORAGE_IMAGE` in layout GENERAL.
    StorageImage,
    /// A `texture2D`, bound as `VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE` in layout GENERAL
    /// (see [`super::Image`] for why GENERAL), all mip levels visible.
    SampledImage,
    /// A `sampler`, bound as `VK_DESCRIPTOR_TYPE_SAMPLER`; GLSL combines it with a
    /// `texture2D` as `sampler2D(tex, smp)`.
    Sampler,
}

impl BindingKind {
    fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            BindingKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
            BindingKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
            BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
            BindingKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
            BindingKind::Sampler => vk::DescriptorType::SAMPLER,
        }
    }
}

/// The workgroup counts of [`ComputePipeline::dispatch_rebound`].
#[derive(Clone, Copy, Debug)]
pub(crate) enum Counts<'a> {
    /// Given counts.
    Groups([u32; 3]),
    /// Read by the device from the buffer at a byte offset, as in
    /// [`ComputePipeline::dispatch_indirect`].
    Indirect(&'a Buffer, u64),
}

/// A resource bound to one slot in [`ComputePipeline::dispatch`].
#[derive(Clone, Copy, Debug)]
pub enum Binding<'a> {
    /// The whole buffer, for a [`BindingKind::StorageBuffer`] or
    /// [`BindingKind::UniformBuffer`] slot.
    Buffer(&'a Buffer),
    /// Mip level 0 of the image in layout GENERAL, for a [`BindingKind::StorageImage`]
    /// slot.
    Image(&'a Image),
    /// One mip level of the image ([`Image::mip_view`]) in layout GENERAL, for a
    /// [`BindingKind::StorageImage`] slot.
    ImageLevel(&'a Image, u32),
    /// The image's view of every mip level in layout GENERAL, for a
    /// [`BindingKind::SampledImage`] slot.
    SampledImage(&'a Image),
    /// A sampler, for a [`BindingKind::Sampler`] slot.
    Sampler(&'a Sampler),
}

impl Binding<'_> {
    /// What is bound, for error messages.
    fn describe(&self) -> String {
        match self {
            Binding::Buffer(buf) => format!("buffer '{}'", buf.name()),
            Binding::Image(img) => format!("image '{}'", img.name()),
            Binding::ImageLevel(img, level) => format!("level {level} of image '{}'", img.name()),
            Binding::SampledImage(img) => format!("sampled image '{}'", img.name()),
            Binding::Sampler(smp) => format!("sampler '{}'", smp.name()),
        }
    }
}

/// A compute pipeline with its layouts. Destroy it with [`ComputePipeline::destroy`].
#[derive(Debug)]
pub struct ComputePipeline {
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    bindings: Vec<BindingKind>,
    push_constant_size: u32,
    creation_time: Duration,
    name: String,
}

impl ComputePipeline {
    /// Builds a compute pipeline from SPIR-V words.
    ///
    /// Binding `i` of set 0 has kind `bindings[i]`; push constants occupy bytes
    /// `0..push_constant_size` (none when 0); `specialization` lists
    /// `(constant_id, value bits)` pairs for 4-byte specialization constants.
    pub fn new(
        ctx: &Context,
        name: &str,
        spirv: &[u32],
        entry: &str,
        bindings: &[BindingKind],
        push_constant_size: u32,
        specialization: &[(u32, u32)],
    ) -> Result<ComputePipeline> {
        let invalid =
            |what: String| Err(Error::InvalidArgument(format!("pipeline '{name}': {what}")));
        if spirv.is_empty() {
            return invalid("empty SPIR-V".into());
        }
        let Ok(entry) = CString::new(entry) else {
            return invalid(format!("entry point {entry:?} contains a NUL byte"));
        };
        if bindings.len() > MAX_BINDINGS {
            return invalid(format!(
                "{} bindings exceed burnish's limit of {MAX_BINDINGS}",
                bindings.len()
            ));
        }
        if bindings.len() > ctx.max_push_descriptors() as usize {
            return invalid(format!(
                "{} bindings exceed the device's maxPushDescriptors ({})",
                bindings.len(),
                ctx.max_push_descriptors()
            ));
        }
        let max_push = ctx.limits().max_push_constants_size;
        if !push_constant_size.is_multiple_of(4) || push_constant_size > max_push {
            return invalid(format!(
                "push constant size {push_constant_size} must be a multiple of 4 and at most {max_push}"
            ));
        }

        let started = Instant::now();
        let device = ctx.device();
        let mut objects = Objects {
            device: Some(device),
            ..Objects::default()
        };

        let module_info = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: valid device; `spirv` is a non-empty word slice. Its contents are the
        // caller's responsibility, as for any SPIR-V consumer (validation checks it).
        objects.module = unsafe { device.create_shader_module(&module_info, None) }
            .vk("vkCreateShaderModule")?;
        ctx.set_name(objects.module, name);

        let layout_bindings: Vec<_> = (0u32..)
            .zip(bindings)
            .map(|(i, kind)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(kind.descriptor_type())
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let set_layout_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&layout_bindings);
        // SAFETY: valid device; VK_KHR_push_descriptor is enabled by `Context::new`.
        objects.set_layout = unsafe { device.create_descriptor_set_layout(&set_layout_info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        ctx.set_name(objects.set_layout, name);

        let set_layouts = [objects.set_layout];
        let push_ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: push_constant_size,
        }];
        let push_ranges: &[vk::PushConstantRange] = if push_constant_size > 0 {
            &push_ranges
        } else {
            &[]
        };
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(push_ranges);
        // SAFETY: valid device and set layout.
        objects.layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .vk("vkCreatePipelineLayout")?;
        ctx.set_name(objects.layout, name);

        let map_entries: Vec<_> = (0u32..)
            .zip(specialization)
            .map(|(i, &(constant_id, _))| vk::SpecializationMapEntry {
                constant_id,
                offset: i * 4,
                size: 4,
            })
            .collect();
        let spec_data: Vec<u8> = specialization
            .iter()
            .flat_map(|&(_, bits)| bits.to_ne_bytes())
            .collect();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&map_entries)
            .data(&spec_data);
        let mut stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(objects.module)
            .name(&entry);
        if !specialization.is_empty() {
            stage = stage.specialization_info(&spec_info);
        }
        let pipeline_info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(objects.layout);
        // SAFETY: every referenced object and slice is alive for the call.
        let pipeline = unsafe {
            device.create_compute_pipelines(ctx.pipeline_cache(), &[pipeline_info], None)
        }
        .map_err(|(_, result)| result)
        .vk("vkCreateComputePipelines")?[0];
        let creation_time = started.elapsed();
        ctx.set_name(pipeline, name);

        // The module is only needed while compiling; `Objects` destroys it on drop.
        let (set_layout, layout) = objects.keep_layouts();
        ctx.resource_created();
        Ok(ComputePipeline {
            pipeline,
            layout,
            set_layout,
            bindings: bindings.to_vec(),
            push_constant_size,
            creation_time,
            name: name.into(),
        })
    }

    /// Wall time `new` spent creating the shader module, layouts and pipeline (mostly
    /// the driver's shader compilation).
    pub fn creation_time(&self) -> Duration {
        self.creation_time
    }

    /// The pipeline handle.
    pub fn raw(&self) -> vk::Pipeline {
        self.pipeline
    }

    /// The pipeline layout handle.
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Records a dispatch of `groups` workgroups into `cmd` (which must be recording,
    /// e.g. the one [`Context::one_shot`] passes) with `bindings` pushed as set 0 and
    /// `push_constants` as the push-constant block.
    ///
    /// Returns [`Error::InvalidArgument`] without recording anything when the bindings do
    /// not match the layout in number or kind, a buffer lacks the usage its slot needs or
    /// exceeds the device's range limit, `push_constants` is not exactly the declared
    /// size, or `groups` exceeds the device limit.
    pub fn dispatch(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        bindings: &[Binding<'_>],
        push_constants: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        self.check_dispatch(ctx, bindings, push_constants, groups)?;
        self.bind(ctx, cmd, bindings, push_constants);
        // SAFETY: `cmd` is recording with this pipeline bound; `groups` was checked.
        unsafe {
            ctx.device()
                .cmd_dispatch(cmd, groups[0], groups[1], groups[2])
        };
        Ok(())
    }

    /// Like [`ComputePipeline::dispatch`], with the workgroup counts read by the device
    /// from `args` at byte `offset` (a `VkDispatchIndirectCommand`, three u32), as
    /// written by an earlier pass; that pass's writes must be made visible to indirect
    /// reads first ([`Context::indirect_barrier`]).
    ///
    /// Returns [`Error::InvalidArgument`] without recording anything for the same
    /// reasons as `dispatch`, and when `args` lacks `INDIRECT_BUFFER` usage or the
    /// command does not fit in it at a 4-byte aligned `offset`. The counts themselves
    /// must be within the device limits (the passes that write them ensure it).
    pub fn dispatch_indirect(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        bindings: &[Binding<'_>],
        push_constants: &[u8],
        args: &crate::vk::Buffer,
        offset: u64,
    ) -> Result<()> {
        self.check_dispatch(ctx, bindings, push_constants, [0; 3])?;
        self.check_indirect(args, offset)?;
        self.bind(ctx, cmd, bindings, push_constants);
        // SAFETY: `cmd` is recording with this pipeline bound; the command lies within
        // the buffer, which has INDIRECT_BUFFER usage.
        unsafe { ctx.device().cmd_dispatch_indirect(cmd, args.raw(), offset) };
        Ok(())
    }

    /// Whether set 0 and the push constants recorded for `other` stay bound for this
    /// pipeline: Vulkan's pipeline layout compatibility (an identically defined set 0
    /// and push-constant range), which layouts created from the same binding kinds and
    /// push-constant size have.
    pub fn layout_compatible(&self, other: &ComputePipeline) -> bool {
        self.bindings == other.bindings && self.push_constant_size == other.push_constant_size
    }

    /// Like [`ComputePipeline::dispatch_indirect`] (or [`ComputePipeline::dispatch`]
    /// with `groups`), reusing the set 0 and push constants that the last dispatch
    /// recorded into `cmd`, of `previous`, pushed: only the pipeline bind and the
    /// dispatch are recorded. Pushing the descriptors again was most of the CPU cost
    /// of recording a frame's per-BRDF dispatches on lavapipe.
    ///
    /// The caller guarantees that the last dispatch recorded into `cmd` was of
    /// `previous` (or of a pipeline compatible with it, itself after such a dispatch)
    /// with the bindings and push constants this dispatch needs. Returns
    /// [`Error::InvalidArgument`] when the layouts are not compatible or the indirect
    /// arguments are bad (as `dispatch_indirect`).
    pub(crate) fn dispatch_rebound(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        previous: &ComputePipeline,
        counts: Counts<'_>,
    ) -> Result<()> {
        if !self.layout_compatible(previous) {
            return Err(Error::InvalidArgument(format!(
                "dispatch of '{}' cannot reuse the bindings of '{}': their layouts differ",
                self.name, previous.name
            )));
        }
        match counts {
            Counts::Groups(groups) => self.check_groups(ctx, groups)?,
            Counts::Indirect(args, offset) => self.check_indirect(args, offset)?,
        }
        let device = ctx.device();
        // SAFETY: `cmd` is recording (documented precondition) with set 0 and the push
        // constants of a compatible layout bound, so they stay valid for this pipeline;
        // the counts were checked above.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline);
            match counts {
                Counts::Groups(g) => device.cmd_dispatch(cmd, g[0], g[1], g[2]),
                Counts::Indirect(args, offset) => {
                    device.cmd_dispatch_indirect(cmd, args.raw(), offset)
                }
            }
        }
        Ok(())
    }

    fn check_indirect(&self, args: &crate::vk::Buffer, offset: u64) -> Result<()> {
        if !args.usage().contains(vk::BufferUsageFlags::INDIRECT_BUFFER) {
            return Err(Error::InvalidArgument(format!(
                "indirect dispatch of '{}': buffer '{}' lacks INDIRECT_BUFFER usage",
                self.name,
                args.name()
            )));
        }
        if !offset.is_multiple_of(4) || offset + 12 > args.size() {
            return Err(Error::InvalidArgument(format!(
                "indirect dispatch of '{}': offset {offset} is not a 4-byte aligned command within buffer '{}' of {} bytes",
                self.name,
                args.name(),
                args.size()
            )));
        }
        Ok(())
    }

    /// Binds the pipeline, pushes `bindings` as set 0 and the push constants
    /// (both already checked by `check_dispatch`).
    fn bind(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        bindings: &[Binding<'_>],
        push_constants: &[u8],
    ) {
        // Fixed-size arrays, not Vecs: recording a frame allocates nothing. The write
        // structs point into the info arrays, so those are filled completely first.
        let n = bindings.len().min(MAX_BINDINGS);
        let mut buffer_infos = [vk::DescriptorBufferInfo::default(); MAX_BINDINGS];
        let mut image_infos = [vk::DescriptorImageInfo::default(); MAX_BINDINGS];
        for (i, b) in bindings.iter().take(n).enumerate() {
            let (image_view, sampler) = match b {
                Binding::Buffer(buf) => {
                    buffer_infos[i] = vk::DescriptorBufferInfo {
                        buffer: buf.raw(),
                        offset: 0,
                        range: vk::WHOLE_SIZE,
                    };
                    continue;
                }
                // Levels were checked in `check_dispatch`.
                Binding::Image(img) => (img.mip_view(0).unwrap_or_default(), vk::Sampler::null()),
                Binding::ImageLevel(img, level) => (
                    img.mip_view(*level).unwrap_or_default(),
                    vk::Sampler::null(),
                ),
                Binding::SampledImage(img) => (img.view(), vk::Sampler::null()),
                Binding::Sampler(smp) => (vk::ImageView::null(), smp.raw()),
            };
            image_infos[i] = vk::DescriptorImageInfo {
                sampler,
                image_view,
                image_layout: vk::ImageLayout::GENERAL,
            };
        }
        let mut writes = [vk::WriteDescriptorSet::default(); MAX_BINDINGS];
        for (i, (binding, kind)) in bindings.iter().zip(&self.bindings).take(n).enumerate() {
            let write = vk::WriteDescriptorSet::default()
                .dst_binding(i as u32)
                .descriptor_type(kind.descriptor_type());
            writes[i] = match binding {
                Binding::Buffer(_) => write.buffer_info(std::slice::from_ref(&buffer_infos[i])),
                _ => write.image_info(std::slice::from_ref(&image_infos[i])),
            };
        }
        let writes = &writes[..n];

        let device = ctx.device();
        // SAFETY: `cmd` is recording (documented precondition); the bindings were checked
        // against the layout above and reference live resources.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline);
            if !writes.is_empty() {
                ctx.push_descriptor().cmd_push_descriptor_set(
                    cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    self.layout,
                    0,
                    writes,
                );
            }
            if !push_constants.is_empty() {
                device.cmd_push_constants(
                    cmd,
                    self.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    push_constants,
                );
            }
        }
    }

    fn check_dispatch(
        &self,
        ctx: &Context,
        bindings: &[Binding<'_>],
        push_constants: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        let name = &self.name;
        let invalid = |what: String| {
            Err(Error::InvalidArgument(format!(
                "dispatch of '{name}': {what}"
            )))
        };
        if bindings.len() != self.bindings.len() {
            return invalid(format!(
                "{} bindings given, the layout has {}",
                bindings.len(),
                self.bindings.len()
            ));
        }
        let limits = ctx.limits();
        for (i, (binding, kind)) in bindings.iter().zip(&self.bindings).enumerate() {
            let (usage, max_range) = match (binding, kind) {
                (Binding::Buffer(_), BindingKind::StorageBuffer) => (
                    vk::BufferUsageFlags::STORAGE_BUFFER,
                    limits.max_storage_buffer_range,
                ),
                (Binding::Buffer(_), BindingKind::UniformBuffer) => (
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                    limits.max_uniform_buffer_range,
                ),
                (Binding::Image(_), BindingKind::StorageImage)
                | (Binding::SampledImage(_), BindingKind::SampledImage)
                | (Binding::Sampler(_), BindingKind::Sampler) => continue,
                (Binding::ImageLevel(img, level), BindingKind::StorageImage) => {
                    if let Err(e) = img.mip_view(*level) {
                        return invalid(format!("binding {i}: {e}"));
                    }
                    continue;
                }
                (b, k) => {
                    let given = b.describe();
                    return invalid(format!("binding {i} is {k:?} but {given} was given"));
                }
            };
            if let Binding::Buffer(buf) = binding {
                if !buf.usage().contains(usage) {
                    return invalid(format!(
                        "binding {i} ({kind:?}): buffer '{}' lacks usage {usage:?}",
                        buf.name()
                    ));
                }
                if buf.size() > u64::from(max_range) {
                    return invalid(format!(
                        "binding {i} ({kind:?}): buffer '{}' of {} bytes exceeds the device limit of {max_range}",
                        buf.name(),
                        buf.size()
                    ));
                }
            }
        }
        if push_constants.len() != self.push_constant_size as usize {
            return invalid(format!(
                "{} bytes of push constants given, the layout declares {}",
                push_constants.len(),
                self.push_constant_size
            ));
        }
        self.check_groups(ctx, groups)
    }

    fn check_groups(&self, ctx: &Context, groups: [u32; 3]) -> Result<()> {
        let max = ctx.limits().max_compute_work_group_count;
        if groups.iter().zip(&max).any(|(g, m)| g > m) {
            return Err(Error::InvalidArgument(format!(
                "dispatch of '{}': {groups:?} workgroups exceed the device limit {max:?}",
                self.name
            )));
        }
        Ok(())
    }

    /// Destroys the pipeline and its layouts. The GPU must be done with it.
    pub fn destroy(self, ctx: &Context) {
        let device = ctx.device();
        // SAFETY: the caller guarantees no pending work uses the pipeline; children go
        // before the layouts they were created from.
        unsafe {
            device.destroy_pipeline(self.pipeline, None);
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
        }
        ctx.resource_destroyed();
    }
}

/// Intermediate objects of [`ComputePipeline::new`], destroyed on drop (in reverse
/// creation order) unless handed over with [`Objects::keep_layouts`]. Null handles are
/// skipped by Vulkan's destroy functions, so partially filled values are fine.
#[derive(Default)]
struct Objects<'a> {
    device: Option<&'a ash::Device>,
    module: vk::ShaderModule,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
}

impl Objects<'_> {
    /// Takes the layouts out (so drop destroys only the shader module).
    fn keep_layouts(mut self) -> (vk::DescriptorSetLayout, vk::PipelineLayout) {
        (
            std::mem::take(&mut self.set_layout),
            std::mem::take(&mut self.layout),
        )
    }
}

impl Drop for Objects<'_> {
    fn drop(&mut self) {
        let Some(device) = self.device else { return };
        // SAFETY: these objects are not referenced by any pending work (pipeline creation
        // has returned); destroying a null handle is a no-op.
        unsafe {
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
            device.destroy_shader_module(self.module, None);
        }
    }
}
