//! A frame, end to end: scene → analytic G-buffer → tile binning → environment and
//! direct lighting → image in host memory, as the frame's [`FramePlan`] says. A pass
//! that contributes nothing is not run: no environment, no environment pass; no
//! lights, no direct pass; no BRDF kind in a tile, no dispatch of that kind there.
//!
//! The [`Renderer`] is a thin standalone wrapper over the embedding API's
//! [`ShadingPass`]: the same plan, pipelines, barriers and recording, with its own
//! images, one submission per frame and a read-back.

use std::borrow::Cow;
use std::cell::RefCell;

use crate::embed::{self, FrameInputs, FrameTargets, ShadingPass, Slot};
use crate::env::reference::{ReferenceImage, ReferenceSum};
use crate::env::GpuEnvironment;
use crate::gbuffer::analytic::{self, AnalyticGeometry};
use crate::gbuffer::raster::{Mesh, RasterGBufferPass, RasterGeometry, RasterTargets};
use crate::gbuffer::{CpuGBuffer, GBuffer, PixelMaterial};
use crate::pass::direct;
use crate::pass::environment::{EnvSettings, EnvironmentPass, Strategy};
use crate::pass::tiles::TileCounts;
use crate::pass::ShaderSource;
use crate::plan::{FramePlan, PassKind, PlanMode};
use crate::scene::Scene;
use crate::shader::Variant;
use crate::vk::{raw, Context, GpuTimer, Image};
use crate::Result;

pub use crate::embed::{Environment, StageTimes};

/// A rendered frame in host memory.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear radiance, RGBA, row 0 at the top; alpha 0 marks background.
    pub pixels: Vec<[f32; 4]>,
    /// GPU time of the shading passes (timestamps), in nanoseconds.
    pub shading_ns: f64,
}

/// What [`Renderer::render`] can also hand back for checking.
pub struct Rendered {
    /// The shaded frame.
    pub frame: Frame,
    /// The G-buffer it was shaded from, read back.
    pub gbuffer: CpuGBuffer,
    /// What the tile binning found, for a planned frame (`None` for an uber frame).
    pub tiles: Option<TileCounts>,
    /// GPU time of each shading stage (timestamps between them); they add up to
    /// [`Frame::shading_ns`]. For the reference, summed over its batches.
    pub stage_ns: StageTimes,
}

/// The pipelines of a frame, created once and reused for every frame.
///
/// Each frame runs the passes of its [`FramePlan`] through the renderer's
/// [`ShadingPass`]: a variant is compiled the first time a frame needs it, and never
/// again ([`Renderer::compilations`]). A frame allocates its tables and tile bins and
/// frees them when it is read back; its G-buffer and output image are kept for the
/// next frame of the same size (`FrameImage`), as a host renderer keeps its
/// images, so between frames the renderer holds its pipelines, its timer and those
/// images ([`Renderer::release_images`] frees them).
pub struct Renderer {
    /// Plan, pipelines and recording; configured for each frame.
    pass: RefCell<ShadingPass>,
    mode: PlanMode,
    /// The variant the uber direct dispatch uses (the default, unless a source said otherwise).
    uber_variant: Variant,
    /// The strategy of the environment pass the renderer was built with.
    strategy: Option<Strategy>,
    timer: GpuTimer,
    /// The last frame's G-buffer (frames that generate or upload theirs).
    gbuffer: RefCell<FrameImage<GBuffer>>,
    /// The last frame's output image.
    output: RefCell<FrameImage<Image>>,
}

/// The frame images a renderer keeps: a frame of the same size reuses them, one of
/// another size replaces them.
///
/// Why they are kept: on lavapipe, freshly allocated memory costs at its first touch,
/// inside the timed pass that touches it. Page faults, and where a page was read
/// before it is written (its first read maps the shared zero page), a copy-on-write
/// whose TLB shootdown interrupts the other worker thread; in a virtual machine each
/// such IPI is a VM exit. A 1024×1024 direct-light frame that allocated its images
/// took about twice its steady time (docs/roofline.md, "Fresh memory"); a host
/// renderer keeps its images and never pays that, so neither does this wrapper.
struct FrameImage<T>(Option<T>);

/// An image a [`FrameImage`] can hold.
trait FrameResource: Sized {
    /// A new one, `w`×`h`.
    fn create(ctx: &Context, w: u32, h: u32) -> Result<Self>;
    fn size(&self) -> (u32, u32);
    fn destroy_image(self, ctx: &Context);
}

/// The output: linear radiance, RGBA32F.
impl FrameResource for Image {
    fn create(ctx: &Context, w: u32, h: u32) -> Result<Self> {
        Image::new_2d(
            ctx,
            w,
            h,
            raw::Format::R32G32B32A32_SFLOAT,
            "frame.radiance",
        )
    }
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }
    fn destroy_image(self, ctx: &Context) {
        self.destroy(ctx);
    }
}

impl FrameResource for GBuffer {
    fn create(ctx: &Context, w: u32, h: u32) -> Result<Self> {
        GBuffer::new(ctx, w, h)
    }
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }
    fn destroy_image(self, ctx: &Context) {
        self.destroy(ctx);
    }
}

impl<T: FrameResource> FrameImage<T> {
    /// The kept image if it is `w`×`h`, else a new one (the old one destroyed: every
    /// frame that used it has completed, since frames wait for their read-back).
    fn get(&mut self, ctx: &Context, (w, h): (u32, u32)) -> Result<&T> {
        let image = match self.0.take() {
            Some(i) if i.size() == (w, h) => i,
            old => {
                if let Some(o) = old {
                    o.destroy_image(ctx);
                }
                T::create(ctx, w, h)?
            }
        };
        Ok(self.0.insert(image))
    }

    fn release(&mut self, ctx: &Context) {
        if let Some(i) = self.0.take() {
            i.destroy_image(ctx);
        }
    }
}

impl Renderer {
    /// Creates a renderer running [`PlanMode::Planned`] frames: the G-buffer generator
    /// is compiled now, the direct pass's per-BRDF variants when a frame first needs them.
    pub fn new(ctx: &Context) -> Result<Renderer> {
        Self::with_mode(ctx, PlanMode::Planned)
    }

    /// Creates a renderer whose direct pass is built as `mode` says (the uber shader
    /// is compiled now in [`PlanMode::Uber`]).
    pub fn with_mode(ctx: &Context, mode: PlanMode) -> Result<Renderer> {
        let mut r = Self::bare(ctx, mode)?;
        if mode == PlanMode::Uber {
            if let Err(e) = r.ensure_direct(ctx, &r.uber_variant.clone()) {
                r.destroy(ctx);
                return Err(e);
            }
        }
        r.mode = mode;
        Ok(r)
    }

    /// Like [`Renderer::new`], with the direct pass built from `source` as the uber
    /// shader: the renderer runs [`PlanMode::Uber`] frames.
    pub fn with_direct_source(ctx: &Context, source: &ShaderSource) -> Result<Renderer> {
        let mut r = Self::bare(ctx, PlanMode::Uber)?;
        let result = match source {
            ShaderSource::Naga(variant) => {
                r.uber_variant = variant.clone();
                r.ensure_direct(ctx, variant)
            }
            ShaderSource::Spirv(words) => r.pass.borrow().cache().insert_spirv(
                ctx,
                direct::SHADER,
                &r.uber_variant,
                words,
                &direct::BINDINGS,
                direct::PUSH_SIZE,
            ),
        };
        if let Err(e) = result {
            r.destroy(ctx);
            return Err(e);
        }
        Ok(r)
    }

    fn bare(ctx: &Context, mode: PlanMode) -> Result<Renderer> {
        let pass = ShadingPass::standalone(mode)?;
        if let Err(e) = pass.cache().ensure(
            ctx,
            analytic::SHADER,
            &Variant::default(),
            &analytic::BINDINGS,
            analytic::PUSH_SIZE,
        ) {
            pass.destroy(ctx);
            return Err(e);
        }
        let timer = match GpuTimer::new(ctx, 4, "renderer.timer") {
            Ok(t) => t,
            Err(e) => {
                pass.destroy(ctx);
                return Err(e);
            }
        };
        Ok(Renderer {
            pass: RefCell::new(pass),
            mode,
            uber_variant: Variant::default(),
            strategy: None,
            timer,
            gbuffer: RefCell::new(FrameImage(None)),
            output: RefCell::new(FrameImage(None)),
        })
    }

    /// Makes later frames run the direct pass's kernels from before issue 16
    /// (`BASELINE_KERNELS = 1` on each of its variants): the same image, kept to time
    /// the current kernels against in one run (`lights_baseline`, docs/roofline.md).
    pub fn set_direct_baseline(&mut self) {
        self.uber_variant = self
            .uber_variant
            .clone()
            .with(crate::shader::BASELINE_CONSTANT_ID, 1);
    }

    /// How the direct pass is built.
    pub fn mode(&self) -> PlanMode {
        self.mode
    }

    /// Switches how later frames build the direct pass (variants already compiled stay cached).
    pub fn set_mode(&mut self, mode: PlanMode) {
        self.mode = mode;
    }

    /// The plan of a frame of `scene` (lit by an environment with `env` if given).
    pub fn plan(&self, scene: &Scene, env: Option<&EnvSettings>) -> FramePlan {
        embed::plan_frame(scene, env, self.mode, &self.uber_variant, false)
    }

    /// Pipelines compiled so far: the G-buffer generator, the tile binning passes, and
    /// the direct and environment passes' variants.
    pub fn compilations(&self) -> usize {
        self.pass.borrow().compilations()
    }

    /// The (shader, variant) pipelines of the renderer's own cache (all but the
    /// environment pass's) compiled so far, sorted.
    pub fn compiled_variants(&self) -> Vec<(String, Variant)> {
        self.pass.borrow().cache().keys()
    }

    fn ensure_direct(&self, ctx: &Context, variant: &Variant) -> Result<()> {
        self.pass.borrow().cache().ensure(
            ctx,
            direct::SHADER,
            variant,
            &direct::BINDINGS,
            direct::PUSH_SIZE,
        )
    }

    /// Sets the pass up for a frame of `scene` with `env` over `gbuffer` (its per-pixel
    /// material images, if any, choose the per-pixel variants): plan, and the
    /// pipelines the plan needs compiled.
    fn configure(
        &self,
        ctx: &Context,
        pass: &mut ShadingPass,
        scene: &Scene,
        env: Option<EnvSettings>,
        gbuffer: Option<&GBuffer>,
    ) -> Result<()> {
        let pixel = gbuffer.is_some_and(|g| g.pixel_material().is_some());
        pass.set_build(self.mode, self.uber_variant.clone(), pixel);
        pass.configure(ctx, scene, env)
    }

    /// Like [`Renderer::new`], able to light frames with the environment by `strategy`.
    pub fn with_environment(ctx: &Context, strategy: Strategy) -> Result<Renderer> {
        Self::with_environment_source(ctx, strategy, &ShaderSource::Naga(Default::default()))
    }

    /// Like [`Renderer::with_environment`], with the environment pass built from `source`.
    pub fn with_environment_source(
        ctx: &Context,
        strategy: Strategy,
        source: &ShaderSource,
    ) -> Result<Renderer> {
        let mut r = Renderer::new(ctx)?;
        if matches!(source, ShaderSource::Spirv(_)) {
            // Given SPIR-V is one pipeline: the uber variant.
            r.mode = PlanMode::Uber;
        }
        match EnvironmentPass::from_source(ctx, strategy, source) {
            Ok(p) => {
                r.strategy = Some(p.strategy());
                r.pass.get_mut().add_environment_pass(p);
            }
            Err(e) => {
                r.destroy(ctx);
                return Err(e);
            }
        }
        Ok(r)
    }

    /// Renders the scene's analytic geometry; returns the frame and its G-buffer.
    pub fn render(&self, ctx: &Context, scene: &Scene) -> Result<Rendered> {
        self.render_lit(ctx, scene, None)
    }

    /// Renders the scene lit by its lights and, if given, the environment.
    pub fn render_lit(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: Option<Environment>,
    ) -> Result<Rendered> {
        scene.validate()?;
        if let Some(e) = &env {
            self.check_environment(e)?;
        }
        check_device_limits(ctx, scene.width, scene.height)?;
        let mut kept = self.gbuffer.borrow_mut();
        let size = (scene.width, scene.height);
        let gbuffer = kept.get(ctx, size)?;
        self.render_into(ctx, scene, gbuffer, true, env)
    }

    /// Shades a G-buffer supplied by the caller (uploaded or rendered elsewhere) with
    /// the scene's materials, lights and camera; the scene's primitives are ignored.
    pub fn shade(&self, ctx: &Context, scene: &Scene, cpu: &CpuGBuffer) -> Result<Frame> {
        let mut kept = self.gbuffer.borrow_mut();
        let size = (cpu.width, cpu.height);
        let gbuffer = kept.get(ctx, size)?;
        gbuffer.upload(ctx, cpu)?;
        self.render_into(ctx, scene, gbuffer, false, None)
            .map(|r| r.frame)
    }

    /// Shades a G-buffer already on the device (e.g. drawn by
    /// [`crate::gbuffer::raster::RasterGBufferPass`]) with the scene's materials, lights
    /// and camera, lit also by `env` if given; the scene's primitives are ignored.
    /// [`Rendered::gbuffer`] is left empty (0×0).
    pub fn shade_gbuffer(
        &self,
        ctx: &Context,
        scene: &Scene,
        gbuffer: &GBuffer,
        env: Option<Environment>,
    ) -> Result<Rendered> {
        scene.validate()?;
        if let Some(e) = &env {
            self.check_environment(e)?;
        }
        self.render_into(ctx, scene, gbuffer, false, env)
    }

    fn render_into(
        &self,
        ctx: &Context,
        scene: &Scene,
        gbuffer: &GBuffer,
        generate: bool,
        env: Option<Environment>,
    ) -> Result<Rendered> {
        let (w, h) = (gbuffer.width(), gbuffer.height());
        // The frame is the G-buffer's size.
        let sized = if (scene.width, scene.height) == (w, h) {
            Cow::Borrowed(scene)
        } else {
            Cow::Owned(Scene {
                width: w,
                height: h,
                ..scene.clone()
            })
        };
        check_device_limits(ctx, w, h)?;
        let mut pass = self.pass.borrow_mut();
        self.configure(
            ctx,
            &mut pass,
            &sized,
            env.map(|e| e.settings),
            Some(gbuffer),
        )?;
        let mut kept = self.output.borrow_mut();
        let output = kept.get(ctx, (w, h))?;
        let slot = Slot::new(ctx, &sized, false)?;
        // A G-buffer filled elsewhere needs no analytic geometry (the scene may have none).
        let geometry = match generate
            .then(|| AnalyticGeometry::new(ctx, scene))
            .transpose()
        {
            Ok(g) => g,
            Err(e) => {
                slot.destroy(ctx);
                return Err(e);
            }
        };
        let result = (|| {
            let targets = FrameTargets::of_images(gbuffer, output);
            ctx.one_shot("frame", |cmd| {
                pass.record_slot(
                    ctx,
                    cmd,
                    &slot,
                    &targets,
                    env,
                    geometry.as_ref(),
                    Some(&self.timer),
                )?;
                // The tile counts are read back on the host after the frame.
                ctx.transfer_to_host_barrier(cmd);
                Ok(())
            })?;
            let stage_ns = StageTimes {
                binning: self.timer.elapsed_ns(ctx, 0, 1)?,
                environment: self.timer.elapsed_ns(ctx, 1, 2)?,
                direct: self.timer.elapsed_ns(ctx, 2, 3)?,
            };
            let shading_ns = self.timer.elapsed_ns(ctx, 0, 3)?;
            let pixels = bytemuck::pod_collect_to_vec(&output.download(ctx)?);
            let gbuffer = if generate {
                gbuffer.download(ctx)?
            } else {
                CpuGBuffer::background(0, 0)
            };
            let tiles = if pass.plan().binned() {
                Some(slot.tiles.counts()?)
            } else {
                None
            };
            Ok(Rendered {
                frame: Frame {
                    width: w,
                    height: h,
                    pixels,
                    shading_ns,
                },
                gbuffer,
                tiles,
                stage_ns,
            })
        })();
        if let Some(g) = geometry {
            g.destroy(ctx);
        }
        slot.destroy(ctx);
        result
    }

    /// The converged reference: `total` MIS sample pairs per pixel (≥ 65,536 for the
    /// benchmark's `reference`), run as batches of `batch` whose f32 sums the host adds
    /// in f64 ([`ReferenceSum`]), then the direct lights on top. The renderer must have been built with
    /// [`Strategy::Reference`].
    pub fn render_reference(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
    ) -> Result<Rendered> {
        self.render_reference_with_error(ctx, scene, env, total, batch)
            .map(|(r, _)| r)
    }

    /// [`Renderer::render_reference`] and the reference's own error estimate: per
    /// pixel and rgb channel, the standard error of the mean of the batches, which are
    /// independent replicates (`shaders/pass/env_reference.comp`); `None` for a single
    /// batch.
    #[allow(clippy::type_complexity)]
    pub fn render_reference_with_error(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
    ) -> Result<(Rendered, Option<Vec<[f32; 3]>>)> {
        self.render_reference_with_progress(ctx, scene, env, total, batch, &mut |_| {})
    }

    /// [`Renderer::render_reference_with_error`], calling `progress(samples done)`
    /// after each batch (e.g. for a progress bar).
    #[allow(clippy::type_complexity)]
    pub fn render_reference_with_progress(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
        progress: &mut dyn FnMut(u32),
    ) -> Result<(Rendered, Option<Vec<[f32; 3]>>)> {
        self.reference_frame(ctx, scene, env, total, batch, None, progress)
    }

    /// The reference over `source`, a G-buffer already on the device (e.g. the raster
    /// pass's), else over the scene's analytic G-buffer; `progress(samples done)` after
    /// each batch.
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn reference_frame(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
        source: Option<&GBuffer>,
        progress: &mut dyn FnMut(u32),
    ) -> Result<(Rendered, Option<Vec<[f32; 3]>>)> {
        scene.validate()?;
        match self.strategy {
            Some(Strategy::Reference) => {}
            _ => {
                return Err(crate::Error::InvalidArgument(
                    "render_reference needs a renderer built with Strategy::Reference".into(),
                ))
            }
        };
        let (w, h) = (scene.width, scene.height);
        // The host's f64 sum of the batches (checks total and batch first).
        let mut sum = ReferenceSum::new((w * h) as usize, total, batch)?;
        let settings = EnvSettings::new(Strategy::Reference, batch);
        settings.validate()?;
        check_device_limits(ctx, w, h)?;
        let mut pass = self.pass.borrow_mut();
        self.configure(ctx, &mut pass, scene, Some(settings), source)?;
        let plan = pass.plan();
        if let Some(g) = source {
            if (g.width(), g.height()) != (w, h) {
                return Err(crate::Error::InvalidArgument(format!(
                    "the G-buffer is {}x{} but the scene is {w}x{h}",
                    g.width(),
                    g.height()
                )));
            }
        }
        // Without a G-buffer given, the analytic one is generated into the renderer's own.
        let mut kept_gbuffer = self.gbuffer.borrow_mut();
        let gbuffer = match source {
            Some(g) => g,
            None => kept_gbuffer.get(ctx, (w, h))?,
        };
        let mut kept_output = self.output.borrow_mut();
        let output = kept_output.get(ctx, (w, h))?;
        let slot = Slot::new(ctx, scene, false)?;
        let geometry = match source
            .is_none()
            .then(|| AnalyticGeometry::new(ctx, scene))
            .transpose()
        {
            Ok(g) => g,
            Err(e) => {
                slot.destroy(ctx);
                return Err(e);
            }
        };
        let view = scene.view();
        let environment = Environment { map: env, settings };
        let result = (|| {
            // The binning writes the background and unknown-material pixels once; the
            // batches leave them as they are.
            let inputs = FrameInputs {
                gbuffer,
                tables: &slot.tables,
                tiles: &slot.tiles,
                view: &view,
                output,
                env: Some(environment),
                geometry: geometry.as_ref(),
            };
            let pipes = pass.pipelines();
            ctx.one_shot("reference.gbuffer", |cmd| {
                for p in plan
                    .passes
                    .iter()
                    .filter(|p| matches!(p.kind, PassKind::AnalyticGBuffer | PassKind::TileBinning))
                {
                    embed::record_pass(ctx, cmd, p, &pipes, &inputs, None)?;
                }
                ctx.transfer_to_host_barrier(cmd);
                Ok(())
            })?;
            let env_pass = plan.environment().ok_or_else(|| {
                crate::Error::InvalidArgument("the reference plan has no environment pass".into())
            })?;
            let mut shading_ns = 0.0;
            for first in (0..total).step_by(batch as usize) {
                ctx.one_shot("reference.batch", |cmd| {
                    self.timer.reset(ctx, cmd);
                    self.timer.write(ctx, cmd, 0)?;
                    embed::record_pass(ctx, cmd, env_pass, &pipes, &inputs, Some((first, total)))?;
                    self.timer.write(ctx, cmd, 1)
                })?;
                shading_ns += self.timer.elapsed_ns(ctx, 0, 1)?;
                let pixels: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&output.download(ctx)?);
                sum.add_batch(&pixels)?;
                progress(first + batch);
            }
            let direct = match plan.direct() {
                Some(direct) => {
                    ctx.one_shot("reference.direct", |cmd| {
                        embed::record_pass(ctx, cmd, direct, &pipes, &inputs, None)
                    })?;
                    Some(bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(
                        &output.download(ctx)?,
                    ))
                }
                None => None,
            };
            let ReferenceImage { pixels, stderr } = sum.finish(direct.as_deref())?;
            Ok((
                Rendered {
                    frame: Frame {
                        width: w,
                        height: h,
                        pixels,
                        shading_ns,
                    },
                    gbuffer: gbuffer.download(ctx)?,
                    tiles: if plan.binned() {
                        Some(slot.tiles.counts()?)
                    } else {
                        None
                    },
                    stage_ns: StageTimes {
                        environment: shading_ns,
                        ..StageTimes::default()
                    },
                },
                stderr,
            ))
        })();
        if let Some(g) = geometry {
            g.destroy(ctx);
        }
        slot.destroy(ctx);
        result
    }

    /// The renderer's environment pass, if it has one.
    fn environment_pass<'a>(&self, pass: &'a ShadingPass) -> Option<&'a EnvironmentPass> {
        let strategy = self.strategy?;
        pass.environment_passes()
            .iter()
            .find(|p| p.strategy() == strategy)
    }

    /// Time spent so far making this renderer's pipelines: (naga's GLSL → SPIR-V
    /// compiles, the driver's pipeline creation).
    pub fn pipeline_times(&self) -> (std::time::Duration, std::time::Duration) {
        let pass = self.pass.borrow();
        let env = self.environment_pass(&pass);
        let cache = pass.cache();
        (
            cache.compile_time() + env.map_or_else(Default::default, |e| e.compile_time()),
            cache.creation_time() + env.map_or_else(Default::default, |e| e.creation_time()),
        )
    }

    /// Pipeline creation time of the environment pass, if the renderer has one.
    pub fn environment_creation_time(&self) -> Option<std::time::Duration> {
        let pass = self.pass.borrow();
        self.environment_pass(&pass).map(|p| p.creation_time())
    }

    fn check_environment(&self, env: &Environment) -> Result<()> {
        env.settings.validate()?;
        match self.strategy {
            Some(Strategy::Reference) => Err(crate::Error::InvalidArgument(
                "the reference strategy renders through Renderer::render_reference".into(),
            )),
            Some(s) if s == env.settings.strategy => Ok(()),
            _ => Err(crate::Error::InvalidArgument(format!(
                "this renderer was not built for the '{}' strategy (use Renderer::with_environment)",
                env.settings.strategy.name()
            ))),
        }
    }

    /// Frees the kept frame images (the G-buffer and output a frame leaves for the next
    /// of its size); the next frame makes new ones.
    pub fn release_images(&self, ctx: &Context) {
        self.output.borrow_mut().release(ctx);
        self.gbuffer.borrow_mut().release(ctx);
    }

    /// Destroys the kept frame images, the timer and the pass's pipelines, in reverse
    /// creation order.
    pub fn destroy(self, ctx: &Context) {
        self.release_images(ctx);
        self.timer.destroy(ctx);
        self.pass.into_inner().destroy(ctx);
    }
}
/// Refuses a `width`×`height` frame that `plan` cannot run on this device, naming the
/// limit, before anything is allocated or recorded: the image size
/// (`maxImageDimension2D`) and the whole-image dispatches of one workgroup per tile
/// (`maxComputeWorkGroupCount`). The tiled dispatches need no check: a tile list runs
/// in rows of [`crate::gpu::TILE_GROUPS_X`] workgroups, and the binning's own limit
/// ([`crate::pass::tiles::MAX_TILES`]) keeps the rows within 65,535.
fn check_device_limits(ctx: &Context, width: u32, height: u32) -> Result<()> {
    let limits = ctx.limits();
    let invalid = |what: String| {
        Err(crate::Error::InvalidArgument(format!(
            "a {width}x{height} frame {what} on {}",
            ctx.device_name()
        )))
    };
    let max_dim = limits.max_image_dimension2_d;
    if width > max_dim || height > max_dim {
        return invalid(format!("exceeds maxImageDimension2D = {max_dim}"));
    }
    let [gx, gy, _] = crate::pass::groups_2d(width, height);
    let max = limits.max_compute_work_group_count;
    if gx > max[0] || gy > max[1] {
        return invalid(format!(
            "needs {gx}x{gy} workgroups, beyond maxComputeWorkGroupCount = {max:?}"
        ));
    }
    Ok(())
}

/// A frame of triangle meshes ([`Renderer::render_mesh`]).
pub struct MeshFrame {
    /// The shaded frame and the raster pass's G-buffer, read back.
    pub rendered: Rendered,
    /// GPU time of the raster G-buffer pass (draws and the copies into the G-buffer), ns.
    pub raster_ns: f64,
}

impl Renderer {
    /// Renders `mesh` (world-space triangles, e.g. a glTF scene's) with `scene`'s camera,
    /// materials and lights: the raster G-buffer pass, then the same shading passes as
    /// every other frame, lit also by `env` if given. With the per-pixel material
    /// images (and the shading variants reading them) when the mesh needs them
    /// ([`Mesh::needs_pixel_material`]).
    pub fn render_mesh(
        &self,
        ctx: &Context,
        raster: &RasterGBufferPass,
        scene: &Scene,
        mesh: &Mesh,
        env: Option<Environment>,
    ) -> Result<MeshFrame> {
        self.render_mesh_with(ctx, raster, scene, mesh, env, mesh.needs_pixel_material())
    }

    /// [`Renderer::render_mesh`] with the per-pixel material images or without them as
    /// `pixel_material` says, whatever the mesh needs (without them its textures'
    /// parameters are not applied: the material table's are), to compare the two on
    /// one geometry (`burnish bench gltf`).
    pub fn render_mesh_with(
        &self,
        ctx: &Context,
        raster: &RasterGBufferPass,
        scene: &Scene,
        mesh: &Mesh,
        env: Option<Environment>,
        pixel_material: bool,
    ) -> Result<MeshFrame> {
        scene.validate()?;
        let gbuffer = mesh_gbuffer(ctx, scene, pixel_material)?;
        let result = (|| {
            let raster_ns = rasterize(ctx, raster, scene, mesh, &gbuffer)?;
            let mut rendered = self.shade_gbuffer(ctx, scene, &gbuffer, env)?;
            rendered.gbuffer = gbuffer.download(ctx)?;
            Ok(MeshFrame {
                rendered,
                raster_ns,
            })
        })();
        gbuffer.destroy(ctx);
        result
    }

    /// The converged reference ([`Renderer::render_reference_with_error`]) of `mesh`
    /// through the raster G-buffer pass: `total` MIS sample pairs per pixel in batches
    /// of `batch`, `progress(samples done)` after each batch. The renderer must have
    /// been built with [`Strategy::Reference`].
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    pub fn render_mesh_reference(
        &self,
        ctx: &Context,
        raster: &RasterGBufferPass,
        scene: &Scene,
        mesh: &Mesh,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
        progress: &mut dyn FnMut(u32),
    ) -> Result<(MeshFrame, Option<Vec<[f32; 3]>>)> {
        scene.validate()?;
        let gbuffer = mesh_gbuffer(ctx, scene, mesh.needs_pixel_material())?;
        let result = (|| {
            let raster_ns = rasterize(ctx, raster, scene, mesh, &gbuffer)?;
            let (rendered, stderr) =
                self.reference_frame(ctx, scene, env, total, batch, Some(&gbuffer), progress)?;
            Ok((
                MeshFrame {
                    rendered,
                    raster_ns,
                },
                stderr,
            ))
        })();
        gbuffer.destroy(ctx);
        result
    }
}

/// The G-buffer of a frame of a mesh: with the per-pixel material images when
/// `pixel_material` (a draw needs them, [`Mesh::needs_pixel_material`]), so that
/// frame's shading runs the per-pixel variants.
fn mesh_gbuffer(ctx: &Context, scene: &Scene, pixel_material: bool) -> Result<GBuffer> {
    let mut gbuffer = GBuffer::new(ctx, scene.width, scene.height)?;
    if pixel_material {
        let pixel = PixelMaterial::new(ctx, scene.width, scene.height)
            .and_then(|p| gbuffer.set_pixel_material(Some(p)));
        if let Err(e) = pixel {
            gbuffer.destroy(ctx);
            return Err(e);
        }
    }
    Ok(gbuffer)
}

/// Draws `mesh` into `gbuffer` (and its per-pixel material images, if it has them)
/// with the raster G-buffer pass; its GPU time in ns.
fn rasterize(
    ctx: &Context,
    raster: &RasterGBufferPass,
    scene: &Scene,
    mesh: &Mesh,
    gbuffer: &GBuffer,
) -> Result<f64> {
    let (w, h) = (gbuffer.width(), gbuffer.height());
    let geometry = RasterGeometry::new(ctx, mesh)?;
    let drawn = RasterTargets::new(ctx, raster, w, h).and_then(|targets| {
        let timed = GpuTimer::new(ctx, 2, "raster.timer").and_then(|timer| {
            let r = ctx
                .one_shot("raster", |cmd| {
                    timer.reset(ctx, cmd);
                    timer.write(ctx, cmd, 0)?;
                    raster.record_with_material(
                        ctx,
                        cmd,
                        &geometry,
                        &scene.camera,
                        &targets,
                        gbuffer,
                        gbuffer.pixel_material(),
                    )?;
                    timer.write(ctx, cmd, 1)
                })
                .and_then(|_| timer.elapsed_ns(ctx, 0, 1));
            timer.destroy(ctx);
            r
        });
        targets.destroy(ctx);
        timed
    });
    geometry.destroy(ctx);
    drawn
}
