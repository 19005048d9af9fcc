//! Planned vs uber direct pass on the default scene: GPU time (timestamps) of the
//! shading passes, median of 5 frames after one warm-up frame, per mode.
//!
//! `cargo run --release --example plan_timing [WxH]` (default 1024x512).

use burnish::plan::PlanMode;
use burnish::render::Renderer;
use burnish::scene::Scene;
use burnish::vk::Context;

fn main() -> anyhow::Result<()> {
    let size = std::env::args().nth(1).unwrap_or_else(|| "1024x512".into());
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .ok_or_else(|| anyhow::anyhow!("size '{size}' is not WxH"))?;
    let mut scene = Scene::builtin("default", None)?;
    (scene.width, scene.height) = (w, h);
    let ctx = Context::new(&Default::default())?;
    println!(
        "device: {}, default scene {w}x{h}, point lights",
        ctx.device_name()
    );
    for mode in [PlanMode::Uber, PlanMode::Planned] {
        let renderer = Renderer::with_mode(&ctx, mode)?;
        renderer.render(&ctx, &scene)?;
        let mut ns: Vec<f64> = (0..5)
            .map(|_| renderer.render(&ctx, &scene).map(|r| r.frame.shading_ns))
            .collect::<burnish::Result<_>>()?;
        ns.sort_by(f64::total_cmp);
        println!(
            "{:>8}: median {:.3} ms (runs: {})",
            mode.name(),
            ns[2] * 1e-6,
            ns.iter()
                .map(|v| format!("{:.3}", v * 1e-6))
                .collect::<Vec<_>>()
                .join(", ")
        );
        renderer.destroy(&ctx);
    }
    Ok(())
}
