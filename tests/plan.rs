//! Frame plans: which passes run, which variants are compiled, the per-tile binning,
//! and planned frames (one specialized pipeline per BRDF, over its tiles) against the
//! uber shaders.

mod common;

use burnish::brdf::{BrdfKind, Material};
use burnish::env::GpuEnvironment;
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::pass::tiles::TileBins;
use burnish::pass::{direct, tiles};
use burnish::plan::{FramePlan, PassKind, PlanMode};
use burnish::render::{Environment, Frame, Renderer};
use burnish::scene::{Scene, BUILTIN_SCENES};
use burnish::shader::{Variant, BRDF_CONSTANT_ID, TANGENT_CONSTANT_ID};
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
        [
            &PassKind::AnalyticGBuffer,
            &PassKind::TileBinning,
            &PassKind::Direct
        ]
    );
    let direct = plan.direct().unwrap();
    assert_eq!(direct.brdfs, BrdfKind::ALL.to_vec());
    assert_eq!(direct.dispatches.len(), 8);
    for (d, k) in direct.dispatches.iter().zip(BrdfKind::ALL) {
        assert_eq!(d.brdf, Some(k), "one dispatch per kind, over its tiles");
    }
    let text = plan.to_string();
    assert!(!text.contains("environment"), "{text}");
    assert!(
        text.contains("BRDF_ONLY = 4 (ward), TILED = 1: over its tiles"),
        "{text}"
    );
    assert!(text.contains("tile binning"), "{text}");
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
        [&PassKind::AnalyticGBuffer, &PassKind::Environment(env)],
        "one BRDF kind: no binning"
    );
    let e = plan.environment().unwrap();
    assert_eq!(e.brdfs, [BrdfKind::Ward]);
    assert_eq!(
        e.dispatches
            .iter()
            .map(|d| (d.brdf, d.tiled))
            .collect::<Vec<_>>(),
        [(Some(BrdfKind::Ward), false)],
        "the environment pass is specialized too, over the whole image"
    );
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
fn isotropic_materials_get_no_tangent_frame_variant() {
    // Only isotropic materials: no dispatch reads the tangent in the direct pass.
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::BlinnPhong))).unwrap();
    let mut ggx = Material::new(BrdfKind::GgxAniso);
    (ggx.params.alpha_x, ggx.params.alpha_y) = (0.2, 0.2);
    scene.materials.push(ggx);
    scene.materials.push(Material::new(BrdfKind::Lambert));
    let plan = FramePlan::new(&scene, None);
    let direct = plan.direct().unwrap();
    assert_eq!(direct.dispatches.len(), 3);
    for d in &direct.dispatches {
        assert!(!d.tangent_frame, "{plan}");
        assert_eq!(
            d.variant
                .constants()
                .find(|(id, _)| *id == TANGENT_CONSTANT_ID),
            Some((TANGENT_CONSTANT_ID, 0))
        );
    }
    assert!(plan.to_string().contains("TANGENT_FRAME = 0"), "{plan}");
    // One anisotropic GGX makes its kind read the tangent; the others still do not.
    let mut aniso = Material::new(BrdfKind::GgxAniso);
    (aniso.params.alpha_x, aniso.params.alpha_y) = (0.05, 0.3);
    scene.materials.push(aniso);
    let plan = FramePlan::new(&scene, None);
    for d in &plan.direct().unwrap().dispatches {
        assert_eq!(
            d.tangent_frame,
            d.brdf == Some(BrdfKind::GgxAniso),
            "{plan}"
        );
    }
    // Banks needs the tangent whatever its parameters.
    assert!(!Material::new(BrdfKind::Banks).is_isotropic());
    // Environment passes keep the tangent frame (their samples are generated in it).
    let env = EnvSettings::new(Strategy::Mc, 4);
    let plan = FramePlan::new(&scene, Some(&env));
    assert!(plan
        .environment()
        .unwrap()
        .dispatches
        .iter()
        .all(|d| d.tangent_frame));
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
    assert!(!plan.binned());
    // G-buffer + classify + compact + 8 direct variants.
    assert_eq!(FramePlan::new(&scene, None).pipelines().len(), 11);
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
        "G-buffer pass + the ward direct variant (one kind: no binning)"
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
    // Two kinds: the binning passes and the two tiled variants.
    scene.materials.push(Material::new(BrdfKind::Ward));
    renderer.render(&gpu, &scene).unwrap();
    assert_eq!(renderer.compilations(), 7);
    // Exactly the plan's pipelines (and the single-kind variants of before) exist.
    let compiled = renderer.compiled_variants();
    let plan = FramePlan::new(&scene, None);
    assert!(plan.binned());
    for (shader, variant) in plan.pipelines() {
        let key = (shader.to_string(), variant);
        assert!(compiled.contains(&key), "{key:?} in {compiled:?}");
    }
    assert!(compiled.contains(&(tiles::CLASSIFY_SHADER.to_string(), Variant::default())));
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
fn planned_and_uber_agree_for_every_environment_strategy() {
    let gpu = Gpu::new();
    let map = common::sun_map();
    let map = GpuEnvironment::upload_with_prefiltered(&gpu, &map).unwrap();
    let mut scene = Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (64, 32);
    for strategy in Strategy::ALL {
        let mut planned = Renderer::with_environment(&gpu, strategy).unwrap();
        planned.set_mode(PlanMode::Planned);
        let mut uber = Renderer::with_environment(&gpu, strategy).unwrap();
        uber.set_mode(PlanMode::Uber);
        let (a, b) = if strategy == Strategy::Reference {
            let a = planned
                .render_reference(&gpu, &scene, &map, 64, 32)
                .unwrap();
            let b = uber.render_reference(&gpu, &scene, &map, 64, 32).unwrap();
            (a, b)
        } else {
            let env = Some(Environment {
                map: &map,
                settings: EnvSettings::new(strategy, 8),
            });
            let a = planned.render_lit(&gpu, &scene, env).unwrap();
            let b = uber.render_lit(&gpu, &scene, env).unwrap();
            (a, b)
        };
        assert!(
            a.tiles.is_some() && b.tiles.is_none(),
            "only planned frames bin"
        );
        let worst = worst_relative(&a.frame, &b.frame);
        println!(
            "{}: worst relative difference planned vs uber {worst:.2e}",
            strategy.name()
        );
        assert!(
            worst <= 1e-5,
            "{}: planned vs uber with an environment: {worst:e}",
            strategy.name()
        );
        planned.destroy(&gpu);
        uber.destroy(&gpu);
    }
    map.destroy(&gpu);
}

#[test]
fn background_tiles_are_not_dispatched() {
    let gpu = Gpu::new();
    let mut scene = Scene::builtin("default", None).unwrap();
    // Not a multiple of 8: the last column and row of tiles are partial.
    (scene.width, scene.height) = (203, 101);
    let renderer = Renderer::new(&gpu).unwrap();
    let r = renderer.render(&gpu, &scene).unwrap();
    renderer.destroy(&gpu);
    let counts = r.tiles.expect("a planned frame bins its tiles");
    let (tx, ty) = (203u32.div_ceil(8), 101u32.div_ceil(8));
    assert_eq!(counts.tiles, tx * ty);
    // The GPU's masks against the masks of the read-back G-buffer, computed on the CPU.
    let want = tiles::cpu_masks(&r.gbuffer, &scene.materials);
    assert_eq!(counts.masks, want, "tile masks");
    for (k, n) in &counts.per_kind {
        let expected = want.iter().filter(|&&m| m & (1 << *k as u32) != 0).count() as u32;
        assert_eq!(*n, expected, "{}: tiles in its list", k.name());
        assert!(*n > 0, "{}: the default scene shows every BRDF", k.name());
    }
    let background = want.iter().filter(|&&m| m == 0).count() as u32;
    println!(
        "{} tiles: {background} background only, {} dispatched, {} workgroups over the 8 kinds",
        counts.tiles,
        counts.shaded_tiles(),
        counts.dispatched_workgroups()
    );
    assert!(
        background > 0,
        "the default scene has background-only tiles"
    );
    assert_eq!(counts.shaded_tiles(), counts.tiles - background);
    assert_eq!(
        counts.dispatched_workgroups(),
        want.iter().map(|m| m.count_ones()).sum::<u32>(),
        "one workgroup per (tile, kind it holds); none for background tiles"
    );
}

#[test]
fn mixed_tiles_shade_each_pixel_once_by_its_own_brdf() {
    let gpu = Gpu::new();
    let mut scene = Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (96, 48);
    let planned = Renderer::new(&gpu).unwrap();
    let uber = Renderer::with_mode(&gpu, PlanMode::Uber).unwrap();
    let mut g = planned.render(&gpu, &scene).unwrap().gbuffer;
    // Every covered pixel gets a random id: one of the 8 materials, an id outside
    // the table, or background; so nearly every tile is mixed.
    let mut rng = common::Rng::new(17);
    let n = scene.materials.len() as u64;
    for id in g.material.iter_mut().filter(|m| **m != BACKGROUND_ID) {
        *id = match rng.next_u64() % (n + 2) {
            k if k < n => k as u32,
            k if k == n => 1000,
            _ => BACKGROUND_ID,
        };
    }
    for mode_env in [false, true] {
        let a;
        let b;
        if mode_env {
            // Lights on top of nothing: accumulate must not double-count any pixel.
            let mut lit = scene.clone();
            lit.lights.push(lit.lights[0]);
            a = planned.shade(&gpu, &lit, &g).unwrap();
            b = uber.shade(&gpu, &lit, &g).unwrap();
        } else {
            a = planned.shade(&gpu, &scene, &g).unwrap();
            b = uber.shade(&gpu, &scene, &g).unwrap();
        }
        let worst = worst_relative(&a, &b);
        assert!(worst <= 1e-5, "mixed tiles: planned vs uber {worst:e}");
        let magenta = a
            .pixels
            .iter()
            .filter(|p| **p == [1.0, 0.0, 1.0, 1.0])
            .count();
        let unknown = g.material.iter().filter(|&&m| m == 1000).count();
        assert_eq!(
            magenta, unknown,
            "every unknown id, and only those, is magenta"
        );
    }
    planned.destroy(&gpu);
    uber.destroy(&gpu);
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

#[test]
fn tile_lists_are_exact_at_the_largest_frame() {
    let gpu = Gpu::new();
    // Exactly MAX_TILES tiles (1000 × 896 today): the list builder's invocations then
    // run the most loop iterations lavapipe allows them (it silently cuts loops
    // beyond). The grid is the most nearly square factorization of the limit, so
    // raising the limit exercises the larger frame; tile coordinates pack in 16 bits.
    let max = tiles::MAX_TILES;
    let tx = (max.isqrt()..=max.min(0xffff))
        .find(|d| max.is_multiple_of(*d))
        .unwrap_or_else(|| max.isqrt() + 1);
    let ty = max / tx;
    assert!(
        ty <= 0xffff && tx * ty <= max && tx * (ty + 1) > max,
        "{tx}×{ty}"
    );
    let tile = burnish::gpu::TILE_SIZE;
    let mut bins = TileBins::new(&gpu, tx * tile, ty * tile).unwrap();
    let mut rng = common::Rng::new(5);
    let masks: Vec<u32> = (0..tx * ty)
        .map(|_| match rng.next_u64() % 4 {
            0 => 0,
            _ => (rng.next_u64() & 0xff) as u32,
        })
        .collect();
    bins.write_masks(&masks).unwrap();
    let compact = tiles::compact_pipeline(&gpu).unwrap();
    gpu.one_shot("lists", |cmd| {
        bins.record_lists(&gpu, cmd, &compact)?;
        gpu.transfer_to_host_barrier(cmd);
        Ok(())
    })
    .unwrap();
    let lists = bins.lists().unwrap();
    for (k, list) in BrdfKind::ALL.into_iter().zip(&lists) {
        let want: Vec<u32> = (0..tx * ty)
            .filter(|&t| masks[t as usize] & (1 << k as u32) != 0)
            .map(|t| (t % tx) | ((t / tx) << 16))
            .collect();
        assert_eq!(list.len(), want.len(), "{}: list length", k.name());
        assert!(*list == want, "{}: entries", k.name());
    }
    let counts = bins.counts().unwrap();
    assert_eq!(counts.masks, masks);
    compact.destroy(&gpu);
    bins.destroy(&gpu);

    // One row of tiles more is refused with the numbers, before any allocation.
    let (w, h) = (tx * tile, (ty + 1) * tile);
    let e = TileBins::new(&gpu, w, h).err().unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("{w}×{h}")) && msg.contains(&format!("takes 1 to {max}")),
        "{msg}"
    );
}

#[test]
fn fis_variants_are_specializations_of_one_shader_and_explained() {
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::GgxAniso))).unwrap();
    scene.lights.clear();
    for (strategy, value, words) in [
        (Strategy::Fis, None, "FIS_VARIANT = 0: isotropic footprint"),
        (
            Strategy::FisAniso,
            Some(1),
            "FIS_VARIANT = 1: anisotropic footprint",
        ),
        (
            Strategy::FisShared,
            Some(7),
            "computed once per material and frame",
        ),
    ] {
        let env = EnvSettings::new(strategy, 40);
        let plan = FramePlan::new(&scene, Some(&env));
        let e = plan.environment().unwrap();
        assert_eq!(e.shader, "pass/env_fis.comp");
        let base = Variant::default().with(BRDF_CONSTANT_ID, BrdfKind::GgxAniso as u32);
        let want = match value {
            Some(v) => base.with(burnish::pass::environment::FIS_CONSTANT_ID, v),
            None => base,
        };
        assert_eq!(e.dispatches[0].variant, want, "{}", strategy.name());
        let text = plan.to_string();
        assert!(text.contains(words), "{text}");
        assert!(text.contains("lod bias 0.5"), "{text}");
    }
}
