//! `burnish bench`: a suite run (`burnish bench [--suite ...]`) or a subcommand.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use anyhow::Context as _;

use crate::bench::harness::{self, Event, Machine};
use crate::bench::suite::Suite;
use crate::bench::{self, EnvBenchConfig};
use crate::vk::{Context, ContextOptions};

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
}

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// Environment strategies × N on the sphere: GPU time and error against the reference.
    Env(EnvArgs),
    /// Attainable FLOP/s of this device: dependent FMA chains, median of timed dispatches.
    Roofline,
    /// What the frame plan saves: planned vs uber frames, a one-BRDF scene vs a
    /// hand-written shader, and pipeline creation with a cold and a warm cache.
    Plan(PlanArgs),
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Frame size (square).
    #[arg(long, default_value_t = 1024)]
    size: u32,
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
    /// Environment map (repeatable); default: chinese_garden_1k.hdr and
    /// studio_small_05_1k.hdr from $BURNISH_DATA/env (default ../shared/data/env).
    #[arg(long = "map")]
    maps: Vec<PathBuf>,
    /// Image size (square).
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Sample counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,40,64,256")]
    samples: Vec<u32>,
    /// Samples per pixel of the reference.
    #[arg(long, default_value_t = 65_536)]
    reference_samples: u32,
    /// Timed dispatches per case, after one warm-up.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Output directory for results.md and results.csv.
    #[arg(long, default_value = "out/bench/env")]
    out: PathBuf,
}

fn default_maps() -> Vec<PathBuf> {
    let data = std::env::var_os("BURNISH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    ["chinese_garden_1k.hdr", "studio_small_05_1k.hdr"]
        .iter()
        .map(|f| data.join("env").join(f))
        .collect()
}

/// The machine, for the report's header (the suite runs' record, as one line).
fn machine(ctx: &Context) -> String {
    Machine::detect(ctx).line()
}

fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let strategy = crate::pass::environment::Strategy::from_name(&args.strategy)?;
    let env = crate::pass::environment::EnvSettings::new(strategy, args.samples);
    env.validate()?;
    let studio = default_maps().pop().filter(|p| p.exists());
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
        env,
        map,
        map_name,
        runs: args.runs,
    };
    let ctx = Context::new(&Default::default())?;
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

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.command {
        None => run_suite(args.suite),
        Some(cmd) => run_command(cmd),
    }
}

fn run_suite(args: SuiteArgs) -> anyhow::Result<()> {
    // The suite is checked before any Vulkan work, so a bad file fails at once.
    let suite = Suite::load(&args.suite)?;
    let out = args.out.unwrap_or_else(harness::default_out_dir);
    let mut opts = ContextOptions::default();
    if let Some(d) = args.device {
        opts.device_filter = Some(d);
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
    let costs = harness::estimated_cost(&suite);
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
    let result = harness::run_suite(&ctx, &suite, &out, machine, &mut |e| match e {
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
    let figures = bench::report::write_all(&results, &images, &out)?;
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
        bench::report::write_docs(&results, &figures, &out, docs, &command)?;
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

fn run_command(cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Plan(args) => run_plan(args),
        BenchCommand::Roofline => {
            let ctx = Context::new(&Default::default())?;
            let r = bench::roofline::measure(&ctx)?;
            println!(
                "{}: {:.1} GFLOP/s (median of {} dispatches of {:.2} GFLOP; runs {:.1?})",
                machine(&ctx),
                r.gflops,
                r.runs.len(),
                r.flops_per_dispatch as f64 * 1e-9,
                r.runs
            );
            Ok(())
        }
        BenchCommand::Env(args) => {
            let maps = if args.maps.is_empty() {
                default_maps()
            } else {
                args.maps
            };
            for m in &maps {
                anyhow::ensure!(
                    m.exists(),
                    "environment map {} not found (set BURNISH_DATA or pass --map)",
                    m.display()
                );
            }
            anyhow::ensure!(
                args.samples
                    .iter()
                    .all(|n| (1..=crate::pass::environment::MAX_SAMPLES).contains(n)),
                "--samples must be between 1 and {}",
                crate::pass::environment::MAX_SAMPLES
            );
            let cfg = EnvBenchConfig {
                maps,
                size: args.size,
                samples: args.samples,
                reference_samples: args.reference_samples,
                runs: args.runs,
            };
            let ctx = Context::new(&Default::default())?;
            let header = machine(&ctx);
            eprintln!("{header}");
            let cases = bench::run_env(&ctx, &cfg, |c| {
                eprintln!(
                    "{} {} {:>11} N={:>3}: {:>9.2} ms, RMSE {:.4}, rel {:.4}",
                    c.map, c.brdf, c.strategy, c.samples, c.gpu_ms, c.rmse, c.rel
                )
            })?;
            std::fs::create_dir_all(&args.out)
                .with_context(|| format!("creating {}", args.out.display()))?;
            let md = format!(
                "Sphere {0}×{0}, reference {1} MIS sample pairs per pixel, median of {2} runs after a warm-up.\n{header}\n\n{3}",
                cfg.size,
                cfg.reference_samples,
                cfg.runs,
                bench::markdown(&cases)
            );
            std::fs::write(args.out.join("results.md"), &md)?;
            std::fs::write(args.out.join("results.csv"), bench::csv(&cases))?;
            println!("{md}");
            Ok(())
        }
    }
}
