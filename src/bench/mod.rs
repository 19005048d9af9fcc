//! Benchmarks that measure what accuracy costs in time, on whatever device is present.
//!
//! `burnish bench [--suite quick|full|FILE.toml]` runs a [`suite::Suite`] (the matrix
//! harness: [`harness`], [`metrics`], [`report`], [`plot`]); `burnish bench env` is the
//! older fixed environment benchmark below.
//!
//! Times are GPU timestamps around the shading pass (G-buffer generation and
//! read-back excluded): the median of `runs` dispatches after one warm-up dispatch.
//! Errors are against the converged `reference` (65,536 MIS sample pairs per pixel
//! by default, cached on disk, see [`crate::cache`]), over the pixels the object
//! covers: RMSE of linear rgb radiance, and the relative error
//! sqrt(Σ (x − ref)² / Σ ref²).

pub mod harness;
pub mod metrics;
pub mod plan;
pub mod plot;
pub mod report;
pub mod roofline;
pub mod suite;

use std::path::PathBuf;

use crate::brdf::{BrdfKind, Material};
use crate::env::{EnvMap, GpuEnvironment};
use crate::gbuffer::BACKGROUND_ID;
use crate::pass::environment::{EnvSettings, Strategy};
use crate::render::{Environment, Frame, Renderer};
use crate::scene::Scene;
use crate::vk::Context;
use crate::{Error, Result};

/// What `burnish bench env` runs.
#[derive(Clone, Debug)]
pub struct EnvBenchConfig {
    /// Environment maps (equirect .hdr/.exr).
    pub maps: Vec<PathBuf>,
    /// Image size (square).
    pub size: u32,
    /// Sample counts N.
    pub samples: Vec<u32>,
    /// Samples per pixel of the reference.
    pub reference_samples: u32,
    /// Timed dispatches per case (after one warm-up).
    pub runs: usize,
}

/// The materials of the environment benchmark: anisotropic GGX (αx 0.05, αy 0.3)
/// and Ward with the same roughnesses.
pub fn bench_materials() -> Vec<Material> {
    let mut ggx = Material::new(BrdfKind::GgxAniso);
    (ggx.params.alpha_x, ggx.params.alpha_y) = (0.05, 0.3);
    let mut ward = Material::new(BrdfKind::Ward);
    (ward.params.alpha_x, ward.params.alpha_y) = (0.05, 0.3);
    vec![ggx, ward]
}

/// One measured case.
#[derive(Clone, Debug)]
pub struct EnvCase {
    /// Map file name.
    pub map: String,
    /// BRDF name.
    pub brdf: &'static str,
    /// Strategy name.
    pub strategy: &'static str,
    /// Samples per pixel (0 for `prefiltered`, which takes none).
    pub samples: u32,
    /// Median GPU time of the shading pass, ms.
    pub gpu_ms: f64,
    /// Smallest and largest of the timed runs, ms.
    pub gpu_ms_range: (f64, f64),
    /// Pipeline creation time, ms.
    pub pipeline_ms: f64,
    /// RMSE against the reference.
    pub rmse: f64,
    /// Relative error against the reference.
    pub rel: f64,
}

/// Error of `x` against `reference` over the covered pixels: (RMSE, relative error).
pub fn errors(x: &Frame, reference: &Frame, covered: &[bool]) -> (f64, f64) {
    let (mut se, mut sr, mut n) = (0.0, 0.0, 0usize);
    for ((a, r), &c) in x.pixels.iter().zip(&reference.pixels).zip(covered) {
        if !c {
            continue;
        }
        for k in 0..3 {
            let d = a[k] as f64 - r[k] as f64;
            se += d * d;
            sr += (r[k] as f64).powi(2);
            n += 1;
        }
    }
    (
        (se / n.max(1) as f64).sqrt(),
        (se / sr.max(f64::MIN_POSITIVE)).sqrt(),
    )
}

/// Runs the environment benchmark; `progress` is told about each case as it finishes.
pub fn run_env(
    ctx: &Context,
    cfg: &EnvBenchConfig,
    mut progress: impl FnMut(&EnvCase),
) -> Result<Vec<EnvCase>> {
    if cfg.runs == 0 || cfg.samples.is_empty() || cfg.maps.is_empty() {
        return Err(Error::InvalidArgument(
            "bench env needs ≥ 1 map, sample count and run".into(),
        ));
    }
    let mut cases = Vec::new();
    for path in &cfg.maps {
        let (map, report) = EnvMap::load(path)?;
        if let Some(w) = report.warning(&path.display().to_string()) {
            eprintln!("{w}");
        }
        let map_name = path.file_name().map_or_else(
            || path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        let env = GpuEnvironment::upload_with_prefiltered(ctx, &map)?;
        let result = bench_map(ctx, cfg, &map, &map_name, &env, &mut cases, &mut progress);
        env.destroy(ctx);
        result?;
    }
    Ok(cases)
}

fn bench_map(
    ctx: &Context,
    cfg: &EnvBenchConfig,
    map: &EnvMap,
    map_name: &str,
    env: &GpuEnvironment,
    cases: &mut Vec<EnvCase>,
    progress: &mut impl FnMut(&EnvCase),
) -> Result<()> {
    for material in bench_materials() {
        let mut scene = Scene::builtin("sphere", Some(material))?;
        (scene.width, scene.height) = (cfg.size, cfg.size);
        scene.lights.clear();
        let reference = reference_frame(ctx, &scene, map, env, cfg.reference_samples)?;
        let plan: Vec<(Strategy, u32)> = std::iter::once((Strategy::Prefiltered, 0))
            .chain(
                [Strategy::Grid, Strategy::Mc, Strategy::Fis, Strategy::Mis]
                    .into_iter()
                    .flat_map(|s| cfg.samples.iter().map(move |&n| (s, n))),
            )
            .collect();
        for (strategy, n) in plan {
            let renderer = Renderer::with_environment(ctx, strategy)?;
            let measured = measure(ctx, &renderer, &scene, env, strategy, n.max(1), cfg.runs);
            let pipeline_ms = renderer
                .environment_creation_time()
                .map_or(0.0, |d| d.as_secs_f64() * 1e3);
            renderer.destroy(ctx);
            let (frame, times, covered) = measured?;
            let (rmse, rel) = errors(&frame, &reference, &covered);
            let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = times.iter().copied().fold(0.0, f64::max);
            let case = EnvCase {
                map: map_name.to_string(),
                brdf: material.kind.name(),
                strategy: strategy.name(),
                samples: n,
                gpu_ms: metrics::Stats::of(&times).median,
                gpu_ms_range: (lo, hi),
                pipeline_ms,
                rmse,
                rel,
            };
            progress(&case);
            cases.push(case);
        }
    }
    Ok(())
}

type Measured = (Frame, Vec<f64>, Vec<bool>);

fn measure(
    ctx: &Context,
    renderer: &Renderer,
    scene: &Scene,
    env: &GpuEnvironment,
    strategy: Strategy,
    n: u32,
    runs: usize,
) -> Result<Measured> {
    let settings = EnvSettings::new(strategy, n);
    let lit = Some(Environment { map: env, settings });
    // Warm-up: the first dispatch pays for LLVM's lazy work on lavapipe.
    let first = renderer.render_lit(ctx, scene, lit)?;
    let covered = first
        .gbuffer
        .material
        .iter()
        .map(|&m| m != BACKGROUND_ID)
        .collect();
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        times.push(renderer.render_lit(ctx, scene, lit)?.frame.shading_ns * 1e-6);
    }
    Ok((first.frame, times, covered))
}

fn reference_frame(
    ctx: &Context,
    scene: &Scene,
    map: &EnvMap,
    env: &GpuEnvironment,
    samples: u32,
) -> Result<Frame> {
    crate::cache::reference(ctx, None, scene, map, env, samples).map(|(f, _)| f)
}

/// The cases as a Markdown table.
pub fn markdown(cases: &[EnvCase]) -> String {
    let mut s = String::from(
        "| map | BRDF | strategy | N | GPU ms (median) | min–max | RMSE | rel. error |\n|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for c in cases {
        let n = if c.samples == 0 {
            "–".to_string()
        } else {
            c.samples.to_string()
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.2} | {:.2}–{:.2} | {:.4} | {:.4} |\n",
            c.map,
            c.brdf,
            c.strategy,
            n,
            c.gpu_ms,
            c.gpu_ms_range.0,
            c.gpu_ms_range.1,
            c.rmse,
            c.rel
        ));
    }
    s
}

/// The cases as CSV.
pub fn csv(cases: &[EnvCase]) -> String {
    let mut s = String::from("map,brdf,strategy,samples,gpu_ms_median,gpu_ms_min,gpu_ms_max,pipeline_ms,rmse,rel_error\n");
    for c in cases {
        s.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.2},{:.6e},{:.6e}\n",
            c.map,
            c.brdf,
            c.strategy,
            c.samples,
            c.gpu_ms,
            c.gpu_ms_range.0,
            c.gpu_ms_range.1,
            c.pipeline_ms,
            c.rmse,
            c.rel
        ));
    }
    s
}
