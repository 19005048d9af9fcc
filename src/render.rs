//! A frame, end to end: scene → analytic G-buffer → environment and direct lighting →
//! image in host memory. A pass that contributes nothing is not run: no environment,
//! no environment pass; no lights, no direct pass.

use crate::env::GpuEnvironment;
use crate::gbuffer::analytic::{AnalyticGBufferPass, AnalyticGeometry};
use crate::gbuffer::{CpuGBuffer, GBuffer};
use crate::pass::direct::DirectPass;
use crate::pass::environment::{EnvSettings, EnvironmentPass, Strategy};
use crate::pass::{SceneTables, ShaderSource};
use crate::scene::Scene;
use crate::vk::{raw, Context, GpuTimer, Image};
use crate::Result;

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
}

/// The pipelines of a frame, created once and reused for every frame.
pub struct Renderer {
    generator: AnalyticGBufferPass,
    direct: DirectPass,
    environment: Option<EnvironmentPass>,
    timer: GpuTimer,
}

/// Environment lighting for a frame: an uploaded map and how to integrate it.
#[derive(Clone, Copy)]
pub struct Environment<'a> {
    /// The uploaded environment.
    pub map: &'a GpuEnvironment,
    /// Strategy and sample count.
    pub settings: EnvSettings,
}

impl Renderer {
    /// Creates the pipelines (naga builds of the default variants).
    pub fn new(ctx: &Context) -> Result<Renderer> {
        Self::with_direct_source(ctx, &ShaderSource::Naga(Default::default()))
    }

    /// Like [`Renderer::new`], with the direct pass built from `source`.
    pub fn with_direct_source(ctx: &Context, source: &ShaderSource) -> Result<Renderer> {
        let generator = AnalyticGBufferPass::new(ctx)?;
        let direct = match DirectPass::from_source(ctx, source) {
            Ok(d) => d,
            Err(e) => {
                generator.destroy(ctx);
                return Err(e);
            }
        };
        let timer = match GpuTimer::new(ctx, 2, "renderer.timer") {
            Ok(t) => t,
            Err(e) => {
                direct.destroy(ctx);
                generator.destroy(ctx);
                return Err(e);
            }
        };
        Ok(Renderer {
            generator,
            direct,
            environment: None,
            timer,
        })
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
        match EnvironmentPass::from_source(ctx, strategy, source) {
            Ok(p) => r.environment = Some(p),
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
        let gbuffer = GBuffer::new(ctx, scene.width, scene.height)?;
        let result = self.render_into(ctx, scene, &gbuffer, true, env);
        gbuffer.destroy(ctx);
        result
    }

    /// Shades a G-buffer supplied by the caller (uploaded or rendered elsewhere) with
    /// the scene's materials, lights and camera; the scene's primitives are ignored.
    pub fn shade(&self, ctx: &Context, scene: &Scene, cpu: &CpuGBuffer) -> Result<Frame> {
        let gbuffer = GBuffer::new(ctx, cpu.width, cpu.height)?;
        let result = gbuffer
            .upload(ctx, cpu)
            .and_then(|_| self.render_into(ctx, scene, &gbuffer, false, None));
        gbuffer.destroy(ctx);
        result.map(|r| r.frame)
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
        let mut view = scene.view();
        view.width = w;
        view.height = h;
        view.accumulate = env.is_some() as u32;
        let tables = SceneTables::new(ctx, &scene.materials, &scene.lights)?;
        let geometry = match AnalyticGeometry::new(ctx, scene) {
            Ok(g) => g,
            Err(e) => {
                tables.destroy(ctx);
                return Err(e);
            }
        };
        let output = match Image::new_2d(
            ctx,
            w,
            h,
            raw::Format::R32G32B32A32_SFLOAT,
            "frame.radiance",
        ) {
            Ok(i) => i,
            Err(e) => {
                geometry.destroy(ctx);
                tables.destroy(ctx);
                return Err(e);
            }
        };
        let result = (|| {
            ctx.one_shot("frame", |cmd| {
                self.timer.reset(ctx, cmd);
                if generate {
                    self.generator.record(ctx, cmd, &geometry, gbuffer)?;
                    ctx.compute_barrier(cmd);
                }
                self.timer.write(ctx, cmd, 0)?;
                if let (Some(e), Some(pass)) = (&env, &self.environment) {
                    pass.record(
                        ctx,
                        cmd,
                        gbuffer,
                        &tables,
                        view.material_count,
                        view.eye,
                        e.map,
                        &e.settings,
                        &output,
                    )?;
                    ctx.compute_barrier(cmd);
                }
                // With an environment and no lights, the direct pass would add nothing.
                if env.is_none() || !scene.lights.is_empty() {
                    self.direct
                        .record(ctx, cmd, gbuffer, &tables, &view, &output)?;
                }
                self.timer.write(ctx, cmd, 1)?;
                Ok(())
            })?;
            let shading_ns = self.timer.elapsed_ns(ctx, 0, 1)?;
            let pixels = bytemuck::pod_collect_to_vec(&output.download(ctx)?);
            let gbuffer = if generate {
                gbuffer.download(ctx)?
            } else {
                CpuGBuffer::background(0, 0)
            };
            Ok(Rendered {
                frame: Frame {
                    width: w,
                    height: h,
                    pixels,
                    shading_ns,
                },
                gbuffer,
            })
        })();
        output.destroy(ctx);
        geometry.destroy(ctx);
        tables.destroy(ctx);
        result
    }

    /// The converged reference: `total` MIS sample pairs per pixel (≥ 65,536 for the
    /// benchmark's `reference`), run as batches of `batch` whose f32 sums the host adds
    /// in f64, then the direct lights on top. The renderer must have been built with
    /// [`Strategy::Reference`].
    pub fn render_reference(
        &self,
        ctx: &Context,
        scene: &Scene,
        env: &GpuEnvironment,
        total: u32,
        batch: u32,
    ) -> Result<Rendered> {
        scene.validate()?;
        let pass = match &self.environment {
            Some(p) if p.strategy() == Strategy::Reference => p,
            _ => {
                return Err(crate::Error::InvalidArgument(
                    "render_reference needs a renderer built with Strategy::Reference".into(),
                ))
            }
        };
        if batch == 0 || total == 0 || !total.is_multiple_of(batch) {
            return Err(crate::Error::InvalidArgument(format!(
                "reference: {total} samples must be a positive multiple of the batch size {batch}"
            )));
        }
        let settings = EnvSettings::new(Strategy::Reference, batch);
        settings.validate()?;
        let (w, h) = (scene.width, scene.height);
        let gbuffer = GBuffer::new(ctx, w, h)?;
        let tables = match SceneTables::new(ctx, &scene.materials, &scene.lights) {
            Ok(t) => t,
            Err(e) => {
                gbuffer.destroy(ctx);
                return Err(e);
            }
        };
        let geometry = match AnalyticGeometry::new(ctx, scene) {
            Ok(g) => g,
            Err(e) => {
                tables.destroy(ctx);
                gbuffer.destroy(ctx);
                return Err(e);
            }
        };
        let output = match Image::new_2d(
            ctx,
            w,
            h,
            raw::Format::R32G32B32A32_SFLOAT,
            "reference.batch",
        ) {
            Ok(i) => i,
            Err(e) => {
                geometry.destroy(ctx);
                tables.destroy(ctx);
                gbuffer.destroy(ctx);
                return Err(e);
            }
        };
        let view = scene.view();
        let result = (|| {
            ctx.one_shot("reference.gbuffer", |cmd| {
                self.generator.record(ctx, cmd, &geometry, &gbuffer)
            })?;
            let mut sum = vec![[0.0f64; 3]; (w * h) as usize];
            let mut alpha = vec![0.0f32; (w * h) as usize];
            let mut shading_ns = 0.0;
            let mut add = |pixels: Vec<[f32; 4]>, scale: f64| {
                for ((acc, a), p) in sum.iter_mut().zip(alpha.iter_mut()).zip(pixels) {
                    for c in 0..3 {
                        acc[c] += p[c] as f64 * scale;
                    }
                    *a = p[3];
                }
            };
            for first in (0..total).step_by(batch as usize) {
                ctx.one_shot("reference.batch", |cmd| {
                    self.timer.reset(ctx, cmd);
                    self.timer.write(ctx, cmd, 0)?;
                    pass.record_batch(
                        ctx,
                        cmd,
                        &gbuffer,
                        &tables,
                        view.material_count,
                        view.eye,
                        env,
                        &settings,
                        (first, total),
                        &output,
                    )?;
                    self.timer.write(ctx, cmd, 1)
                })?;
                shading_ns += self.timer.elapsed_ns(ctx, 0, 1)?;
                add(
                    bytemuck::pod_collect_to_vec(&output.download(ctx)?),
                    1.0 / total as f64,
                );
            }
            if !scene.lights.is_empty() {
                ctx.one_shot("reference.direct", |cmd| {
                    self.direct
                        .record(ctx, cmd, &gbuffer, &tables, &view, &output)
                })?;
                add(bytemuck::pod_collect_to_vec(&output.download(ctx)?), 1.0);
            }
            let pixels = sum
                .iter()
                .zip(&alpha)
                .map(|(s, &a)| [s[0] as f32, s[1] as f32, s[2] as f32, a])
                .collect();
            Ok(Rendered {
                frame: Frame {
                    width: w,
                    height: h,
                    pixels,
                    shading_ns,
                },
                gbuffer: gbuffer.download(ctx)?,
            })
        })();
        output.destroy(ctx);
        geometry.destroy(ctx);
        tables.destroy(ctx);
        gbuffer.destroy(ctx);
        result
    }

    /// Pipeline creation time of the environment pass, if the renderer has one.
    pub fn environment_creation_time(&self) -> Option<std::time::Duration> {
        self.environment.as_ref().map(|p| p.creation_time())
    }

    fn check_environment(&self, env: &Environment) -> Result<()> {
        env.settings.validate()?;
        match &self.environment {
            Some(p) if p.strategy() == Strategy::Reference => Err(crate::Error::InvalidArgument(
                "the reference strategy renders through Renderer::render_reference".into(),
            )),
            Some(p) if p.strategy() == env.settings.strategy => Ok(()),
            _ => Err(crate::Error::InvalidArgument(format!(
                "this renderer was not built for the '{}' strategy (use Renderer::with_environment)",
                env.settings.strategy.name()
            ))),
        }
    }

    /// Destroys the pipelines, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        if let Some(p) = self.environment {
            p.destroy(ctx);
        }
        self.timer.destroy(ctx);
        self.direct.destroy(ctx);
        self.generator.destroy(ctx);
    }
}
