//! `burnish bench gltf`: a glTF scene's frame on this device, stage by stage: the
//! raster G-buffer pass ([`crate::gbuffer::raster`]) and the shading passes per
//! environment strategy, GPU timestamps, the median of `runs` frames after a warm-up.
//!
//! Each strategy has two rows on the same geometry: per-material (the raster pipeline
//! without the per-pixel material attachments, the shading variants with
//! `PER_PIXEL_MATERIAL = 0`: the material table's parameters) and per-pixel (the
//! attachments written, `PER_PIXEL_MATERIAL = 1`), their frames alternating so both see
//! the same machine load.

use std::path::PathBuf;

use serde::Serialize;

use super::metrics::Stats;
use crate::env::{EnvMap, GpuEnvironment};
use crate::gbuffer::raster::RasterGBufferPass;
use crate::pass::environment::{EnvSettings, Strategy};
use crate::render::{Environment, Renderer};
use crate::scene::gltf::{load, LoadOptions};
use crate::vk::Context;
use crate::{Error, Result};

/// What to measure.
pub struct GltfBenchConfig {
    /// The `.gltf` or `.glb`.
    pub file: PathBuf,
    /// Frame size.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The environment map, and its name for the report.
    pub map: EnvMap,
    /// Its name in the report.
    pub map_name: String,
    /// Strategies, in report order (not `split` or `reference`).
    pub strategies: Vec<Strategy>,
    /// Samples per pixel.
    pub samples: u32,
    /// Timed frames per strategy, after one warm-up.
    pub runs: usize,
}

/// One strategy's times (ms), per-material or per-pixel.
#[derive(Clone, Debug, Serialize)]
pub struct GltfCase {
    /// The strategy.
    pub strategy: String,
    /// `per-material` or `per-pixel` ([`PARAMETERS`]).
    pub parameters: String,
    /// Raster G-buffer pass (draws and the copies into the G-buffer).
    pub raster: Stats,
    /// Shading passes.
    pub shading: Stats,
    /// Both, per frame.
    pub frame: Stats,
}

/// The measurements.
#[derive(Clone, Debug, Serialize)]
pub struct GltfBenchReport {
    /// The file, as given.
    pub file: String,
    /// Triangles and draws of the loaded mesh.
    pub triangles: usize,
    /// Draws.
    pub draws: usize,
    /// Frame size.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// Timed frames per case.
    pub runs: usize,
    /// The map's name.
    pub map: String,
    /// Per strategy.
    pub cases: Vec<GltfCase>,
}

/// The two ways a case's frame gets its material parameters, in row order: the
/// material table alone, or the per-pixel images.
pub const PARAMETERS: [&str; 2] = ["per-material", "per-pixel"];

/// Renders the file's frame `runs + 1` times per strategy and per [`PARAMETERS`]
/// (alternating, lit by the map alone, as `burnish render FILE --env MAP` with a file
/// without lights) and keeps the GPU times of the last `runs`.
pub fn run(
    ctx: &Context,
    cfg: &GltfBenchConfig,
    mut progress: impl FnMut(&str),
) -> Result<GltfBenchReport> {
    if cfg.runs == 0 || cfg.width == 0 || cfg.height == 0 || cfg.strategies.is_empty() {
        return Err(Error::InvalidArgument(
            "bench gltf needs a size ≥ 1, runs ≥ 1 and at least one strategy".into(),
        ));
    }
    for s in &cfg.strategies {
        if matches!(
            s,
            Strategy::Split | Strategy::SplitTable | Strategy::Reference
        ) {
            return Err(Error::InvalidArgument(format!(
                "bench gltf times one-pass strategies; '{}' is not one",
                s.name()
            )));
        }
        EnvSettings::new(*s, cfg.samples).validate()?;
    }
    let loaded = load(
        &cfg.file,
        &LoadOptions {
            camera: None,
            size: Some((cfg.width, cfg.height)),
        },
    )?;
    let raster = RasterGBufferPass::new(ctx)?;
    let map = match GpuEnvironment::upload_with_prefiltered(ctx, &cfg.map) {
        Ok(m) => m,
        Err(e) => {
            raster.destroy(ctx);
            return Err(e);
        }
    };
    let result = (|| {
        let mut cases = Vec::new();
        for &strategy in &cfg.strategies {
            progress(strategy.name());
            let renderer = Renderer::with_environment(ctx, strategy)?;
            let env = Environment {
                map: &map,
                settings: EnvSettings::new(strategy, cfg.samples),
            };
            let mut times = [Vec::new(), Vec::new()];
            let timed = (0..=cfg.runs).try_for_each(|_| {
                for (pixel, t) in times.iter_mut().enumerate() {
                    let f = renderer.render_mesh_with(
                        ctx,
                        &raster,
                        &loaded.scene,
                        &loaded.mesh,
                        Some(env),
                        pixel == 1,
                    )?;
                    t.push((f.raster_ns * 1e-6, f.rendered.frame.shading_ns * 1e-6));
                }
                Ok::<(), Error>(())
            });
            renderer.destroy(ctx);
            timed?;
            for (times, parameters) in times.iter().zip(PARAMETERS) {
                // The first frame compiles and warms up.
                let t = &times[1..];
                cases.push(GltfCase {
                    strategy: strategy.name().to_string(),
                    parameters: parameters.to_string(),
                    raster: Stats::of(&t.iter().map(|x| x.0).collect::<Vec<_>>()),
                    shading: Stats::of(&t.iter().map(|x| x.1).collect::<Vec<_>>()),
                    frame: Stats::of(&t.iter().map(|x| x.0 + x.1).collect::<Vec<_>>()),
                });
            }
        }
        Ok(cases)
    })();
    map.destroy(ctx);
    raster.destroy(ctx);
    Ok(GltfBenchReport {
        file: cfg.file.display().to_string(),
        triangles: loaded.mesh.indices.len() / 3,
        draws: loaded.mesh.draws.len(),
        width: cfg.width,
        height: cfg.height,
        samples: cfg.samples,
        runs: cfg.runs,
        map: cfg.map_name.clone(),
        cases: result?,
    })
}

impl GltfBenchReport {
    /// The table: per strategy and [`PARAMETERS`], median (min–max) ms of each stage
    /// and the frame, then the per-pixel / per-material ratios of the medians.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "{} ({} triangles, {} draws) at {}×{}, lit by {} alone, N = {}; GPU timestamps, \
             median (min–max) of {} frames after a warm-up, ms; per-material and per-pixel \
             frames alternate.\n\n\
             | strategy | parameters | raster G-buffer | shading | whole frame |\n\
             |---|---|---:|---:|---:|\n",
            self.file,
            self.triangles,
            self.draws,
            self.width,
            self.height,
            self.map,
            self.samples,
            self.runs
        );
        let cell = |x: &Stats| format!("{:.1} ({:.1}–{:.1})", x.median, x.min, x.max);
        for c in &self.cases {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                c.strategy,
                c.parameters,
                cell(&c.raster),
                cell(&c.shading),
                cell(&c.frame)
            ));
        }
        s.push_str(
            "\nper-pixel / per-material, ratio of the medians:\n\n\
             | strategy | raster G-buffer | shading | whole frame |\n|---|---:|---:|---:|\n",
        );
        for pair in self.cases.chunks_exact(2) {
            let r = |f: fn(&GltfCase) -> &Stats| f(&pair[1]).median / f(&pair[0]).median;
            s.push_str(&format!(
                "| {} | {:.3} | {:.3} | {:.3} |\n",
                pair[0].strategy,
                r(|c| &c.raster),
                r(|c| &c.shading),
                r(|c| &c.frame)
            ));
        }
        s
    }
}
