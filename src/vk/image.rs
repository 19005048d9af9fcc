//! 2D images, optionally with a mip chain, used as storage and sampled images.
//!
//! burnish's images always live in `VK_IMAGE_LAYOUT_GENERAL`, every mip level:
//! [`Image::new_2d`] / [`Image::new_2d_mipped`] transition them there once, and every other recorded command (dispatches, clears,
//! barriers) keeps them there. GENERAL is the layout storage images must be in for
//! shader access anyway, so keeping one layout removes a whole class of layout-tracking
//! bugs. Sampled reads ([`super::Binding::SampledImage`]) use GENERAL too: it is valid
//! for every access, and on the compute-only workloads burnish runs it costs nothing
//! measurable, while SHADER_READ_ONLY_OPTIMAL would need a transition before every pass
//! that writes a level (the mip-chain builder) and after it. The one exception is
//! internal: [`Image::upload_level`] and [`Image::download_level`] move the copied level to `TRANSFER_DST_OPTIMAL`/`TRANSFER_SRC_OPTIMAL` for the copy and back to
//! GENERAL within their own submission (the validation layer flags copies in GENERAL as
//! a performance warning), so outside those calls the image is always in GENERAL.
//!
//! # Views
//!
//! [`Image::view`] covers every mip level (for sampling); [`Image::mip_view`] covers one
//! level (for storage access, which Vulkan allows only on single-level views).
//! [`super::Binding::Image`] binds level 0 and [`super::Binding::ImageLevel`] any level.

use std::borrow::Cow;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{raw, Buffer, Context};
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

/// The colour subresource range of `level_count` levels starting at `base`.
const fn color_range(base: u32, level_count: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: base,
        level_count,
        base_array_layer: 0,
        layer_count: 1,
    }
}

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

/// A 2D image with one or more mip levels and views, usable as a storage image, sampled
/// image and transfer source/destination, always in layout GENERAL. Destroy it with
/// [`Image::destroy`].
#[derive(Debug)]
pub struct Image {
    raw: vk::Image,
    view: vk::ImageView,
    /// One single-level view per mip level when `mip_levels > 1` (empty otherwise: `view`
    /// is then already single-level).
    level_views: Vec<vk::ImageView>,
    mip_levels: u32,
    /// `None` for a caller's image ([`Image::borrowed`]): burnish never frees it.
    allocation: Option<Allocation>,
    format: vk::Format,
    width: u32,
    height: u32,
    /// Static for borrowed images, so that wrapping a caller's image every frame
    /// allocates nothing.
    name: Cow<'static, str>,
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
        Self::new_2d_mipped(ctx, width, height, format, 1, name)
    }

    /// The number of levels of a full mip chain for a `width`×`height` image, down to
    /// 1×1: `floor(log2(max(width, height))) + 1` (level `k` is
    /// `max(1, width >> k)` × `max(1, height >> k)`).
    pub fn full_mip_count(width: u32, height: u32) -> u32 {
        32 - width.max(height).max(1).leading_zeros()
    }

    /// Extent of mip level `level` of a `width`×`height` image: each dimension halves,
    /// rounding down, and stops at 1 (Vulkan's rule).
    pub fn mip_extent(width: u32, height: u32, level: u32) -> (u32, u32) {
        let shrink = |d: u32| d.checked_shr(level).unwrap_or(0).max(1);
        (shrink(width), shrink(height))
    }

    /// Like [`Image::new_2d`] with `mip_levels` levels (1 ..= [`Image::full_mip_count`]).
    /// Every level is in layout GENERAL with undefined contents; fill them with
    /// [`Image::upload_level`] or a compute pass writing [`Image::mip_view`]s.
    pub fn new_2d_mipped(
        ctx: &Context,
        width: u32,
        height: u32,
        format: vk::Format,
        mip_levels: u32,
        name: &str,
    ) -> Result<Image> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidArgument(format!(
                "image '{name}' has zero extent {width}x{height}"
            )));
        }
        let max_levels = Self::full_mip_count(width, height);
        if mip_levels == 0 || mip_levels > max_levels {
            return Err(Error::InvalidArgument(format!(
                "image '{name}' ({width}x{height}) cannot have {mip_levels} mip levels (1..={max_levels})"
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
            .mip_levels(mip_levels)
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
        let allocation = match ctx.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: `raw` is unused and unbound.
                unsafe { device.destroy_image(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once.
        let bound =
            unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) }
                .vk("vkBindImageMemory");
        let make_view = |range: vk::ImageSubresourceRange| {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(range);
            // SAFETY: `raw` is bound to memory; the view matches its format and range.
            unsafe { device.create_image_view(&view_info, None) }.vk("vkCreateImageView")
        };
        let mut views = Vec::new();
        let mut status = bound;
        if status.is_ok() {
            // views[0] covers every level; views[1 + k] level k (only for mip chains).
            let single = (0..mip_levels).filter(|_| mip_levels > 1);
            for range in
                std::iter::once(color_range(0, mip_levels)).chain(single.map(|k| color_range(k, 1)))
            {
                match make_view(range) {
                    Ok(v) => views.push(v),
                    Err(e) => {
                        status = Err(e);
                        break;
                    }
                }
            }
        }
        if let Err(e) = status {
            // SAFETY: nothing uses the views or the image yet; views go before the image,
            // which goes before its memory is freed.
            unsafe {
                for &v in &views {
                    device.destroy_image_view(v, None);
                }
                device.destroy_image(raw, None);
            }
            let _ = ctx.free(allocation);
            return Err(e);
        }
        let view = views[0];
        let level_views = views.split_off(1);
        ctx.set_name(raw, name);
        ctx.set_name(view, &format!("{name} view"));
        for (k, &v) in level_views.iter().enumerate() {
            ctx.set_name(v, &format!("{name} mip {k} view"));
        }
        ctx.resource_created();
        let image = Image {
            raw,
            view,
            level_views,
            mip_levels,
            allocation: Some(allocation),
            format,
            width,
            height,
            name: Cow::Owned(name.into()),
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
                .subresource_range(image.all_levels());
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

    /// Wraps a caller's single-level 2D colour image and view so burnish's passes can
    /// bind it. Nothing is created or allocated: the wrapper is not counted in
    /// [`Context::live_resources`], and [`Image::destroy`] on it frees nothing; the
    /// caller keeps the image alive while burnish's recorded work uses it. burnish's
    /// passes access it in layout GENERAL; whoever binds it
    /// ([`crate::embed::ShadingPass::record`]) moves it there and back.
    pub fn borrowed(
        raw: vk::Image,
        view: vk::ImageView,
        format: vk::Format,
        width: u32,
        height: u32,
        name: &'static str,
    ) -> Image {
        Image {
            raw,
            view,
            level_views: Vec::new(),
            mip_levels: 1,
            allocation: None,
            format,
            width,
            height,
            name: Cow::Borrowed(name),
        }
    }

    /// Whether this wraps a caller's image ([`Image::borrowed`]).
    pub fn is_borrowed(&self) -> bool {
        self.allocation.is_none()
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

    /// Size in bytes of the tightly packed texel data of mip level `level`.
    fn byte_size(&self, level: u32) -> Result<u64> {
        let (w, h) = self.level_extent(level)?;
        Ok(u64::from(w) * u64::from(h) * u64::from(Self::texel_size(self.format)?))
    }

    /// The extent of mip level `level`, or [`Error::InvalidArgument`] if it does not exist.
    pub fn level_extent(&self, level: u32) -> Result<(u32, u32)> {
        if level >= self.mip_levels {
            return Err(Error::InvalidArgument(format!(
                "image '{}' has {} mip levels, level {level} does not exist",
                self.name, self.mip_levels
            )));
        }
        Ok(Self::mip_extent(self.width, self.height, level))
    }

    /// The subresource range of every level.
    fn all_levels(&self) -> vk::ImageSubresourceRange {
        color_range(0, self.mip_levels)
    }

    fn copy_region(&self, level: u32) -> vk::BufferImageCopy {
        let (width, height) = Self::mip_extent(self.width, self.height, level);
        vk::BufferImageCopy {
            buffer_offset: 0,
            // Zero means "tightly packed" for both.
            buffer_row_length: 0,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: level,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D::default(),
            image_extent: vk::Extent3D {
                width,
                height,
                depth: 1,
            },
        }
    }

    /// A barrier on the levels `range` of this image, moving them between the given layouts.
    fn barrier(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        range: vk::ImageSubresourceRange,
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
            .subresource_range(range);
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

    /// Copies mip level 0 back to the CPU as tightly packed rows (row 0 first).
    pub fn download(&self, ctx: &Context) -> Result<Vec<u8>> {
        self.download_level(ctx, 0)
    }

    /// Copies mip level `level` back to the CPU as tightly packed rows (row 0 first).
    pub fn download_level(&self, ctx: &Context, level: u32) -> Result<Vec<u8>> {
        let size = self.byte_size(level)?;
        let staging = Buffer::new(
            ctx,
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
            &format!("{} download", self.name),
        )?;
        let range = color_range(level, 1);
        let copied = ctx.one_shot(&format!("{} download", self.name), |cmd| {
            let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
            self.barrier(
                ctx,
                cmd,
                range,
                (ANY_STAGE, WRITES, LAYOUT),
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_READ,
                    src_layout,
                ),
            );
            // SAFETY: `cmd` is recording; the level is in TRANSFER_SRC_OPTIMAL and the
            // staging buffer holds exactly the tightly packed extent.
            unsafe {
                ctx.device().cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    src_layout,
                    staging.raw(),
                    &[self.copy_region(level)],
                );
            }
            self.back_to_general(ctx, cmd, range, vk::AccessFlags::TRANSFER_READ, src_layout);
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        });
        let bytes = copied.and_then(|()| staging.read::<u8>());
        staging.destroy(ctx);
        let mut bytes = bytes?;
        bytes.truncate(size as usize);
        Ok(bytes)
    }

    /// Replaces the contents of mip level 0 with `bytes`, tightly packed rows of
    /// `width × texel_size` bytes; the length must be exactly `width × height × texel_size`.
    pub fn upload(&self, ctx: &Context, bytes: &[u8]) -> Result<()> {
        self.upload_level(ctx, 0, bytes)
    }

    /// Replaces the contents of mip level `level` (extent [`Image::level_extent`]) with
    /// `bytes`, tightly packed rows; other levels are untouched.
    pub fn upload_level(&self, ctx: &Context, level: u32, bytes: &[u8]) -> Result<()> {
        let size = self.byte_size(level)?;
        if bytes.len() as u64 != size {
            return Err(Error::InvalidArgument(format!(
                "uploading {} bytes to level {level} of image '{}' ({}x{} {:?}) which needs exactly {size}",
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
        let range = color_range(level, 1);
        let copied = ctx.one_shot(&format!("{} upload", self.name), |cmd| {
            // Earlier reads and writes of the level must finish before it is overwritten;
            // its old contents are discarded.
            let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
            self.barrier(
                ctx,
                cmd,
                range,
                (ANY_STAGE, WRITES, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_WRITE,
                    dst_layout,
                ),
            );
            // SAFETY: `cmd` is recording; the level is in TRANSFER_DST_OPTIMAL and the
            // staging buffer holds exactly the extent.
            unsafe {
                ctx.device().cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw(),
                    self.raw,
                    dst_layout,
                    &[self.copy_region(level)],
                );
            }
            self.back_to_general(ctx, cmd, range, vk::AccessFlags::TRANSFER_WRITE, dst_layout);
            Ok(())
        });
        staging.destroy(ctx);
        copied
    }

    /// Sets every texel of every level to zero.
    pub fn clear(&self, ctx: &Context) -> Result<()> {
        ctx.one_shot(&format!("{} clear", self.name), |cmd| {
            self.record_clear(ctx, cmd);
            Ok(())
        })
    }

    /// Records, into `cmd` (recording), setting every texel of every level to zero,
    /// ordered after every earlier access and made visible to every later one.
    pub fn record_clear(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        let range = self.all_levels();
        {
            self.barrier(
                ctx,
                cmd,
                range,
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
                    &[range],
                );
            }
            self.back_to_general(ctx, cmd, range, vk::AccessFlags::TRANSFER_WRITE, LAYOUT);
        }
    }

    /// Returns `range` to GENERAL after a transfer, making the transfer's accesses
    /// visible to (or, for reads, ordered before) whatever comes next.
    fn back_to_general(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        range: vk::ImageSubresourceRange,
        transfer_access: vk::AccessFlags,
        from: vk::ImageLayout,
    ) {
        self.barrier(
            ctx,
            cmd,
            range,
            (vk::PipelineStageFlags::TRANSFER, transfer_access, from),
            (ANY_STAGE, ANY_ACCESS, LAYOUT),
        );
    }

    /// The Vulkan image handle.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    /// The 2D view covering every mip level (what a sampled-image binding uses).
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// A 2D view of mip level `level` alone (what a storage-image binding uses), or
    /// [`Error::InvalidArgument`] if the level does not exist.
    pub fn mip_view(&self, level: u32) -> Result<vk::ImageView> {
        self.level_extent(level)?;
        Ok(if self.mip_levels == 1 {
            self.view
        } else {
            self.level_views[level as usize]
        })
    }

    /// Number of mip levels.
    pub fn mip_levels(&self) -> u32 {
        self.mip_levels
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

    /// Destroys the views and image and frees their memory. The GPU must be done with the
    /// image (every [`Context::one_shot`] using it has returned).
    pub fn destroy(self, ctx: &Context) {
        let Some(allocation) = self.allocation else {
            // A caller's image: not ours to destroy.
            return;
        };
        // SAFETY: the caller guarantees the GPU no longer uses the image; the view goes
        // before the image, and both before the memory.
        unsafe {
            for &v in self.level_views.iter().rev() {
                ctx.device().destroy_image_view(v, None);
            }
            ctx.device().destroy_image_view(self.view, None);
            ctx.device().destroy_image(self.raw, None);
        }
        if let Err(e) = ctx.free(allocation) {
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
        Err(result) => Err(crate::error::vk_error("vkGetPhysicalDeviceImageFormatProperties", result)),
    }
}

/// One of the caller's images, as burnish is to use it (the embedding API's
/// `ShadingPass::record` targets, the environment builder's source). burnish never
/// frees it; it must stay alive until the frame's submission completes.
#[derive(Clone, Copy, Debug)]
pub struct TargetImage {
    /// The image: 2D, one mip level, one layer, colour.
    pub image: raw::Image,
    /// A 2D view of its level 0.
    pub view: raw::ImageView,
    /// Its format (checked against what the pass that reads it needs).
    pub format: raw::Format,
    /// Its extent (checked against the pass's).
    pub extent: raw::Extent2D,
    /// The usage flags it was created with (Vulkan cannot be asked; checked against
    /// what the pass needs).
    pub usage: raw::ImageUsageFlags,
    /// Its layout when the recorded work starts.
    pub layout: raw::ImageLayout,
    /// The layout burnish leaves it in.
    pub final_layout: raw::ImageLayout,
}

/// The usage of the images [`Image::new_2d`] creates.
const OWN_USAGE: raw::ImageUsageFlags = raw::ImageUsageFlags::from_raw(
    raw::ImageUsageFlags::STORAGE.as_raw()
        | raw::ImageUsageFlags::SAMPLED.as_raw()
        | raw::ImageUsageFlags::TRANSFER_SRC.as_raw()
        | raw::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

impl TargetImage {
    /// One of burnish's own images, made by [`Image::new_2d`] (which leaves it in
    /// `GENERAL`), as a target that arrives in and is left in `GENERAL`.
    pub fn of_image(img: &Image) -> TargetImage {
        TargetImage {
            image: img.raw(),
            view: img.view(),
            format: img.format(),
            extent: raw::Extent2D {
                width: img.width(),
                height: img.height(),
            },
            usage: OWN_USAGE,
            layout: raw::ImageLayout::GENERAL,
            final_layout: raw::ImageLayout::GENERAL,
        }
    }
}
