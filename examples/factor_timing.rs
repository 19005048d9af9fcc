//! GPU time per pixel of the `factorized` material kind against direct evaluation of
//! the same BRDF, with 1 and 8 point lights: the sphere scene, both through the uber
//! direct shader (a factored scene always runs it, src/plan), timestamps of the direct
//! pass, median of 9 frames after one warm-up frame, divided by the sphere's pixels.
//! Maps: 32² (Options::new(32)), through the disk cache.
//!
//! The measurement is `burnish bench factor`'s ([`burnish::bench::factor`]), which
//! also covers every analytic BRDF; this example keeps a quick look at a few.
//!
//! `cargo run --release --example factor_timing [WxH]` (default 256x256).

use std::sync::Arc;

use burnish::bench::factor::time_per_pixel;
use burnish::brdf::poulin_fournier::PoulinFournier;
use burnish::brdf::{factorized, BrdfKind, Material};
use burnish::factor::{self, Options, Source};
use burnish::plan::PlanMode;
use burnish::render::Renderer;
use burnish::vk::Context;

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
            let fac = time_per_pixel(
                &ctx,
                &renderer,
                Material::new(BrdfKind::Factorized),
                n,
                (w, h),
                9,
            )?;
            match direct {
                Some(m) => {
                    let d = time_per_pixel(&ctx, &renderer, *m, n, (w, h), 9)?;
                    println!("| {name} | {n} | {d:.2} | {fac:.2} | {:.2} |", fac / d);
                }
                None => println!("| {name} | {n} | — | {fac:.2} | — |"),
            }
        }
    }
    renderer.destroy(&ctx);
    Ok(())
}
