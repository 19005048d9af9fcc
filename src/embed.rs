//! burnish as one pass of someone else's Vulkan frame.
//!
//! # Frame flow
//!
//! A host renderer that already has its instance, device, queues, allocator, G-buffer
//! images and frame loop uses burnish like this:
//!
//! 1. At start-up it creates its device with [`vk::required_device_extensions`]
//!    enabled and wraps it with [`Context::from_external`] (optionally handing over
//!    its gpu-allocator `Arc<Mutex<Allocator>>`, which burnish then allocates from).
//! 2. It creates one [`ShadingPass`] for the frame extent, the materials, lights,
//!    camera, environment settings and the number of frames it keeps in flight. This
//!    compiles the pipelines the [`FramePlan`] needs and allocates the per-frame-slot
//!    tile bins, material and light tables and timestamp pools: a frame allocates
//!    nothing afterwards.
//! 3. Every frame it records its own passes, then
//!    [`ShadingPass::record`]`(ctx, cmd, frame, &targets, env)` into its own command
//!    buffer, then its own passes reading burnish's output, and submits with its own
//!    fence. `record` never submits and never waits.
//! 4. Between frames it may call [`ShadingPass::set_materials`],
//!    [`ShadingPass::set_lights`], [`ShadingPass::set_camera`] and
//!    [`ShadingPass::set_environment`]; [`ShadingPass::resize`] changes the extent.
//!    With the environment in an image of its own, the host calls
//!    [`ShadingPass::set_environment_image`] once and records frames with
//!    [`ShadingPass::record_with_environment_image`]; after rewriting the image it calls
//!    [`ShadingPass::environment_changed`], and the next frame first records the GPU
//!    rebuild of the mip chain and sampling table ([`crate::env::build`]).
//! 5. At shutdown, once the GPU is done, [`ShadingPass::destroy`], then drop the
//!    context, then destroy its own device and instance.
//!
//! # Ownership
//!
//! The caller owns the instance, device, queue, command buffers, fences, its
//! allocator, the G-buffer and output images and their views: burnish never frees
//! them. burnish owns what it creates: the context's command pool (used only by the
//! uploads of creation time), pipeline cache and (if none was given) allocator, and the
//! pass's pipelines, buffers and query pools, all released by
//! [`ShadingPass::destroy`] and dropping the [`Context`].
//!
//! # Layouts and synchronization
//!
//! Each image of [`FrameTargets`] declares the layout it is in when the recorded work
//! starts ([`TargetImage::layout`]) and the one it must be left in
//! ([`TargetImage::final_layout`]). `record` checks every format, extent and usage
//! flag before recording anything ([`Error::InvalidArgument`] naming the image) and
//! then records:
//! - one barrier moving all five images (seven with the optional per-pixel material
//!   images, [`FrameTargets::pixel_material`]) to `GENERAL`, from `ALL_COMMANDS` /
//!   `MEMORY_WRITE` (whatever the caller did before, e.g. the G-buffer writes, is
//!   complete and visible) to the compute and transfer stages. The inputs may arrive
//!   in any defined layout (`GENERAL`, `SHADER_READ_ONLY_OPTIMAL`, ...); the output
//!   may be `UNDEFINED`, since every pixel is overwritten;
//! - the frame's passes, as the [`FramePlan`] lists them;
//! - one barrier moving them all to their final layouts, making burnish's writes
//!   visible to `ALL_COMMANDS` / `MEMORY_READ | MEMORY_WRITE`.
//!
//! The caller needs no barrier of its own around burnish's pass.
//!
//! # Frames in flight
//!
//! The pass has [`PassDesc::frames_in_flight`] slots (1 to [`MAX_FRAMES_IN_FLIGHT`]).
//! Frame `f` uses slot `f % frames_in_flight`: its own tile bins, material and light
//! tables and timestamp pool; the camera travels in push constants, recorded into the
//! command buffer. State set between frames reaches a slot's tables when a frame is
//! next recorded into that slot, so frame `f + 1` never touches what frame `f` is still
//! reading. The one rule for the caller: before recording frame `f`, the submission of
//! frame `f - frames_in_flight` must have completed (its fence waited on), the usual
//! frames-in-flight loop. [`ShadingPass::resize`], [`ShadingPass::destroy`] and
//! changing the environment strategy for the first time need every frame completed.
//!
//! # Minimal listing
//!
//! ```no_run
//! # fn demo(ext: burnish::vk::ExternalDevice, scene: &burnish::scene::Scene,
//! #         cmd: ash::vk::CommandBuffer, targets: &burnish::embed::FrameTargets)
//! #         -> burnish::Result<()> {
//! use burnish::embed::{PassDesc, ShadingPass};
//! let ctx = burnish::vk::Context::from_external(ext)?;
//! let mut pass = ShadingPass::new(&ctx, &PassDesc::new(scene))?;
//! for frame in 0..100u64 {
//!     // ... wait on the fence of frame - 2, begin `cmd`, record the G-buffer ...
//!     pass.record(&ctx, cmd, frame, targets, None)?;
//!     // ... record the passes reading the output, end `cmd`, submit with the fence ...
//! }
//! // ... wait for the device to finish ...
//! pass.destroy(&ctx);
//! # Ok(()) }
//! ```
//!
//! `examples/embed.rs` is a complete host program (its own instance, device, G-buffer
//! pass, tone map, two frames in flight).
//!
//! # The executor
//!
//! `record_plan` walks a [`FramePlan`]'s passes and dispatches in order and looks
//! each pipeline up by the dispatch's (shader, variant); it is the one code path that
//! records shading. The standalone [`Renderer`](crate::render::Renderer) is a thin
//! wrapper over a [`ShadingPass`] of its own: it sets the pass up for each frame's
//! scene, records it into its own command buffer over its own images (as targets in
//! `GENERAL`, the analytic G-buffer pass first), submits and reads back, so both
//! produce the same image.

use crate::brdf::Material;
use crate::env::build::{EnvBuilder, EnvImage};
use crate::env::GpuEnvironment;
use crate::gbuffer::analytic::{self, AnalyticGeometry};
use crate::gbuffer::GBuffer;
use crate::gpu::{GpuLight, GpuMaterial, GpuView, ToGpu, MIN_TABLE_ENTRIES};
use crate::pass::direct;
use crate::pass::environment::{EnvSettings, EnvironmentPass, Strategy};
use crate::pass::tiles::{self, TileBins};
use crate::pass::{Coverage, SceneTables};
use crate::plan::{Dispatch, FramePlan, PassKind, PlanMode, PlannedPass, VariantCache};
use crate::scene::{Camera, Light, Scene};
use crate::shader::Variant;
pub use crate::vk::TargetImage;
use crate::vk::{self, raw, Context, GpuTimer, Image};
use crate::{Error, Result};

/// Most frames a [`ShadingPass`] may have in flight.
pub const MAX_FRAMES_IN_FLIGHT: u32 = 8;

/// Formats of the G-buffer inputs: position, normal, tangent, material id (see
/// [`crate::gbuffer`]).
pub const GBUFFER_FORMATS: [raw::Format; 4] = [
    raw::Format::R32G32B32A32_SFLOAT,
    raw::Format::R32G32B32A32_SFLOAT,
    raw::Format::R32G32B32A32_SFLOAT,
    raw::Format::R32_UINT,
];

/// Format of the output: linear radiance, alpha 0 on background.
pub const OUTPUT_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;

/// Usage every G-buffer input needs: burnish reads it as a storage image.
pub const INPUT_USAGE: raw::ImageUsageFlags = raw::ImageUsageFlags::STORAGE;

/// Usage the output needs: a storage image, and a transfer destination (the tile
/// binning clears the background with a transfer clear).
pub const OUTPUT_USAGE: raw::ImageUsageFlags = raw::ImageUsageFlags::from_raw(
    raw::ImageUsageFlags::STORAGE.as_raw() | raw::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

/// The images one frame reads and writes.
#[derive(Clone, Copy, Debug)]
pub struct FrameTargets {
    /// World position (`R32G32B32A32_SFLOAT`).
    pub position: TargetImage,
    /// Shading normal (`R32G32B32A32_SFLOAT`).
    pub normal: TargetImage,
    /// Tangent and handedness (`R32G32B32A32_SFLOAT`).
    pub tangent: TargetImage,
    /// Material id (`R32_UINT`).
    pub material: TargetImage,
    /// The shaded radiance (`R32G32B32A32_SFLOAT`), every pixel written.
    pub output: TargetImage,
    /// The G-buffer's optional per-pixel material images (base, mra), both
    /// [`PIXEL_MATERIAL_FORMAT`] = `R16G16B16A16_SFLOAT` with [`INPUT_USAGE`], of the
    /// frame's extent, laid out as [`crate::gbuffer`]'s table says: base = linear
    /// base colour rgb, a = occlusion (1 + strength·(R − 1)); mra = metallic,
    /// roughness (glTF's, before squaring), anisotropy strength, a = 1 where the
    /// pixel's material is glTF metallic-roughness (its `ggx_aniso` entry's parameters
    /// are then replaced per pixel), 0 where the material table applies. `None`: the
    /// material table alone (1×1 placeholders are bound). The first frame recorded with
    /// (or without) them after the other kind replans and compiles the variants, like
    /// a first environment strategy.
    pub pixel_material: Option<(TargetImage, TargetImage)>,
}

const TARGET_NAMES: [&str; 5] = [
    "caller.position",
    "caller.normal",
    "caller.tangent",
    "caller.material",
    "caller.output",
];

const PIXEL_TARGET_NAMES: [&str; 2] = ["caller.pixel_base", "caller.pixel_mra"];

/// Format of both per-pixel material images ([`FrameTargets::pixel_material`]).
pub const PIXEL_MATERIAL_FORMAT: raw::Format = crate::gbuffer::PIXEL_MATERIAL_FORMAT;

impl FrameTargets {
    fn all(&self) -> [&TargetImage; 5] {
        [
            &self.position,
            &self.normal,
            &self.tangent,
            &self.material,
            &self.output,
        ]
    }

    /// The per-pixel material images, if given.
    fn pixel(&self) -> impl Iterator<Item = &TargetImage> {
        self.pixel_material.iter().flat_map(|(b, m)| [b, m])
    }

    /// burnish's own G-buffer ([`GBuffer::new`]) and output image ([`Image::new_2d`])
    /// as the targets ([`TargetImage::of_image`]).
    /// The G-buffer's per-pixel material images, if it has them, are the
    /// [`FrameTargets::pixel_material`].
    pub fn of_images(gbuffer: &GBuffer, output: &Image) -> FrameTargets {
        FrameTargets {
            position: TargetImage::of_image(&gbuffer.position),
            normal: TargetImage::of_image(&gbuffer.normal),
            tangent: TargetImage::of_image(&gbuffer.tangent),
            material: TargetImage::of_image(&gbuffer.material),
            output: TargetImage::of_image(output),
            pixel_material: gbuffer.pixel_material().map(|p| {
                (
                    TargetImage::of_image(&p.base),
                    TargetImage::of_image(&p.mra),
                )
            }),
        }
    }

    /// Checks formats, extents, usage flags and layouts; names the first bad image.
    pub fn check(&self, width: u32, height: u32) -> Result<()> {
        let named = self
            .all()
            .into_iter()
            .zip(TARGET_NAMES)
            .chain(self.pixel().zip(PIXEL_TARGET_NAMES));
        for (i, (t, name)) in named.enumerate() {
            let output = i == 4;
            let (format, usage) = match i {
                4 => (OUTPUT_FORMAT, OUTPUT_USAGE),
                0..=3 => (GBUFFER_FORMATS[i], INPUT_USAGE),
                _ => (PIXEL_MATERIAL_FORMAT, INPUT_USAGE),
            };
            let bad = |what: String| Err(Error::InvalidArgument(format!("{name}: {what}")));
            if t.format != format {
                return bad(format!("format {:?}, burnish needs {format:?}", t.format));
            }
            if (t.extent.width, t.extent.height) != (width, height) {
                return bad(format!(
                    "extent {}x{}, the pass is {width}x{height}",
                    t.extent.width, t.extent.height
                ));
            }
            if !t.usage.contains(usage) {
                return bad(format!("usage {:?} lacks {:?}", t.usage, usage & !t.usage));
            }
            if t.image == raw::Image::null() || t.view == raw::ImageView::null() {
                return bad("null image or view".into());
            }
            let undefined = [
                raw::ImageLayout::UNDEFINED,
                raw::ImageLayout::PREINITIALIZED,
            ];
            if !output && undefined.contains(&t.layout) {
                return bad(format!(
                    "arrives in {:?}, but its contents are read (only the output may be UNDEFINED)",
                    t.layout
                ));
            }
            if undefined.contains(&t.final_layout) {
                return bad(format!(
                    "cannot be left in {:?}: give the layout the next pass reads it in",
                    t.final_layout
                ));
            }
        }
        Ok(())
    }
}

/// Environment lighting for a frame: an uploaded map and how to integrate it.
#[derive(Clone, Copy)]
pub struct Environment<'a> {
    /// The uploaded environment.
    pub map: &'a GpuEnvironment,
    /// Strategy and sample count.
    pub settings: EnvSettings,
}

/// GPU time of the stages of a frame, in nanoseconds (0 for a stage the plan lacks).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Tile classification and list building.
    pub binning: f64,
    /// The environment pass.
    pub environment: f64,
    /// The direct pass.
    pub direct: f64,
}

impl StageTimes {
    /// The three stages together.
    pub fn total(&self) -> f64 {
        self.binning + self.environment + self.direct
    }
}

/// The pipelines a plan is executed with.
pub(crate) struct Pipelines<'a> {
    /// G-buffer generator, binning and direct variants.
    pub cache: &'a VariantCache,
    /// The environment pass of the plan's strategy, if the plan has one.
    pub environment: Option<&'a EnvironmentPass>,
}

/// What a frame reads and writes.
pub(crate) struct FrameInputs<'a> {
    pub gbuffer: &'a GBuffer,
    pub tables: &'a SceneTables,
    pub tiles: &'a TileBins,
    pub view: &'a GpuView,
    pub output: &'a Image,
    pub env: Option<Environment<'a>>,
    /// Geometry for the analytic G-buffer pass; `None` skips it (a given G-buffer).
    pub geometry: Option<&'a AnalyticGeometry>,
}

/// Compiles the pipelines of `plan` that are not compiled yet; `uber` is the variant
/// of the direct pass's dispatches specialized to no BRDF.
pub(crate) fn prepare_plan(ctx: &Context, plan: &FramePlan, pipes: &Pipelines) -> Result<()> {
    for p in &plan.passes {
        match p.kind {
            PassKind::AnalyticGBuffer => {}
            PassKind::TileBinning => {
                pipes.cache.ensure(
                    ctx,
                    tiles::CLASSIFY_SHADER,
                    &Variant::default(),
                    &tiles::CLASSIFY_BINDINGS,
                    tiles::CLASSIFY_PUSH_SIZE,
                )?;
                pipes.cache.ensure(
                    ctx,
                    tiles::COMPACT_SHADER,
                    &Variant::default(),
                    &tiles::COMPACT_BINDINGS,
                    tiles::COMPACT_PUSH_SIZE,
                )?;
            }
            PassKind::Direct => {
                for d in &p.dispatches {
                    pipes.cache.ensure(
                        ctx,
                        d.shader,
                        &d.variant,
                        &direct::BINDINGS,
                        direct::PUSH_SIZE,
                    )?;
                }
            }
            PassKind::Environment(_) => {
                let pass = pipes.environment.ok_or_else(|| {
                    Error::InvalidArgument(
                        "the plan has an environment pass but there is no environment pipeline"
                            .into(),
                    )
                })?;
                for d in &p.dispatches {
                    pass.prepare_with(ctx, d.brdf, d.tiled, plan.pixel_material)?;
                }
            }
        }
    }
    Ok(())
}

fn cached<'a>(
    pipes: &'a Pipelines,
    shader: &str,
    variant: &Variant,
) -> Result<std::cell::Ref<'a, vk::ComputePipeline>> {
    pipes
        .cache
        .get(shader, variant)
        .ok_or_else(|| Error::InvalidArgument(format!("{shader} variant {variant:?} not prepared")))
}

/// Where dispatch `d` of a shading pass runs: over its BRDF's tiles, or the image.
pub(crate) fn coverage<'a>(d: &Dispatch, tiles: &'a TileBins) -> Coverage<'a> {
    match d.brdf {
        Some(k) if d.tiled => Coverage::Tiles(tiles, k),
        brdf => Coverage::Image(brdf),
    }
}

/// The stage a pass's timing belongs to: timestamp `stage` is written after it
/// (0: after the G-buffer, 1 binning, 2 environment, 3 direct).
fn stage(kind: &PassKind) -> u32 {
    match kind {
        PassKind::AnalyticGBuffer => 0,
        PassKind::TileBinning => 1,
        PassKind::Environment(_) => 2,
        PassKind::Direct => 3,
    }
}

/// Records every pass of `plan`, in order, into `cmd`. With a `timer` (4 queries,
/// reset by the caller), timestamp `s` is written after stage `s` (0: G-buffer,
/// 1: binning, 2: environment, 3: direct), also for stages the plan lacks, so
/// consecutive differences are the stage times. Allocates nothing.
pub(crate) fn record_plan(
    ctx: &Context,
    cmd: raw::CommandBuffer,
    plan: &FramePlan,
    pipes: &Pipelines,
    inputs: &FrameInputs,
    timer: Option<&GpuTimer>,
) -> Result<()> {
    let mut written = 0u32;
    let mut stamp_before = |s: u32| -> Result<()> {
        if let Some(t) = timer {
            while written < s {
                t.write(ctx, cmd, written)?;
                written += 1;
            }
        }
        Ok(())
    };
    for p in &plan.passes {
        stamp_before(stage(&p.kind))?;
        record_pass(ctx, cmd, p, pipes, inputs, None)?;
    }
    stamp_before(4)
}

/// Records pass `p` of a plan; `batch` = (first sample, total) for the reference's
/// environment batches (`None`: the settings' samples from 0).
pub(crate) fn record_pass(
    ctx: &Context,
    cmd: raw::CommandBuffer,
    p: &PlannedPass,
    pipes: &Pipelines,
    inputs: &FrameInputs,
    batch: Option<(u32, u32)>,
) -> Result<()> {
    let FrameInputs {
        gbuffer,
        tables,
        tiles,
        view,
        output,
        ..
    } = *inputs;
    match p.kind {
        PassKind::AnalyticGBuffer => {
            if let Some(geometry) = inputs.geometry {
                let pipeline = cached(pipes, analytic::SHADER, &Variant::default())?;
                analytic::record_with(&pipeline, ctx, cmd, geometry, gbuffer)?;
                ctx.compute_barrier(cmd);
            }
        }
        PassKind::TileBinning => {
            let classify = cached(pipes, tiles::CLASSIFY_SHADER, &Variant::default())?;
            let compact = cached(pipes, tiles::COMPACT_SHADER, &Variant::default())?;
            tiles.record(ctx, cmd, &classify, &compact, gbuffer, tables, view, output)?;
        }
        PassKind::Environment(_) => {
            let env = inputs.env.as_ref().ok_or_else(|| {
                Error::InvalidArgument(
                    "the plan has an environment pass but no map was given".into(),
                )
            })?;
            let pass = pipes
                .environment
                .ok_or_else(|| Error::InvalidArgument("there is no environment pipeline".into()))?;
            for d in &p.dispatches {
                pass.record_batch(
                    ctx,
                    cmd,
                    gbuffer,
                    tables,
                    tiles,
                    view.material_count,
                    view.eye,
                    env.map,
                    &env.settings,
                    batch.unwrap_or((0, env.settings.samples)),
                    output,
                    coverage(d, tiles),
                )?;
            }
            ctx.compute_barrier(cmd);
        }
        PassKind::Direct => {
            // Every dispatch of the pass binds the same resources and view: the first
            // pushes them, the rest reuse them (a compatible layout keeps them bound).
            let mut previous: Option<std::cell::Ref<vk::ComputePipeline>> = None;
            for d in &p.dispatches {
                let pipeline = cached(pipes, d.shader, &d.variant)?;
                match &previous {
                    Some(prev) if pipeline.layout_compatible(prev) => {
                        crate::pass::dispatch_shading_rebound(
                            &pipeline,
                            prev,
                            ctx,
                            cmd,
                            (gbuffer.width(), gbuffer.height()),
                            coverage(d, tiles),
                        )?
                    }
                    _ => direct::record_with(
                        &pipeline,
                        ctx,
                        cmd,
                        gbuffer,
                        tables,
                        tiles,
                        view,
                        output,
                        coverage(d, tiles),
                    )?,
                }
                previous = Some(pipeline);
            }
        }
    }
    Ok(())
}

/// The plan of a frame of `scene` lit by an environment with `env` if given:
/// [`FramePlan::with_mode`], with the direct pass's uber dispatches built as `uber`
/// (the default variant unless a renderer's direct source says otherwise), so the
/// executor looks every pipeline up by the plan alone; with `pixel_material` when the
/// frame's G-buffer has the per-pixel material images.
pub(crate) fn plan_frame(
    scene: &Scene,
    env: Option<&EnvSettings>,
    mode: PlanMode,
    uber: &Variant,
    pixel_material: bool,
) -> FramePlan {
    let mut plan = FramePlan::with_mode(scene, env, mode);
    if *uber != Variant::default() {
        // An uber variant that sets BASELINE_KERNELS keeps it for every variant of the
        // pass, as the environment pass does (`lights_baseline`, docs/roofline.md).
        let baseline = uber
            .constants()
            .any(|(id, v)| id == crate::shader::BASELINE_CONSTANT_ID && v != 0);
        for p in plan
            .passes
            .iter_mut()
            .filter(|p| p.kind == PassKind::Direct)
        {
            for d in p.dispatches.iter_mut() {
                if d.brdf.is_none() {
                    d.variant = uber.clone();
                } else if baseline {
                    d.variant = d
                        .variant
                        .clone()
                        .with(crate::shader::BASELINE_CONSTANT_ID, 1);
                }
            }
        }
    }
    plan.with_pixel_material(pixel_material)
}

/// How a [`ShadingPass`] starts out.
#[derive(Clone, Debug)]
pub struct PassDesc<'a> {
    /// Extent (`width`, `height`), materials, lights and camera; the primitives are
    /// ignored (the caller renders the G-buffer).
    pub scene: &'a Scene,
    /// Environment strategy and samples, if frames are lit by an environment (the map
    /// is given to each [`ShadingPass::record`]).
    pub environment: Option<EnvSettings>,
    /// How the shading passes are built.
    pub mode: PlanMode,
    /// Frames the caller keeps in flight (1 ..= [`MAX_FRAMES_IN_FLIGHT`]).
    pub frames_in_flight: u32,
    /// Whether each frame writes GPU timestamps ([`ShadingPass::stage_times`]).
    pub timestamps: bool,
}

impl<'a> PassDesc<'a> {
    /// `scene`, no environment, planned shading, two frames in flight, no timestamps.
    pub fn new(scene: &'a Scene) -> PassDesc<'a> {
        PassDesc {
            scene,
            environment: None,
            mode: PlanMode::Planned,
            frames_in_flight: 2,
            timestamps: false,
        }
    }
}

/// The resources of one frame slot.
pub(crate) struct Slot {
    pub(crate) tables: SceneTables,
    material_capacity: usize,
    light_capacity: usize,
    pub(crate) tiles: TileBins,
    timer: Option<GpuTimer>,
    /// The [`ShadingPass::version`] its tables hold.
    version: u64,
}

impl Slot {
    pub(crate) fn new(ctx: &Context, scene: &Scene, timestamps: bool) -> Result<Slot> {
        let tables = SceneTables::new(ctx, &scene.materials, &scene.lights)?;
        let tiles = match TileBins::new(ctx, scene.width, scene.height) {
            Ok(t) => t,
            Err(e) => {
                tables.destroy(ctx);
                return Err(e);
            }
        };
        let timer = if timestamps {
            match GpuTimer::new(ctx, 4, "pass.timer") {
                Ok(t) => Some(t),
                Err(e) => {
                    tiles.destroy(ctx);
                    tables.destroy(ctx);
                    return Err(e);
                }
            }
        } else {
            None
        };
        Ok(Slot {
            tables,
            material_capacity: scene.materials.len().max(MIN_TABLE_ENTRIES as usize),
            light_capacity: scene.lights.len().max(MIN_TABLE_ENTRIES as usize),
            tiles,
            timer,
            version: 0,
        })
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        if let Some(t) = self.timer {
            t.destroy(ctx);
        }
        self.tiles.destroy(ctx);
        self.tables.destroy(ctx);
    }
}

/// burnish's shading as a pass of the caller's frame: created once, recorded into
/// the caller's command buffer every frame (see the [module docs](self)).
pub struct ShadingPass {
    cache: VariantCache,
    /// One per strategy used so far (kept: a frame in flight may still use one).
    environments: Vec<EnvironmentPass>,
    /// Extent, materials, lights and camera (no primitives).
    scene: Scene,
    environment: Option<EnvSettings>,
    mode: PlanMode,
    /// The variant of the direct pass's uber dispatch ([`plan_frame`]).
    uber_variant: Variant,
    /// Frames come with the per-pixel material images ([`FrameTargets::pixel_material`]).
    pixel_material: bool,
    plan: FramePlan,
    gpu_materials: Vec<GpuMaterial>,
    gpu_lights: Vec<GpuLight>,
    /// Bumped by every change of materials or lights.
    version: u64,
    slots: Vec<Slot>,
    /// The environment built from a caller's image, once set up
    /// ([`ShadingPass::set_environment_image`]).
    caller_env: Option<EnvBuilder>,
}

impl ShadingPass {
    /// Creates the pass: compiles the pipelines its plan needs and allocates the
    /// per-slot tables, tile bins and timers.
    pub fn new(ctx: &Context, desc: &PassDesc) -> Result<ShadingPass> {
        let n = desc.frames_in_flight;
        if n == 0 || n > MAX_FRAMES_IN_FLIGHT {
            return Err(Error::InvalidArgument(format!(
                "{n} frames in flight: burnish supports 1 to {MAX_FRAMES_IN_FLIGHT}"
            )));
        }
        let scene = Scene {
            primitives: Vec::new(),
            ..desc.scene.clone()
        };
        scene.validate()?;
        let mut pass = ShadingPass {
            cache: VariantCache::new(),
            environments: Vec::new(),
            plan: FramePlan::with_mode(&scene, None, desc.mode),
            gpu_materials: gpu_table(&scene.materials, Material::to_gpu),
            gpu_lights: gpu_table(&scene.lights, Light::to_gpu),
            scene,
            environment: None,
            mode: desc.mode,
            uber_variant: Variant::default(),
            pixel_material: false,
            version: 1,
            slots: Vec::new(),
            caller_env: None,
        };
        let built = (|| {
            for _ in 0..n {
                let slot = Slot::new(ctx, &pass.scene, desc.timestamps)?;
                pass.slots.push(slot);
            }
            pass.set_environment(ctx, desc.environment)
        })();
        match built {
            Ok(()) => Ok(pass),
            Err(e) => {
                pass.destroy(ctx);
                Err(e)
            }
        }
    }

    /// The plan frames are recorded by.
    pub fn plan(&self) -> &FramePlan {
        &self.plan
    }

    /// The extent.
    pub fn extent(&self) -> (u32, u32) {
        (self.scene.width, self.scene.height)
    }

    /// Frame slots (frames that may be in flight).
    pub fn frames_in_flight(&self) -> u32 {
        self.slots.len() as u32
    }

    /// Pipelines compiled so far.
    pub fn compilations(&self) -> usize {
        self.cache.compilations()
            + self
                .environments
                .iter()
                .map(EnvironmentPass::compilations)
                .sum::<usize>()
    }

    fn replan(&mut self, ctx: &Context) -> Result<()> {
        let plan = plan_frame(
            &self.scene,
            self.environment.as_ref(),
            self.mode,
            &self.uber_variant,
            self.pixel_material,
        );
        prepare_plan(ctx, &plan, &self.pipelines())?;
        self.plan = plan;
        Ok(())
    }

    /// A pass with no frame slots and no pipelines yet, for the standalone
    /// [`Renderer`](crate::render::Renderer): it records frames through
    /// [`ShadingPass::record_slot`] with slots of its own, after
    /// [`ShadingPass::configure`].
    pub(crate) fn standalone(mode: PlanMode) -> Result<ShadingPass> {
        let mut scene = Scene::builtin("default", None)?;
        scene.primitives.clear();
        scene.materials.clear();
        scene.lights.clear();
        Ok(ShadingPass {
            cache: VariantCache::new(),
            environments: Vec::new(),
            plan: FramePlan::with_mode(&scene, None, mode),
            gpu_materials: gpu_table(&scene.materials, Material::to_gpu),
            gpu_lights: gpu_table(&scene.lights, Light::to_gpu),
            scene,
            environment: None,
            mode,
            uber_variant: Variant::default(),
            pixel_material: false,
            version: 1,
            slots: Vec::new(),
            caller_env: None,
        })
    }

    /// The pipeline cache of the G-buffer generator, binning and direct passes.
    pub(crate) fn cache(&self) -> &VariantCache {
        &self.cache
    }

    /// Sets how the direct pass is built, its uber variant and whether frames have the
    /// per-pixel material images (takes effect at the next [`ShadingPass::configure`]).
    pub(crate) fn set_build(&mut self, mode: PlanMode, uber: Variant, pixel_material: bool) {
        self.mode = mode;
        self.uber_variant = uber;
        self.pixel_material = pixel_material;
    }

    /// Replans for frames with (`on`) or without the per-pixel material images when
    /// that changes (compiling the variants on first use).
    fn use_pixel_material(&mut self, ctx: &Context, on: bool) -> Result<()> {
        if self.pixel_material == on {
            return Ok(());
        }
        self.pixel_material = on;
        if let Err(e) = self.replan(ctx) {
            self.pixel_material = !on;
            return Err(e);
        }
        Ok(())
    }

    /// The environment passes created so far.
    pub(crate) fn environment_passes(&self) -> &[EnvironmentPass] {
        &self.environments
    }

    /// Adds an environment pass built elsewhere (e.g. from given SPIR-V); the pass
    /// destroys it.
    pub(crate) fn add_environment_pass(&mut self, pass: EnvironmentPass) {
        self.environments.push(pass);
    }

    /// Sets everything a frame depends on at once: `scene`'s extent, materials,
    /// lights and camera, and `env` (any strategy with a pipeline, the reference's
    /// too), then plans the frame (planned from the whole `scene`, primitives
    /// included) and compiles what the plan needs. Slots are untouched: the caller
    /// of [`ShadingPass::record_slot`] brings its own.
    pub(crate) fn configure(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        env: Option<EnvSettings>,
    ) -> Result<()> {
        let plan = plan_frame(
            scene,
            env.as_ref(),
            self.mode,
            &self.uber_variant,
            self.pixel_material,
        );
        self.environment = env;
        prepare_plan(ctx, &plan, &self.pipelines())?;
        self.plan = plan;
        self.scene.camera = scene.camera;
        self.scene.width = scene.width;
        self.scene.height = scene.height;
        self.scene.materials.clone_from(&scene.materials);
        self.scene.lights.clone_from(&scene.lights);
        self.gpu_materials = gpu_table(&scene.materials, Material::to_gpu);
        self.gpu_lights = gpu_table(&scene.lights, Light::to_gpu);
        self.version += 1;
        Ok(())
    }

    pub(crate) fn pipelines(&self) -> Pipelines<'_> {
        let strategy = self.environment.map(|e| e.strategy);
        Pipelines {
            cache: &self.cache,
            environment: self
                .environments
                .iter()
                .find(|p| Some(p.strategy()) == strategy),
        }
    }

    /// Replaces the material table (from the next recorded frame on; frames in
    /// flight keep theirs). Compiles the variants a new BRDF kind needs.
    pub fn set_materials(&mut self, ctx: &Context, materials: &[Material]) -> Result<()> {
        let old = std::mem::replace(&mut self.scene.materials, materials.to_vec());
        if let Err(e) = self.replan(ctx) {
            self.scene.materials = old;
            return Err(e);
        }
        self.gpu_materials = gpu_table(materials, Material::to_gpu);
        self.version += 1;
        Ok(())
    }

    /// Replaces the lights (from the next recorded frame on).
    pub fn set_lights(&mut self, ctx: &Context, lights: &[Light]) -> Result<()> {
        let old = std::mem::replace(&mut self.scene.lights, lights.to_vec());
        if let Err(e) = self.replan(ctx) {
            self.scene.lights = old;
            return Err(e);
        }
        self.gpu_lights = gpu_table(lights, Light::to_gpu);
        self.version += 1;
        Ok(())
    }

    /// Moves the camera (from the next recorded frame on: it travels in push constants).
    pub fn set_camera(&mut self, camera: Camera) {
        self.scene.camera = camera;
    }

    /// Sets the environment strategy and samples (`None`: no environment). The first
    /// use of a strategy creates its pipelines.
    pub fn set_environment(&mut self, ctx: &Context, env: Option<EnvSettings>) -> Result<()> {
        if let Some(s) = &env {
            s.validate()?;
            if s.strategy == Strategy::Reference {
                return Err(Error::InvalidArgument(
                    "the reference strategy renders in batches through Renderer::render_reference"
                        .into(),
                ));
            }
            if !self.environments.iter().any(|p| p.strategy() == s.strategy) {
                self.environments
                    .push(EnvironmentPass::new(ctx, s.strategy)?);
            }
        }
        let old = std::mem::replace(&mut self.environment, env);
        if let Err(e) = self.replan(ctx) {
            self.environment = old;
            return Err(e);
        }
        Ok(())
    }

    /// Changes the extent. Every recorded frame must have completed.
    pub fn resize(&mut self, ctx: &Context, width: u32, height: u32) -> Result<()> {
        let probe = Scene {
            width,
            height,
            ..self.scene.clone()
        };
        probe.validate()?;
        for slot in &mut self.slots {
            let tiles = TileBins::new(ctx, width, height)?;
            std::mem::replace(&mut slot.tiles, tiles).destroy(ctx);
        }
        self.scene.width = width;
        self.scene.height = height;
        Ok(())
    }

    /// Records frame `frame` into `cmd` (recording, outside a render pass, on a queue
    /// of the context's queue family): barriers from the targets' layouts, the plan's
    /// passes, barriers to their final layouts. Never submits or waits; allocates
    /// nothing (unless materials or lights grew past a slot's tables since that slot
    /// was last used). The submission of frame `frame - frames_in_flight` must have
    /// completed. `env` is the environment map, needed when an environment is set.
    ///
    /// Fails with [`Error::InvalidArgument`] before recording anything when a target's
    /// format, extent, usage or layout is wrong, or an environment is set without a map.
    pub fn record(
        &mut self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        frame: u64,
        targets: &FrameTargets,
        env: Option<&GpuEnvironment>,
    ) -> Result<()> {
        let (w, h) = self.extent();
        targets.check(w, h)?;
        let env = match (self.environment, env) {
            (Some(settings), Some(map)) => Some(Environment { map, settings }),
            (Some(_), None) => {
                return Err(Error::InvalidArgument(
                    "an environment is set but no map was given to record".into(),
                ))
            }
            (None, _) => None,
        };
        if self.slots.is_empty() {
            return Err(Error::InvalidArgument(
                "this pass has no frame slots to record into".into(),
            ));
        }
        self.use_pixel_material(ctx, targets.pixel_material.is_some())?;
        let slot_index = (frame % self.slots.len() as u64) as usize;
        self.sync_slot(ctx, slot_index)?;
        let slot = &self.slots[slot_index];
        self.record_slot(ctx, cmd, slot, targets, env, None, slot.timer.as_ref())
    }

    /// Sets up (or, with `None`, drops) an environment built on the GPU from a caller's
    /// `width`×`height` equirectangular image ([`crate::env::build`]): allocates its map
    /// and table and creates the build's pipelines. Frames are then recorded with
    /// [`ShadingPass::record_with_environment_image`]; the first one builds. Every
    /// recorded frame must have completed when an earlier one is replaced.
    pub fn set_environment_image(
        &mut self,
        ctx: &Context,
        extent: Option<(u32, u32)>,
    ) -> Result<()> {
        let builder = extent
            .map(|(w, h)| EnvBuilder::new(ctx, w, h))
            .transpose()?;
        if let Some(old) = std::mem::replace(&mut self.caller_env, builder) {
            old.destroy(ctx);
        }
        Ok(())
    }

    /// Tells the pass the caller's environment image changed: the next
    /// [`ShadingPass::record_with_environment_image`] rebuilds the mip chain and the
    /// sampling table from it before shading (frames recorded before keep the old data
    /// until their reads complete: the rebuild waits for earlier compute work on the
    /// queue).
    pub fn environment_changed(&mut self) {
        if let Some(b) = &mut self.caller_env {
            b.mark_changed();
        }
    }

    /// Like [`ShadingPass::record`], lit by the environment built from the caller's
    /// `image` ([`ShadingPass::set_environment_image`]): first records the rebuild if
    /// the image changed (or was never built), then the frame. The strategies it serves
    /// are `grid`, `mc`, `fis`, `fis_aniso`, `fis_shared`, `mis` and `split` (as `fis`:
    /// the lights are found on the CPU); `prefiltered` is refused. Everything is
    /// checked before anything is recorded.
    pub fn record_with_environment_image(
        &mut self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        frame: u64,
        targets: &FrameTargets,
        image: &EnvImage,
    ) -> Result<()> {
        let (w, h) = self.extent();
        targets.check(w, h)?;
        let settings = self.environment.ok_or_else(|| {
            Error::InvalidArgument(
                "an environment image was given but no environment strategy is set".into(),
            )
        })?;
        if settings.strategy == Strategy::Prefiltered {
            return Err(Error::InvalidArgument(
                "the prefiltered strategy cannot use a caller's environment image (its \
                 irradiance is built on the CPU): use grid, mc, fis, fis_aniso, fis_shared, \
                 mis or split"
                    .into(),
            ));
        }
        let Some(builder) = &self.caller_env else {
            return Err(Error::InvalidArgument(
                "no environment image was set up (ShadingPass::set_environment_image)".into(),
            ));
        };
        let (ew, eh) = builder.size();
        image.check_environment(ew, eh)?;
        if self.slots.is_empty() {
            return Err(Error::InvalidArgument(
                "this pass has no frame slots to record into".into(),
            ));
        }
        self.use_pixel_material(ctx, targets.pixel_material.is_some())?;
        let slot_index = (frame % self.slots.len() as u64) as usize;
        self.sync_slot(ctx, slot_index)?;
        if let Some(b) = &mut self.caller_env {
            b.record(ctx, cmd, image)?;
        }
        let Some(builder) = &self.caller_env else {
            return Ok(());
        };
        let env = Environment {
            map: builder.environment(),
            settings,
        };
        let slot = &self.slots[slot_index];
        self.record_slot(
            ctx,
            cmd,
            slot,
            targets,
            Some(env),
            None,
            slot.timer.as_ref(),
        )
    }

    /// Records a frame into `cmd` with `slot`'s tables and tile bins (holding the
    /// pass's materials and lights) and `timer` (4 queries, reset here); `targets` were
    /// checked ([`FrameTargets::check`]) or made to match; with `geometry`, the analytic G-buffer pass first fills the G-buffer
    /// targets. The one recording path of [`ShadingPass::record`] and the standalone
    /// [`Renderer`](crate::render::Renderer).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record_slot(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        slot: &Slot,
        targets: &FrameTargets,
        env: Option<Environment>,
        geometry: Option<&AnalyticGeometry>,
        timer: Option<&GpuTimer>,
    ) -> Result<()> {
        let (w, h) = self.extent();
        let image = |t: &TargetImage, name: &'static str| {
            Image::borrowed(t.image, t.view, t.format, w, h, name)
        };
        let mut gbuffer = GBuffer::from_images(
            image(&targets.position, TARGET_NAMES[0]),
            image(&targets.normal, TARGET_NAMES[1]),
            image(&targets.tangent, TARGET_NAMES[2]),
            image(&targets.material, TARGET_NAMES[3]),
        )?;
        if targets.pixel_material.is_some() != self.plan.pixel_material {
            return Err(Error::InvalidArgument(format!(
                "the frame plan is for frames {} the per-pixel material images, the targets {} them",
                if self.plan.pixel_material { "with" } else { "without" },
                if targets.pixel_material.is_some() { "have" } else { "lack" },
            )));
        }
        if let Some((base, mra)) = &targets.pixel_material {
            gbuffer.set_pixel_material(Some(crate::gbuffer::PixelMaterial {
                base: image(base, PIXEL_TARGET_NAMES[0]),
                mra: image(mra, PIXEL_TARGET_NAMES[1]),
            }))?;
        }
        let output = image(&targets.output, TARGET_NAMES[4]);
        let mut view = self.scene.view();
        view.accumulate = env.is_some() as u32;

        transition(ctx, cmd, targets, Direction::In);
        if let Some(t) = timer {
            t.reset(ctx, cmd);
        }
        let inputs = FrameInputs {
            gbuffer: &gbuffer,
            tables: &slot.tables,
            tiles: &slot.tiles,
            view: &view,
            output: &output,
            env,
            geometry,
        };
        record_plan(ctx, cmd, &self.plan, &self.pipelines(), &inputs, timer)?;
        transition(ctx, cmd, targets, Direction::Out);
        Ok(())
    }

    /// Brings slot `i`'s tables up to the current materials and lights.
    fn sync_slot(&mut self, ctx: &Context, i: usize) -> Result<()> {
        let slot = &mut self.slots[i];
        if slot.version == self.version {
            return Ok(());
        }
        if self.gpu_materials.len() > slot.material_capacity
            || self.gpu_lights.len() > slot.light_capacity
        {
            // Grown past the slot's tables: reallocate them, once (the slot is free by
            // the frames-in-flight rule).
            slot.tables
                .replace(ctx, &self.scene.materials, &self.scene.lights)?;
            slot.material_capacity = self.gpu_materials.len();
            slot.light_capacity = self.gpu_lights.len();
        } else {
            slot.tables.materials.write(&self.gpu_materials)?;
            slot.tables.lights.write(&self.gpu_lights)?;
        }
        slot.version = self.version;
        Ok(())
    }

    /// GPU time of the stages of the last frame recorded into `frame`'s slot, once its
    /// submission completed; `None` without [`PassDesc::timestamps`].
    pub fn stage_times(&self, ctx: &Context, frame: u64) -> Result<Option<StageTimes>> {
        let slot = &self.slots[(frame % self.slots.len() as u64) as usize];
        let Some(t) = &slot.timer else {
            return Ok(None);
        };
        Ok(Some(StageTimes {
            binning: t.elapsed_ns(ctx, 0, 1)?,
            environment: t.elapsed_ns(ctx, 1, 2)?,
            direct: t.elapsed_ns(ctx, 2, 3)?,
        }))
    }

    /// Destroys everything the pass created, in reverse creation order. Every recorded
    /// frame must have completed.
    pub fn destroy(self, ctx: &Context) {
        if let Some(b) = self.caller_env {
            b.destroy(ctx);
        }
        for slot in self.slots.into_iter().rev() {
            slot.destroy(ctx);
        }
        for p in self.environments.into_iter().rev() {
            p.destroy(ctx);
        }
        self.cache.destroy(ctx);
    }
}

/// A table for upload, padded with zeroed entries to [`MIN_TABLE_ENTRIES`] (Vulkan
/// cannot bind an empty buffer, and the direct pass reads that many; the counts in
/// the view keep the shaders from using them).
fn gpu_table<T, G: Default>(items: &[T], f: impl Fn(&T) -> G) -> Vec<G> {
    let mut v: Vec<G> = items.iter().map(f).collect();
    while v.len() < MIN_TABLE_ENTRIES as usize {
        v.push(G::default());
    }
    v
}

#[derive(Clone, Copy, PartialEq)]
enum Direction {
    In,
    Out,
}

/// Records the barrier moving every target to GENERAL (`In`) or to its final layout
/// (`Out`); see the module docs for the scopes.
fn transition(ctx: &Context, cmd: raw::CommandBuffer, targets: &FrameTargets, dir: Direction) {
    let burnish_stages =
        raw::PipelineStageFlags::COMPUTE_SHADER | raw::PipelineStageFlags::TRANSFER;
    let burnish_access = raw::AccessFlags::SHADER_READ
        | raw::AccessFlags::SHADER_WRITE
        | raw::AccessFlags::TRANSFER_WRITE;
    let caller_access = raw::AccessFlags::MEMORY_READ | raw::AccessFlags::MEMORY_WRITE;
    let barrier = |t: &TargetImage| {
        let (old, new, src, dst) = match dir {
            Direction::In => (
                t.layout,
                raw::ImageLayout::GENERAL,
                raw::AccessFlags::MEMORY_WRITE,
                burnish_access,
            ),
            Direction::Out => (
                raw::ImageLayout::GENERAL,
                t.final_layout,
                raw::AccessFlags::SHADER_WRITE | raw::AccessFlags::TRANSFER_WRITE,
                caller_access,
            ),
        };
        raw::ImageMemoryBarrier::default()
            .src_access_mask(src)
            .dst_access_mask(dst)
            .old_layout(old)
            .new_layout(new)
            .src_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
            .image(t.image)
            .subresource_range(raw::ImageSubresourceRange {
                aspect_mask: raw::ImageAspectFlags::COLOR,
                base_mip_level: 0,
                level_count: 1,
                base_array_layer: 0,
                layer_count: 1,
            })
    };
    // The five targets, then the per-pixel images if given; no allocation per frame.
    let mut barriers = [raw::ImageMemoryBarrier::default(); 7];
    let mut n = 0;
    for t in targets.all().into_iter().chain(targets.pixel()) {
        barriers[n] = barrier(t);
        n += 1;
    }
    let barriers = &barriers[..n];
    let (src_stage, dst_stage) = match dir {
        Direction::In => (raw::PipelineStageFlags::ALL_COMMANDS, burnish_stages),
        Direction::Out => (burnish_stages, raw::PipelineStageFlags::ALL_COMMANDS),
    };
    // SAFETY: `cmd` is recording (the contract of `record`); the images are the
    // caller's live images, in the layouts it declared.
    unsafe {
        ctx.device().cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            raw::DependencyFlags::empty(),
            &[],
            &[],
            barriers,
        );
    }
}
