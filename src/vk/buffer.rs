//! Buffers backed by gpu-allocator memory.
//!
//! Host access ([`Buffer::write`], [`Buffer::read`]) is only allowed on memory that is
//! both HOST_VISIBLE and HOST_COHERENT. gpu-allocator only ever picks coherent memory
//! for [`MemoryLocation::CpuToGpu`] and [`MemoryLocation::GpuToCpu`], so those always
//! work and no flush/invalidate is needed. Host-visible but non-coherent memory (which
//! `GpuOnly` can land in on some integrated GPUs) is refused with an error rather than
//! accessed without the flush it would need: a correct flush needs the range rounded to
//! `nonCoherentAtomSize` and clamped to the memory block, whose size gpu-allocator does
//! not expose.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

/// Smallest buffer burnish creates, so that an empty list still yields a bindable buffer.
const MIN_SIZE: u64 = 16;

/// A `VkBuffer` with its memory. Destroy it with [`Buffer::destroy`].
#[derive(Debug)]
pub struct Buffer {
    raw: vk::Buffer,
    allocation: Allocation,
    size: u64,
    usage: vk::BufferUsageFlags,
    name: String,
}

impl Buffer {
    /// Creates a buffer of `size` bytes (rounded up to 16 when smaller, so empty lists
    /// still bind) in memory of the given `location`, named `name`.
    pub fn new(
        ctx: &Context,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
        name: &str,
    ) -> Result<Buffer> {
        let size = size.max(MIN_SIZE);
        // A buffer no heap can hold is refused here, before vkCreateBuffer sees a size
        // it may reject with a validation error instead of an error code.
        let heap = ctx.largest_heap(u32::MAX);
        if size > heap {
            return Err(Error::OutOfMemory {
                memory: crate::error::MemoryKind::Device,
                what: format!(
                    "buffer '{name}' of {size} bytes is larger than every memory heap of {} \
                     (the largest holds {heap} bytes)",
                    ctx.device_name()
                ),
            });
        }
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: `raw` is a buffer of this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };

        let allocation = ctx.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: `raw` is unused and unbound.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once, at its offset.
        let bound =
            unsafe { device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        if let Err(result) = bound {
            // Freeing can only fail for an allocation the allocator does not know, which
            // cannot be the case here; the bind error is the one worth reporting.
            let _ = ctx.free(allocation);
            // SAFETY: `raw` is unused.
            unsafe { device.destroy_buffer(raw, None) };
            return Err(crate::error::vk_error("vkBindBufferMemory", result));
        }

        ctx.set_name(raw, name);
        ctx.resource_created();
        Ok(Buffer {
            raw,
            allocation,
            size,
            usage,
            name: name.into(),
        })
    }

    /// Creates a host-visible ([`MemoryLocation::CpuToGpu`]) buffer holding `data`.
    pub fn from_slice<T: bytemuck::Pod>(
        ctx: &Context,
        data: &[T],
        usage: vk::BufferUsageFlags,
        name: &str,
    ) -> Result<Buffer> {
        let bytes = std::mem::size_of_val(data) as u64;
        let mut buffer = Buffer::new(ctx, bytes, usage, MemoryLocation::CpuToGpu, name)?;
        if let Err(e) = buffer.write(data) {
            buffer.destroy(ctx);
            return Err(e);
        }
        Ok(buffer)
    }

    /// The mapped bytes of the whole buffer, or an error when it is not host-accessible.
    fn host_bytes(&self) -> Result<&[u8]> {
        self.check_host_access()?;
        let mapped = self
            .allocation
            .mapped_slice()
            .ok_or_else(|| self.not_mapped())?;
        Ok(&mapped[..self.size as usize])
    }

    fn check_host_access(&self) -> Result<()> {
        let props = self.allocation.memory_properties();
        if props.contains(
            vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
        ) {
            Ok(())
        } else {
            Err(Error::InvalidArgument(format!(
                "buffer '{}' is not in host-visible coherent memory (properties {props:?}); \
                 create it with MemoryLocation::CpuToGpu or GpuToCpu to access it from the CPU",
                self.name
            )))
        }
    }

    fn not_mapped(&self) -> Error {
        Error::InvalidArgument(format!("buffer '{}' is not mapped", self.name))
    }

    /// Copies `data` to the start of the buffer. The buffer must be host-visible and at
    /// least as large as `data`. The GPU sees the data in any submission made after
    /// this returns.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        if bytes.len() as u64 > self.size {
            return Err(Error::InvalidArgument(format!(
                "writing {} bytes into buffer '{}' of {} bytes",
                bytes.len(),
                self.name,
                self.size
            )));
        }
        self.check_host_access()?;
        let name = &self.name;
        let mapped = self
            .allocation
            .mapped_slice_mut()
            .ok_or_else(|| Error::InvalidArgument(format!("buffer '{name}' is not mapped")))?;
        mapped[..bytes.len()].copy_from_slice(bytes);
        Ok(())
    }

    /// Reads the whole buffer as `size / size_of::<T>()` elements of `T` (a trailing
    /// partial element is ignored). The buffer must be host-visible; GPU writes must have
    /// been made visible to the host first (see [`Context::transfer_to_host_barrier`]).
    pub fn read<T: bytemuck::Pod>(&self) -> Result<Vec<T>> {
        self.read_prefix(usize::MAX)
    }

    /// Like [`Buffer::read`], only the first `count` elements (fewer if the buffer
    /// is smaller).
    pub fn read_prefix<T: bytemuck::Pod>(&self, count: usize) -> Result<Vec<T>> {
        let elem = std::mem::size_of::<T>();
        if elem == 0 {
            return Err(Error::InvalidArgument(format!(
                "reading buffer '{}' as a zero-sized type",
                self.name
            )));
        }
        let bytes = self.host_bytes()?;
        let len = (bytes.len() / elem).min(count) * elem;
        // Copies into a fresh, properly aligned Vec: the mapping's alignment is only
        // guaranteed to suit `T` if the allocator happened to align it so.
        Ok(bytemuck::pod_collect_to_vec(&bytes[..len]))
    }

    /// The Vulkan buffer handle.
    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// Size of the buffer in bytes (at least 16, see [`Buffer::new`]).
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The usage flags the buffer was created with.
    pub fn usage(&self) -> vk::BufferUsageFlags {
        self.usage
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Destroys the buffer and frees its memory. The GPU must be done with it (every
    /// [`Context::one_shot`] using it has returned).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller guarantees the GPU no longer uses the buffer; the buffer is
        // destroyed before its memory is returned to the allocator.
        unsafe { ctx.device().destroy_buffer(self.raw, None) };
        if let Err(e) = ctx.free(self.allocation) {
            eprintln!(
                "burnish: warning: freeing memory of buffer '{}' failed: {e}",
                self.name
            );
        }
        ctx.resource_destroyed();
    }
}
