//! The `burnish` command line.

mod bench;
mod brdf;
mod dev;
mod render;

pub use brdf::parse_pairs;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Anisotropic BRDFs shading a G-buffer in Vulkan compute shaders.
///
/// With no command, renders the built-in default scene (one sphere per BRDF) to
/// out/default.exr and out/default.png.
#[derive(Parser, Debug)]
#[command(name = "burnish", version, about, long_about)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a built-in scene to a linear EXR and a tone-mapped sRGB PNG.
    Render(render::RenderArgs),
    /// Tabulate a BRDF.
    #[command(subcommand)]
    Brdf(brdf::BrdfCommand),
    /// Measure what accuracy costs in time: a suite of scene × BRDF × lighting ×
    /// strategy × N cases (default `quick`), or `bench env`.
    Bench(bench::BenchArgs),
    /// Print the Vulkan device burnish would use.
    Info,
    /// Developer commands (regenerate committed artifacts).
    #[command(subcommand, hide = true)]
    Dev(dev::DevCommand),
}

/// The device options of the command line, from its environment: `BURNISH_DEVICE`
/// (a case-insensitive substring of the device name), `BURNISH_VALIDATION` (`1`: the
/// validation layer is required, `0`: off; else the build's default) and
/// `BURNISH_PIPELINE_CACHE` (`0`: no on-disk pipeline cache; else one under
/// [`cache_dir`]`/pipelines`). The library itself reads none of them.
pub fn context_options() -> crate::vk::ContextOptions {
    use crate::vk::{ContextOptions, Validation};
    let defaults = ContextOptions::default();
    ContextOptions {
        validation: match std::env::var("BURNISH_VALIDATION").as_deref() {
            Ok("1") => Validation::Required,
            Ok("0") => Validation::Off,
            _ => defaults.validation,
        },
        device_filter: std::env::var("BURNISH_DEVICE")
            .ok()
            .filter(|s| !s.trim().is_empty()),
        pipeline_cache_dir: match std::env::var("BURNISH_PIPELINE_CACHE").as_deref() {
            Ok("0") => None,
            _ => Some(cache_dir().join("pipelines")),
        },
    }
}

/// The command line's cache directory: `$BURNISH_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/burnish`, else `$HOME/.cache/burnish`, else `./.burnish-cache`.
/// [`main`] hands it to the library with [`crate::cache::set_cache_dir`].
pub fn cache_dir() -> std::path::PathBuf {
    use std::path::{Path, PathBuf};
    if let Some(d) = std::env::var_os("BURNISH_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Path::new(&d).join("burnish");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return Path::new(&h).join(".cache/burnish");
    }
    PathBuf::from(".burnish-cache")
}

/// Parses the arguments and runs; returns the process exit code.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::from_arg_matches(&command().get_matches()).unwrap_or_else(|e| e.exit());
    crate::cache::set_cache_dir(Some(cache_dir()));
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("burnish: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// The command-line grammar: [`Cli`]'s, with every flag that takes a value accepting
/// a negative number as one (`--lod-bias -1`, not only `--lod-bias=-1`); without
/// this clap takes `-1` for a short flag. Applied here so that no flag can miss it.
pub fn command() -> clap::Command {
    fn negative_numbers(cmd: clap::Command) -> clap::Command {
        cmd.mut_args(|a| {
            if a.get_action().takes_values() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(negative_numbers)
    }
    negative_numbers(Cli::command())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => render::run(&render::RenderArgs::default_scene()),
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Brdf(cmd)) => brdf::run(cmd),
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::Info) => {
            let ctx = crate::vk::Context::new(&context_options())?;
            println!("device: {}", ctx.device_name());
            println!("driver: {}", ctx.driver_info());
            println!("validation: {}", ctx.validation_enabled());
            Ok(())
        }
        Some(Command::Dev(cmd)) => dev::run(cmd),
    }
}
