//! Graphics pipelines (vertex + fragment) rendering into attachments of their own: the
//! one raster pass burnish has, the glTF G-buffer ([`crate::gbuffer::raster`]).
//!
//! Unlike burnish's storage images ([`super::Image`], always in GENERAL), an
//! [`Attachment`] is a render target: the render pass clears it, draws into it and
//! leaves it in `TRANSFER_SRC_OPTIMAL` (colour) so that the caller copies it into the
//! storage images the compute passes read. Its inputs are vertex buffers, push
//! constants (visible to both stages) and, for the fragment stage, sampled images and
//! samplers in one push-descriptor set ([`GraphicsPipeline::push_textures`]).

use std::ffi::CString;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Context, Image, Sampler};
use crate::error::VkResultExt;
use crate::{Error, Result};

/// A colour or depth render target in GPU memory. Destroy it with [`Attachment::destroy`].
#[derive(Debug)]
pub struct Attachment {
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    format: vk::Format,
    width: u32,
    height: u32,
}

impl Attachment {
    /// A `width`×`height` attachment of `format`: a depth attachment for a depth format,
    /// else a colour attachment that can also be copied from. Its layout is UNDEFINED
    /// until a render pass writes it.
    pub fn new(
        ctx: &Context,
        width: u32,
        height: u32,
        format: vk::Format,
        name: &str,
    ) -> Result<Attachment> {
        let depth = is_depth(format);
        let (usage, feature, aspect) = if depth {
            (
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
                vk::ImageAspectFlags::DEPTH,
            )
        } else {
            (
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::FormatFeatureFlags::COLOR_ATTACHMENT,
                vk::ImageAspectFlags::COLOR,
            )
        };
        if width == 0 || height == 0 {
            return Err(Error::InvalidArgument(format!(
                "attachment '{name}' has zero extent {width}x{height}"
            )));
        }
        // SAFETY: a plain query on this context's physical device.
        let features = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), format)
        }
        .optimal_tiling_features;
        if !features.contains(feature) {
            return Err(Error::InvalidArgument(format!(
                "attachment '{name}': format {format:?} cannot be rendered to on {}",
                ctx.device_name()
            )));
        }
        let device = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device; the format supports this usage (checked above).
        let raw = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        let mut att = Attachment {
            raw,
            view: vk::ImageView::null(),
            allocation: None,
            format,
            width,
            height,
        };
        // SAFETY: `raw` is an image of this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        match ctx.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => att.allocation = Some(a),
            Err(e) => {
                att.destroy_parts(ctx);
                return Err(e);
            }
        }
        let bound = match &att.allocation {
            // SAFETY: the allocation satisfies `requirements` and is bound once.
            Some(a) => unsafe { device.bind_image_memory(raw, a.memory(), a.offset()) }
                .vk("vkBindImageMemory"),
            None => Ok(()),
        };
        let view = bound.and_then(|_| {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: aspect,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            // SAFETY: `raw` is bound to memory; the view matches its format.
            unsafe { device.create_image_view(&view_info, None) }.vk("vkCreateImageView")
        });
        match view {
            Ok(v) => att.view = v,
            Err(e) => {
                att.destroy_parts(ctx);
                return Err(e);
            }
        }
        ctx.set_name(raw, name);
        ctx.set_name(att.view, &format!("{name} view"));
        ctx.resource_created();
        Ok(att)
    }

    /// The image.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    /// Its view.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// Its format.
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    fn destroy_parts(&mut self, ctx: &Context) {
        // SAFETY: the GPU no longer uses the image (caller's guarantee, or it was never
        // used); the view goes before the image, both before the memory.
        unsafe {
            if self.view != vk::ImageView::null() {
                ctx.device().destroy_image_view(self.view, None);
            }
            ctx.device().destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            if let Err(e) = ctx.free(a) {
                eprintln!("burnish: warning: freeing an attachment's memory failed: {e}");
            }
        }
    }

    /// Destroys the view and image and frees the memory; the GPU must be done with it.
    pub fn destroy(mut self, ctx: &Context) {
        self.destroy_parts(ctx);
        ctx.resource_destroyed();
    }
}

fn is_depth(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::D32_SFLOAT
            | vk::Format::D16_UNORM
            | vk::Format::X8_D24_UNORM_PACK32
            | vk::Format::D24_UNORM_S8_UINT
            | vk::Format::D32_SFLOAT_S8_UINT
    )
}

/// One vertex attribute of the single interleaved vertex buffer (binding 0).
#[derive(Clone, Copy, Debug)]
pub struct VertexAttribute {
    /// `layout(location = ...)` in the vertex shader.
    pub location: u32,
    /// Its format, e.g. `R32G32B32_SFLOAT` for a `vec3`.
    pub format: vk::Format,
    /// Byte offset in a vertex.
    pub offset: u32,
}

/// What a [`GraphicsPipeline`] is built from.
pub struct GraphicsDesc<'a> {
    /// Debug name.
    pub name: &'a str,
    /// Vertex shader SPIR-V (entry `main`).
    pub vertex: &'a [u32],
    /// Fragment shader SPIR-V (entry `main`).
    pub fragment: &'a [u32],
    /// Bytes per vertex of binding 0.
    pub vertex_stride: u32,
    /// The attributes of binding 0.
    pub attributes: &'a [VertexAttribute],
    /// Colour attachment formats, in `layout(location = i) out` order.
    pub color_formats: &'a [vk::Format],
    /// Depth attachment format (depth test LESS, depth written).
    pub depth_format: vk::Format,
    /// Push-constant bytes, visible to both stages.
    pub push_constant_size: u32,
    /// Fragment-stage descriptors of set 0 (push descriptors), binding `i` = entry `i`:
    /// `true` a sampled image (`texture2D`), `false` a sampler.
    pub fragment_images: &'a [bool],
}

/// A triangle-list graphics pipeline with its render pass (clear, store, colour left in
/// `TRANSFER_SRC_OPTIMAL`), no culling (the fragment shader decides about back faces),
/// dynamic viewport and scissor. Destroy it with [`GraphicsPipeline::destroy`].
#[derive(Debug)]
pub struct GraphicsPipeline {
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    render_pass: vk::RenderPass,
    color_count: usize,
    push_constant_size: u32,
    fragment_images: Vec<bool>,
}

impl GraphicsPipeline {
    /// Builds the render pass and pipeline.
    pub fn new(ctx: &Context, desc: &GraphicsDesc) -> Result<GraphicsPipeline> {
        let name = desc.name;
        let max_push = ctx.limits().max_push_constants_size;
        if !desc.push_constant_size.is_multiple_of(4) || desc.push_constant_size > max_push {
            return Err(Error::InvalidArgument(format!(
                "pipeline '{name}': push constant size {} must be a multiple of 4 and at most {max_push}",
                desc.push_constant_size
            )));
        }
        if desc.color_formats.len() > ctx.limits().max_color_attachments as usize {
            return Err(Error::InvalidArgument(format!(
                "pipeline '{name}': {} colour attachments exceed maxColorAttachments",
                desc.color_formats.len()
            )));
        }
        let mut gp = GraphicsPipeline {
            pipeline: vk::Pipeline::null(),
            layout: vk::PipelineLayout::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            render_pass: vk::RenderPass::null(),
            color_count: desc.color_formats.len(),
            push_constant_size: desc.push_constant_size,
            fragment_images: desc.fragment_images.to_vec(),
        };
        if desc.fragment_images.len() > ctx.max_push_descriptors() as usize {
            return Err(Error::InvalidArgument(format!(
                "pipeline '{name}': {} descriptors exceed the device's maxPushDescriptors ({})",
                desc.fragment_images.len(),
                ctx.max_push_descriptors()
            )));
        }
        let result = gp.build(ctx, desc);
        if let Err(e) = result {
            gp.destroy_parts(ctx);
            return Err(e);
        }
        ctx.set_name(gp.pipeline, name);
        ctx.set_name(gp.layout, name);
        ctx.set_name(gp.render_pass, name);
        ctx.resource_created();
        Ok(gp)
    }

    fn build(&mut self, ctx: &Context, desc: &GraphicsDesc) -> Result<()> {
        let device = ctx.device();
        let mut attachments: Vec<vk::AttachmentDescription> = desc
            .color_formats
            .iter()
            .map(|&f| {
                vk::AttachmentDescription::default()
                    .format(f)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                    .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                    .initial_layout(vk::ImageLayout::UNDEFINED)
                    .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            })
            .collect();
        attachments.push(
            vk::AttachmentDescription::default()
                .format(desc.depth_format)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
        );
        let color_refs: Vec<vk::AttachmentReference> = (0..desc.color_formats.len() as u32)
            .map(|i| vk::AttachmentReference {
                attachment: i,
                layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            })
            .collect();
        let depth_ref = vk::AttachmentReference {
            attachment: desc.color_formats.len() as u32,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        };
        let subpasses = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&color_refs)
            .depth_stencil_attachment(&depth_ref)];
        // Earlier copies out of the attachments (a previous frame) finish before the
        // clear; the copies after the pass wait for the colour writes.
        let dependencies = [
            vk::SubpassDependency::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(0)
                .src_stage_mask(vk::PipelineStageFlags::TRANSFER)
                .dst_stage_mask(
                    vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS,
                )
                .src_access_mask(vk::AccessFlags::TRANSFER_READ)
                .dst_access_mask(
                    vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
                ),
            vk::SubpassDependency::default()
                .src_subpass(0)
                .dst_subpass(vk::SUBPASS_EXTERNAL)
                .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
        ];
        let rp_info = vk::RenderPassCreateInfo::default()
            .attachments(&attachments)
            .subpasses(&subpasses)
            .dependencies(&dependencies);
        // SAFETY: valid device; the references index `attachments`.
        self.render_pass =
            unsafe { device.create_render_pass(&rp_info, None) }.vk("vkCreateRenderPass")?;

        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let push_ranges = [vk::PushConstantRange {
            stage_flags: stages,
            offset: 0,
            size: desc.push_constant_size,
        }];
        let push_ranges: &[vk::PushConstantRange] = if desc.push_constant_size > 0 {
            &push_ranges
        } else {
            &[]
        };
        let layout_bindings: Vec<_> = (0u32..)
            .zip(desc.fragment_images)
            .map(|(i, &image)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(descriptor_type(image))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let set_layout_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&layout_bindings);
        // SAFETY: valid device; VK_KHR_push_descriptor is enabled by `Context::new`.
        self.set_layout = unsafe { device.create_descriptor_set_layout(&set_layout_info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        let set_layouts = [self.set_layout];
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(push_ranges);
        // SAFETY: valid device.
        self.layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .vk("vkCreatePipelineLayout")?;

        let module = |words: &[u32]| {
            let info = vk::ShaderModuleCreateInfo::default().code(words);
            // SAFETY: valid device; non-empty SPIR-V (validation checks its contents).
            unsafe { device.create_shader_module(&info, None) }.vk("vkCreateShaderModule")
        };
        if desc.vertex.is_empty() || desc.fragment.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "pipeline '{}': empty SPIR-V",
                desc.name
            )));
        }
        let vs = module(desc.vertex)?;
        let fs = match module(desc.fragment) {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: `vs` is unused.
                unsafe { device.destroy_shader_module(vs, None) };
                return Err(e);
            }
        };
        let entry = CString::from(c"main");
        let stage_infos = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs)
                .name(&entry),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs)
                .name(&entry),
        ];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: desc.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs: Vec<vk::VertexInputAttributeDescription> = desc
            .attributes
            .iter()
            .map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding: 0,
                format: a.format,
                offset: a.offset,
            })
            .collect();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attrs);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::LESS);
        let blend_attachments: Vec<vk::PipelineColorBlendAttachmentState> = desc
            .color_formats
            .iter()
            .map(|_| {
                vk::PipelineColorBlendAttachmentState::default()
                    .blend_enable(false)
                    .color_write_mask(vk::ColorComponentFlags::RGBA)
            })
            .collect();
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stage_infos)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(self.layout)
            .render_pass(self.render_pass)
            .subpass(0);
        // SAFETY: every referenced object is alive; the modules are destroyed after.
        let created =
            unsafe { device.create_graphics_pipelines(ctx.pipeline_cache(), &[info], None) };
        // SAFETY: pipeline creation has returned; the modules are no longer needed.
        unsafe {
            device.destroy_shader_module(fs, None);
            device.destroy_shader_module(vs, None);
        }
        match created {
            Ok(p) => {
                self.pipeline = p[0];
                Ok(())
            }
            Err((_, result)) => Err(crate::error::vk_error("vkCreateGraphicsPipelines", result)),
        }
    }

    /// The render pass.
    pub fn render_pass(&self) -> vk::RenderPass {
        self.render_pass
    }

    /// The pipeline.
    pub fn raw(&self) -> vk::Pipeline {
        self.pipeline
    }

    /// The pipeline layout (for push constants).
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }

    /// Colour attachments of the render pass.
    pub fn color_count(&self) -> usize {
        self.color_count
    }

    /// Push-constant bytes.
    pub fn push_constant_size(&self) -> u32 {
        self.push_constant_size
    }

    /// Records the fragment stage's descriptors for the following draws: `images` for
    /// the sampled-image bindings and `samplers` for the sampler bindings, each in
    /// binding order (images in layout GENERAL, as every burnish [`Image`]).
    pub fn push_textures(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        images: &[&Image],
        samplers: &[&Sampler],
    ) -> Result<()> {
        let wanted = self.fragment_images.iter().filter(|&&i| i).count();
        if images.len() != wanted || samplers.len() != self.fragment_images.len() - wanted {
            return Err(Error::InvalidArgument(format!(
                "graphics pipeline: {} images and {} samplers given, the layout has {wanted} and {}",
                images.len(),
                samplers.len(),
                self.fragment_images.len() - wanted
            )));
        }
        let (mut next_image, mut next_sampler) = (images.iter(), samplers.iter());
        let infos: Vec<vk::DescriptorImageInfo> = self
            .fragment_images
            .iter()
            .map(|&image| {
                let (image_view, sampler) = if image {
                    (
                        next_image
                            .next()
                            .map_or_else(vk::ImageView::null, |i| i.view()),
                        vk::Sampler::null(),
                    )
                } else {
                    (
                        vk::ImageView::null(),
                        next_sampler
                            .next()
                            .map_or_else(vk::Sampler::null, |s| s.raw()),
                    )
                };
                vk::DescriptorImageInfo {
                    sampler,
                    image_view,
                    image_layout: vk::ImageLayout::GENERAL,
                }
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = (0u32..)
            .zip(&self.fragment_images)
            .zip(&infos)
            .map(|((i, &image), info)| {
                vk::WriteDescriptorSet::default()
                    .dst_binding(i)
                    .descriptor_type(descriptor_type(image))
                    .image_info(std::slice::from_ref(info))
            })
            .collect();
        if writes.is_empty() {
            return Ok(());
        }
        // SAFETY: `cmd` is recording; the writes match the set layout (checked above) and
        // reference live images and samplers.
        unsafe {
            ctx.push_descriptor().cmd_push_descriptor_set(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &writes,
            );
        }
        Ok(())
    }

    fn destroy_parts(&mut self, ctx: &Context) {
        let device = ctx.device();
        // SAFETY: the GPU no longer uses the pipeline; pipeline, then layouts and render pass.
        unsafe {
            if self.pipeline != vk::Pipeline::null() {
                device.destroy_pipeline(self.pipeline, None);
            }
            if self.layout != vk::PipelineLayout::null() {
                device.destroy_pipeline_layout(self.layout, None);
            }
            if self.set_layout != vk::DescriptorSetLayout::null() {
                device.destroy_descriptor_set_layout(self.set_layout, None);
            }
            if self.render_pass != vk::RenderPass::null() {
                device.destroy_render_pass(self.render_pass, None);
            }
        }
    }

    /// Destroys the pipeline, its layout and render pass.
    pub fn destroy(mut self, ctx: &Context) {
        self.destroy_parts(ctx);
        ctx.resource_destroyed();
    }
}

fn descriptor_type(image: bool) -> vk::DescriptorType {
    if image {
        vk::DescriptorType::SAMPLED_IMAGE
    } else {
        vk::DescriptorType::SAMPLER
    }
}

/// A framebuffer over a [`GraphicsPipeline`]'s render pass: colour attachments in
/// order, then depth. Destroy it with [`Framebuffer::destroy`] before its attachments.
#[derive(Debug)]
pub struct Framebuffer {
    raw: vk::Framebuffer,
    width: u32,
    height: u32,
}

impl Framebuffer {
    /// A framebuffer of `colors` and `depth`, all of one extent.
    pub fn new(
        ctx: &Context,
        pipeline: &GraphicsPipeline,
        colors: &[&Attachment],
        depth: &Attachment,
        name: &str,
    ) -> Result<Framebuffer> {
        let (width, height) = (depth.width, depth.height);
        if colors.len() != pipeline.color_count
            || colors
                .iter()
                .any(|c| (c.width, c.height) != (width, height))
        {
            return Err(Error::InvalidArgument(format!(
                "framebuffer '{name}': needs {} colour attachments of {width}x{height}",
                pipeline.color_count
            )));
        }
        let views: Vec<vk::ImageView> = colors
            .iter()
            .map(|c| c.view)
            .chain(std::iter::once(depth.view))
            .collect();
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(pipeline.render_pass)
            .attachments(&views)
            .width(width)
            .height(height)
            .layers(1);
        // SAFETY: valid device; the views match the render pass's attachments.
        let raw =
            unsafe { ctx.device().create_framebuffer(&info, None) }.vk("vkCreateFramebuffer")?;
        ctx.set_name(raw, name);
        ctx.resource_created();
        Ok(Framebuffer { raw, width, height })
    }

    /// The framebuffer.
    pub fn raw(&self) -> vk::Framebuffer {
        self.raw
    }

    /// Its extent.
    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D {
            width: self.width,
            height: self.height,
        }
    }

    /// Destroys the framebuffer; the GPU must be done with it.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: caller's guarantee that the GPU is done with it.
        unsafe { ctx.device().destroy_framebuffer(self.raw, None) };
        ctx.resource_destroyed();
    }
}
