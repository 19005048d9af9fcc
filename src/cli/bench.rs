//! `burnish bench`: a suite run (`burnish bench [--suite ...]`) or a subcommand.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use anyhow::Context as _;

use crate::bench;
use crate::bench::harness::{self, Event, Machine, Results};
use crate::bench::report::{self, compare};
use crate::bench::suite::{self, Suite};
use crate::vk::Context;

/// `burnish bench`: with no subcommand, runs a suite.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: Option<BenchCommand>,
    #[command(flatten)]
    suite: SuiteArgs,
}

/// Options of a suite run.
#[derive(clap::Args, Debug)]
pub struct SuiteArgs {
    /// `quick` (under a minute), `full` (under 10 minutes; behind docs/results.md) or a
    /// suite file (TOML, see docs/bench.md).
    #[arg(long, default_value = "quick")]
    suite: String,
    /// Vulkan device: a case-insensitive substring of its name (default: $BURNISH_DEVICE,
    /// else the first device).
    #[arg(long)]
    device: Option<String>,
    /// Output directory (default out/bench/<UTC date>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Also write DIR/results.md and its figures under DIR/results/ (e.g. `--write-docs docs`).
    #[arg(long, value_name = "DIR")]
    write_docs: Option<PathBuf>,
    /// A remark on the conditions of the run (e.g. other load on the machine), kept in
    /// results.json and shown in the reports.
    #[arg(long, value_name = "TEXT")]
    note: Option<String>,
    /// Run only the cases whose one-line name (as the progress bar shows it, e.g.
    /// `strategies: sphere ggx_aniso alpha_x=0.05 alpha_y=0.3 / sun / fis N=40 bias=1`)
    /// contains PATTERN; `*` matches any run of characters.
    #[arg(long, value_name = "PATTERN")]
    filter: Option<String>,
    /// Compare with an earlier run: writes compare.md and compare.csv (time and error
    /// ratios per case, flagged where the change exceeds the runs' spread).
    #[arg(long, value_name = "OLD/results.json")]
    compare: Option<PathBuf>,
}

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// The built-in `env` suite (environment strategies × N on the sphere under two
    /// maps, GGX and Ward), with its size, N, reference, runs and maps from the flags.
    Env(EnvArgs),
    /// Compares two runs' results.json: time and error ratio of each case in both,
    /// flagged where the change exceeds the runs' own spread.
    Compare(CompareArgs),
    /// Attainable FLOP/s of this device: dependent FMA chains, median of timed dispatches.
    Roofline,
    /// What the frame plan saves: planned vs uber frames, a one-BRDF scene vs a
    /// hand-written shader, and pipeline creation with a cold and a warm cache.
    Plan(PlanArgs),
    /// Factored BRDFs: error against map size, factorization time, and GPU time per
    /// pixel against direct evaluation with 1 and 8 point lights (src/bench/factor.rs).
    Factor(FactorArgs),
    /// A glTF scene's frame: raster G-buffer pass and shading per strategy, GPU time
    /// (src/bench/gltf.rs).
    Gltf(GltfArgs),
    /// The embedding API: CPU time of `ShadingPass::record` and the GPU time of a
    /// frame through it against the standalone `Renderer` (src/bench/embed.rs).
    Embed(EmbedArgs),
}

#[derive(clap::Args, Debug)]
pub struct GltfArgs {
    /// The .gltf or .glb; default: AnisotropyBarnLamp from $BURNISH_DATA/gltf.
    file: Option<PathBuf>,
    /// Environment map; default: studio_small_05_1k.hdr from $BURNISH_DATA/env.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Frame size (square).
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Strategies, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = ["prefiltered", "grid", "mc", "fis", "fis_aniso", "fis_shared", "mis"].map(String::from)
    )]
    strategies: Vec<String>,
    /// Samples per pixel.
    #[arg(long, default_value_t = 40)]
    samples: u32,
    /// Timed frames per strategy, after one warm-up.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Output directory for gltf.md and gltf.json.
    #[arg(long, default_value = "out/bench/gltf")]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct EmbedArgs {
    /// Built-in scene.
    #[arg(long, default_value = "default")]
    scene: String,
    /// Frame size (square), or its width with --height.
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Frame height (default: --size).
    #[arg(long)]
    height: Option<u32>,
    /// Timed `record` calls.
    #[arg(long, default_value_t = 2000)]
    records: usize,
    /// Timed GPU frames per path (alternating).
    #[arg(long, default_value_t = 15)]
    frames: usize,
    /// Output directory: embed.json and embed.md.
    #[arg(long, default_value = "out/bench/embed")]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct FactorArgs {
    /// Sources, comma-separated: analytic BRDFs and poulin_fournier (default: all).
    #[arg(long = "brdf", value_delimiter = ',')]
    sources: Vec<String>,
    /// Map sizes N of the error table, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [8, 16, 32, 64, 128])]
    sizes: Vec<usize>,
    /// Map size of the GPU timing.
    #[arg(long, default_value_t = 32)]
    maps: usize,
    /// Side of the sphere frame of the GPU timing.
    #[arg(long, default_value_t = 128)]
    frame: u32,
    /// Timed frames per case, after one warm-up.
    #[arg(long, default_value_t = 9)]
    runs: usize,
    /// Direction pairs of the error estimate.
    #[arg(long, default_value_t = crate::factor::ERROR_PAIRS)]
    error_pairs: usize,
    /// Output directory: factor.json, factor.csv, factor.md and the plots.
    #[arg(long, default_value = "out/bench/factor")]
    out: PathBuf,
    /// Also put the tables and the error plot into DIR/results.md as its factor section
    /// (e.g. `--write-docs docs`).
    #[arg(long, value_name = "DIR")]
    write_docs: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Frame size (square), or its width with --height.
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Frame height (default: --size, a square frame).
    #[arg(long)]
    height: Option<u32>,
    /// Environment strategy of the mixed case.
    #[arg(long, default_value = "fis")]
    strategy: String,
    /// Its samples per pixel.
    #[arg(long, default_value_t = 40)]
    samples: u32,
    /// Environment map; default: studio_small_05_1k.hdr from $BURNISH_DATA/env if
    /// present, else a synthetic sun map.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Timed frames per case, after one warm-up frame.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Output directory for report.md.
    #[arg(long, default_value = "out/bench/plan")]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct EnvArgs {
    /// Environment map (repeatable); default: the suite's chinese_garden_1k.hdr and
    /// studio_small_05_1k.hdr from $BURNISH_DATA/env (default ../shared/data/env).
    #[arg(long = "map")]
    maps: Vec<PathBuf>,
    /// Image size (square); default the suite's, 512.
    #[arg(long)]
    size: Option<u32>,
    /// Sample counts, comma-separated; default the suite's, 1,4,16,40,64,256.
    #[arg(long, value_delimiter = ',')]
    samples: Vec<u32>,
    /// Samples per pixel of the reference; default the suite's, 65536.
    #[arg(long)]
    reference_samples: Option<u32>,
    /// Timed dispatches per case, after one warm-up (≥ 5); default the suite's, 5.
    #[arg(long)]
    runs: Option<usize>,
    /// Output directory: the suite run's files and results.md, the environment table.
    #[arg(long, default_value = "out/bench/env")]
    out: PathBuf,
    /// Also write the table to DIR/bench-env.md (e.g. `--write-docs docs`).
    #[arg(long, value_name = "DIR")]
    write_docs: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The earlier run's results.json.
    old: PathBuf,
    /// The later run's results.json.
    new: PathBuf,
    /// Where compare.md and compare.csv go (default: beside NEW).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The machine, for the report's header (the suite runs' record, as one line).
fn machine(ctx: &Context) -> String {
    Machine::detect(ctx).line()
}

fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let strategy = crate::pass::environment::Strategy::from_name(&args.strategy)?;
    let env = crate::pass::environment::EnvSettings::new(strategy, args.samples);
    env.validate()?;
    let studio = Some(suite::data_dir().join("env/studio_small_05_1k.hdr")).filter(|p| p.exists());
    let (map, map_name) = match args.map.or(studio) {
        Some(path) => {
            let (map, report) = crate::env::EnvMap::load(&path)?;
            if let Some(w) = report.warning(&path.display().to_string()) {
                eprintln!("{w}");
            }
            let name = path.file_name().map_or_else(
                || path.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            );
            (map, name)
        }
        None => (
            crate::env::EnvMap::synthetic_sun()?,
            "synthetic sun".to_string(),
        ),
    };
    let cfg = bench::plan::PlanBenchConfig {
        size: args.size,
        height: args.height.unwrap_or(args.size),
        env,
        map,
        map_name,
        runs: args.runs,
    };
    let ctx = Context::new(&crate::cli::context_options())?;
    let header = machine(&ctx);
    eprintln!("{header}");
    let report = bench::plan::run_plan(&ctx, &cfg, |what| eprintln!("bench plan: {what}"))?;
    drop(ctx);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let md = format!(
        "# Frame plan benchmark\n\n{header}. GPU timestamps of the shading stages, median (min–max) of {} frames after a warm-up; both sides of a row pair run in one process.\n\n{}",
        cfg.runs,
        report.markdown()
    );
    let path = args.out.join("report.md");
    std::fs::write(&path, &md).with_context(|| format!("writing {}", path.display()))?;
    println!("{md}");
    Ok(())
}

fn run_embed(args: EmbedArgs) -> anyhow::Result<()> {
    let cfg = bench::embed::EmbedBenchConfig {
        scene: args.scene,
        width: args.size,
        height: args.height.unwrap_or(args.size),
        records: args.records,
        frames: args.frames,
    };
    let ctx = Context::new(&crate::cli::context_options())?;
    let report = bench::embed::run_embed(&ctx, &cfg)?;
    drop(ctx);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let json = args.out.join("embed.json");
    std::fs::write(&json, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let md = report.markdown();
    let path = args.out.join("embed.md");
    std::fs::write(&path, &md).with_context(|| format!("writing {}", path.display()))?;
    println!("{md}");
    Ok(())
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.command {
        None => run_suite(args.suite),
        Some(cmd) => run_command(cmd),
    }
}

fn run_suite(args: SuiteArgs) -> anyhow::Result<()> {
    // The suite is checked before any Vulkan work, so a bad file fails at once.
    let mut suite = Suite::load(&args.suite)?;
    if let Some(p) = &args.filter {
        suite.filter(p)?;
    }
    let old = args.compare.as_deref().map(compare::load).transpose()?;
    let out = args.out.clone().unwrap_or_else(harness::default_out_dir);
    let (results, figures) = run_loaded(&suite, &out, &args)?;
    if let (Some(old), Some(path)) = (&old, &args.compare) {
        write_comparison(old, &results, path, &out, args.quiet)?;
    }
    if let Some(docs) = &args.write_docs {
        let mut command = format!(
            "burnish bench --suite {} --out {} --write-docs {}",
            args.suite,
            out.display(),
            docs.display()
        );
        if let Some(n) = &args.note {
            command.push_str(&format!(" --note {n:?}"));
        }
        report::write_docs(&results, &figures, &out, docs, &command)?;
        if !args.quiet {
            eprintln!("wrote {}", docs.join("results.md").display());
        }
    }
    if !args.quiet {
        eprintln!(
            "{} cases in {:.1} s; open {}",
            results.cases.len(),
            results.elapsed_s,
            out.join("index.html").display()
        );
    }
    println!("{}", out.display());
    Ok(())
}

/// Runs `suite` into `out` with a progress bar and writes its reports.
fn run_loaded(
    suite: &Suite,
    out: &std::path::Path,
    args: &SuiteArgs,
) -> anyhow::Result<(Results, Vec<report::Figure>)> {
    let mut opts = crate::cli::context_options();
    if let Some(d) = &args.device {
        opts.device_filter = Some(d.clone());
    }
    let ctx = Context::new(&opts)?;
    let mut machine = Machine::detect(&ctx);
    machine.note = args.note.clone();
    let show = !args.quiet && std::io::stderr().is_terminal();
    if !args.quiet {
        eprintln!(
            "suite {} ({} cases) on {}",
            suite.name,
            suite.cases.len(),
            machine.line()
        );
        for s in &suite.skipped {
            eprintln!("skipped: {s}");
        }
    }
    let costs = harness::estimated_cost(suite);
    let total: f64 = costs.iter().sum();
    // Progress in units of estimated cost, so that the ETA accounts for expensive cases.
    let bar = if show {
        indicatif::ProgressBar::new(total.max(1.0) as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {percent:>3}% ETA {eta} case {msg}",
        )
        .map_err(|e| anyhow::anyhow!("progress bar template: {e}"))?
        .progress_chars("=> "),
    );
    let n = suite.cases.len();
    let mut done = 0.0;
    let result = harness::run_suite(&ctx, suite, out, machine, &mut |e| match e {
        Event::Start { index, label, .. } => bar.set_message(format!("{}/{n}: {label}", index + 1)),
        Event::Done { cost, .. } => {
            done += cost;
            bar.set_position(done as u64);
        }
    });
    bar.finish_and_clear();
    let (results, images) = result.with_context(|| {
        format!(
            "the cases finished so far are in {}",
            out.join("results.json").display()
        )
    })?;
    let figures = report::write_all(&results, &images, out)?;
    Ok((results, figures))
}

/// Writes `compare.md` and `compare.csv` under `out` and says what was flagged.
fn write_comparison(
    old: &Results,
    new: &Results,
    old_path: &std::path::Path,
    out: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<compare::Comparison> {
    let c = compare::compare(old, new, &old_path.display().to_string());
    c.write(out)?;
    if !quiet {
        let flagged: Vec<&str> = c.flagged().map(|r| r.label.as_str()).collect();
        eprintln!(
            "against {}: {} cases compared, {} flagged{}{}; see {}",
            old_path.display(),
            c.rows.len(),
            flagged.len(),
            if flagged.is_empty() { "" } else { ": " },
            flagged.join("; "),
            out.join("compare.md").display()
        );
    }
    Ok(c)
}

/// The built-in `env` suite with the flags of `bench env` applied.
fn env_suite(args: &EnvArgs) -> anyhow::Result<Suite> {
    use toml::Value;
    let mut t: toml::Table = toml::from_str(suite::ENV)?;
    let int = |v: u64| Value::Integer(v.try_into().unwrap_or(i64::MAX));
    if let Some(v) = args.size {
        t.insert("size".into(), int(v.into()));
    }
    if let Some(v) = args.reference_samples {
        t.insert("reference_samples".into(), int(v.into()));
    }
    if let Some(v) = args.runs {
        t.insert("runs".into(), int(v as u64));
    }
    let m = t
        .get_mut("matrix")
        .and_then(Value::as_array_mut)
        .and_then(|a| a.first_mut())
        .and_then(Value::as_table_mut)
        .context("the built-in env suite has no matrix")?;
    if !args.samples.is_empty() {
        let n = args.samples.iter().map(|&n| int(n.into())).collect();
        m.insert("samples".into(), Value::Array(n));
    }
    if !args.maps.is_empty() {
        let mut maps = Vec::new();
        for p in &args.maps {
            // Relative to the working directory, as a user typing a path means it.
            let p = std::path::absolute(p).with_context(|| format!("{}", p.display()))?;
            let mut l = toml::Table::new();
            l.insert("file".into(), Value::String(p.display().to_string()));
            maps.push(Value::Table(l));
        }
        m.insert("lighting".into(), Value::Array(maps));
    }
    Ok(Suite::parse(&toml::to_string(&t)?, "builtin:env", None)?)
}

/// The environment table of `bench env`: one row per case.
fn env_table(results: &Results) -> String {
    let mut s = String::from(
        "| map | BRDF | strategy | N | GPU ms (median) | min–max | RMSE | rel. error |\n|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for c in &results.cases {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.2} | {:.2}–{:.2} | {:.4} | {:.4} |\n",
            c.lighting_source,
            c.brdf,
            c.strategy_name(),
            report::tables::n_text(c),
            c.gpu_ms.median,
            c.gpu_ms.min,
            c.gpu_ms.max,
            c.errors.rmse,
            c.errors.rel_rmse
        ));
    }
    s
}

fn run_env(args: EnvArgs) -> anyhow::Result<()> {
    let suite = env_suite(&args)?;
    let suite_args = SuiteArgs {
        suite: "env".into(),
        device: None,
        out: Some(args.out.clone()),
        quiet: false,
        write_docs: None,
        note: None,
        filter: None,
        compare: None,
    };
    let (results, _) = run_loaded(&suite, &args.out, &suite_args)?;
    let first = suite.cases.first();
    let md = format!(
        "Sphere {0}×{0}, reference {1} MIS sample pairs per pixel, median of {2} runs after a warm-up.\n{3}\n\n{4}",
        first.map_or(0, |c| c.size),
        first.map_or(0, |c| c.reference_samples),
        suite.runs,
        results.machine.line(),
        env_table(&results)
    );
    let path = args.out.join("results.md");
    std::fs::write(&path, &md).with_context(|| format!("writing {}", path.display()))?;
    if let Some(docs) = &args.write_docs {
        std::fs::create_dir_all(docs).with_context(|| format!("creating {}", docs.display()))?;
        let path = docs.join("bench-env.md");
        let doc = format!(
            "# `burnish bench env`\n\nGenerated by `burnish bench env` (the built-in `env` suite, src/bench/suites/env.toml, through the suite harness); do not edit by hand. The suite run's report is in its output directory.\n\n{md}"
        );
        std::fs::write(&path, doc).with_context(|| format!("writing {}", path.display()))?;
    }
    println!("{md}");
    Ok(())
}

fn run_factor(args: FactorArgs) -> anyhow::Result<()> {
    let mut cfg = bench::factor::FactorBenchConfig::full();
    if !args.sources.is_empty() {
        for s in &args.sources {
            // Checked before any work, so a typo fails at once.
            crate::factor::source_from_cli(s, &[], None)?;
        }
        cfg.sources = args.sources.clone();
    }
    cfg.sizes = args.sizes.clone();
    cfg.maps = args.maps;
    cfg.frame = args.frame;
    cfg.runs = args.runs;
    cfg.error_pairs = args.error_pairs;
    let ctx = Context::new(&crate::cli::context_options())?;
    eprintln!("{}", machine(&ctx));
    let report = bench::factor::run(&ctx, &cfg, |what| eprintln!("bench factor: {what}"))?;
    drop(ctx);
    report.write(&args.out)?;
    if let Some(docs) = &args.write_docs {
        // The command as typed, so that the docs say how to regenerate them.
        let command = std::iter::once("burnish".to_string())
            .chain(std::env::args().skip(1))
            .collect::<Vec<_>>()
            .join(" ");
        let p = bench::factor::write_docs(&report, &args.out, docs, &command)?;
        eprintln!("wrote {}", p.display());
    }
    println!("{}", report.markdown());
    Ok(())
}

fn run_gltf(args: GltfArgs) -> anyhow::Result<()> {
    let strategies = args
        .strategies
        .iter()
        .map(|s| crate::pass::environment::Strategy::from_name(s))
        .collect::<crate::Result<Vec<_>>>()?;
    let file = args.file.unwrap_or_else(|| {
        suite::data_dir().join("gltf/AnisotropyBarnLamp/AnisotropyBarnLamp.gltf")
    });
    let map_path = args
        .map
        .unwrap_or_else(|| suite::data_dir().join("env/studio_small_05_1k.hdr"));
    let (map, report) = crate::env::EnvMap::load(&map_path)?;
    if let Some(w) = report.warning(&map_path.display().to_string()) {
        eprintln!("{w}");
    }
    let cfg = bench::gltf::GltfBenchConfig {
        file,
        width: args.size,
        height: args.size,
        map,
        map_name: map_path.file_name().map_or_else(
            || map_path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        ),
        strategies,
        samples: args.samples,
        runs: args.runs,
    };
    let ctx = Context::new(&crate::cli::context_options())?;
    let header = machine(&ctx);
    eprintln!("{header}");
    let report = bench::gltf::run(&ctx, &cfg, |what| eprintln!("bench gltf: {what}"))?;
    drop(ctx);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let md = format!(
        "# glTF frame benchmark\n\n{header}.\n\n{}",
        report.markdown()
    );
    let path = args.out.join("gltf.md");
    std::fs::write(&path, &md).with_context(|| format!("writing {}", path.display()))?;
    let path = args.out.join("gltf.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{md}");
    Ok(())
}

fn run_command(cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Factor(args) => run_factor(args),
        BenchCommand::Gltf(args) => run_gltf(args),
        BenchCommand::Plan(args) => run_plan(args),
        BenchCommand::Embed(args) => run_embed(args),
        BenchCommand::Roofline => {
            let ctx = Context::new(&crate::cli::context_options())?;
            let r = bench::roofline::measure(&ctx)?;
            println!(
                "{}: {:.1} GFLOP/s (median of {} dispatches of {:.2} GFLOP; runs {:.1?})",
                machine(&ctx),
                r.gflops,
                r.runs.len(),
                r.flops_per_dispatch as f64 * 1e-9,
                r.runs
            );
            let l = bench::roofline::measure_lookups(&ctx, &r)?;
            for (what, x) in [
                ("transcendental calls", &l.transcendental),
                ("integer ops", &l.integer),
                ("trilinear texture samples (levels 2.5-5.5)", &l.texture),
                ("texture samples at level 0", &l.texture_lod0),
                ("dependent memory reads", &l.memory),
                ("independent memory reads", &l.memory_random),
                ("storage-image loads (rgba32f)", &l.image_load),
                ("storage-image stores (rgba32f)", &l.image_store),
                ("invocations (launch, one store taken out)", &l.invocation),
            ] {
                println!(
                    "{:.3} G {what}/s ({}, median of {} dispatches, runs {:.2?} ms)",
                    x.g_per_s,
                    x.shader,
                    x.run_ms.len(),
                    x.run_ms
                );
            }
            let dir = crate::cli::cache_dir();
            let mut c = l.ceilings(&r, ctx.device_name());
            // A suite run's calibration on this device stays (only a suite measures it).
            if let Ok(Some(old)) = crate::plan::cost::Ceilings::load(&dir) {
                if old.device == c.device {
                    c.calibration = old.calibration;
                }
            }
            c.store(&dir)?;
            println!(
                "ceilings stored in {} (read by `burnish render --explain`)",
                crate::plan::cost::Ceilings::path(&dir).display()
            );
            Ok(())
        }
        BenchCommand::Env(args) => run_env(args),
        BenchCommand::Compare(args) => {
            let (old, new) = (compare::load(&args.old)?, compare::load(&args.new)?);
            let out = args.out.clone().unwrap_or_else(|| {
                args.new
                    .parent()
                    .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf)
            });
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let c = write_comparison(&old, &new, &args.old, &out, false)?;
            println!("{}", c.markdown());
            Ok(())
        }
    }
}
