//! `burnish bench factor`: what factoring a BRDF (McCool, Ang & Ahmad 2001; the method
//! and its error measure: [`crate::factor`]) costs and buys.
//!
//! For each source (the analytic BRDFs and Poulin–Fournier, default parameters):
//! - the relative cos-weighted L2 error of the factored form against the source
//!   ([`factor::estimate`], 2¹⁸ pairs, with its standard error) at each map size, with the factorization's
//!   wall time (not cached: the time is the measurement) and CG iterations;
//! - GPU time per pixel of the direct pass on the sphere (`frame`², both sides through
//!   the uber shader, since a factored scene always runs it, see [`crate::plan`]),
//!   median of `runs` frames after a warm-up (the two materials' frames interleaved), with
//!   1 and 8 point lights: the factored
//!   kind (maps of `maps`²) against direct evaluation of the same BRDF (Poulin–Fournier
//!   has no GPU form, so only its factored time).
//!
//! The outputs are `factor.json`, `factor.csv`, `factor.md` and the plots
//! `factor_error.png` and `factor_time.png`; `--write-docs DIR` puts the Markdown and the
//! error plot into DIR/results.md as one section between [`BEGIN`] and [`END`], which
//! the suite's report writer keeps ([`keep_section`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::bench::plot::{self, Chart, Series};
use crate::brdf::{factorized, BrdfKind, Material};
use crate::factor::{self, Options};
use crate::gbuffer::BACKGROUND_ID;
use crate::plan::PlanMode;
use crate::render::Renderer;
use crate::scene::{Light, Scene};
use crate::vk::Context;
use crate::{Error, Result};

/// The first line of the docs/results.md section this benchmark owns.
pub const BEGIN: &str = "<!-- factor:begin -->";
/// Its last line.
pub const END: &str = "<!-- factor:end -->";

/// What to measure.
#[derive(Clone, Debug, Serialize)]
pub struct FactorBenchConfig {
    /// Source names (analytic BRDFs, `poulin_fournier`).
    pub sources: Vec<String>,
    /// Map sizes N of the error table.
    pub sizes: Vec<usize>,
    /// Map size of the GPU timing.
    pub maps: usize,
    /// Side of the square sphere frame of the GPU timing.
    pub frame: u32,
    /// Timed frames per case, after one warm-up.
    pub runs: usize,
    /// Direction pairs of the error estimate.
    pub error_pairs: usize,
}

impl FactorBenchConfig {
    /// Every analytic BRDF and Poulin–Fournier, 8² … 128², maps 32², 128² frames, 9 runs.
    pub fn full() -> FactorBenchConfig {
        let mut sources: Vec<String> = BrdfKind::ALL.iter().map(|k| k.name().to_string()).collect();
        sources.push("poulin_fournier".into());
        FactorBenchConfig {
            sources,
            sizes: vec![8, 16, 32, 64, 128],
            maps: 32,
            frame: 128,
            runs: 9,
            error_pairs: factor::ERROR_PAIRS,
        }
    }
}

/// One factorization.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorRow {
    /// Source name.
    pub source: String,
    /// Map size N.
    pub size: usize,
    /// Relative cos-weighted L2 error.
    pub error: f64,
    /// Its standard error ([`factor::estimate`]).
    pub std_error: f64,
    /// Wall time of the factorization, seconds.
    pub seconds: f64,
    /// CG iterations.
    pub iterations: usize,
}

/// One GPU timing.
#[derive(Clone, Debug, Serialize)]
pub struct TimingRow {
    /// Source name.
    pub source: String,
    /// Point lights.
    pub lights: usize,
    /// Median ns per sphere pixel of the direct pass, direct evaluation (`None` without
    /// a GPU form).
    pub direct_ns: Option<f64>,
    /// The same, factored kind.
    pub factored_ns: f64,
}

impl TimingRow {
    /// factored / direct.
    pub fn ratio(&self) -> Option<f64> {
        self.direct_ns.map(|d| self.factored_ns / d)
    }
}

/// The measurements of one run.
#[derive(Clone, Debug, Serialize)]
pub struct FactorReport {
    /// The machine, one line.
    pub machine: String,
    /// What was measured.
    pub config: FactorBenchConfig,
    /// Error and time of each factorization.
    pub errors: Vec<ErrorRow>,
    /// GPU time per pixel.
    pub timings: Vec<TimingRow>,
}

/// `n` point lights on a ring above and in front of the sphere, total intensity 10 W/sr.
pub fn ring_lights(n: usize) -> Vec<Light> {
    (0..n)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / n as f64 + 0.3;
            Light::Point {
                position: DVec3::new(3.0 * a.cos(), 2.0 + 0.2 * k as f64, 3.0 * a.sin() + 2.0),
                intensity: DVec3::splat(10.0 / n as f64),
            }
        })
        .collect()
}

/// The sphere scene of the timing: `m`, `size` pixels, `lights` ring lights.
fn timing_scene(m: Material, lights: usize, size: (u32, u32)) -> Result<Scene> {
    let mut scene = Scene::builtin("sphere", Some(m))?;
    (scene.width, scene.height) = size;
    scene.lights = ring_lights(lights);
    Ok(scene)
}

/// Median ns per sphere pixel of the direct pass of each of `materials` on the sphere
/// (`size` pixels, `lights` ring lights): one warm-up frame each, then `runs` rounds of
/// one frame per material, interleaved so that a change of load on a shared machine
/// falls on every material alike.
pub fn times_per_pixel(
    ctx: &Context,
    r: &Renderer,
    materials: &[Material],
    lights: usize,
    size: (u32, u32),
    runs: usize,
) -> Result<Vec<f64>> {
    let scenes: Vec<Scene> = materials
        .iter()
        .map(|&m| timing_scene(m, lights, size))
        .collect::<Result<_>>()?;
    let mut pixels = Vec::with_capacity(scenes.len());
    for scene in &scenes {
        let first = r.render(ctx, scene)?;
        let n = first
            .gbuffer
            .material
            .iter()
            .filter(|&&id| id != BACKGROUND_ID)
            .count();
        if n == 0 || runs == 0 {
            return Err(Error::InvalidArgument(
                "factor timing: the sphere covers no pixel, or no runs".into(),
            ));
        }
        pixels.push(n as f64);
    }
    let mut t = vec![Vec::with_capacity(runs); scenes.len()];
    for _ in 0..runs {
        for (k, scene) in scenes.iter().enumerate() {
            t[k].push(r.render(ctx, scene)?.stage_ns.direct);
        }
    }
    Ok(t.into_iter()
        .zip(pixels)
        .map(|(mut t, px)| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2] / px
        })
        .collect())
}

/// [`times_per_pixel`] of one material.
pub fn time_per_pixel(
    ctx: &Context,
    r: &Renderer,
    m: Material,
    lights: usize,
    size: (u32, u32),
    runs: usize,
) -> Result<f64> {
    Ok(times_per_pixel(ctx, r, &[m], lights, size, runs)?[0])
}

/// The direct material of a source name, if it has a GPU form.
fn direct_material(name: &str) -> Option<Material> {
    BrdfKind::from_name(name)
        .ok()
        .filter(|&k| k != BrdfKind::Factorized)
        .map(Material::new)
}

/// Runs the benchmark; `progress` hears what runs next.
pub fn run(
    ctx: &Context,
    cfg: &FactorBenchConfig,
    mut progress: impl FnMut(&str),
) -> Result<FactorReport> {
    if cfg.sources.is_empty() || cfg.sizes.is_empty() || cfg.runs == 0 {
        return Err(Error::InvalidArgument(
            "bench factor: no sources, no sizes or no runs".into(),
        ));
    }
    if let Some(&n) = cfg.sizes.iter().chain([&cfg.maps]).find(|&&n| n < 2) {
        return Err(Error::InvalidArgument(format!(
            "bench factor: map size {n} < 2"
        )));
    }
    let renderer = Renderer::with_mode(ctx, PlanMode::Uber)?;
    let result = run_with(ctx, &renderer, cfg, &mut progress);
    renderer.destroy(ctx);
    result
}

fn run_with(
    ctx: &Context,
    renderer: &Renderer,
    cfg: &FactorBenchConfig,
    progress: &mut impl FnMut(&str),
) -> Result<FactorReport> {
    let mut errors = Vec::new();
    let mut timings = Vec::new();
    let size = (cfg.frame, cfg.frame);
    for name in &cfg.sources {
        let source = factor::source_from_cli(name, &[], None)?;
        let mut timing_fact = None;
        for &n in &cfg.sizes {
            progress(&format!("{name}: factoring at {n}²"));
            let t = Instant::now();
            let f = factor::factor(source.as_ref(), &Options::new(n))?;
            let seconds = t.elapsed().as_secs_f64();
            let e = factor::error::estimate(source.as_ref(), &f, cfg.error_pairs);
            errors.push(ErrorRow {
                source: name.clone(),
                size: n,
                error: e.value,
                std_error: e.std_error,
                seconds,
                iterations: f.iterations,
            });
            if n == cfg.maps {
                timing_fact = Some(f);
            }
        }
        let f = match timing_fact {
            Some(f) => f,
            None => factor::factor_cached(source.as_ref(), &Options::new(cfg.maps))?.0,
        };
        let factored = factorized::material(std::sync::Arc::new(f.table()?));
        for lights in [1, 8] {
            progress(&format!("{name}: GPU timing, {lights} lights"));
            let mut materials = vec![factored];
            materials.extend(direct_material(name));
            let t = times_per_pixel(ctx, renderer, &materials, lights, size, cfg.runs)?;
            let (factored_ns, direct_ns) = (t[0], t.get(1).copied());
            timings.push(TimingRow {
                source: name.clone(),
                lights,
                direct_ns,
                factored_ns,
            });
        }
    }
    Ok(FactorReport {
        machine: crate::bench::harness::Machine::detect(ctx).line(),
        config: cfg.clone(),
        errors,
        timings,
    })
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl FactorReport {
    /// The error row of `source` at `size`.
    pub fn error(&self, source: &str, size: usize) -> Option<&ErrorRow> {
        self.errors
            .iter()
            .find(|r| r.source == source && r.size == size)
    }

    /// The two tables and a summary, Markdown (figures not included).
    pub fn markdown(&self) -> String {
        let c = &self.config;
        let mut s = format!(
            "{}. Error: relative cos-weighted L2 error of the factored form against the BRDF \
             ({} direction pairs drawn from a mixture of densities, default parameters; ± its \
             standard error, see `src/factor/error.rs`); in brackets the factorization's wall time \
             (uncached, one run, coarser levels of the refinement included) and CG iterations.\n\n| BRDF |",
            self.machine, c.error_pairs
        );
        for n in &c.sizes {
            s.push_str(&format!(" {n}² |"));
        }
        s.push_str("\n|---|");
        s.push_str(&"---:|".repeat(c.sizes.len()));
        s.push('\n');
        for name in &c.sources {
            s.push_str(&format!("| {name} |"));
            for &n in &c.sizes {
                match self.error(name, n) {
                    Some(r) => s.push_str(&format!(
                        " {} ± {} ({:.1} s, {} it) |",
                        fmt_error(r.error),
                        fmt_error(r.std_error),
                        r.seconds,
                        r.iterations
                    )),
                    None => s.push_str(" – |"),
                }
            }
            s.push('\n');
        }
        s.push_str(&format!(
            "\nGPU time of the direct pass per sphere pixel ({0}×{0} sphere, uber shader on both \
             sides, maps {1}², median of {2} frames after a warm-up, the factored and direct frames \
             interleaved, ring of point lights):\n\n\
             | BRDF | lights | direct ns/px | factored ns/px | factored / direct | error at {1}² |\n\
             |---|---:|---:|---:|---:|---:|\n",
            c.frame, c.maps, c.runs
        ));
        for t in &self.timings {
            let err = self
                .error(&t.source, c.maps)
                .map_or("–".to_string(), |r| fmt_error(r.error));
            s.push_str(&format!(
                "| {} | {} | {} | {:.1} | {} | {err} |\n",
                t.source,
                t.lights,
                t.direct_ns.map_or("–".into(), |d| format!("{d:.1}")),
                t.factored_ns,
                t.ratio().map_or("–".into(), |r| format!("{r:.2}")),
            ));
        }
        s.push('\n');
        s.push_str(&self.summary());
        s
    }

    /// What the timing table says, computed from it.
    pub fn summary(&self) -> String {
        let with: Vec<&TimingRow> = self
            .timings
            .iter()
            .filter(|t| t.direct_ns.is_some())
            .collect();
        let faster: Vec<String> = with
            .iter()
            .filter(|t| t.ratio().is_some_and(|r| r < 1.0))
            .map(|t| {
                format!(
                    "{} with {} light{}",
                    t.source,
                    t.lights,
                    if t.lights == 1 { "" } else { "s" }
                )
            })
            .collect();
        let ratios: Vec<f64> = with.iter().filter_map(|t| t.ratio()).collect();
        let (lo, hi) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
        if ratios.is_empty() {
            return "No BRDF with a direct GPU form was timed.\n".into();
        }
        format!(
            "On this device the factored kind is faster than direct evaluation in {} of {} cases{}; \
             factored / direct ranges over {lo:.2}–{hi:.2}. A factored BRDF also carries the \
             error of the error table at its map size, so it pays only where it is both faster and \
             accurate enough, or where the BRDF has no GPU form at all (Poulin–Fournier).\n",
            faster.len(),
            ratios.len(),
            if faster.is_empty() {
                String::new()
            } else {
                format!(" ({})", faster.join(", "))
            }
        )
    }

    /// factor.csv: one row per factorization and per timing.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "table,source,size,lights,error,std_error,seconds,iterations,direct_ns,factored_ns,ratio\n",
        );
        for r in &self.errors {
            s.push_str(&format!(
                "error,{},{},,{:e},{:e},{},{},,,\n",
                r.source, r.size, r.error, r.std_error, r.seconds, r.iterations
            ));
        }
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        for t in &self.timings {
            s.push_str(&format!(
                "timing,{},{},{},,,,,{},{},{}\n",
                t.source,
                self.config.maps,
                t.lights,
                opt(t.direct_ns),
                t.factored_ns,
                opt(t.ratio())
            ));
        }
        s
    }

    fn chart(&self, title: &str, y_desc: &str, y: impl Fn(&ErrorRow) -> f64) -> Chart {
        let series = self
            .config
            .sources
            .iter()
            .enumerate()
            .map(|(i, name)| Series {
                name: name.clone(),
                // The palette has 8 colours; a 9th source gets grey.
                color: if i < 8 {
                    plot::palette(i)
                } else {
                    plotters::style::RGBColor(140, 140, 140)
                },
                points: self
                    .errors
                    .iter()
                    .filter(|r| &r.source == name)
                    .map(|r| (r.size as f64, y(r), None))
                    .collect(),
                markers: true,
            })
            .collect();
        Chart {
            title: title.into(),
            x_desc: "map size N (N² texels per map)".into(),
            y_desc: y_desc.into(),
            x_log: true,
            y_log: true,
            series,
        }
    }

    /// Writes factor.json, factor.csv, factor.md, factor_error.png and factor_time.png
    /// into `out`; returns their paths.
    pub fn write(&self, out: &Path) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(out).map_err(io(out))?;
        let json = serde_json::to_string_pretty(self)
            .map_err(|e| Error::InvalidArgument(format!("factor.json: {e}")))?;
        let mut written = Vec::new();
        for (name, text) in [
            ("factor.json", json),
            ("factor.csv", self.csv()),
            ("factor.md", self.markdown()),
        ] {
            let p = out.join(name);
            std::fs::write(&p, text).map_err(io(&p))?;
            written.push(p);
        }
        let p = out.join("factor_error.png");
        plot::line_chart(
            &p,
            &self.chart(
                "Factored BRDF: relative cos-weighted error against map size",
                "relative error",
                |r| r.error,
            ),
            (900, 560),
        )?;
        written.push(p);
        let p = out.join("factor_time.png");
        plot::line_chart(
            &p,
            &self.chart("Factorization wall time against map size", "seconds", |r| {
                r.seconds
            }),
            (900, 560),
        )?;
        written.push(p);
        Ok(written)
    }

    /// The docs/results.md section: [`BEGIN`], a heading, the tables with the error plot
    /// at `figure` (relative to the document), the command that made it, [`END`].
    pub fn section(&self, figure: &str, command: &str) -> String {
        format!(
            "{BEGIN}\n## BRDF factorization: error, factoring time, GPU time\n\n\
             Generated by `{command}` (src/bench/factor.rs); do not edit by hand. Method and \
             reading: docs/factorization.md.\n\n{}\n![Relative error against map size]({figure})\n{END}\n",
            self.markdown()
        )
    }
}

/// Four decimals, or two significant digits below 10⁻³ (Lambert's error is CG's
/// residual, ~10⁻⁶, which four decimals would print as 0.0000).
fn fmt_error(e: f64) -> String {
    if e < 1e-3 {
        format!("{e:.1e}")
    } else {
        format!("{e:.4}")
    }
}

/// The factor section of `doc` (from [`BEGIN`] to [`END`], inclusive, with its final
/// newline), if it has one.
pub fn keep_section(doc: &str) -> Option<&str> {
    let a = doc.find(BEGIN)?;
    let b = doc[a..].find(END)? + a + END.len();
    let b = if doc[b..].starts_with('\n') { b + 1 } else { b };
    Some(&doc[a..b])
}

/// `doc` with its factor section replaced by `section`, or `section` appended at the end
/// (after a blank line) when it has none.
pub fn splice(doc: &str, section: &str) -> String {
    match keep_section(doc) {
        Some(old) => doc.replacen(old, section, 1),
        None => {
            let mut s = doc.trim_end().to_string();
            if !s.is_empty() {
                s.push_str("\n\n");
            }
            s.push_str(section);
            s
        }
    }
}

/// Puts the report's section into `docs`/results.md (creating the file if needed) and
/// its error plot at `docs`/results/factor_error.png; `out` holds the written plot.
pub fn write_docs(
    report: &FactorReport,
    out: &Path,
    docs: &Path,
    command: &str,
) -> Result<PathBuf> {
    let fig_dir = docs.join("results");
    std::fs::create_dir_all(&fig_dir).map_err(io(&fig_dir))?;
    let dst = fig_dir.join("factor_error.png");
    let src = out.join("factor_error.png");
    std::fs::copy(&src, &dst).map_err(io(&src))?;
    let p = docs.join("results.md");
    let old = match std::fs::read_to_string(&p) {
        Ok(s) => s,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(io(&p)(e)),
    };
    let doc = splice(&old, &report.section("results/factor_error.png", command));
    std::fs::write(&p, doc).map_err(io(&p))?;
    Ok(p)
}
