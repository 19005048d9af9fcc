//! What the frame plan saves (`burnish bench plan`): planned frames (specialized
//! pipelines over binned tiles) against the uber shaders, a one-BRDF scene against a
//! shader written by hand for that BRDF, and pipeline creation with a cold and a warm
//! on-disk pipeline cache.
//!
//! Times are GPU timestamps of the shading stages (G-buffer generation excluded):
//! median, min and max of `runs` frames after one warm-up frame. Each comparison runs
//! both sides in the same process, one after the other, on the same G-buffer.

use std::time::{Duration, Instant};

use crate::brdf::{BrdfKind, Material};
use crate::env::{EnvMap, GpuEnvironment};
use crate::gbuffer::{CpuGBuffer, GBuffer};
use crate::gpu::GpuView;
use crate::pass::environment::{EnvSettings, Strategy};
use crate::pass::tiles::TileBins;
use crate::pass::{direct, Coverage, SceneTables};
use crate::plan::PlanMode;
use crate::render::{Environment, Frame, Rendered, Renderer, StageTimes};
use crate::scene::Scene;
use crate::vk::{raw, ComputePipeline, Context, ContextOptions, GpuTimer, Image};
use crate::{Error, Result};

/// The hand-written one-BRDF baseline shader.
pub const HANDWRITTEN_SHADER: &str = "bench/direct_blinn_phong.comp";

/// What `burnish bench plan` runs.
#[derive(Clone, Debug)]
pub struct PlanBenchConfig {
    /// Frame width, 1024 in the measurement.
    pub size: u32,
    /// Frame height (`size` for a square frame; scripts/gpu-bench.sh runs 1920×1080).
    pub height: u32,
    /// Environment strategy and samples of the mixed case (fis, 40).
    pub env: EnvSettings,
    /// The environment map of the mixed case.
    pub map: EnvMap,
    /// Its name, for the report.
    pub map_name: String,
    /// Timed frames per case, after one warm-up frame.
    pub runs: usize,
}

/// Median and range of a case's timed frames, ms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Median, ms.
    pub median: f64,
    /// Fastest, ms.
    pub min: f64,
    /// Slowest, ms.
    pub max: f64,
}

impl Timing {
    fn of(ms: Vec<f64>) -> Timing {
        let s = super::metrics::Stats::of(&ms);
        Timing {
            median: s.median,
            min: s.min,
            max: s.max,
        }
    }
}

/// One measured side of a comparison.
#[derive(Clone, Debug)]
pub struct PlanCase {
    /// What ran.
    pub name: String,
    /// Shading GPU time.
    pub gpu: Timing,
    /// Median of each stage, ms.
    pub stages_ms: StageTimes,
}

/// A comparison: a candidate against its baseline, with the worst relative pixel
/// difference between their images.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// What is compared.
    pub title: String,
    /// The planned side.
    pub candidate: PlanCase,
    /// The side it is measured against.
    pub baseline: PlanCase,
    /// Worst |a − b| / max(|a|, |b|, 1e-6 · peak) over all channels.
    pub worst_relative_difference: f64,
    /// What the issue asks of the ratio, for people.
    pub target: String,
}

impl Comparison {
    /// Baseline median / candidate median (> 1: the candidate is faster).
    pub fn speedup(&self) -> f64 {
        self.baseline.gpu.median / self.candidate.gpu.median
    }
}

/// Pipeline creation of a planned frame of the mixed case on a fresh context.
#[derive(Clone, Debug)]
pub struct CreationCase {
    /// `cold` or `warm`.
    pub cache: &'static str,
    /// Bytes of saved pipeline-cache data the context started from.
    pub cache_bytes_loaded: usize,
    /// naga GLSL → SPIR-V, ms.
    pub naga_ms: f64,
    /// Driver pipeline creation, ms.
    pub driver_ms: f64,
    /// Wall time of the first frame (which includes any compilation a driver defers
    /// to first use), ms.
    pub first_frame_ms: f64,
    /// Wall time of the second frame, ms.
    pub second_frame_ms: f64,
}

/// Everything `burnish bench plan` measured.
#[derive(Clone, Debug)]
pub struct PlanBenchReport {
    /// The comparisons.
    pub comparisons: Vec<Comparison>,
    /// Cold and warm pipeline creation.
    pub creation: Vec<CreationCase>,
}

fn worst_relative(a: &Frame, b: &Frame) -> f64 {
    let peak = a
        .pixels
        .iter()
        .flat_map(|p| p[..3].iter())
        .fold(0.0f32, |m, &v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..4 {
            let d = (x[c] - y[c]).abs();
            let rel = if d == 0.0 {
                0.0
            } else {
                d / x[c].abs().max(y[c].abs()).max(1e-6 * peak)
            };
            worst = worst.max(if rel.is_nan() { f32::INFINITY } else { rel } as f64);
        }
    }
    worst
}

/// Renders `runs` + 1 frames; returns the last frame and the case.
fn time_frames(
    name: &str,
    runs: usize,
    mut frame: impl FnMut() -> Result<Rendered>,
) -> Result<(Frame, PlanCase)> {
    frame()?;
    let mut rendered = Vec::with_capacity(runs);
    for _ in 0..runs {
        rendered.push(frame()?);
    }
    let stage = |f: fn(&StageTimes) -> f64| {
        Timing::of(rendered.iter().map(|r| f(&r.stage_ns) * 1e-6).collect()).median
    };
    let case = PlanCase {
        name: name.into(),
        gpu: Timing::of(rendered.iter().map(|r| r.frame.shading_ns * 1e-6).collect()),
        stages_ms: StageTimes {
            binning: stage(|s| s.binning),
            environment: stage(|s| s.environment),
            direct: stage(|s| s.direct),
        },
    };
    let last = rendered
        .pop()
        .ok_or_else(|| Error::InvalidArgument("bench plan needs ≥ 1 run".into()))?;
    Ok((last.frame, case))
}

/// Planned against uber on `scene`, lit by `env` if given.
fn planned_vs_uber(
    ctx: &Context,
    title: &str,
    target: &str,
    scene: &Scene,
    env: Option<Environment>,
    runs: usize,
) -> Result<Comparison> {
    let mut sides = Vec::new();
    for mode in [PlanMode::Planned, PlanMode::Uber] {
        let mut r = match &env {
            Some(e) => Renderer::with_environment(ctx, e.settings.strategy)?,
            None => Renderer::new(ctx)?,
        };
        r.set_mode(mode);
        let measured = time_frames(mode.name(), runs, || r.render_lit(ctx, scene, env));
        r.destroy(ctx);
        sides.push(measured?);
    }
    let (base_frame, baseline) = sides
        .pop()
        .ok_or(Error::InvalidArgument("no side".into()))?;
    let (frame, candidate) = sides
        .pop()
        .ok_or(Error::InvalidArgument("no side".into()))?;
    Ok(Comparison {
        title: title.into(),
        worst_relative_difference: worst_relative(&frame, &base_frame),
        candidate,
        baseline,
        target: target.into(),
    })
}

/// The hand-written Blinn–Phong direct pass on an uploaded G-buffer, timed.
fn handwritten(
    ctx: &Context,
    scene: &Scene,
    cpu: &CpuGBuffer,
    runs: usize,
) -> Result<(Frame, PlanCase)> {
    let words = crate::shader::compile(HANDWRITTEN_SHADER, &Default::default())?;
    let pipeline = ComputePipeline::new(
        ctx,
        HANDWRITTEN_SHADER,
        &words,
        crate::shader::compile::ENTRY,
        &direct::BINDINGS,
        direct::PUSH_SIZE,
        &[],
    )?;
    let result = handwritten_with(ctx, &pipeline, scene, cpu, runs);
    pipeline.destroy(ctx);
    result
}

fn handwritten_with(
    ctx: &Context,
    pipeline: &ComputePipeline,
    scene: &Scene,
    cpu: &CpuGBuffer,
    runs: usize,
) -> Result<(Frame, PlanCase)> {
    let (w, h) = (cpu.width, cpu.height);
    let gbuffer = GBuffer::new(ctx, w, h)?;
    let tables = match SceneTables::new(ctx, &scene.materials, &scene.lights) {
        Ok(t) => t,
        Err(e) => {
            gbuffer.destroy(ctx);
            return Err(e);
        }
    };
    let result = (|| {
        let tiles = TileBins::new(ctx, w, h)?;
        let result = (|| {
            let output = Image::new_2d(
                ctx,
                w,
                h,
                raw::Format::R32G32B32A32_SFLOAT,
                "bench.handwritten",
            )?;
            let result = (|| {
                let timer = GpuTimer::new(ctx, 2, "bench.handwritten")?;
                let result = time_handwritten(
                    ctx, pipeline, scene, cpu, runs, &gbuffer, &tables, &tiles, &output, &timer,
                );
                timer.destroy(ctx);
                result
            })();
            output.destroy(ctx);
            result
        })();
        tiles.destroy(ctx);
        result
    })();
    tables.destroy(ctx);
    gbuffer.destroy(ctx);
    result
}

#[allow(clippy::too_many_arguments)]
fn time_handwritten(
    ctx: &Context,
    pipeline: &ComputePipeline,
    scene: &Scene,
    cpu: &CpuGBuffer,
    runs: usize,
    gbuffer: &GBuffer,
    tables: &SceneTables,
    tiles: &TileBins,
    output: &Image,
    timer: &GpuTimer,
) -> Result<(Frame, PlanCase)> {
    let (w, h) = (cpu.width, cpu.height);
    gbuffer.upload(ctx, cpu)?;
    let view = GpuView {
        width: w,
        height: h,
        ..scene.view()
    };
    time_frames("hand-written blinn_phong", runs, || {
        ctx.one_shot("bench.handwritten", |cmd| {
            timer.reset(ctx, cmd);
            timer.write(ctx, cmd, 0)?;
            direct::record_with(
                pipeline,
                ctx,
                cmd,
                gbuffer,
                tables,
                tiles,
                &view,
                output,
                Coverage::Image(None),
            )?;
            timer.write(ctx, cmd, 1)
        })?;
        let ns = timer.elapsed_ns(ctx, 0, 1)?;
        Ok(Rendered {
            frame: Frame {
                width: w,
                height: h,
                pixels: bytemuck::pod_collect_to_vec(&output.download(ctx)?),
                shading_ns: ns,
            },
            gbuffer: CpuGBuffer::background(0, 0),
            tiles: None,
            stage_ns: StageTimes {
                direct: ns,
                ..StageTimes::default()
            },
        })
    })
}

/// A one-BRDF isotropic scene: planned against the hand-written shader.
fn one_brdf_vs_handwritten(
    ctx: &Context,
    (size, height): (u32, u32),
    runs: usize,
) -> Result<Comparison> {
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::BlinnPhong)))?;
    (scene.width, scene.height) = (size, height);
    let renderer = Renderer::new(ctx)?;
    let result = (|| {
        let cpu = renderer.render(ctx, &scene)?.gbuffer;
        let planned = time_frames("planned", runs, || {
            renderer.shade(ctx, &scene, &cpu).map(|frame| Rendered {
                stage_ns: StageTimes {
                    direct: frame.shading_ns,
                    ..StageTimes::default()
                },
                frame,
                gbuffer: CpuGBuffer::background(0, 0),
                tiles: None,
            })
        })?;
        let hand = handwritten(ctx, &scene, &cpu, runs)?;
        Ok(Comparison {
            title: format!("sphere, blinn_phong only, {size}×{height}, point lights"),
            worst_relative_difference: worst_relative(&planned.0, &hand.0),
            candidate: planned.1,
            baseline: hand.1,
            target: "planned within 10% of the hand-written shader (speedup ≥ 0.91)".into(),
        })
    })();
    renderer.destroy(ctx);
    result
}

/// Pipeline creation of the mixed case's planned frame on a fresh context using the
/// pipeline cache in `dir`.
fn creation(
    cfg: &PlanBenchConfig,
    scene: &Scene,
    dir: &std::path::Path,
    label: &'static str,
) -> Result<CreationCase> {
    let opts = ContextOptions {
        pipeline_cache_dir: Some(dir.to_path_buf()),
        ..crate::cli::context_options()
    };
    let ctx = Context::new(&opts)?;
    let env = GpuEnvironment::upload(&ctx, &cfg.map)?;
    let result = (|| {
        let renderer = Renderer::with_environment(&ctx, cfg.env.strategy)?;
        let lit = Some(Environment {
            map: &env,
            settings: cfg.env,
        });
        let measured = (|| {
            let t0 = Instant::now();
            renderer.render_lit(&ctx, scene, lit)?;
            let first = t0.elapsed();
            let t1 = Instant::now();
            renderer.render_lit(&ctx, scene, lit)?;
            Ok::<(Duration, Duration), Error>((first, t1.elapsed()))
        })();
        let (naga, driver) = renderer.pipeline_times();
        renderer.destroy(&ctx);
        let (first, second) = measured?;
        Ok(CreationCase {
            cache: label,
            cache_bytes_loaded: ctx.pipeline_cache_loaded_bytes(),
            naga_ms: naga.as_secs_f64() * 1e3,
            driver_ms: driver.as_secs_f64() * 1e3,
            first_frame_ms: first.as_secs_f64() * 1e3,
            second_frame_ms: second.as_secs_f64() * 1e3,
        })
    })();
    env.destroy(&ctx);
    // Dropping the context saves the cache for the warm run.
    drop(ctx);
    result
}

/// Runs the plan benchmark; `progress` is told what starts.
pub fn run_plan(
    ctx: &Context,
    cfg: &PlanBenchConfig,
    mut progress: impl FnMut(&str),
) -> Result<PlanBenchReport> {
    if cfg.runs == 0 || cfg.size == 0 || cfg.height == 0 {
        return Err(Error::InvalidArgument(
            "bench plan needs size ≥ 1, height ≥ 1 and runs ≥ 1".into(),
        ));
    }
    cfg.env.validate()?;
    let mut scene = Scene::builtin("default", None)?;
    (scene.width, scene.height) = (cfg.size, cfg.height);
    let env = if cfg.env.strategy == Strategy::Prefiltered {
        GpuEnvironment::upload_with_prefiltered(ctx, &cfg.map)?
    } else {
        GpuEnvironment::upload(ctx, &cfg.map)?
    };
    let mut comparisons = Vec::new();
    let result = (|| {
        progress("default scene: point lights + environment, planned and uber");
        comparisons.push(planned_vs_uber(
            ctx,
            &format!(
                "default scene (8 BRDFs + background), {0}×{4}, point lights + {1} N={2} ({3})",
                cfg.size,
                cfg.env.strategy.name(),
                cfg.env.samples,
                cfg.map_name,
                cfg.height
            ),
            "planned ≥ 2× faster (speedup ≥ 2)",
            &scene,
            Some(Environment {
                map: &env,
                settings: cfg.env,
            }),
            cfg.runs,
        )?);
        progress("default scene: point lights only, planned and uber");
        comparisons.push(planned_vs_uber(
            ctx,
            &format!(
                "default scene, {}×{}, point lights only",
                cfg.size, cfg.height
            ),
            "(no target; for reference)",
            &scene,
            None,
            cfg.runs,
        )?);
        progress("one isotropic BRDF: planned and hand-written");
        comparisons.push(one_brdf_vs_handwritten(
            ctx,
            (cfg.size, cfg.height),
            cfg.runs,
        )?);
        Ok::<(), Error>(())
    })();
    env.destroy(ctx);
    result?;
    progress("pipeline creation, cold and warm cache");
    let dir = std::env::temp_dir().join(format!("burnish-bench-plan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cold = creation(cfg, &scene, &dir, "cold");
    let warm = cold
        .as_ref()
        .ok()
        .map(|_| creation(cfg, &scene, &dir, "warm"));
    let _ = std::fs::remove_dir_all(&dir);
    let creation = vec![
        cold?,
        warm.ok_or(Error::InvalidArgument("no warm run".into()))??,
    ];
    Ok(PlanBenchReport {
        comparisons,
        creation,
    })
}

impl PlanBenchReport {
    /// The report as Markdown tables.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| case | side | GPU ms (median) | min–max | binning | environment | direct | speedup | worst rel. diff | target |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n",
        );
        for c in &self.comparisons {
            for (side, p) in [("candidate", &c.candidate), ("baseline", &c.baseline)] {
                let (speedup, diff, target) = if side == "candidate" {
                    (
                        format!("{:.2}×", c.speedup()),
                        format!("{:.1e}", c.worst_relative_difference),
                        c.target.as_str(),
                    )
                } else {
                    (String::new(), String::new(), "")
                };
                s.push_str(&format!(
                    "| {} | {} | {:.2} | {:.2}–{:.2} | {:.2} | {:.2} | {:.2} | {speedup} | {diff} | {target} |\n",
                    c.title,
                    p.name,
                    p.gpu.median,
                    p.gpu.min,
                    p.gpu.max,
                    p.stages_ms.binning,
                    p.stages_ms.environment,
                    p.stages_ms.direct,
                ));
            }
        }
        s.push_str("\nPipeline creation of the planned mixed frame on a fresh context:\n\n| pipeline cache | bytes loaded | naga ms | driver ms | first frame ms | second frame ms |\n|---|---:|---:|---:|---:|---:|\n");
        for c in &self.creation {
            s.push_str(&format!(
                "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} |\n",
                c.cache,
                c.cache_bytes_loaded,
                c.naga_ms,
                c.driver_ms,
                c.first_frame_ms,
                c.second_frame_ms
            ));
        }
        s
    }
}
