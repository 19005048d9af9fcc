//! GPU timestamps.
//!
//! Timestamps are written at BOTTOM_OF_PIPE, i.e. when all previously recorded work has
//! finished, so the difference between two of them is the GPU time of the commands
//! recorded between them.

use ash::vk;

use super::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

/// A pool of `capacity` timestamp queries. Destroy it with [`GpuTimer::destroy`].
#[derive(Debug)]
pub struct GpuTimer {
    pool: vk::QueryPool,
    capacity: u32,
    name: String,
}

impl GpuTimer {
    /// Creates a timer with `capacity` timestamp slots. Fails with
    /// [`Error::InvalidArgument`] when the queue family does not support timestamps
    /// (`timestampValidBits == 0`) or `capacity` is 0.
    pub fn new(ctx: &Context, capacity: u32, name: &str) -> Result<GpuTimer> {
        if ctx.timestamp_valid_bits() == 0 {
            return Err(Error::InvalidArgument(format!(
                "GPU timer '{name}': timestamps are unsupported on the compute queue of {} \
                 (timestampValidBits = 0)",
                ctx.device_name()
            )));
        }
        if capacity == 0 {
            return Err(Error::InvalidArgument(format!(
                "GPU timer '{name}' needs a capacity of at least 1"
            )));
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        // SAFETY: valid device and create info.
        let pool =
            unsafe { ctx.device().create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        ctx.set_name(pool, name);
        ctx.resource_created();
        Ok(GpuTimer {
            pool,
            capacity,
            name: name.into(),
        })
    }

    /// Number of timestamp slots.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// The query pool handle.
    pub fn raw(&self) -> vk::QueryPool {
        self.pool
    }

    /// Records a reset of every slot into `cmd` (which must be recording); required
    /// before the slots are written, including the first time.
    pub fn reset(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        // SAFETY: documented precondition on `cmd`; the range is the whole pool.
        unsafe {
            ctx.device()
                .cmd_reset_query_pool(cmd, self.pool, 0, self.capacity)
        };
    }

    /// Records writing timestamp `index` into `cmd` (which must be recording) once all
    /// previously recorded commands have completed.
    pub fn write(&self, ctx: &Context, cmd: vk::CommandBuffer, index: u32) -> Result<()> {
        self.check_range(index, 1)?;
        // SAFETY: documented precondition on `cmd`; `index` is within the pool and the
        // queue family supports timestamps (checked in `new`).
        unsafe {
            ctx.device().cmd_write_timestamp(
                cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.pool,
                index,
            );
        }
        Ok(())
    }

    fn check_range(&self, first: u32, count: u32) -> Result<()> {
        if first
            .checked_add(count)
            .is_some_and(|end| end <= self.capacity)
        {
            Ok(())
        } else {
            Err(Error::InvalidArgument(format!(
                "GPU timer '{}': slots {first}..{first}+{count} out of range (capacity {})",
                self.name, self.capacity
            )))
        }
    }

    /// Raw tick values of slots `first..first + count`, masked to the valid bits.
    ///
    /// Queries are read with availability rather than `WAIT`: waiting on a slot that was
    /// reset but never written would block forever, whereas this reports an error. The
    /// submission that wrote them must have completed (as it has once
    /// [`Context::one_shot`] returns).
    fn read_ticks(&self, ctx: &Context, first: u32, count: u32) -> Result<Vec<u64>> {
        self.check_range(first, count)?;
        // Each query yields [value, availability].
        let mut data = vec![[0u64; 2]; count as usize];
        // SAFETY: the range is within the pool; the element type matches
        // TYPE_64 | WITH_AVAILABILITY (two u64 per query).
        let result = unsafe {
            ctx.device().get_query_pool_results(
                self.pool,
                first,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WITH_AVAILABILITY,
            )
        };
        match result {
            // NOT_READY just means some are unavailable, reported per slot below.
            Ok(()) | Err(vk::Result::NOT_READY) => {}
            Err(e) => return Err(crate::error::vk_error("vkGetQueryPoolResults", e)),
        }
        let mask = valid_mask(ctx.timestamp_valid_bits());
        (first..)
            .zip(data)
            .map(|(slot, [value, available])| {
                if available == 0 {
                    Err(Error::InvalidArgument(format!(
                        "GPU timer '{}': timestamp {slot} is not available (never written, or \
                         its submission has not completed)",
                        self.name
                    )))
                } else {
                    Ok(value & mask)
                }
            })
            .collect()
    }

    /// Timestamps of slots `first..first + count` in nanoseconds (from an arbitrary,
    /// device-defined origin).
    pub fn read_ns(&self, ctx: &Context, first: u32, count: u32) -> Result<Vec<f64>> {
        let period = f64::from(ctx.timestamp_period_ns());
        Ok(self
            .read_ticks(ctx, first, count)?
            .into_iter()
            .map(|t| t as f64 * period)
            .collect())
    }

    /// Nanoseconds between timestamps `start_index` and `end_index`, allowing for the
    /// counter wrapping around once in between.
    pub fn elapsed_ns(&self, ctx: &Context, start_index: u32, end_index: u32) -> Result<f64> {
        let start = self.read_ticks(ctx, start_index, 1)?[0];
        let end = self.read_ticks(ctx, end_index, 1)?[0];
        let ticks = end.wrapping_sub(start) & valid_mask(ctx.timestamp_valid_bits());
        Ok(ticks as f64 * f64::from(ctx.timestamp_period_ns()))
    }

    /// Destroys the query pool. The GPU must be done with it.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller guarantees no pending work uses the pool.
        unsafe { ctx.device().destroy_query_pool(self.pool, None) };
        ctx.resource_destroyed();
    }
}

fn valid_mask(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}
