//! `burnish render`.

use std::path::PathBuf;

use anyhow::Context as _;

use crate::brdf::{BrdfKind, Material};
use crate::env::{EnvMap, GpuEnvironment};
use crate::output;
use crate::pass::environment::{EnvSettings, Strategy};
use crate::plan::{FramePlan, PlanMode};
use crate::render::{Environment, Renderer};
use crate::scene::Scene;
use crate::vk::Context;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// A glTF 2.0 scene (.gltf or .glb) to render instead of a built-in scene, lit by
    /// its own KHR_lights_punctual lights (and --env); see docs/gltf.md.
    #[arg(value_name = "FILE.gltf|FILE.glb")]
    file: Option<PathBuf>,
    /// The glTF file's camera to render through (its index in `cameras`).
    #[arg(long, value_name = "N")]
    camera: Option<usize>,
    /// Built-in scene: default, sphere, plane or disc.
    #[arg(long, default_value = "default")]
    scene: String,
    /// BRDF of the single-object scenes (sphere, plane, disc). `factorized:NAME`
    /// factors NAME (an analytic BRDF with its --param, or poulin_fournier) at
    /// --factor-size (cached on disk); `factorized:DIR` reads what `burnish brdf factor
    /// --output DIR` wrote.
    #[arg(long)]
    brdf: Option<String>,
    /// Map size N of `--brdf factorized:NAME`.
    #[arg(long, default_value_t = 32)]
    factor_size: usize,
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
    /// Equirectangular environment map (.hdr or .exr) lighting the scene.
    #[arg(long)]
    env: Option<PathBuf>,
    /// Environment strategy: prefiltered, grid, mc, fis, fis_aniso, fis_shared, mis, mis_alias, split, split_table, reference, fis_baseline (fis with the kernels before issue 16's speed-ups, to time against), mis_guided (mis with its CDF bisections narrowed by guide tables: the same image, not faster on lavapipe).
    #[arg(long, default_value = "fis")]
    strategy: String,
    /// Samples (grid directions) per pixel for the environment [default: 40, or
    /// 65536 for the reference].
    #[arg(long)]
    samples: Option<u32>,
    /// Filtered importance sampling lod bias.
    #[arg(long, default_value_t = crate::pass::environment::DEFAULT_LOD_BIAS)]
    lod_bias: f32,
    /// Without point lights: light the scene by the environment alone.
    #[arg(long)]
    no_lights: bool,
    /// How the shading passes are built: planned (one pipeline per BRDF the scene
    /// uses, each over the screen tiles holding that BRDF) or uber (one shader per
    /// pass dispatching on the material kind, the baseline; `burnish bench plan`
    /// measures the two).
    #[arg(long, default_value = "planned")]
    plan: String,
    /// Print the frame plan (passes, variants and why) before rendering.
    #[arg(long)]
    explain: bool,
}

impl RenderArgs {
    /// What `burnish` with no arguments renders.
    pub fn default_scene() -> RenderArgs {
        RenderArgs {
            file: None,
            camera: None,
            scene: "default".into(),
            brdf: None,
            factor_size: 32,
            params: Vec::new(),
            size: None,
            output: None,
            exposure: 1.0,
            env: None,
            strategy: "fis".into(),
            samples: None,
            lod_bias: crate::pass::environment::DEFAULT_LOD_BIAS,
            no_lights: false,
            plan: "planned".into(),
            explain: false,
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
    if let Some(file) = &args.file {
        return run_gltf(args, file);
    }
    if args.camera.is_some() {
        anyhow::bail!("--camera N picks a glTF file's camera; give the file too");
    }
    let material = match (&args.brdf, args.params.is_empty()) {
        (Some(name), _) if name.starts_with("factorized") => {
            Some(factored_material(name, &args.params, args.factor_size)?)
        }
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
    if args.no_lights {
        scene.lights.clear();
    }
    scene.validate()?;
    let (settings, samples) = env_settings(args)?;
    let (env_map, settings, split_note) = load_environment(args, settings)?;
    if !(args.exposure.is_finite() && args.exposure > 0.0) {
        anyhow::bail!("--exposure {} must be a positive number", args.exposure);
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{}.exr", args.scene)));
    let (exr, png) = output::output_paths(&out);

    let mode = PlanMode::from_name(&args.plan)?;
    if args.explain {
        let env = env_map.as_ref().map(|_| &settings);
        let plan = split_note.apply(FramePlan::with_mode(&scene, env, mode));
        print!("{plan}");
        let pixels = u64::from(scene.width) * u64::from(scene.height);
        let dir = crate::cli::cache_dir();
        print!(
            "{}",
            crate::plan::cost::explain(&plan, &dir, pixels, scene.lights.len())?
        );
    }
    let ctx = Context::new(&crate::cli::context_options())?;
    let frame = match &env_map {
        None => {
            let renderer = Renderer::with_mode(&ctx, mode)?;
            let rendered = renderer.render(&ctx, &scene);
            renderer.destroy(&ctx);
            rendered?.frame
        }
        Some(map) => {
            let gpu_map = if settings.strategy == Strategy::Prefiltered {
                GpuEnvironment::upload_with_prefiltered(&ctx, map)?
            } else {
                GpuEnvironment::upload(&ctx, map)?
            };
            let rendered = Renderer::with_environment(&ctx, settings.strategy).and_then(|mut r| {
                r.set_mode(mode);
                let out = if settings.strategy == Strategy::Reference {
                    render_reference_cached(&ctx, &r, &scene, map, &gpu_map, samples)
                } else {
                    let env = Environment {
                        map: &gpu_map,
                        settings,
                    };
                    r.render_lit(&ctx, &scene, Some(env)).map(|x| x.frame)
                };
                r.destroy(&ctx);
                out
            });
            gpu_map.destroy(&ctx);
            rendered?
        }
    };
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

/// The material of `--brdf factorized:NAME|DIR`, its table registered
/// ([`crate::brdf::factorized`]).
fn factored_material(spec: &str, params: &[String], size: usize) -> anyhow::Result<Material> {
    use crate::brdf::factorized;
    use crate::factor;
    let Some(what) = spec.strip_prefix("factorized:").filter(|w| !w.is_empty()) else {
        anyhow::bail!(
            "--brdf {spec}: write factorized:NAME (a BRDF to factor, e.g. factorized:ward) \
             or factorized:DIR (the output of `burnish brdf factor`)"
        );
    };
    let source_name = BrdfKind::from_name(what).is_ok_and(|k| k != BrdfKind::Factorized)
        || what == "poulin_fournier";
    let fact = if source_name {
        let source = factor::source_from_cli(what, params, None)?;
        let (f, cached) = factor::factor_cached(source.as_ref(), &factor::Options::new(size))?;
        eprintln!(
            "factorized:{what} at {size}x{size}{}",
            if cached { " (from the disk cache)" } else { "" }
        );
        f
    } else {
        if !params.is_empty() {
            anyhow::bail!("--brdf factorized:DIR takes no --param (the maps are the BRDF)");
        }
        factor::read_dir(std::path::Path::new(what))?
    };
    Ok(factorized::material(std::sync::Arc::new(fact.table()?)))
}

/// The `--env` map (its load warning printed), and `settings` resolved for it: the
/// plan runs `split` only on a map with bright regions, `fis` otherwise (the note
/// says why, for `--explain`).
fn load_environment(
    args: &RenderArgs,
    settings: EnvSettings,
) -> anyhow::Result<(Option<EnvMap>, EnvSettings, SplitNote)> {
    let Some(path) = &args.env else {
        return Ok((None, settings, SplitNote::default()));
    };
    let (map, report) = EnvMap::load(path)?;
    if let Some(w) = report.warning(&path.display().to_string()) {
        eprintln!("{w}");
    }
    let (settings, note, shape) = crate::plan::resolve_split(settings, &map)?;
    Ok((Some(map), settings, SplitNote { note, shape }))
}

/// What [`crate::plan::resolve_split`] found, for `--explain`.
#[derive(Default)]
struct SplitNote {
    note: Option<String>,
    shape: Option<crate::env::split::SplitShape>,
}

impl SplitNote {
    /// `plan` with the split's shape and note.
    fn apply(&self, plan: FramePlan) -> FramePlan {
        let mut plan = plan.with_split(self.shape);
        if let Some(note) = &self.note {
            plan.note_environment(note);
        }
        plan
    }
}

/// The environment settings of `args`, checked, and the sample count (the
/// reference's total, which its batches may take beyond one dispatch's limit).
fn env_settings(args: &RenderArgs) -> anyhow::Result<(EnvSettings, u32)> {
    let strategy = Strategy::from_name(&args.strategy)?;
    let samples = args.samples.unwrap_or(if strategy == Strategy::Reference {
        65_536
    } else {
        40
    });
    let settings = EnvSettings {
        lod_bias: args.lod_bias,
        ..EnvSettings::new(strategy, samples.min(crate::pass::environment::MAX_SAMPLES))
    };
    // The reference runs in batches, so only it may exceed one dispatch's limit.
    if strategy != Strategy::Reference || samples == 0 {
        EnvSettings {
            samples,
            ..settings
        }
        .validate()?;
    }
    if strategy == Strategy::Reference && samples > 4096 && !samples.is_multiple_of(4096) {
        anyhow::bail!(
            "--samples {samples} for the reference must be a multiple of 4096 (or at most 4096)"
        );
    }
    Ok((settings, samples))
}

/// A progress bar over the reference's `samples` (drawn only on a terminal).
fn reference_bar(samples: u32) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(u64::from(samples));
    let style = indicatif::ProgressStyle::with_template(
        "reference {elapsed_precise} [{bar:30}] {pos}/{len} samples, ETA {eta}",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// `burnish render FILE.gltf|FILE.glb`: the raster G-buffer pass, then the shading passes.
fn run_gltf(args: &RenderArgs, file: &std::path::Path) -> anyhow::Result<()> {
    use crate::gbuffer::raster::RasterGBufferPass;
    use crate::scene::gltf::{load, LoadOptions};
    if args.scene != "default" || args.brdf.is_some() || !args.params.is_empty() {
        anyhow::bail!(
            "--scene, --brdf and --param apply to the built-in scenes; a glTF file brings its own \
             materials (see the `extras` schema in docs/gltf.md)"
        );
    }
    let size = args.size.as_deref().map(parse_size).transpose()?;
    let loaded = load(
        file,
        &LoadOptions {
            camera: args.camera,
            size,
        },
    )?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut scene = loaded.scene.clone();
    if args.no_lights {
        scene.lights.clear();
    }
    scene.validate()?;
    let (settings, samples) = env_settings(args)?;
    let (env_map, settings, split_note) = load_environment(args, settings)?;
    if env_map.is_none() && settings.strategy == Strategy::Reference {
        anyhow::bail!("--strategy reference needs --env MAP");
    }
    if env_map.is_none() && scene.lights.is_empty() {
        eprintln!(
            "warning: {} has no lights{} and no --env was given: the image is black",
            file.display(),
            if args.no_lights { " (--no-lights)" } else { "" }
        );
    }
    if !(args.exposure.is_finite() && args.exposure > 0.0) {
        anyhow::bail!("--exposure {} must be a positive number", args.exposure);
    }
    let stem = file
        .file_stem()
        .map_or_else(|| "gltf".into(), |s| s.to_string_lossy().into_owned());
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{stem}.exr")));
    let (exr, png) = output::output_paths(&out);
    let mode = PlanMode::from_name(&args.plan)?;
    if args.explain {
        let env = env_map.as_ref().map(|_| &settings);
        let pixel = loaded.mesh.needs_pixel_material();
        let mut plan =
            split_note.apply(FramePlan::with_mode(&scene, env, mode).with_pixel_material(pixel));
        plan.passes
            .retain(|p| p.kind != crate::plan::PassKind::AnalyticGBuffer);
        println!(
            "raster G-buffer (pass/gbuffer_raster.vert + {}): {} triangles in {} draws, \
             {} materials, through {}; {}",
            if pixel {
                ".frag"
            } else {
                "gbuffer_raster_geometry.frag"
            },
            loaded.mesh.indices.len() / 3,
            loaded.mesh.draws.len(),
            scene.materials.len(),
            loaded.camera_note,
            if pixel {
                "with the per-pixel material attachments (a draw has a base colour, \
                 metallic-roughness, occlusion or anisotropy texture)"
            } else {
                "without the per-pixel material attachments (no draw's textures vary its parameters)"
            }
        );
        print!("{plan}");
    }
    let ctx = Context::new(&crate::cli::context_options())?;
    let raster = RasterGBufferPass::new(&ctx)?;
    let result = (|| -> anyhow::Result<crate::render::MeshFrame> {
        match &env_map {
            None => {
                let renderer = Renderer::with_mode(&ctx, mode)?;
                let r = renderer.render_mesh(&ctx, &raster, &scene, &loaded.mesh, None);
                renderer.destroy(&ctx);
                Ok(r?)
            }
            Some(map) => {
                let gpu_map = if settings.strategy == Strategy::Prefiltered {
                    GpuEnvironment::upload_with_prefiltered(&ctx, map)?
                } else {
                    GpuEnvironment::upload(&ctx, map)?
                };
                let r = Renderer::with_environment(&ctx, settings.strategy).and_then(|mut r| {
                    r.set_mode(mode);
                    let out = if settings.strategy == Strategy::Reference {
                        // Not from the disk cache: its key does not cover the mesh.
                        let bar = reference_bar(samples);
                        let batch = crate::cache::reference_batch(samples);
                        let out = r.render_mesh_reference(
                            &ctx,
                            &raster,
                            &scene,
                            &loaded.mesh,
                            &gpu_map,
                            samples,
                            batch,
                            &mut |done| bar.set_position(u64::from(done)),
                        );
                        bar.finish_and_clear();
                        out.map(|(frame, _)| frame)
                    } else {
                        let env = Environment {
                            map: &gpu_map,
                            settings,
                        };
                        r.render_mesh(&ctx, &raster, &scene, &loaded.mesh, Some(env))
                    };
                    r.destroy(&ctx);
                    out
                });
                gpu_map.destroy(&ctx);
                Ok(r?)
            }
        }
    })();
    raster.destroy(&ctx);
    let frame = result?;
    output::write_exr(&exr, &frame.rendered.frame)?;
    output::write_png(&png, &frame.rendered.frame, args.exposure)?;
    println!(
        "rendered {} {}x{} on {} (raster {:.2} ms, shading {:.2} ms GPU): {} and {}",
        file.display(),
        scene.width,
        scene.height,
        ctx.device_name(),
        frame.raster_ns * 1e-6,
        frame.rendered.frame.shading_ns * 1e-6,
        exr.display(),
        png.display()
    );
    Ok(())
}

/// The reference frame, from the disk cache when the same inputs were rendered before.
fn render_reference_cached(
    ctx: &Context,
    renderer: &Renderer,
    scene: &Scene,
    map: &EnvMap,
    env: &GpuEnvironment,
    samples: u32,
) -> crate::Result<crate::render::Frame> {
    let bar = reference_bar(samples);
    let rendered = crate::cache::reference_with_progress(
        ctx,
        Some(renderer),
        scene,
        map,
        env,
        samples,
        &mut |done| bar.set_position(u64::from(done)),
    );
    bar.finish_and_clear();
    let (frame, _, origin) = rendered?;
    if origin == crate::cache::Origin::Cached {
        eprintln!(
            "reference: read from the disk cache ({})",
            crate::cli::cache_dir().display()
        );
    }
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use crate::cli::{command, Cli, Command};
    use clap::FromArgMatches;

    #[test]
    fn negative_numbers_are_values() {
        let parse = |args: &[&str]| {
            command()
                .try_get_matches_from(args)
                .and_then(|m| Cli::from_arg_matches(&m))
        };
        let cli = parse(&[
            "burnish",
            "render",
            "--lod-bias",
            "-1",
            "--exposure",
            "-2.5",
        ])
        .unwrap_or_else(|e| panic!("{e}"));
        let Some(Command::Render(args)) = cli.command else {
            panic!("not render: {cli:?}")
        };
        assert_eq!((args.lod_bias, args.exposure), (-1.0, -2.5));
        // Flags still parse as flags.
        assert!(parse(&["burnish", "render", "-x"]).is_err());
        command().debug_assert();
    }
}
