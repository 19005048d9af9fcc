//! Shading passes over a G-buffer. Each pass is one compute shader
//! (`shaders/pass/<name>.comp`) and one file here; none of them cares where its
//! G-buffer came from.

pub mod brdf_eval;
pub mod brdf_sample;
pub mod direct;
pub mod environment;
pub mod prefiltered;
pub mod tiles;

use crate::brdf::{BrdfKind, Material};
use crate::gpu::{GpuLight, GpuMaterial, ToGpu};
use crate::scene::Light;
use crate::shader::{Variant, BRDF_CONSTANT_ID, PER_PIXEL_CONSTANT_ID, TILED_CONSTANT_ID};
use crate::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline, Context, MemoryLocation};
use crate::Result;

// The generic kernel helpers live in the shader layer, below `env` and `gbuffer` which
// use them too; re-exported here where the passes have always found them.
pub(crate) use crate::shader::kernel::load_pipeline;
pub use crate::shader::kernel::{groups_2d, ShaderSource, TILE};

/// The variant of a shading pass for `brdf` (`None`: the uber variant): `BRDF_ONLY`
/// set to the kind, and `TILED = 1` if it runs over the kind's tile list
/// (`shading_pixel` in `shaders/include/shading.glsl`).
/// The one function that decides a shading pass's variant: the frame plan, the
/// executor and the environment passes all call it.
pub fn shading_variant(brdf: Option<BrdfKind>, tiled: bool) -> Variant {
    match brdf {
        None => Variant::default(),
        Some(k) if tiled => Variant::default()
            .with(BRDF_CONSTANT_ID, k as u32)
            .with(TILED_CONSTANT_ID, 1),
        Some(k) => Variant::default().with(BRDF_CONSTANT_ID, k as u32),
    }
}

/// `variant` with `PER_PIXEL_MATERIAL = 1` ([`PER_PIXEL_CONSTANT_ID`]) when `on`:
/// the shading variant of a frame whose G-buffer has the per-pixel material images
/// ([`crate::gbuffer::PixelMaterial`]); unchanged otherwise, so the frames without
/// them run the committed default variants.
pub fn pixel_variant(variant: Variant, on: bool) -> Variant {
    if on {
        variant.with(PER_PIXEL_CONSTANT_ID, 1)
    } else {
        variant
    }
}

/// The per-frame tables the shading passes read: materials, lights and the factored
/// BRDFs' tables.
pub struct SceneTables {
    /// Material table (`GpuMaterial[]`), indexed by G-buffer material id.
    pub materials: Buffer,
    /// Light list (`GpuLight[]`).
    pub lights: Buffer,
    /// The factored BRDFs' words ([`crate::brdf::factorized::pack`]) when a material is
    /// [`BrdfKind::Factorized`](crate::brdf::BrdfKind), else a placeholder.
    pub factor: Buffer,
    /// 1×1 stand-ins bound at slots 12–13 when a frame's G-buffer has no per-pixel
    /// material images (never read then: `PER_PIXEL_MATERIAL = 0`).
    pub pixel_placeholder: crate::gbuffer::PixelMaterial,
}

/// The material table and the factor-table words of `materials`: the maps of every
/// factored BRDF packed into one buffer, each material's offset in its entry
/// ([`crate::brdf::factorized::pack`]).
pub(crate) fn material_tables(materials: &[Material]) -> Result<(Vec<GpuMaterial>, Vec<f32>)> {
    let (words, offsets) = crate::brdf::factorized::pack(materials)?;
    let mut m: Vec<GpuMaterial> = materials
        .iter()
        .zip(offsets)
        .map(|(m, off)| GpuMaterial {
            factor: off,
            ..m.to_gpu()
        })
        .collect();
    // Zeroed entries pad it (Vulkan cannot bind an empty buffer, and the direct pass
    // reads the first MIN_TABLE_ENTRIES whatever the count); the counts in the view
    // keep the shaders from using them.
    m.resize(
        m.len().max(crate::gpu::MIN_TABLE_ENTRIES as usize),
        GpuMaterial::default(),
    );
    Ok((m, words))
}

impl SceneTables {
    /// Uploads a material table and a light list, and creates the per-pixel
    /// placeholders (which records and submits their layout transition: not while the
    /// caller records into a command buffer of the same queue; see
    /// [`SceneTables::replace`]).
    pub fn new(ctx: &Context, materials: &[Material], lights: &[Light]) -> Result<SceneTables> {
        let (materials, lights, factor) = Self::buffers(ctx, materials, lights)?;
        let pixel_placeholder = match crate::gbuffer::PixelMaterial::new(ctx, 1, 1) {
            Ok(p) => p,
            Err(e) => {
                factor.destroy(ctx);
                lights.destroy(ctx);
                materials.destroy(ctx);
                return Err(e);
            }
        };
        Ok(SceneTables {
            materials,
            lights,
            factor,
            pixel_placeholder,
        })
    }

    /// Replaces the material table and light list with new buffers of `materials` and
    /// `lights` (the old ones destroyed; the placeholders kept). Submits nothing, so
    /// it may run while a frame is recorded.
    pub fn replace(
        &mut self,
        ctx: &Context,
        materials: &[Material],
        lights: &[Light],
    ) -> Result<()> {
        let (materials, lights, factor) = Self::buffers(ctx, materials, lights)?;
        std::mem::replace(&mut self.factor, factor).destroy(ctx);
        std::mem::replace(&mut self.lights, lights).destroy(ctx);
        std::mem::replace(&mut self.materials, materials).destroy(ctx);
        Ok(())
    }

    /// The material, light and factor buffers.
    fn buffers(
        ctx: &Context,
        materials: &[Material],
        lights: &[Light],
    ) -> Result<(Buffer, Buffer, Buffer)> {
        let (m, words) = material_tables(materials)?;
        let mut l: Vec<GpuLight> = lights.iter().map(|l| l.to_gpu()).collect();
        // Padded as the materials are (material_tables).
        l.resize(
            l.len().max(crate::gpu::MIN_TABLE_ENTRIES as usize),
            GpuLight::default(),
        );
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let materials = Buffer::from_slice(ctx, &m, usage, "scene.materials")?;
        let lights = match Buffer::from_slice(ctx, &l, usage, "scene.lights") {
            Ok(b) => b,
            Err(e) => {
                materials.destroy(ctx);
                return Err(e);
            }
        };
        let factor = match Buffer::from_slice(ctx, &words, usage, "scene.factor") {
            Ok(b) => b,
            Err(e) => {
                lights.destroy(ctx);
                materials.destroy(ctx);
                return Err(e);
            }
        };
        Ok((materials, lights, factor))
    }

    /// Frees the images and buffers, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        self.pixel_placeholder.destroy(ctx);
        self.factor.destroy(ctx);
        self.lights.destroy(ctx);
        self.materials.destroy(ctx);
    }
}

/// Queries per dispatch of a table pass: 64 per workgroup, well under the 65,535
/// workgroups every device supports.
const TABLE_BATCH: usize = 1 << 20;

/// Runs a 1-D "table" pass (`brdf_eval`, `brdf_sample`): bindings are (queries,
/// materials, results, factor table), the push constants start with the query count, workgroups
/// are 64 wide. Uploads `materials` once, then `queries` in batches; `push` builds
/// the push constants for a batch of `count` queries. Returns `vec4s_per_query`
/// result vectors per query, in order.
pub(crate) fn run_table_pass<Q: bytemuck::Pod>(
    ctx: &Context,
    pipeline: &ComputePipeline,
    name: &str,
    queries: &[Q],
    materials: &[Material],
    vec4s_per_query: usize,
    push: impl Fn(u32) -> Vec<u8>,
) -> Result<Vec<[f32; 4]>> {
    let (m, words) = material_tables(materials)?;
    let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
    let mbuf = Buffer::from_slice(ctx, &m, usage, &format!("{name}.materials"))?;
    let fbuf = match Buffer::from_slice(ctx, &words, usage, &format!("{name}.factor")) {
        Ok(b) => b,
        Err(e) => {
            mbuf.destroy(ctx);
            return Err(e);
        }
    };
    let mut results = Vec::with_capacity(queries.len() * vec4s_per_query);
    let mut status = Ok(());
    for batch in queries.chunks(TABLE_BATCH) {
        status = table_batch(
            ctx,
            pipeline,
            name,
            batch,
            [&mbuf, &fbuf],
            vec4s_per_query,
            &push,
        )
        .map(|r| results.extend(r));
        if status.is_err() {
            break;
        }
    }
    fbuf.destroy(ctx);
    mbuf.destroy(ctx);
    status.map(|_| results)
}

fn table_batch<Q: bytemuck::Pod>(
    ctx: &Context,
    pipeline: &ComputePipeline,
    name: &str,
    queries: &[Q],
    [materials, factor]: [&Buffer; 2],
    vec4s_per_query: usize,
    push: &impl Fn(u32) -> Vec<u8>,
) -> Result<Vec<[f32; 4]>> {
    let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
    let qbuf = Buffer::from_slice(ctx, queries, usage, &format!("{name}.queries"))?;
    let size = (queries.len() * vec4s_per_query * 16) as u64;
    let out = match Buffer::new(
        ctx,
        size,
        usage,
        MemoryLocation::GpuToCpu,
        &format!("{name}.results"),
    ) {
        Ok(b) => b,
        Err(e) => {
            qbuf.destroy(ctx);
            return Err(e);
        }
    };
    let count = queries.len() as u32;
    let read = ctx
        .one_shot(name, |cmd| {
            let bindings = [
                Binding::Buffer(&qbuf),
                Binding::Buffer(materials),
                Binding::Buffer(&out),
                Binding::Buffer(factor),
            ];
            pipeline.dispatch(
                ctx,
                cmd,
                &bindings,
                &push(count),
                [count.div_ceil(64), 1, 1],
            )?;
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        })
        .and_then(|_| out.read::<[f32; 4]>());
    out.destroy(ctx);
    qbuf.destroy(ctx);
    let mut read = read?;
    read.truncate(queries.len() * vec4s_per_query);
    Ok(read)
}

/// The kinds of slots 0–6, which every shading pass shares
/// (`shaders/include/shading.glsl`): the G-buffer, the output radiance, the material
/// table and the tile buffer. Passes append their own slots from 7 on.
pub(crate) const SHADING_BINDINGS: [BindingKind; 7] = [
    BindingKind::StorageImage,  // G-buffer position
    BindingKind::StorageImage,  // normal
    BindingKind::StorageImage,  // tangent
    BindingKind::StorageImage,  // material id
    BindingKind::StorageImage,  // output radiance, RGBA32F
    BindingKind::StorageBuffer, // materials
    BindingKind::StorageBuffer, // tile buffer (src/pass/tiles.rs)
];

/// A shading pass's layout: [`SHADING_BINDINGS`], then `extra` from slot 7 on
/// (`M` = 7 + `extra.len()`, checked at compile time).
pub(crate) const fn shading_layout<const M: usize>(extra: &[BindingKind]) -> [BindingKind; M] {
    let n = SHADING_BINDINGS.len();
    assert!(
        M == n + extra.len(),
        "layout size must be 7 + the extra slots"
    );
    let mut out = [BindingKind::StorageImage; M];
    let mut i = 0;
    while i < n {
        out[i] = SHADING_BINDINGS[i];
        i += 1;
    }
    while i < M {
        out[i] = extra[i - n];
        i += 1;
    }
    out
}

/// Slot of the first per-pixel material image ([`crate::gpu::PIXEL_BASE_BINDING`]);
/// the mra image follows it.
const PIXEL_SLOT: usize = crate::gpu::PIXEL_BASE_BINDING as usize;
const _: () = assert!(crate::gpu::PIXEL_MRA_BINDING as usize == PIXEL_SLOT + 1);

/// A shading pass's layout `layout` (slots 0 to N − 1, N ≤ 12), then storage-buffer
/// placeholders up to slot 11 (bound to the factor table, never read), then the
/// per-pixel material images at 12–13 ([`crate::gpu::PIXEL_BASE_BINDING`]), which
/// every shading pass declares (`shaders/include/shading.glsl`): naga keeps them in
/// the SPIR-V of the variant that does not read them, behind a constant-false branch.
pub(crate) const fn with_pixel_slots<const N: usize>(
    layout: [BindingKind; N],
) -> [BindingKind; PIXEL_SLOT + 2] {
    assert!(N <= PIXEL_SLOT, "a pass's own slots must end before 12");
    let mut out = [BindingKind::StorageBuffer; PIXEL_SLOT + 2];
    let mut i = 0;
    while i < N {
        out[i] = layout[i];
        i += 1;
    }
    out[PIXEL_SLOT] = BindingKind::StorageImage;
    out[PIXEL_SLOT + 1] = BindingKind::StorageImage;
    out
}

/// Appends to a pass's `bindings` (slots 0 to N − 1) the placeholders and the two
/// per-pixel images of [`with_pixel_slots`]: the G-buffer's own, or the tables' 1×1
/// stand-ins.
pub(crate) fn push_pixel_bindings<'a>(
    bindings: &mut Vec<Binding<'a>>,
    gbuffer: &'a crate::gbuffer::GBuffer,
    tables: &'a SceneTables,
) {
    while bindings.len() < PIXEL_SLOT {
        bindings.push(Binding::Buffer(&tables.factor));
    }
    bindings.extend(pixel_slots(gbuffer, tables));
}

/// The resources of slots 12–13: the G-buffer's per-pixel material images, or the
/// tables' 1×1 stand-ins.
pub(crate) fn pixel_slots<'a>(
    gbuffer: &'a crate::gbuffer::GBuffer,
    tables: &'a SceneTables,
) -> [Binding<'a>; 2] {
    let pixel = gbuffer
        .pixel_material()
        .unwrap_or(&tables.pixel_placeholder);
    [Binding::Image(&pixel.base), Binding::Image(&pixel.mra)]
}

/// The resources of slots 0–6 ([`SHADING_BINDINGS`]), as an array: binding them
/// allocates nothing.
pub(crate) fn shading_slots<'a>(
    gbuffer: &'a crate::gbuffer::GBuffer,
    tables: &'a SceneTables,
    tiles: &'a tiles::TileBins,
    output: &'a crate::vk::Image,
) -> [Binding<'a>; 7] {
    [
        Binding::Image(&gbuffer.position),
        Binding::Image(&gbuffer.normal),
        Binding::Image(&gbuffer.tangent),
        Binding::Image(&gbuffer.material),
        Binding::Image(output),
        Binding::Buffer(&tables.materials),
        Binding::Buffer(tiles.buffer()),
    ]
}

/// The resources of slots 0–6, for a pass that appends its own.
pub(crate) fn shading_bindings<'a>(
    gbuffer: &'a crate::gbuffer::GBuffer,
    tables: &'a SceneTables,
    tiles: &'a tiles::TileBins,
    output: &'a crate::vk::Image,
) -> Vec<Binding<'a>> {
    shading_slots(gbuffer, tables, tiles, output).to_vec()
}

/// Where a shading pass's dispatch runs, which also says its variant
/// ([`shading_variant`]).
#[derive(Clone, Copy)]
pub enum Coverage<'a> {
    /// The whole image, one invocation per pixel: the uber variant (`None`), or the
    /// variant specialized to one kind for a material table of that kind only.
    Image(Option<crate::brdf::BrdfKind>),
    /// The tiles of `kind`'s list, by indirect dispatch: the tiled variant
    /// specialized to `kind`, after [`tiles::TileBins::record`] ran.
    Tiles(&'a tiles::TileBins, crate::brdf::BrdfKind),
}

impl Coverage<'_> {
    /// The variant a dispatch over this coverage runs.
    pub fn variant(&self) -> Variant {
        match *self {
            Coverage::Image(brdf) => shading_variant(brdf, false),
            Coverage::Tiles(_, k) => shading_variant(Some(k), true),
        }
    }
}

/// Records a shading pass's dispatch over `coverage` right after a dispatch of
/// `previous` with the same bindings and push constants, reusing them
/// ([`ComputePipeline::dispatch_rebound`]).
pub(crate) fn dispatch_shading_rebound(
    pipeline: &ComputePipeline,
    previous: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    size: (u32, u32),
    coverage: Coverage<'_>,
) -> Result<()> {
    let counts = match coverage {
        Coverage::Image(_) => crate::vk::Counts::Groups(groups_2d(size.0, size.1)),
        Coverage::Tiles(tiles, kind) => {
            crate::vk::Counts::Indirect(tiles.buffer(), tiles::TileBins::command_offset(kind))
        }
    };
    pipeline.dispatch_rebound(ctx, cmd, previous, counts)
}

/// Records a shading pass's dispatch over `coverage`.
pub(crate) fn dispatch_shading(
    pipeline: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    bindings: &[Binding<'_>],
    push_constants: &[u8],
    size: (u32, u32),
    coverage: Coverage<'_>,
) -> Result<()> {
    match coverage {
        Coverage::Image(_) => pipeline.dispatch(
            ctx,
            cmd,
            bindings,
            push_constants,
            groups_2d(size.0, size.1),
        ),
        Coverage::Tiles(tiles, kind) => pipeline.dispatch_indirect(
            ctx,
            cmd,
            bindings,
            push_constants,
            tiles.buffer(),
            tiles::TileBins::command_offset(kind),
        ),
    }
}
