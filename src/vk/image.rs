//! 2D storage images.
//!
//! burnish's storage images always live in `VK_IMAGE_LAYOUT_GENERAL`: [`Image::new_2d`]
//! transitions them there once, and every other recorded command (dispatches, clears,
//! barriers) keeps them there. GENERAL is the layout storage images must be in for
//! shader access anyway, so keeping one layout removes a whole class of layout-tracking
//! bugs. The one exception is internal: [`Image::upload`] and [`Image::download`] move
//! the image to `TRANSFER_DST_OPTIMAL`/`TRANSFER_SRC_OPTIMAL` for the copy and back to
//! GENERAL within their own submission (the validation layer flags copies in GENERAL as
//! a performance warning), so outside those calls the image is always in GENERAL.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Buffer, Context};
use crate::error::VkResultExt;
use crate::{Error, Result};

/// The one layout every burnish image is in after creation.
const LAYOUT: vk::ImageLayout = vk::ImageLayout::GENERAL;

const USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::STORAGE.as_raw()
        | vk::ImageUsageFlags::TRANSFER_SRC.as_raw()
        | vk::ImageUsageFlags::TRANSFER_DST.as_raw()
        | vk::ImageUsageFlags::SAMPLED.as_raw(),
);

const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

/// Every access burnish makes to an image, for barriers that order against "whatever
/// came before / comes after".
const ANY_ACCESS: vk::AccessFlags = vk::AccessFlags::from_raw(
    vk::AccessFlags::SHADER_READ.as_raw()
        | vk::AccessFlags::SHADER_WRITE.as_raw()
        | vk::AccessFlags::TRANSFER_READ.as_raw()
        | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
);
const WRITES: vk::AccessFlags = vk::AccessFlags::from_raw(
    vk::AccessFlags::SHADER_WRITE.as_raw() | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
);
const ANY_STAGE: vk::PipelineStageFlags = vk::PipelineStageFlags::from_raw(
    vk::PipelineStageFlags::COMPUTE_SHADER.as_raw() | vk::PipelineStageFlags::TRANSFER.as_raw(),
);

/// A single-mip 2D image with a view, usable as a storage image, sampled image and
/// transfer source/destination, always in layout GENERAL. Destroy it with
/// [`Image::destroy`].
#[derive(Debug)]
pub struct Image {
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Allocation,
    format: vk::Format,
    width: u32,
    height: u32,
    name: String,
}

impl Image {
    /// Creates a `width`×`height` image of `format` in GPU memory and transitions it to
    /// layout GENERAL. Fails with [`Error::InvalidArgument`] for a zero or too large
    /// extent, or a format the device cannot use as an optimally tiled storage image.
    pub fn new_2d(
        ctx: &Context,
        width: u32,
        height: u32,
        format: vk::Format,
        name: &str,
    ) -> Result<Image> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidArgument(format!(
                "image '{name}' has zero extent {width}x{height}"
            )));
        }
        check_format(ctx, width, height, format, name)?;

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
            .usage(USAGE)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device; the format/usage/extent combination was checked above.
        let raw = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        // SAFETY: `raw` is an image of this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = match ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: `raw` is unused and unbound.
                unsafe { device.destroy_image(raw, None) };
                return Err(Error::Alloc {
                    name: name.into(),
                    source,
                });
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once.
        let bound =
            unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) }
                .vk("vkBindImageMemory");
        let view = bound.and_then(|()| {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(COLOR_RANGE);
            // SAFETY: `raw` is bound to memory; the view matches its format and range.
            unsafe { device.create_image_view(&view_info, None) }.vk("vkCreateImageView")
        });
        let view = match view {
            Ok(v) => v,
            Err(e) => {
                // SAFETY: `raw` is unused; it is destroyed before its memory is freed.
                unsafe { device.destroy_image(raw, None) };
                let _ = ctx.allocator().free(allocation);
                return Err(e);
            }
        };
        ctx.set_name(raw, name);
        ctx.set_name(view, &format!("{name} view"));
        ctx.resource_created();
        let image = Image {
            raw,
            view,
            allocation,
            format,
            width,
            height,
            name: name.into(),
        };

        let transitioned = ctx.one_shot(&format!("{name}: to GENERAL"), |cmd| {
            let barrier = vk::ImageMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::empty())
                .dst_access_mask(ANY_ACCESS)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(LAYOUT)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image.raw)
                .subresource_range(COLOR_RANGE);
            // SAFETY: `cmd` is recording; the barrier references a live image.
            unsafe {
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    ANY_STAGE,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[barrier],
                );
            }
            Ok(())
        });
        match transitioned {
            Ok(()) => Ok(image),
            Err(e) => {
                image.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Bytes per texel of the formats burnish reads and writes; other formats are
    /// rejected with [`Error::InvalidArgument`].
    pub fn texel_size(format: vk::Format) -> Result<u32> {
        match format {
            vk::Format::R32_UINT | vk::Format::R32_SFLOAT | vk::Format::R8G8B8A8_UNORM => Ok(4),
            vk::Format::R16G16B16A16_SFLOAT => Ok(8),
            vk::Format::R32G32B32A32_SFLOAT => Ok(16),
            other => Err(Error::InvalidArgument(format!(
                "image format {other:?} is not supported for upload/download"
            ))),
        }
    }

    /// Size in bytes of the tightly packed texel data.
    fn byte_size(&self) -> Result<u64> {
        Ok(u64::from(self.width)
            * u64::from(self.height)
            * u64::from(Self::texel_size(self.format)?))
    }

    fn copy_region(&self) -> vk::BufferImageCopy {
        vk::BufferImageCopy {
            buffer_offset: 0,
            // Zero means "tightly packed" for both.
            buffer_row_length: 0,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D::default(),
            image_extent: vk::Extent3D {
                width: self.width,
                height: self.height,
                depth: 1,
            },
        }
    }

    /// A barrier on this image, moving it between the given layouts.
    fn barrier(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        (src_stage, src_access, old_layout): (
            vk::PipelineStageFlags,
            vk::AccessFlags,
            vk::ImageLayout,
        ),
        (dst_stage, dst_access, new_layout): (
            vk::PipelineStageFlags,
            vk::AccessFlags,
            vk::ImageLayout,
        ),
    ) {
        let barrier = vk::ImageMemoryBarrier::default()
            .src_access_mask(src_access)
            .dst_access_mask(dst_access)
            .old_layout(old_layout)
            .new_layout(new_layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.raw)
            .subresource_range(COLOR_RANGE);
        // SAFETY: callers pass a recording command buffer; the image is live.
        unsafe {
            ctx.device().cmd_pipeline_barrier(
                cmd,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[barrier],
            );
        }
    }

    /// Copies the image back to the CPU as tightly packed rows (row 0 first).
    pub fn download(&self, ctx: &Context) -> Result<Vec<u8>> {
        let size = self.byte_size()?;
        let staging = Buffer::new(
            ctx,
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
            &format!("{} download", self.name),
        )?;
        let copied = ctx.one_shot(&format!("{} download", self.name), |cmd| {
            let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
            self.barrier(
                ctx,
                cmd,
                (ANY_STAGE, WRITES, LAYOUT),
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_READ,
                    src_layout,
                ),
            );
            // SAFETY: `cmd` is recording; the image is in TRANSFER_SRC_OPTIMAL and the
            // staging buffer holds exactly the tightly packed extent.
            unsafe {
                ctx.device().cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    src_layout,
                    staging.raw(),
                    &[self.copy_region()],
                );
            }
            self.back_to_general(ctx, cmd, vk::AccessFlags::TRANSFER_READ, src_layout);
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        });
        let bytes = copied.and_then(|()| staging.read::<u8>());
        staging.destroy(ctx);
        let mut bytes = bytes?;
        bytes.truncate(size as usize);
        Ok(bytes)
    }

    /// Replaces the image contents with `bytes`, tightly packed rows of
    /// `width × texel_size` bytes; the length must be exactly `width × height × texel_size`.
    pub fn upload(&self, ctx: &Context, bytes: &[u8]) -> Result<()> {
        let size = self.byte_size()?;
        if bytes.len() as u64 != size {
            return Err(Error::InvalidArgument(format!(
                "uploading {} bytes to image '{}' ({}x{} {:?}) which needs exactly {size}",
                bytes.len(),
                self.name,
                self.width,
                self.height,
                self.format
            )));
        }
        let staging = Buffer::from_slice(
            ctx,
            bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
            &format!("{} upload", self.name),
        )?;
        let copied = ctx.one_shot(&format!("{} upload", self.name), |cmd| {
            // Earlier reads and writes of the image must finish before it is overwritten;
            // the old contents are discarded.
            let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
            self.barrier(
                ctx,
                cmd,
                (ANY_STAGE, WRITES, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_WRITE,
                    dst_layout,
                ),
            );
            // SAFETY: `cmd` is recording; the image is in TRANSFER_DST_OPTIMAL and the
            // staging buffer holds exactly the extent.
            unsafe {
                ctx.device().cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw(),
                    self.raw,
                    dst_layout,
                    &[self.copy_region()],
                );
            }
            self.back_to_general(ctx, cmd, vk::AccessFlags::TRANSFER_WRITE, dst_layout);
            Ok(())
        });
        staging.destroy(ctx);
        copied
    }

    /// Sets every texel to zero.
    pub fn clear(&self, ctx: &Context) -> Result<()> {
        ctx.one_shot(&format!("{} clear", self.name), |cmd| {
            self.barrier(
                ctx,
                cmd,
                (ANY_STAGE, WRITES, LAYOUT),
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_WRITE,
                    LAYOUT,
                ),
            );
            // SAFETY: `cmd` is recording; GENERAL is a valid layout for clears and the
            // image has TRANSFER_DST usage.
            unsafe {
                ctx.device().cmd_clear_color_image(
                    cmd,
                    self.raw,
                    LAYOUT,
                    &vk::ClearColorValue::default(),
                    &[COLOR_RANGE],
                );
            }
            self.back_to_general(ctx, cmd, vk::AccessFlags::TRANSFER_WRITE, LAYOUT);
            Ok(())
        })
    }

    /// Returns the image to GENERAL after a transfer, making the transfer's accesses
    /// visible to (or, for reads, ordered before) whatever comes next.
    fn back_to_general(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        transfer_access: vk::AccessFlags,
        from: vk::ImageLayout,
    ) {
        self.barrier(
            ctx,
            cmd,
            (vk::PipelineStageFlags::TRANSFER, transfer_access, from),
            (ANY_STAGE, ANY_ACCESS, LAYOUT),
        );
    }

    /// The Vulkan image handle.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    /// The 2D view covering the whole image.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel format.
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Destroys the view and image and frees their memory. The GPU must be done with the
    /// image (every [`Context::one_shot`] using it has returned).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller guarantees the GPU no longer uses the image; the view goes
        // before the image, and both before the memory.
        unsafe {
            ctx.device().destroy_image_view(self.view, None);
            ctx.device().destroy_image(self.raw, None);
        }
        if let Err(e) = ctx.allocator().free(self.allocation) {
            eprintln!(
                "burnish: warning: freeing memory of image '{}' failed: {e}",
                self.name
            );
        }
        ctx.resource_destroyed();
    }
}

/// Checks up front what `vkCreateImage` would otherwise reject with a validation error.
fn check_format(
    ctx: &Context,
    width: u32,
    height: u32,
    format: vk::Format,
    name: &str,
) -> Result<()> {
    let instance = ctx.instance();
    // SAFETY: plain queries on this context's physical device.
    let features =
        unsafe { instance.get_physical_device_format_properties(ctx.physical_device(), format) }
            .optimal_tiling_features;
    if !features.contains(vk::FormatFeatureFlags::STORAGE_IMAGE) {
        return Err(Error::InvalidArgument(format!(
            "image '{name}': format {format:?} does not support optimal-tiling storage images on {}",
            ctx.device_name()
        )));
    }
    // SAFETY: as above.
    let props = unsafe {
        instance.get_physical_device_image_format_properties(
            ctx.physical_device(),
            format,
            vk::ImageType::TYPE_2D,
            vk::ImageTiling::OPTIMAL,
            USAGE,
            vk::ImageCreateFlags::empty(),
        )
    };
    match props {
        Ok(p) if width <= p.max_extent.width && height <= p.max_extent.height => Ok(()),
        Ok(p) => Err(Error::InvalidArgument(format!(
            "image '{name}': {width}x{height} exceeds the device maximum {}x{} for {format:?}",
            p.max_extent.width, p.max_extent.height
        ))),
        Err(vk::Result::ERROR_FORMAT_NOT_SUPPORTED) => Err(Error::InvalidArgument(format!(
            "image '{name}': format {format:?} does not support storage+sampled+transfer usage on {}",
            ctx.device_name()
        ))),
        Err(result) => Err(Error::Vk { call: "vkGetPhysicalDeviceImageFormatProperties", result }),
    }
}
