//! Two environment strategies (by default `fis` against `fis_baseline`, its kernels
//! before issue 16's speed-ups) on the roofline suite's environment case (sphere,
//! anisotropic GGX 0.05/0.3, no point lights, the studio map), frames interleaved
//! A B B A … so that a changing load on a shared machine falls on both alike: GPU time
//! (timestamps) of the environment pass per frame, medians and the median of the
//! per-pair ratios. The twin of `direct_pairs`, for the environment passes.
//!
//! `cargo run --release --example env_pairs [SIZE] [PAIRS] [A] [B] [N] [MAP]` (default
//! 1024, 20, fis, fis_baseline, 40, `$BURNISH_DATA/env/studio_small_05_1k.hdr`).

use burnish::brdf::{BrdfKind, Material, ParamName};
use burnish::embed::Environment;
use burnish::env::{EnvMap, GpuEnvironment};
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::render::Renderer;
use burnish::scene::Scene;
use burnish::vk::Context;
use std::path::PathBuf;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| -> String { args.get(i).cloned().unwrap_or_else(|| d.into()) };
    let size: u32 = arg(1, "1024").parse()?;
    let pairs: u32 = arg(2, "20").parse::<u32>()?.max(1);
    let (a, b) = (
        Strategy::from_name(&arg(3, "fis"))?,
        Strategy::from_name(&arg(4, "fis_baseline"))?,
    );
    let n: u32 = arg(5, "40").parse()?;
    let map_path = args
        .get(6)
        .map(PathBuf::from)
        .unwrap_or_else(|| burnish::bench::suite::data_dir().join("env/studio_small_05_1k.hdr"));
    let mut material = Material::new(BrdfKind::GgxAniso);
    material.params.set(ParamName::AlphaX, 0.05)?;
    material.params.set(ParamName::AlphaY, 0.3)?;
    let mut scene = Scene::builtin("sphere", Some(material))?;
    (scene.width, scene.height) = (size, size);
    scene.lights.clear();
    let ctx = Context::new(&Default::default())?;
    let (map, _) = EnvMap::load(&map_path)?;
    let env = GpuEnvironment::upload(&ctx, &map)?;
    let ra = Renderer::with_environment(&ctx, a)?;
    let rb = Renderer::with_environment(&ctx, b)?;
    let lit = |s: Strategy| {
        Some(Environment {
            map: &env,
            settings: EnvSettings::new(s, n),
        })
    };
    let time = |r: &Renderer, s: Strategy| -> anyhow::Result<f64> {
        Ok(r.render_lit(&ctx, &scene, lit(s))?.stage_ns.environment * 1e-6)
    };
    // Warm-up: the first dispatch pays for LLVM's lazy work on lavapipe.
    time(&ra, a)?;
    time(&rb, b)?;
    let (mut ta, mut tb, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for p in 0..pairs {
        let (x, y) = if p % 2 == 0 {
            let x = time(&ra, a)?;
            (x, time(&rb, b)?)
        } else {
            let y = time(&rb, b)?;
            (time(&ra, a)?, y)
        };
        ta.push(x);
        tb.push(y);
        ratio.push(x / y);
    }
    println!(
        "{} {size}x{size}, N = {n}, {pairs} pairs: {} {:.1} ms, {} {:.1} ms (medians), {}/{} {:.3} (median of pair ratios)",
        ctx.device_name(),
        a.name(),
        median(&mut ta),
        b.name(),
        median(&mut tb),
        a.name(),
        b.name(),
        median(&mut ratio)
    );
    ra.destroy(&ctx);
    rb.destroy(&ctx);
    env.destroy(&ctx);
    Ok(())
}
