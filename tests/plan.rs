//! Frame plans: which passes run, which variants are compiled, and planned frames
//! (one specialized direct pipeline per BRDF) against the uber shader.

mod common;

use burnish::brdf::{BrdfKind, Material};
use burnish::env::{EnvMap, GpuEnvironment};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::direct;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::plan::{FramePlan, PassKind, PlanMode};
use burnish::render::{Environment, Frame, Renderer};
use burnish::scene::{Scene, BUILTIN_SCENES};
use burnish::shader::{Variant, BRDF_CONSTANT_ID};
use common::Gpu;

fn kinds(plan: &FramePlan) -> Vec<&PassKind> {
    plan.passes.iter().map(|p| &p.kind).collect()
}

#[test]
fn no_environment_means_no_environment_pass() {
    let scene = Scene::builtin("default", None).unwrap();
    let plan = FramePlan::new(&scene, None);
    assert!(plan.environment().is_none(), "{plan}");
    assert_eq!(
        kinds(&plan),
        [&PassKind::AnalyticGBuffer, &PassKind::Direct]
    );
    let direct = plan.direct().unwrap();
    assert_eq!(direct.brdfs, BrdfKind::ALL.to_vec());
    assert_eq!(direct.dispatches.len(), 8);
    assert_eq!(
        direct
            .dispatches
            .iter()
            .filter(|d| d.writes_unshaded)
            .count(),
        1,
        "exactly one dispatch writes background and error pixels"
    );
    let text = plan.to_string();
    assert!(!text.contains("environment"), "{text}");
    assert!(text.contains("BRDF_ONLY = 4 (ward)"), "{text}");
}

#[test]
fn environment_without_lights_means_no_direct_pass() {
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::Ward))).unwrap();
    scene.lights.clear();
    let env = EnvSettings::new(Strategy::Fis, 16);
    let plan = FramePlan::new(&scene, Some(&env));
    assert!(plan.direct().is_none(), "{plan}");
    assert_eq!(
        kinds(&plan),
        [&PassKind::AnalyticGBuffer, &PassKind::Environment(env)]
    );
    assert_eq!(plan.environment().unwrap().brdfs, [BrdfKind::Ward]);
    assert!(plan.to_string().contains("'fis' strategy, 16 sample(s)"));

    // No lights and no environment: the direct pass still writes the output.
    let plan = FramePlan::new(&scene, None);
    let direct = plan.direct().expect("something must write the output");
    assert!(direct.reason.contains("nothing else"), "{plan}");

    // Lights and an environment: both.
    scene.lights = burnish::scene::default_lights();
    let plan = FramePlan::new(&scene, Some(&env));
    assert!(plan.environment().is_some() && plan.direct().is_some());
}

#[test]
fn plan_modes_parse_and_uber_has_one_direct_dispatch() {
    assert_eq!(PlanMode::from_name("uber").unwrap(), PlanMode::Uber);
    assert_eq!(PlanMode::from_name("planned").unwrap(), PlanMode::Planned);
    assert!(PlanMode::from_name("fast").is_err());
    let scene = Scene::builtin("default", None).unwrap();
    let plan = FramePlan::with_mode(&scene, None, PlanMode::Uber);
    let d = plan.direct().unwrap();
    assert_eq!(d.dispatches.len(), 1);
    assert_eq!(d.dispatches[0].variant, Variant::default());
    assert_eq!(plan.pipelines().len(), 2);
    assert_eq!(FramePlan::new(&scene, None).pipelines().len(), 9);
}

#[test]
fn a_brdf_absent_from_the_scene_is_never_compiled() {
    let gpu = Gpu::new();
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::Ward))).unwrap();
    scene.width = 32;
    scene.height = 32;
    let renderer = Renderer::new(&gpu).unwrap();
    assert_eq!(
        renderer.compilations(),
        1,
        "only the G-buffer pass up front"
    );
    renderer.render(&gpu, &scene).unwrap();
    assert_eq!(
        renderer.compilations(),
        2,
        "G-buffer pass + the ward direct variant"
    );
    let ward = Variant::default().with(BRDF_CONSTANT_ID, BrdfKind::Ward as u32);
    assert_eq!(
        renderer.compiled_variants(),
        vec![
            (direct::SHADER.to_string(), ward),
            (
                burnish::gbuffer::analytic::SHADER.to_string(),
                Variant::default()
            ),
        ]
    );
    // The same variant is never compiled twice.
    renderer.render(&gpu, &scene).unwrap();
    assert_eq!(renderer.compilations(), 2);
    // A new BRDF adds exactly its own variant.
    scene.materials[0] = Material::new(BrdfKind::Lambert);
    renderer.render(&gpu, &scene).unwrap();
    assert_eq!(renderer.compilations(), 3);
    renderer.destroy(&gpu);

    let uber = Renderer::with_mode(&gpu, PlanMode::Uber).unwrap();
    assert_eq!(uber.compilations(), 2, "G-buffer pass + the uber shader");
    uber.render(&gpu, &scene).unwrap();
    assert_eq!(uber.compilations(), 2);
    uber.destroy(&gpu);
}

/// Worst |a − b| / max(|a|, |b|, 1e-6 · peak) over every channel, alpha included.
fn worst_relative(a: &Frame, b: &Frame) -> f32 {
    let peak = a
        .pixels
        .iter()
        .flat_map(|p| p[..3].iter())
        .fold(0.0f32, |m, &v| m.max(v.abs()));
    let mut worst = 0.0f32;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..4 {
            let rel = (x[c] - y[c]).abs() / x[c].abs().max(y[c].abs()).max(1e-6 * peak);
            assert!(x[c].is_finite() && y[c].is_finite());
            worst = worst.max(rel);
        }
    }
    worst
}

#[test]
fn planned_and_uber_frames_agree_for_every_builtin_scene() {
    let gpu = Gpu::new();
    let planned = Renderer::with_mode(&gpu, PlanMode::Planned).unwrap();
    let uber = Renderer::with_mode(&gpu, PlanMode::Uber).unwrap();
    for name in BUILTIN_SCENES {
        let mut scene = Scene::builtin(name, None).unwrap();
        (scene.width, scene.height) = if *name == "default" {
            (128, 64)
        } else {
            (64, 64)
        };
        assert!(!scene.lights.is_empty(), "{name}: point lights");
        let a = planned.render(&gpu, &scene).unwrap();
        let b = uber.render(&gpu, &scene).unwrap().frame;
        let surface = a
            .gbuffer
            .material
            .iter()
            .filter(|&&m| m != BACKGROUND_ID)
            .count();
        assert!(surface > 0, "{name}: something is visible");
        let worst = worst_relative(&a.frame, &b);
        println!("{name}: worst relative difference planned vs uber {worst:.2e}");
        assert!(worst <= 1e-5, "{name}: planned vs uber differ by {worst:e}");
    }
    planned.destroy(&gpu);
    uber.destroy(&gpu);
}

#[test]
fn planned_and_uber_agree_on_top_of_an_environment() {
    let gpu = Gpu::new();
    let map = EnvMap::constant([0.6, 0.5, 0.4], 32, 16).unwrap();
    let map = GpuEnvironment::upload(&gpu, &map).unwrap();
    let settings = EnvSettings::new(Strategy::Mc, 4);
    let mut planned = Renderer::with_environment(&gpu, Strategy::Mc).unwrap();
    planned.set_mode(PlanMode::Planned);
    let mut uber = Renderer::with_environment(&gpu, Strategy::Mc).unwrap();
    uber.set_mode(PlanMode::Uber);
    let mut scene = Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (64, 32);
    let env = Some(Environment {
        map: &map,
        settings,
    });
    let a = planned.render_lit(&gpu, &scene, env).unwrap().frame;
    let b = uber.render_lit(&gpu, &scene, env).unwrap().frame;
    let worst = worst_relative(&a, &b);
    assert!(
        worst <= 1e-5,
        "planned vs uber with an environment: {worst:e}"
    );
    planned.destroy(&gpu);
    uber.destroy(&gpu);
    map.destroy(&gpu);
}

#[test]
fn unknown_material_id_shows_the_error_colour_in_the_planned_frame() {
    let gpu = Gpu::new();
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::Ward))).unwrap();
    (scene.width, scene.height) = (32, 32);
    let renderer = Renderer::new(&gpu).unwrap();
    assert_eq!(renderer.mode(), PlanMode::Planned);
    let r = renderer.render(&gpu, &scene).unwrap();
    let mut g = r.gbuffer.clone();
    let centre = (16 * 32 + 16) as usize;
    assert_eq!(g.material[centre], 0, "the sphere covers the centre");
    g.material[centre] = 7;
    let corner = 0usize;
    assert_eq!(g.material[corner], BACKGROUND_ID);
    let shaded = renderer.shade(&gpu, &scene, &g).unwrap();
    renderer.destroy(&gpu);
    assert_eq!(
        shaded.pixels[centre],
        [1.0, 0.0, 1.0, 1.0],
        "magenta for a material id outside the table"
    );
    assert_eq!(shaded.pixels[corner], [0.0; 4], "background");
    for i in 0..shaded.pixels.len() {
        if i != centre {
            assert_eq!(shaded.pixels[i], r.frame.pixels[i], "pixel {i}");
        }
    }
}
