//! The direct pass's current kernel against its baseline (`BASELINE_KERNELS = 1`) on
//! the roofline suite's point-light case (sphere, anisotropic GGX 0.05/0.3, its three
//! point lights), frames interleaved A B B A … so that a changing load on a shared
//! machine falls on both alike: GPU time (timestamps) of the shading pass per frame,
//! medians and the median of the per-pair ratios.
//!
//! `cargo run --release --example direct_pairs [SIZE] [PAIRS] [LIGHTS]` (default 1024,
//! 20, the scene's 3; more repeat them).

use burnish::brdf::{BrdfKind, Material, ParamName};
use burnish::render::Renderer;
use burnish::scene::Scene;
use burnish::vk::Context;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let arg = |i: usize, d: u32| -> anyhow::Result<u32> {
        Ok(std::env::args().nth(i).map_or(Ok(d), |a| a.parse())?)
    };
    let (size, pairs) = (arg(1, 1024)?, arg(2, 20)?.max(1));
    let mut material = Material::new(BrdfKind::GgxAniso);
    material.params.set(ParamName::AlphaX, 0.05)?;
    material.params.set(ParamName::AlphaY, 0.3)?;
    let mut scene = Scene::builtin("sphere", Some(material))?;
    (scene.width, scene.height) = (size, size);
    let lights = arg(3, scene.lights.len() as u32)? as usize;
    scene.lights = scene.lights.iter().copied().cycle().take(lights).collect();
    let ctx = Context::new(&Default::default())?;
    let current = Renderer::new(&ctx)?;
    let mut baseline = Renderer::new(&ctx)?;
    baseline.set_direct_baseline();
    // Warm-up: the first dispatch pays for LLVM's lazy work on lavapipe.
    current.render(&ctx, &scene)?;
    baseline.render(&ctx, &scene)?;
    let (mut a, mut b, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for p in 0..pairs {
        let time = |r: &Renderer| -> anyhow::Result<f64> {
            Ok(r.render(&ctx, &scene)?.frame.shading_ns * 1e-6)
        };
        let (c, o) = if p % 2 == 0 {
            let c = time(&current)?;
            (c, time(&baseline)?)
        } else {
            let o = time(&baseline)?;
            (time(&current)?, o)
        };
        a.push(c);
        b.push(o);
        ratio.push(c / o);
    }
    println!(
        "{} {size}x{size}, {} lights, {pairs} pairs: current {:.1} ms, baseline {:.1} ms (medians), current/baseline {:.3} (median of pair ratios)",
        ctx.device_name(),
        scene.lights.len(),
        median(&mut a),
        median(&mut b),
        median(&mut ratio)
    );
    current.destroy(&ctx);
    baseline.destroy(&ctx);
    Ok(())
}
