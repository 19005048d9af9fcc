//! A frame, end to end: scene → analytic G-buffer → direct lighting → image in host memory.

use crate::gbuffer::analytic::{AnalyticGBufferPass, AnalyticGeometry};
use crate::gbuffer::{CpuGBuffer, GBuffer};
use crate::pass::direct::DirectPass;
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
    /// GPU time of the shading pass (timestamps), in nanoseconds.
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
    timer: GpuTimer,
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
            timer,
        })
    }

    /// Renders the scene's analytic geometry; returns the frame and its G-buffer.
    pub fn render(&self, ctx: &Context, scene: &Scene) -> Result<Rendered> {
        scene.validate()?;
        let gbuffer = GBuffer::new(ctx, scene.width, scene.height)?;
        let result = self.render_into(ctx, scene, &gbuffer, true);
        gbuffer.destroy(ctx);
        result
    }

    /// Shades a G-buffer supplied by the caller (uploaded or rendered elsewhere) with
    /// the scene's materials, lights and camera; the scene's primitives are ignored.
    pub fn shade(&self, ctx: &Context, scene: &Scene, cpu: &CpuGBuffer) -> Result<Frame> {
        let gbuffer = GBuffer::new(ctx, cpu.width, cpu.height)?;
        let result = gbuffer
            .upload(ctx, cpu)
            .and_then(|_| self.render_into(ctx, scene, &gbuffer, false));
        gbuffer.destroy(ctx);
        result.map(|r| r.frame)
    }

    fn render_into(
        &self,
        ctx: &Context,
        scene: &Scene,
        gbuffer: &GBuffer,
        generate: bool,
    ) -> Result<Rendered> {
        let (w, h) = (gbuffer.width(), gbuffer.height());
        let mut view = scene.view();
        view.width = w;
        view.height = h;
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
                self.direct
                    .record(ctx, cmd, gbuffer, &tables, &view, &output)?;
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

    /// Destroys the pipelines, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        self.timer.destroy(ctx);
        self.direct.destroy(ctx);
        self.generator.destroy(ctx);
    }
}
