//! Planned vs uber frames on the default scene: GPU time (timestamps) of the shading
//! passes, median of 5 frames after one warm-up frame, per mode, with the stages.
//!
//! `cargo run --release --example plan_timing [WxH] [STRATEGY:N]` (default 1024x512,
//! point lights only; e.g. `fis:40` adds a synthetic sun environment).

use burnish::env::{EnvMap, GpuEnvironment};
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::plan::PlanMode;
use burnish::render::{Environment, Renderer};
use burnish::scene::Scene;
use burnish::vk::Context;

fn main() -> anyhow::Result<()> {
    let size = std::env::args().nth(1).unwrap_or_else(|| "1024x512".into());
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .ok_or_else(|| anyhow::anyhow!("size '{size}' is not WxH"))?;
    let env_arg = std::env::args().nth(2);
    let settings = match &env_arg {
        Some(a) => {
            let (s, n) = a
                .split_once(':')
                .ok_or_else(|| anyhow::anyhow!("'{a}' is not STRATEGY:N"))?;
            Some(EnvSettings::new(Strategy::from_name(s)?, n.parse()?))
        }
        None => None,
    };
    let mut scene = Scene::builtin("default", None)?;
    (scene.width, scene.height) = (w, h);
    let ctx = Context::new(&Default::default())?;
    println!(
        "device: {}, default scene {w}x{h}, point lights{}",
        ctx.device_name(),
        env_arg
            .as_deref()
            .map(|a| format!(" + {a}"))
            .unwrap_or_default()
    );
    let map = EnvMap::synthetic_sun()?;
    let gpu_map = match settings {
        Some(s) if s.strategy == Strategy::Prefiltered => {
            Some(GpuEnvironment::upload_with_prefiltered(&ctx, &map)?)
        }
        Some(_) => Some(GpuEnvironment::upload(&ctx, &map)?),
        None => None,
    };
    for mode in [PlanMode::Uber, PlanMode::Planned] {
        let mut renderer = match settings {
            Some(s) => Renderer::with_environment(&ctx, s.strategy)?,
            None => Renderer::new(&ctx)?,
        };
        renderer.set_mode(mode);
        let env = settings
            .zip(gpu_map.as_ref())
            .map(|(settings, map)| Environment { map, settings });
        renderer.render_lit(&ctx, &scene, env)?;
        let frames: Vec<_> = (0..5)
            .map(|_| renderer.render_lit(&ctx, &scene, env))
            .collect::<burnish::Result<_>>()?;
        let median = |f: &dyn Fn(&burnish::render::Rendered) -> f64| {
            let mut v: Vec<f64> = frames.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v[2] * 1e-6
        };
        println!(
            "{:>8}: median {:.3} ms (binning {:.3}, environment {:.3}, direct {:.3})",
            mode.name(),
            median(&|r| r.frame.shading_ns),
            median(&|r| r.stage_ns.binning),
            median(&|r| r.stage_ns.environment),
            median(&|r| r.stage_ns.direct),
        );
        renderer.destroy(&ctx);
    }
    if let Some(m) = gpu_map {
        m.destroy(&ctx);
    }
    Ok(())
}
