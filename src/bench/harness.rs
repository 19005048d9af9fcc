//! Runs a [`Suite`]: every case timed and compared to its reference, `results.json`
//! rewritten (atomically) after each case so that an interrupted run keeps what it
//! finished.
//!
//! Timing: one warm-up frame, then `runs` timed frames; GPU time is the timestamp
//! pair around the shading passes (G-buffer generation and read-back excluded), wall
//! time is the whole `render_lit` call (allocation, submission, read-back included).
//! The renderer of each strategy is built once per run, so its pipeline-creation time
//! is reported with every case that uses it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::metrics::{self, Errors, Stats};
use super::suite::{CaseSpec, LightingSource, Suite};
use crate::brdf::BrdfKind;
use crate::env::{EnvMap, GpuEnvironment};
use crate::gbuffer::BACKGROUND_ID;
use crate::pass::environment::{EnvSettings, Strategy};
use crate::render::{Environment, Frame, Renderer};
use crate::scene::Scene;
use crate::vk::Context;
use crate::{Error, Result};

/// Version of the `results.json` layout.
pub const SCHEMA: u32 = 1;

/// The machine a run was measured on.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Machine {
    /// Vulkan device name.
    pub device: String,
    /// Driver name and version.
    pub driver: String,
    /// CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Hardware threads available to the process.
    pub cores: usize,
    /// `LP_NUM_THREADS` (lavapipe's thread count), `default` when unset.
    pub lp_num_threads: String,
    /// `git rev-parse HEAD` of the source tree, if known.
    pub git_commit: Option<String>,
    /// Whether that tree had uncommitted changes.
    pub git_dirty: Option<bool>,
    /// Start of the run, UTC, ISO 8601.
    pub date: String,
    /// What the person running it said about the conditions (`--note`).
    pub note: Option<String>,
}

impl Machine {
    /// Describes this machine and `ctx`'s device.
    pub fn detect(ctx: &Context) -> Machine {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|m| m.trim().to_string())
            })
            .unwrap_or_else(|| "unknown CPU".into());
        let git = |args: &[&str]| {
            std::process::Command::new("git")
                .arg("-C")
                .arg(env!("CARGO_MANIFEST_DIR"))
                .args(args)
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        };
        Machine {
            device: ctx.device_name().to_string(),
            driver: ctx.driver_info(),
            cpu,
            cores: std::thread::available_parallelism().map_or(0, |n| n.get()),
            lp_num_threads: std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "default".into()),
            git_commit: git(&["rev-parse", "HEAD"]),
            git_dirty: git(&["status", "--porcelain", "--untracked-files=no"])
                .map(|s| !s.is_empty()),
            date: utc_now(),
            note: None,
        }
    }

    /// One line for report headers.
    pub fn line(&self) -> String {
        format!(
            "device {} ({}), CPU {}, {} threads, LP_NUM_THREADS={}, commit {}{}, {}",
            self.device,
            self.driver,
            self.cpu,
            self.cores,
            self.lp_num_threads,
            self.git_commit
                .as_deref()
                .map_or("unknown", |c| &c[..c.len().min(12)]),
            if self.git_dirty == Some(true) {
                " (modified)"
            } else {
                ""
            },
            self.date
        )
    }
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Days since 1970-01-01 → (year, month, day), proleptic Gregorian (H. Hinnant's
/// `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// One measured case, as stored in `results.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseResult {
    /// Position in the suite, from 0.
    pub index: usize,
    /// Matrix name.
    pub matrix: String,
    /// Scene name.
    pub scene: String,
    /// Image size (square).
    pub size: u32,
    /// The BRDF model.
    pub brdf: BrdfKind,
    /// BRDF with its parameters as the suite gave them.
    pub brdf_label: String,
    /// Anisotropy of BRDFs with αx, αy: the larger over the smaller (≥ 1).
    pub anisotropy: Option<f64>,
    /// Lighting name.
    pub lighting: String,
    /// What the lighting is.
    pub lighting_source: String,
    /// The environment strategy; `None` (`"lights"` in the JSON) for point lights.
    #[serde(with = "strategy_or_lights")]
    pub strategy: Option<Strategy>,
    /// Point lights only: the direct pass ran its kernels from before issue 16
    /// (strategy [`LIGHTS_BASELINE`] in the reports; absent from the JSON when false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub direct_baseline: bool,
    /// Samples per pixel (0: none taken).
    pub samples: u32,
    /// FIS lod bias.
    pub lod_bias: Option<f32>,
    /// Samples per pixel of the reference (`None` for point lights, whose reference is
    /// the f64 CPU evaluation of the same lights).
    pub reference_samples: Option<u32>,
    /// GPU time of the shading pass, ms.
    pub gpu_ms: Stats,
    /// Wall time of the whole frame (G-buffer, shading, read-back), ms.
    pub wall_ms: Stats,
    /// Driver pipeline-creation time of the environment pass, ms.
    pub pipeline_ms: Option<f64>,
    /// Wall time to build the renderer (shader compilation and pipelines), ms.
    pub setup_ms: f64,
    /// Wall time spent computing this case's reference, ms (`None`: reused or cached).
    pub reference_ms: Option<f64>,
    /// Whether the reference came from the disk cache.
    pub reference_cached: bool,
    /// The reference's own error estimate as a relative RMSE, comparable with
    /// `errors.rel_rmse`: sqrt(Σ σ² / Σ ref²) over the covered pixels, σ the standard
    /// error of its independent batches (`None`: point lights, or no estimate).
    #[serde(default)]
    pub reference_noise: Option<f64>,
    /// Errors against the reference.
    pub errors: Errors,
    /// Attainable GFLOP/s of the device: the roofline microbenchmark of the same run
    /// ([`super::roofline`]).
    pub roofline_gflops: Option<f64>,
    /// Modelled FLOPs per covered pixel of the pass ([`super::roofline::flops_per_pixel`];
    /// `None` for point lights, which have no op model yet).
    pub flops_per_pixel: Option<f64>,
    /// Attained fraction of that peak: covered pixels × FLOPs per pixel / median GPU
    /// time / roofline.
    pub fraction_of_peak: Option<f64>,
    /// Operations per covered pixel of the pass as the frame plan runs it
    /// ([`crate::plan::PlannedPass::pixel_ops`]): arithmetic, transcendentals, texture
    /// samples, memory reads.
    #[serde(default)]
    pub ops_per_pixel: Option<crate::shader::ops::OpCounts>,
    /// The ceiling that binds the pass (the largest term of the cost model,
    /// [`crate::plan::cost`]): `fma`, `transcendental`, `texture` or `memory`.
    #[serde(default)]
    pub binding_ceiling: Option<crate::plan::cost::Ceiling>,
    /// Fraction of the binding ceiling attained: the time that ceiling's work takes at
    /// the measured rate / the median GPU time.
    #[serde(default)]
    pub fraction_of_ceiling: Option<f64>,
    /// GPU time the cost model predicts for the covered pixels, ms.
    #[serde(default)]
    pub predicted_ms: Option<f64>,
    /// The ceilings this case's prediction used, where the suite measures them per
    /// case ([`super::suite::Suite::ceilings_per_case`]: the mean of the rates measured
    /// just before and just after its timed frames); absent where it used the run's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceilings: Option<crate::plan::cost::Ceilings>,
}

/// What `strategy` holds for a point-light case in `results.json` and the reports.
pub const LIGHTS: &str = "lights";

/// The point-light case whose direct pass runs the kernels from before issue 16
/// (`BASELINE_KERNELS = 1`), timed against [`LIGHTS`] in one run; a suite asks for it
/// in `strategies`.
pub const LIGHTS_BASELINE: &str = "lights_baseline";

/// A case's strategy name: the strategy's, [`LIGHTS`] for point lights.
pub fn strategy_name(s: Option<Strategy>) -> &'static str {
    s.map_or(LIGHTS, Strategy::name)
}

/// [`strategy_name`], with [`LIGHTS_BASELINE`] for point lights on the old kernels.
pub fn case_strategy_name(s: Option<Strategy>, direct_baseline: bool) -> &'static str {
    match s {
        None if direct_baseline => LIGHTS_BASELINE,
        _ => strategy_name(s),
    }
}

/// `strategy` as `results.json` spells it: the strategy's name or [`LIGHTS`].
mod strategy_or_lights {
    use serde::{Deserialize, Deserializer, Serializer};

    use crate::names::Named;
    use crate::pass::environment::Strategy;

    pub fn serialize<S: Serializer>(v: &Option<Strategy>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(super::strategy_name(*v))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Strategy>, D::Error> {
        let s = String::deserialize(d)?;
        if s == super::LIGHTS {
            return Ok(None);
        }
        Strategy::parse(&s)
            .map(Some)
            .map_err(serde::de::Error::custom)
    }
}

impl CaseResult {
    /// Its strategy's name ([`case_strategy_name`]).
    pub fn strategy_name(&self) -> &'static str {
        case_strategy_name(self.strategy, self.direct_baseline)
    }

    /// The case as one line, as the suite names it ([`super::suite::case_label`]).
    pub fn label(&self) -> String {
        super::suite::case_label(
            &self.matrix,
            &self.scene,
            &self.brdf_label,
            &self.lighting,
            self.strategy_name(),
            self.samples,
            self.lod_bias,
        )
    }
}

/// Summary of the suite stored with the results.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SuiteInfo {
    /// Its name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// `builtin:NAME` or the file.
    pub source: String,
    /// Timed runs per case.
    pub runs: usize,
    /// Threshold of `frac_above`.
    pub threshold: f64,
    /// The N the findings and image grids compare at (the nearest a group has).
    #[serde(default = "super::suite::default_focus_samples")]
    pub focus_samples: u32,
    /// Lightings left out (optional files missing).
    pub skipped: Vec<String>,
}

/// Everything `results.json` holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Results {
    /// [`SCHEMA`].
    pub schema: u32,
    /// The suite.
    pub suite: SuiteInfo,
    /// The machine.
    pub machine: Machine,
    /// Cases in the suite.
    pub total_cases: usize,
    /// Whether every case finished.
    pub complete: bool,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// Wall time of the run so far, s.
    pub elapsed_s: f64,
    /// The roofline of the device, measured at the start of the run: `gflops` (median),
    /// `runs_gflops`, `flops_per_dispatch` and the shader.
    pub roofline: Option<serde_json::Value>,
    /// The finished cases, in run order.
    pub cases: Vec<CaseResult>,
}

/// Frames kept for the image grids: per group, the reference and the cases at the
/// group's grid N (the N nearest the suite's `focus_samples`) and `prefiltered`.
#[derive(Default)]
pub struct Images {
    /// Group key ([`group_key`]) → (reference, [(strategy, N, frame)]).
    pub groups: Vec<(String, ImageGroup)>,
}

/// The frames of one group.
pub struct ImageGroup {
    /// Size of the frames.
    pub size: u32,
    /// Covered pixels.
    pub covered: Vec<bool>,
    /// The reference, rgb.
    pub reference: Vec<[f64; 3]>,
    /// (strategy, N, rgb).
    pub cases: Vec<(Strategy, u32, Vec<[f64; 3]>)>,
}

/// The plots' and grids' grouping: matrix, scene, lighting, BRDF.
pub fn group_key(matrix: &str, scene: &str, lighting: &str, brdf_label: &str) -> String {
    format!("{matrix} / {scene} / {lighting} / {brdf_label}")
}

/// What [`run_suite`] reports as it goes.
pub enum Event<'a> {
    /// A case starts; `cost` is its estimated share of the run (arbitrary units).
    Start {
        /// Its index.
        index: usize,
        /// The case.
        case: &'a CaseSpec,
        /// A one-line description.
        label: String,
    },
    /// A case finished.
    Done {
        /// Its result.
        result: &'a CaseResult,
        /// Its estimated cost (same units as [`estimated_cost`]).
        cost: f64,
    },
}

/// A rough relative cost of each case (pixels × samples × strategy weight, plus the
/// first use of each reference), for the progress bar's ETA.
pub fn estimated_cost(suite: &Suite) -> Vec<f64> {
    let mut seen = std::collections::HashSet::new();
    suite
        .cases
        .iter()
        .map(|c| {
            let px = f64::from(c.size * c.size);
            let weight = match c.strategy {
                Some(Strategy::Grid) => 0.3,
                Some(Strategy::Mis | Strategy::MisAlias | Strategy::MisGuided) => 2.4,
                _ => 1.0,
            };
            let frames = (suite.runs + 1) as f64;
            let mut cost = px * frames * (f64::from(c.samples.max(1)) * weight + 20.0);
            if c.strategy.is_some() && seen.insert(reference_id(c, suite)) {
                cost += px * f64::from(c.reference_samples) * 5.5;
            }
            cost
        })
        .collect()
}

fn reference_id(c: &CaseSpec, suite: &Suite) -> String {
    format!(
        "{}|{}|{:?}|{}|{}",
        c.scene, c.size, c.material, suite.lightings[c.lighting].name, c.reference_samples
    )
}

/// Writes `value` as pretty JSON to `path` through a temporary file and a rename, so
/// that a reader (or a crash) never sees half a file.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| Error::Io { path: p, source }
    };
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::InvalidArgument(format!("serializing {}: {e}", path.display())))?;
    let tmp = path.with_extension(format!("json.tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// GPU state shared by the cases: uploaded maps, one renderer per strategy, references.
struct State {
    envs: HashMap<usize, (EnvMap, GpuEnvironment)>,
    /// Keyed by strategy and [`CaseSpec::direct_baseline`].
    renderers: HashMap<(Option<Strategy>, bool), (Renderer, f64)>,
    references: HashMap<String, Vec<[f64; 3]>>,
    /// Each reference's [`CaseResult::reference_noise`].
    noise: HashMap<String, Option<f64>>,
    /// The device's attainable FLOP/s, measured once at the start of the run.
    roofline: super::roofline::Roofline,
    /// Op counts of each (strategy, BRDF) pass variant, counted once.
    ops: HashMap<(Strategy, BrdfKind), super::roofline::PassOps>,
    /// The device's ceilings, measured beside the roofline.
    ceilings: crate::plan::cost::Ceilings,
}

impl State {
    fn destroy(self, ctx: &Context) {
        for (_, (r, _)) in self.renderers {
            r.destroy(ctx);
        }
        for (_, (_, e)) in self.envs {
            e.destroy(ctx);
        }
    }
}

/// Runs every case of `suite`, writing `out/results.json` after each; returns the
/// results and the frames for the image grids. On an error the cases finished so far
/// stay in `results.json` (with `complete: false` and the error) and the error is returned.
pub fn run_suite(
    ctx: &Context,
    suite: &Suite,
    out: &Path,
    machine: Machine,
    progress: &mut dyn FnMut(Event),
) -> Result<(Results, Images)> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let json = out.join("results.json");
    let start = Instant::now();
    let mut results = Results {
        schema: SCHEMA,
        suite: SuiteInfo {
            name: suite.name.clone(),
            description: suite.description.clone(),
            source: suite.source.clone(),
            runs: suite.runs,
            threshold: suite.threshold,
            focus_samples: suite.focus_samples,
            skipped: suite.skipped.clone(),
        },
        machine,
        total_cases: suite.cases.len(),
        complete: false,
        error: None,
        elapsed_s: 0.0,
        roofline: None,
        cases: Vec::new(),
    };
    // The same-run roofline: attainable FLOP/s of this device, now, under the same load.
    let roofline = super::roofline::measure(ctx)?;
    let lookups = super::roofline::measure_lookups(ctx, &roofline)?;
    let ceilings = lookups.ceilings(&roofline, ctx.device_name());
    results.roofline = Some(serde_json::json!({
        "gflops": roofline.gflops,
        "runs_gflops": roofline.runs,
        "flops_per_dispatch": roofline.flops_per_dispatch,
        "shader": super::roofline::SHADER,
        "ceilings": ceilings,
        "lookups": lookups.to_json(),
    }));
    // The plan's cost model reads the last measurement (`render --explain`).
    if let Some(dir) = crate::cache::cache_dir() {
        ceilings.store(&dir)?;
    }
    write_json_atomic(&json, &results)?;
    let grid_n = grid_samples(suite);
    let costs = estimated_cost(suite);
    let mut images = Images::default();
    let mut state = State {
        envs: HashMap::new(),
        renderers: HashMap::new(),
        references: HashMap::new(),
        noise: HashMap::new(),
        roofline,
        ops: HashMap::new(),
        ceilings,
    };
    let mut outcome = Ok(());
    for (index, case) in suite.cases.iter().enumerate() {
        progress(Event::Start {
            index,
            case,
            label: suite.describe(case),
        });
        match run_case(ctx, suite, case, index, &mut state, &grid_n, &mut images) {
            Ok(r) => {
                results.cases.push(r);
                results.elapsed_s = start.elapsed().as_secs_f64();
                if let Err(e) = write_json_atomic(&json, &results) {
                    outcome = Err(e);
                    break;
                }
                if let Some(r) = results.cases.last() {
                    progress(Event::Done {
                        result: r,
                        cost: costs[index],
                    });
                }
            }
            Err(e) => {
                outcome = Err(Error::InvalidArgument(format!(
                    "case {} ({}): {e}",
                    index + 1,
                    suite.describe(case)
                )));
                break;
            }
        }
    }
    // The cost model's calibration on this device: the median of measured / predicted.
    let ratios: Vec<f64> = results
        .cases
        .iter()
        .filter_map(|c| c.predicted_ms.map(|p| c.gpu_ms.median / p))
        .filter(|r| r.is_finite() && *r > 0.0)
        .collect();
    if !ratios.is_empty() {
        state.ceilings.calibration = super::metrics::Stats::of(&ratios).median;
        if let Some(r) = results.roofline.as_mut() {
            r["ceilings"]["calibration"] = state.ceilings.calibration.into();
        }
        if let Some(dir) = crate::cache::cache_dir() {
            state.ceilings.store(&dir)?;
        }
    }
    state.destroy(ctx);
    results.elapsed_s = start.elapsed().as_secs_f64();
    match outcome {
        Ok(()) => {
            results.complete = true;
            write_json_atomic(&json, &results)?;
            Ok((results, images))
        }
        Err(e) => {
            results.error = Some(e.to_string());
            // The error that stopped the run matters more than a failure to record it.
            let _ = write_json_atomic(&json, &results);
            Err(e)
        }
    }
}

/// Per group, the N whose frames the image grid shows: the suite's `focus_samples` if
/// the group has it, else the nearest.
fn grid_samples(suite: &Suite) -> HashMap<String, u32> {
    let mut m: HashMap<String, u32> = HashMap::new();
    for c in suite.cases.iter().filter(|c| c.samples > 0) {
        let k = key_of(c, suite);
        let focus = suite.focus_samples;
        let better = |old: u32| c.samples.abs_diff(focus) < old.abs_diff(focus);
        match m.get(&k) {
            Some(&old) if !better(old) => {}
            _ => {
                m.insert(k, c.samples);
            }
        }
    }
    m
}

fn key_of(c: &CaseSpec, suite: &Suite) -> String {
    group_key(
        &c.matrix,
        &c.scene,
        &suite.lightings[c.lighting].name,
        &c.brdf_label,
    )
}

fn rgb(frame: &Frame) -> Vec<[f64; 3]> {
    frame
        .pixels
        .iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])
        .collect()
}

fn anisotropy(c: &CaseSpec) -> Option<f64> {
    use crate::brdf::{BrdfKind, ParamName};
    let k = c.material.kind;
    let (ax, ay) = (c.material.params.alpha_x, c.material.params.alpha_y);
    (k.params().contains(&ParamName::AlphaX) && k != BrdfKind::Lambert)
        .then(|| ax.max(ay) / ax.min(ay))
}

fn run_case(
    ctx: &Context,
    suite: &Suite,
    case: &CaseSpec,
    index: usize,
    state: &mut State,
    grid_n: &HashMap<String, u32>,
    images: &mut Images,
) -> Result<CaseResult> {
    let lighting = &suite.lightings[case.lighting];
    let mut scene = Scene::builtin(&case.scene, Some(case.material))?;
    (scene.width, scene.height) = (case.size, case.size);
    let point = lighting.source == LightingSource::PointLights;
    if !point {
        scene.lights.clear();
        if let std::collections::hash_map::Entry::Vacant(slot) = state.envs.entry(case.lighting) {
            let map = match &lighting.source {
                LightingSource::File(path) => {
                    let (map, report) = EnvMap::load(path)?;
                    if let Some(w) = report.warning(&path.display().to_string()) {
                        eprintln!("{w}");
                    }
                    map
                }
                LightingSource::Sun => EnvMap::synthetic_sun()?,
                LightingSource::SunSky => EnvMap::synthetic_sun_sky()?,
                LightingSource::Constant => EnvMap::constant([1.0; 3], 64, 32)?,
                LightingSource::PointLights => return Err(no_map()),
            };
            let gpu = GpuEnvironment::upload_with_prefiltered(ctx, &map)?;
            slot.insert((map, gpu));
        }
    }
    let renderer_key = (case.strategy, case.direct_baseline);
    if let std::collections::hash_map::Entry::Vacant(slot) = state.renderers.entry(renderer_key) {
        let t = Instant::now();
        let mut r = match case.strategy {
            Some(s) => Renderer::with_environment(ctx, s)?,
            None => Renderer::new(ctx)?,
        };
        if case.direct_baseline {
            r.set_direct_baseline();
        }
        slot.insert((r, t.elapsed().as_secs_f64() * 1e3));
    }
    let (renderer, setup_ms) = state
        .renderers
        .get(&renderer_key)
        .ok_or_else(|| Error::InvalidArgument("renderer missing".into()))?;
    let env = state.envs.get(&case.lighting).map(|(_, g)| g);
    let lit = match (case.strategy, env) {
        (Some(s), Some(map)) => {
            let mut settings = EnvSettings::new(s, case.samples.max(1));
            if let Some(b) = case.lod_bias {
                settings.lod_bias = b;
            }
            Some(Environment { map, settings })
        }
        _ => None,
    };
    // Warm-up: the first dispatch pays for LLVM's lazy work on lavapipe.
    let first = renderer.render_lit(ctx, &scene, lit)?;
    let ceilings_before = if suite.ceilings_per_case {
        Some(measure_ceilings(ctx)?)
    } else {
        None
    };
    let covered: Vec<bool> = first
        .gbuffer
        .material
        .iter()
        .map(|&m| m != BACKGROUND_ID)
        .collect();
    let (mut gpu, mut wall) = (Vec::new(), Vec::new());
    for _ in 0..suite.runs {
        let t = Instant::now();
        let r = renderer.render_lit(ctx, &scene, lit)?;
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        gpu.push(r.frame.shading_ns * 1e-6);
    }
    let case_ceilings = match ceilings_before {
        Some(before) => Some(before.mean(&measure_ceilings(ctx)?)),
        None => None,
    };
    let ceilings = case_ceilings.as_ref().unwrap_or(&state.ceilings);
    let (mut reference_ms, mut reference_cached) = (None, false);
    let ref_id = reference_id(case, suite);
    if !state.references.contains_key(&ref_id) {
        let mut noise = None;
        let frame = match (point, state.envs.get(&case.lighting)) {
            (true, _) => crate::pass::direct::reference(
                &scene.materials,
                &scene.lights,
                &scene.view(),
                &first.gbuffer,
            )
            .into_iter()
            .map(|v| [v.x, v.y, v.z])
            .collect(),
            (false, Some((map, gpu_env))) => {
                let t = Instant::now();
                let (frame, stderr, origin) = crate::cache::reference_with_error(
                    ctx,
                    None,
                    &scene,
                    map,
                    gpu_env,
                    case.reference_samples,
                )?;
                reference_cached = origin == crate::cache::Origin::Cached;
                if !reference_cached {
                    reference_ms = Some(t.elapsed().as_secs_f64() * 1e3);
                }
                let reference = rgb(&frame);
                noise = stderr.map(|e| relative_noise(&e, &reference, &covered));
                reference
            }
            (false, None) => return Err(no_map()),
        };
        state.references.insert(ref_id.clone(), frame);
        state.noise.insert(ref_id.clone(), noise);
    }
    let reference = state
        .references
        .get(&ref_id)
        .ok_or_else(|| Error::InvalidArgument("reference missing".into()))?;
    let x = rgb(&first.frame);
    let errors =
        metrics::image_errors(&x, reference, &covered, case.size as usize, suite.threshold);
    let gpu_stats = Stats::of(&gpu);
    let (flops_per_pixel, fraction_of_peak) = match case.strategy {
        Some(strategy) if !point => {
            let key = (strategy, case.material.kind);
            let ops = match state.ops.entry(key) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    let variant = crate::plan::shading_variant(Some(case.material.kind), false);
                    e.insert(super::roofline::pass_ops(strategy.shader(), &variant)?)
                }
            };
            let samples = if strategy == Strategy::Prefiltered {
                0
            } else {
                case.samples
            };
            let fpp = ops.fixed.flops() + f64::from(samples) * ops.in_loops.flops();
            let pixels = covered.iter().filter(|&&c| c).count() as u64;
            let fraction = (gpu_stats.median > 0.0).then(|| {
                super::roofline::fraction_of_peak(gpu_stats.median, pixels, fpp, &state.roofline)
            });
            (Some(fpp), fraction)
        }
        _ => (None, None),
    };
    // The cost model: the pass as the frame plan runs it, over the covered pixels.
    let pixels = covered.iter().filter(|&&c| c).count() as u64;
    // The renderer's own plan, so the counts are of the kernels it ran (its
    // `set_direct_baseline` included).
    let plan = renderer
        .plan(&scene, lit.as_ref().map(|l| &l.settings))
        .with_split(
            lit.as_ref()
                .and_then(|l| l.settings.strategy.split_shape_on(l.map)),
        );
    let pass = if point {
        plan.direct()
    } else {
        plan.environment()
    };
    let ops_per_pixel = match pass {
        Some(p) => p.pixel_ops(scene.lights.len())?,
        None => None,
    };
    // A pass dispatched over the whole image also runs its background pixels.
    let background = match pass {
        Some(p) if p.dispatches.iter().all(|d| !d.tiled) => covered.len() as u64 - pixels,
        _ => 0,
    };
    let (binding_ceiling, fraction_of_ceiling, predicted_ms) = match ops_per_pixel {
        Some(ops) if gpu_stats.median > 0.0 => {
            let (c, ns) = ceilings.binding(&ops);
            let ms = |ns: f64| ns * pixels as f64 * 1e-6;
            (
                Some(c),
                Some(ms(ns) / gpu_stats.median),
                Some(ceilings.predict_pass_ns(&ops, pixels, background) * 1e-6),
            )
        }
        _ => (None, None, None),
    };
    // Keep the frames the image grid shows.
    let key = key_of(case, suite);
    let shown = case.strategy == Some(Strategy::Prefiltered)
        || (grid_n.get(&key) == Some(&case.samples)
            && case
                .lod_bias
                .is_none_or(|b| b == crate::pass::environment::DEFAULT_LOD_BIAS));
    if shown && !point {
        let strategy = case.strategy.ok_or_else(no_map)?;
        let pos = match images.groups.iter().position(|(k, _)| *k == key) {
            Some(p) => p,
            None => {
                images.groups.push((
                    key.clone(),
                    ImageGroup {
                        size: case.size,
                        covered: covered.clone(),
                        reference: reference.clone(),
                        cases: Vec::new(),
                    },
                ));
                images.groups.len() - 1
            }
        };
        images.groups[pos].1.cases.push((strategy, case.samples, x));
    }
    Ok(CaseResult {
        index,
        matrix: case.matrix.clone(),
        scene: case.scene.clone(),
        size: case.size,
        brdf: case.material.kind,
        brdf_label: case.brdf_label.clone(),
        anisotropy: anisotropy(case),
        lighting: lighting.name.clone(),
        lighting_source: lighting.describe(),
        strategy: case.strategy,
        direct_baseline: case.direct_baseline,
        samples: case.samples,
        lod_bias: case.lod_bias,
        reference_samples: (!point).then_some(case.reference_samples),
        gpu_ms: gpu_stats,
        wall_ms: Stats::of(&wall),
        pipeline_ms: renderer
            .environment_creation_time()
            .map(|d| d.as_secs_f64() * 1e3),
        setup_ms: *setup_ms,
        reference_ms,
        reference_cached,
        reference_noise: state.noise.get(&ref_id).copied().flatten(),
        errors,
        roofline_gflops: Some(state.roofline.gflops),
        flops_per_pixel,
        fraction_of_peak,
        ops_per_pixel,
        binding_ceiling,
        fraction_of_ceiling,
        predicted_ms,
        ceilings: case_ceilings,
    })
}

/// The ceilings measured now (the FMA roofline, then the lookup benchmarks).
fn measure_ceilings(ctx: &Context) -> Result<crate::plan::cost::Ceilings> {
    let roofline = super::roofline::measure(ctx)?;
    let lookups = super::roofline::measure_lookups(ctx, &roofline)?;
    Ok(lookups.ceilings(&roofline, ctx.device_name()))
}

/// sqrt(Σ σ² / Σ ref²) over the covered pixels and rgb channels.
fn relative_noise(stderr: &[[f32; 3]], reference: &[[f64; 3]], covered: &[bool]) -> f64 {
    let (mut var, mut energy) = (0.0, 0.0);
    for ((e, r), _) in stderr
        .iter()
        .zip(reference)
        .zip(covered)
        .filter(|(_, &c)| c)
    {
        for c in 0..3 {
            var += f64::from(e[c]).powi(2);
            energy += r[c] * r[c];
        }
    }
    (var / energy.max(f64::MIN_POSITIVE)).sqrt()
}

/// An environment case found no map (an internal inconsistency, reported, not a panic).
fn no_map() -> Error {
    Error::InvalidArgument("internal: environment case without an uploaded map".into())
}

/// The converged reference of `scene` under `map`: from the disk cache if there
/// (returns `true`), else rendered and stored ([`crate::cache::reference`]).
pub fn reference_frame(
    ctx: &Context,
    scene: &Scene,
    map: &EnvMap,
    env: &GpuEnvironment,
    samples: u32,
) -> Result<(Frame, bool)> {
    crate::cache::reference(ctx, None, scene, map, env, samples)
        .map(|(f, origin)| (f, origin == crate::cache::Origin::Cached))
}

/// Default output directory: `out/bench/<UTC date>`.
pub fn default_out_dir() -> PathBuf {
    PathBuf::from("out/bench").join(&utc_now()[..10])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_802), (2026, 12, 15));
    }
}
