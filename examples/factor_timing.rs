//! GPU time per pixel of the `factorized` material kind against direct evaluation of
//! the same BRDF, with 1 and 8 point lights: the sphere scene, both through the uber
//! direct shader (a factored scene always runs it, src/plan), timestamps of the direct
//! pass, median of 9 frames after one warm-up frame, divided by the sphere's pixels.
//! Maps: 32² (Options::new(32)), through the disk cache.
//!
//! `cargo run --release --example factor_timing [WxH]` (default 256x256).

use std::sync::Arc;

use burnish::brdf::poulin_fournier::PoulinFournier;
use burnish::brdf::{factorized, BrdfKind, Material};
use burnish::factor::{self, Options, Source};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::plan::PlanMode;
use burnish::render::Renderer;
use burnish::scene::{Light, Scene};
use burnish::vk::Context;
use glam::DVec3;

fn lights(n: usize) -> Vec<Light> {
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

/// Median ns per sphere pixel of the direct pass.
fn time(
    ctx: &Context,
    r: &Renderer,
    m: Material,
    n: usize,
    size: (u32, u32),
) -> anyhow::Result<f64> {
    let mut scene = Scene::builtin("sphere", Some(m))?;
    (scene.width, scene.height) = size;
    scene.lights = lights(n);
    let first = r.render(ctx, &scene)?;
    let pixels = first
        .gbuffer
        .material
        .iter()
        .filter(|&&id| id != BACKGROUND_ID)
        .count() as f64;
    let mut t: Vec<f64> = (0..9)
        .map(|_| r.render(ctx, &scene).map(|x| x.stage_ns.direct))
        .collect::<Result<_, _>>()?;
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2] / pixels)
}

fn main() -> anyhow::Result<()> {
    let size = std::env::args().nth(1).unwrap_or_else(|| "256x256".into());
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .ok_or_else(|| anyhow::anyhow!("size '{size}' is not WxH"))?;
    let ctx = Context::new(&Default::default())?;
    let renderer = Renderer::with_mode(&ctx, PlanMode::Uber)?;
    println!(
        "device: {}, sphere {w}x{h}, uber direct pass, maps 32², median of 9",
        ctx.device_name()
    );
    println!("| BRDF | lights | direct ns/px | factored ns/px | factored / direct |");
    println!("|---|---|---|---|---|");
    let sources: Vec<(&str, Option<Material>, Box<dyn Source>)> = vec![
        (
            "ward",
            Some(Material::new(BrdfKind::Ward)),
            Box::new(Material::new(BrdfKind::Ward)),
        ),
        (
            "ggx_aniso",
            Some(Material::new(BrdfKind::GgxAniso)),
            Box::new(Material::new(BrdfKind::GgxAniso)),
        ),
        (
            "ashikhmin_shirley",
            Some(Material::new(BrdfKind::AshikhminShirley)),
            Box::new(Material::new(BrdfKind::AshikhminShirley)),
        ),
        ("poulin_fournier", None, Box::new(PoulinFournier::default())),
    ];
    for (name, direct, source) in &sources {
        let (f, _) = factor::factor_cached(source.as_ref(), &Options::new(32))?;
        factorized::install(Arc::new(f.table()?));
        for n in [1, 8] {
            let fac = time(
                &ctx,
                &renderer,
                Material::new(BrdfKind::Factorized),
                n,
                (w, h),
            )?;
            match direct {
                Some(m) => {
                    let d = time(&ctx, &renderer, *m, n, (w, h))?;
                    println!("| {name} | {n} | {d:.2} | {fac:.2} | {:.2} |", fac / d);
                }
                None => println!("| {name} | {n} | — | {fac:.2} | — |"),
            }
        }
    }
    renderer.destroy(&ctx);
    Ok(())
}
