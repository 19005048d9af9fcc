//! `burnish render`.

use std::path::PathBuf;

use anyhow::Context as _;

use crate::brdf::{BrdfKind, Material};
use crate::output;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::vk::Context;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Built-in scene: default, sphere, plane or disc.
    #[arg(long, default_value = "default")]
    scene: String,
    /// BRDF of the single-object scenes (sphere, plane, disc).
    #[arg(long)]
    brdf: Option<String>,
    /// BRDF parameter, KEY=VALUE (repeatable), e.g. --param alpha_x=0.05.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Image size, WxH (default: the scene's own).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Output path; both PATH.exr (linear) and PATH.png (tone-mapped) are written.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Exposure multiplier applied before tone mapping the PNG.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
}

impl RenderArgs {
    /// What `burnish` with no arguments renders.
    pub fn default_scene() -> RenderArgs {
        RenderArgs {
            scene: "default".into(),
            brdf: None,
            params: Vec::new(),
            size: None,
            output: None,
            exposure: 1.0,
        }
    }
}

/// Parses "WxH".
pub fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size '{s}' is not of the form WxH (e.g. 512x512)"))?;
    let w: u32 = w
        .trim()
        .parse()
        .with_context(|| format!("--size '{s}': bad width"))?;
    let h: u32 = h
        .trim()
        .parse()
        .with_context(|| format!("--size '{s}': bad height"))?;
    Ok((w, h))
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let material = match (&args.brdf, args.params.is_empty()) {
        (Some(name), _) => Some(Material::from_key_values(
            BrdfKind::from_name(name)?,
            &args.params,
        )?),
        (None, false) if args.scene != "default" => {
            Some(Material::from_key_values(BrdfKind::GgxAniso, &args.params)?)
        }
        (None, false) => {
            anyhow::bail!("--param needs --brdf (the default scene has one sphere per BRDF)")
        }
        (None, true) => None,
    };
    let mut scene = Scene::builtin(&args.scene, material)?;
    if let Some(size) = &args.size {
        (scene.width, scene.height) = parse_size(size)?;
    }
    scene.validate()?;
    if !(args.exposure.is_finite() && args.exposure > 0.0) {
        anyhow::bail!("--exposure {} must be a positive number", args.exposure);
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{}.exr", args.scene)));
    let (exr, png) = output::output_paths(&out);

    let ctx = Context::new(&Default::default())?;
    let renderer = Renderer::new(&ctx)?;
    let rendered = renderer.render(&ctx, &scene);
    renderer.destroy(&ctx);
    let frame = rendered?.frame;
    output::write_exr(&exr, &frame)?;
    output::write_png(&png, &frame, args.exposure)?;
    println!(
        "rendered '{}' {}x{} on {} (shading {:.2} ms GPU): {} and {}",
        args.scene,
        frame.width,
        frame.height,
        ctx.device_name(),
        frame.shading_ns * 1e-6,
        exr.display(),
        png.display()
    );
    Ok(())
}
