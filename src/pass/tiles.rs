//! Per-tile material binning: which 8×8 screen tiles hold which BRDF kinds, so that
//! each pipeline specialized to one BRDF runs only on the tiles that need it.
//!
//! Two passes, recorded before the shading passes of a planned frame:
//! 1. the output image is cleared to 0 (the background value), and
//!    `shaders/pass/tile_classify.comp`, one invocation per tile, ORs the kinds of the
//!    tile's pixels into a mask and writes the error colour where a material id is
//!    outside the table;
//! 2. `shaders/pass/tile_compact.comp`, one workgroup, turns the masks into one list
//!    of tiles per kind (in tile order, by a prefix sum) and writes each list's length
//!    as the group count of that kind's indirect dispatch.
//!
//! A tile of background (or unknown ids) only is in no list, so no shading pass is
//! dispatched for it; a mixed tile is in the list of every kind it holds, and each of
//! those passes shades only its own pixels ([`crate::shader`]'s `shading_pixel`).
//!
//! The tile buffer, in 32-bit words, with `T` tiles and `B` = [`TILE_BINS`] kinds:
//!
//! | words | contents |
//! |---|---|
//! | `4 b .. 4 b + 3` | bin `b`'s `VkDispatchIndirectCommand` (tiles in its list, 1, 1) and a pad word |
//! | `4 B + t` | tile `t`'s mask (bit `k`: kind `k` is present), `t = y · tiles_x + x` |
//! | `4 B + T + b T ..` | bin `b`'s list: `x \| y << 16` per tile |

use super::SceneTables;
use crate::brdf::BrdfKind;
use crate::gbuffer::GBuffer;
use crate::gpu::{GpuTileParams, GpuView, TILE_BINS, TILE_HEADER_WORDS, TILE_SIZE};
use crate::vk::{
    raw, Binding, BindingKind, Buffer, ComputePipeline, Context, Image, MemoryLocation,
};
use crate::{Error, Result};

/// The classification pass's shader.
pub const CLASSIFY_SHADER: &str = "pass/tile_classify.comp";
/// The list-building pass's shader.
pub const COMPACT_SHADER: &str = "pass/tile_compact.comp";

/// Bindings of the classification pass: the shading slots 0–6.
pub(crate) const CLASSIFY_BINDINGS: [BindingKind; 7] = super::SHADING_BINDINGS;
/// Push-constant size of the classification pass.
pub(crate) const CLASSIFY_PUSH_SIZE: u32 = std::mem::size_of::<GpuView>() as u32;
/// Bindings of the list-building pass: the tile buffer.
pub(crate) const COMPACT_BINDINGS: [BindingKind; 1] = [BindingKind::StorageBuffer];
/// Push-constant size of the list-building pass.
pub(crate) const COMPACT_PUSH_SIZE: u32 = std::mem::size_of::<GpuTileParams>() as u32;

/// Invocations of the list-building workgroup (`LANES` in `tile_compact.comp`).
const COMPACT_LANES: u32 = 256;
/// Most tiles one list-building invocation may take: it runs TILE_BINS × (2 chunk + 8)
/// loop iterations, and lavapipe ends an invocation's loops after 65,535 of them.
const MAX_CHUNK: u32 = 3500;
/// Most tiles a frame may have (896,000: about 7,680 × 7,460 pixels).
pub const MAX_TILES: u32 = COMPACT_LANES * MAX_CHUNK;

/// Compiles the list-building pass on its own (the renderer keeps its pipelines in
/// its variant cache), e.g. to build lists from masks given by
/// [`TileBins::write_masks`].
pub fn compact_pipeline(ctx: &Context) -> Result<ComputePipeline> {
    super::load_pipeline(
        ctx,
        COMPACT_SHADER,
        &crate::shader::Variant::default(),
        &COMPACT_BINDINGS,
        COMPACT_PUSH_SIZE,
    )
}

/// The tile buffer of one frame size.
pub struct TileBins {
    buffer: Buffer,
    tiles_x: u32,
    tiles_y: u32,
}

/// What the binning of a frame found, read back from the tile buffer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TileCounts {
    /// Tiles of the frame.
    pub tiles: u32,
    /// Tiles in each kind's list (the workgroups its indirect dispatch runs), in
    /// [`BrdfKind::ALL`] order.
    pub per_kind: Vec<(BrdfKind, u32)>,
    /// Each tile's kind mask, row by row.
    pub masks: Vec<u32>,
}

impl TileCounts {
    /// Tiles dispatched by at least one specialized pass (those whose mask is not 0).
    pub fn shaded_tiles(&self) -> u32 {
        self.masks.iter().filter(|&&m| m != 0).count() as u32
    }

    /// Workgroups dispatched over all kinds (a mixed tile counts once per kind).
    pub fn dispatched_workgroups(&self) -> u32 {
        self.per_kind.iter().map(|(_, n)| n).sum()
    }
}

impl TileBins {
    /// A tile buffer for `width` × `height` frames.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<TileBins> {
        let (tiles_x, tiles_y) = (width.div_ceil(TILE_SIZE), height.div_ceil(TILE_SIZE));
        let tiles = u64::from(tiles_x) * u64::from(tiles_y);
        if tiles == 0 || tiles > u64::from(MAX_TILES) {
            return Err(Error::InvalidArgument(format!(
                "a {width}×{height} frame has {tiles} tiles of {TILE_SIZE}×{TILE_SIZE}; \
                 the per-tile binning takes 1 to {MAX_TILES}"
            )));
        }
        let words = u64::from(TILE_HEADER_WORDS) + tiles * (1 + u64::from(TILE_BINS));
        // Host-visible so the counts can be read back (tests, `--explain`); on lavapipe
        // all memory is host memory anyway.
        let buffer = Buffer::new(
            ctx,
            words * 4,
            raw::BufferUsageFlags::STORAGE_BUFFER | raw::BufferUsageFlags::INDIRECT_BUFFER,
            MemoryLocation::GpuToCpu,
            "frame.tiles",
        )?;
        Ok(TileBins {
            buffer,
            tiles_x,
            tiles_y,
        })
    }

    /// The tile buffer (binding 6 of every shading pass).
    pub fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    /// Tiles per row and rows.
    pub fn tiles(&self) -> (u32, u32) {
        (self.tiles_x, self.tiles_y)
    }

    /// Byte offset of `kind`'s indirect-dispatch command.
    pub fn command_offset(kind: BrdfKind) -> u64 {
        16 * kind as u64
    }

    /// Records the classification and list-building passes and the barrier that makes
    /// the lists visible to the shading passes' indirect dispatches. `view` gives the
    /// frame size and material count; `output` receives the background and
    /// unknown-material pixels.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        classify: &ComputePipeline,
        compact: &ComputePipeline,
        gbuffer: &GBuffer,
        tables: &SceneTables,
        view: &GpuView,
        output: &Image,
    ) -> Result<()> {
        let (w, h) = (gbuffer.width(), gbuffer.height());
        if (w.div_ceil(TILE_SIZE), h.div_ceil(TILE_SIZE)) != (self.tiles_x, self.tiles_y) {
            return Err(Error::InvalidArgument(format!(
                "tile buffer for {}×{} tiles given a {w}×{h} G-buffer",
                self.tiles_x, self.tiles_y
            )));
        }
        // Background pixels are 0: a clear writes them far faster than the shader's
        // per-pixel stores would (measured on lavapipe: they were most of the binning).
        output.record_clear(ctx, cmd);
        let bindings = super::shading_slots(gbuffer, tables, self, output);
        let tiles = self.tiles_x * self.tiles_y;
        classify.dispatch(
            ctx,
            cmd,
            &bindings,
            bytemuck::bytes_of(view),
            [tiles.div_ceil(64), 1, 1],
        )?;
        ctx.compute_barrier(cmd);
        self.record_lists(ctx, cmd, compact)
    }

    /// Records the list-building pass alone, from the masks already in the buffer
    /// (written by the classification, or by [`TileBins::write_masks`]), and the
    /// barrier before the indirect dispatches.
    pub fn record_lists(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        compact: &ComputePipeline,
    ) -> Result<()> {
        let params = GpuTileParams {
            tiles_x: self.tiles_x,
            tiles_y: self.tiles_y,
            pad0: 0,
            pad1: 0,
        };
        compact.dispatch(
            ctx,
            cmd,
            &[Binding::Buffer(&self.buffer)],
            bytemuck::bytes_of(&params),
            [1, 1, 1],
        )?;
        ctx.indirect_barrier(cmd);
        Ok(())
    }

    /// Writes per-tile kind masks from the host (one per tile, row by row), for a
    /// caller that classifies tiles itself, and for testing the list building.
    pub fn write_masks(&mut self, masks: &[u32]) -> Result<()> {
        let tiles = (self.tiles_x * self.tiles_y) as usize;
        if masks.len() != tiles {
            return Err(Error::InvalidArgument(format!(
                "{} tile masks given for {tiles} tiles",
                masks.len()
            )));
        }
        let mut words = vec![0u32; TILE_HEADER_WORDS as usize];
        words.extend_from_slice(masks);
        self.buffer.write(&words)
    }

    /// Reads back each kind's tile list (entries `x | y << 16`), in [`BrdfKind::ALL`]
    /// order, after a submission that built them finished (host visibility as for
    /// [`TileBins::counts`]).
    pub fn lists(&self) -> Result<Vec<Vec<u32>>> {
        let words: Vec<u32> = self.buffer.read()?;
        let tiles = (self.tiles_x * self.tiles_y) as usize;
        Ok(BrdfKind::ALL
            .into_iter()
            .map(|k| {
                let n = words[4 * k as usize + 3] as usize;
                let start = TILE_HEADER_WORDS as usize + tiles + k as usize * tiles;
                words[start..start + n.min(tiles)].to_vec()
            })
            .collect())
    }

    /// Reads back what the last recorded binning found (after its submission finished,
    /// with its writes made visible to the host: [`Context::transfer_to_host_barrier`]).
    /// Reads the headers and masks only, not the lists.
    pub fn counts(&self) -> Result<TileCounts> {
        let tiles = self.tiles_x * self.tiles_y;
        let words: Vec<u32> = self
            .buffer
            .read_prefix((TILE_HEADER_WORDS + tiles) as usize)?;
        let header = TILE_HEADER_WORDS as usize;
        let per_kind = BrdfKind::ALL
            .into_iter()
            .map(|k| (k, words[4 * k as usize + 3]))
            .collect();
        let masks = words[header..header + tiles as usize].to_vec();
        Ok(TileCounts {
            tiles,
            per_kind,
            masks,
        })
    }

    /// Frees the buffer.
    pub fn destroy(self, ctx: &Context) {
        self.buffer.destroy(ctx);
    }
}

/// The tile masks of a host G-buffer, computed as `tile_classify.comp` does: the f64-free
/// CPU mirror the tests compare the GPU's binning against.
pub fn cpu_masks(
    gbuffer: &crate::gbuffer::CpuGBuffer,
    materials: &[crate::brdf::Material],
) -> Vec<u32> {
    let (tx, ty) = (
        gbuffer.width.div_ceil(TILE_SIZE),
        gbuffer.height.div_ceil(TILE_SIZE),
    );
    let mut masks = vec![0u32; (tx * ty) as usize];
    for y in 0..gbuffer.height {
        for x in 0..gbuffer.width {
            let id = gbuffer.material[(y * gbuffer.width + x) as usize];
            if let Some(m) = materials.get(id as usize) {
                masks[((y / TILE_SIZE) * tx + x / TILE_SIZE) as usize] |= 1 << m.kind as u32;
            }
        }
    }
    masks
}
