//! What the embedding API costs (`burnish bench embed`, issue #10): the CPU time of
//! one [`ShadingPass::record`] into a command buffer, and the steady-state GPU time of
//! a frame recorded through it against the standalone [`Renderer`] path, same scene,
//! extent and G-buffer.
//!
//! * **record CPU time**: wall time of the `record` call alone (the command buffer's
//!   begin, end and reset are outside the timed span), median of `records` calls
//!   after `records / 10 + 1` untimed ones; nothing is submitted.
//! * **GPU time**: the frame's timestamps from after the G-buffer to after the direct
//!   pass (binning, environment, direct), as [`crate::render::Frame::shading_ns`]
//!   measures it for the renderer. The two paths alternate frame by frame, after one
//!   warm-up frame each, so a change in the machine's load shows in both; medians and
//!   their ratio are from the one run.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::metrics::Stats;
use crate::embed::{FrameTargets, PassDesc, ShadingPass};
use crate::gbuffer::GBuffer;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::vk::{raw, Context, Image};
use crate::{Error, Result};

/// What `burnish bench embed` runs.
#[derive(Clone, Debug)]
pub struct EmbedBenchConfig {
    /// Built-in scene name (`default` in the measurement).
    pub scene: String,
    /// Frame width (1024 in the measurement).
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Timed `record` calls.
    pub records: usize,
    /// Timed GPU frames per path.
    pub frames: usize,
}

/// The measured figures.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EmbedReport {
    /// The device and driver.
    pub device: String,
    /// Scene name.
    pub scene: String,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// CPU time of one `record`, µs.
    pub record_us: Stats,
    /// GPU time of a frame through the embedding API, ms.
    pub embed_gpu_ms: Stats,
    /// GPU time of a frame through `Renderer::shade_gbuffer`, ms.
    pub renderer_gpu_ms: Stats,
    /// `embed_gpu_ms.median / renderer_gpu_ms.median`.
    pub gpu_ratio: f64,
}

impl EmbedReport {
    /// The report as a Markdown section.
    pub fn markdown(&self) -> String {
        let row = |what: &str, unit: &str, s: &Stats| {
            format!(
                "| {what} | {:.2} {unit} | {:.2}–{:.2} | {} |\n",
                s.median,
                s.min,
                s.max,
                s.runs.len()
            )
        };
        format!(
            "# Embedding benchmark\n\n{}, `{}` scene at {}×{}.\n\n| measure | median | min–max | runs |\n|---|---:|---:|---:|\n{}{}{}\nGPU time ratio embedding / renderer: {:.3} (medians of alternating frames; record CPU target ≤ 50 µs at 1024×1024).\n",
            self.device,
            self.scene,
            self.width,
            self.height,
            row("`ShadingPass::record` CPU time", "µs", &self.record_us),
            row("GPU frame, embedding API", "ms", &self.embed_gpu_ms),
            row("GPU frame, `Renderer`", "ms", &self.renderer_gpu_ms),
            self.gpu_ratio
        )
    }
}

/// Runs the benchmark on `ctx`.
pub fn run_embed(ctx: &Context, cfg: &EmbedBenchConfig) -> Result<EmbedReport> {
    if cfg.records == 0 || cfg.frames == 0 {
        return Err(Error::InvalidArgument(
            "the embedding benchmark needs at least one record call and one frame".into(),
        ));
    }
    let mut scene = Scene::builtin(&cfg.scene, None)?;
    scene.width = cfg.width;
    scene.height = cfg.height;
    scene.validate()?;
    let renderer = Renderer::new(ctx)?;
    let result = with_renderer(ctx, cfg, &scene, &renderer);
    renderer.destroy(ctx);
    result
}

fn with_renderer(
    ctx: &Context,
    cfg: &EmbedBenchConfig,
    scene: &Scene,
    renderer: &Renderer,
) -> Result<EmbedReport> {
    let (w, h) = (scene.width, scene.height);
    let cpu = renderer.render(ctx, scene)?.gbuffer;
    let gbuffer = GBuffer::new(ctx, w, h)?;
    let result = gbuffer.upload(ctx, &cpu).and_then(|()| {
        let output = Image::new_2d(ctx, w, h, raw::Format::R32G32B32A32_SFLOAT, "bench out")?;
        let r = with_images(ctx, cfg, scene, renderer, &gbuffer, &output);
        output.destroy(ctx);
        r
    });
    gbuffer.destroy(ctx);
    result
}

fn with_images(
    ctx: &Context,
    cfg: &EmbedBenchConfig,
    scene: &Scene,
    renderer: &Renderer,
    gbuffer: &GBuffer,
    output: &Image,
) -> Result<EmbedReport> {
    let targets = FrameTargets::of_images(gbuffer, output);
    let mut desc = PassDesc::new(scene);
    desc.timestamps = true;
    desc.frames_in_flight = 1;
    let mut pass = ShadingPass::new(ctx, &desc)?;
    let result = measure(ctx, cfg, scene, renderer, gbuffer, &targets, &mut pass);
    pass.destroy(ctx);
    result
}

fn measure(
    ctx: &Context,
    cfg: &EmbedBenchConfig,
    scene: &Scene,
    renderer: &Renderer,
    gbuffer: &GBuffer,
    targets: &FrameTargets,
    pass: &mut ShadingPass,
) -> Result<EmbedReport> {
    let record_us = time_records(ctx, cfg.records, targets, pass)?;
    let embed_frame = |pass: &mut ShadingPass| -> Result<f64> {
        ctx.one_shot("bench.embed", |cmd| pass.record(ctx, cmd, 0, targets, None))?;
        let t = pass.stage_times(ctx, 0)?.ok_or_else(|| {
            Error::InvalidArgument("the pass was created without timestamps".into())
        })?;
        Ok(t.total() * 1e-6)
    };
    let renderer_frame = || -> Result<f64> {
        Ok(renderer
            .shade_gbuffer(ctx, scene, gbuffer, None)?
            .frame
            .shading_ns
            * 1e-6)
    };
    // One warm-up frame each (pipeline caches, first-touch of the buffers).
    embed_frame(pass)?;
    renderer_frame()?;
    let mut embed = Vec::with_capacity(cfg.frames);
    let mut standalone = Vec::with_capacity(cfg.frames);
    for _ in 0..cfg.frames {
        embed.push(embed_frame(pass)?);
        standalone.push(renderer_frame()?);
    }
    let embed_gpu_ms = Stats::of(&embed);
    let renderer_gpu_ms = Stats::of(&standalone);
    Ok(EmbedReport {
        device: super::harness::Machine::detect(ctx).line(),
        scene: cfg.scene.clone(),
        width: scene.width,
        height: scene.height,
        gpu_ratio: embed_gpu_ms.median / renderer_gpu_ms.median,
        record_us,
        embed_gpu_ms,
        renderer_gpu_ms,
    })
}

/// Median CPU time of `record` into a command buffer of its own, never submitted.
fn time_records(
    ctx: &Context,
    records: usize,
    targets: &FrameTargets,
    pass: &mut ShadingPass,
) -> Result<Stats> {
    use crate::error::VkResultExt;
    let d = ctx.device();
    // SAFETY: valid device and queue family; the pool is destroyed below, after the
    // last use of its command buffer, which is never submitted.
    let pool = unsafe {
        d.create_command_pool(
            &raw::CommandPoolCreateInfo::default()
                .flags(raw::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
                .queue_family_index(ctx.queue_family()),
            None,
        )
    }
    .vk("creating the benchmark's command pool")?;
    let result = (|| {
        // SAFETY: `pool` is a live pool of this device.
        let cmd = unsafe {
            d.allocate_command_buffers(
                &raw::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .command_buffer_count(1),
            )
        }
        .vk("allocating the benchmark's command buffer")?[0];
        let warm = records / 10 + 1;
        let mut us = Vec::with_capacity(records);
        for i in 0..warm + records {
            // SAFETY: `cmd` is never submitted, so it may be begun, ended and reset.
            unsafe { d.begin_command_buffer(cmd, &raw::CommandBufferBeginInfo::default()) }
                .vk("beginning the benchmark's command buffer")?;
            let started = Instant::now();
            let recorded = pass.record(ctx, cmd, i as u64, targets, None);
            let elapsed = started.elapsed();
            // SAFETY: as above.
            unsafe { d.end_command_buffer(cmd) }.vk("ending the benchmark's command buffer")?;
            // SAFETY: as above.
            unsafe { d.reset_command_buffer(cmd, raw::CommandBufferResetFlags::empty()) }
                .vk("resetting the benchmark's command buffer")?;
            recorded?;
            if i >= warm {
                us.push(elapsed.as_secs_f64() * 1e6);
            }
        }
        Ok(Stats::of(&us))
    })();
    // SAFETY: nothing recorded into the pool's buffer was submitted.
    unsafe { d.destroy_command_pool(pool, None) };
    result
}
