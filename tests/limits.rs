//! Inputs beyond what the device or burnish supports get a clear error naming the
//! limit before any Vulkan call can fail (and the validation canary stays quiet).

mod common;

use burnish::brdf::{BrdfKind, Material};
use burnish::env::{EnvMap, GpuEnvironment};
use burnish::pass::environment::{EnvSettings, Strategy, MAX_SAMPLES};
use burnish::pass::tiles::{self, TileBins};
use burnish::plan::PlanMode;
use burnish::render::{Environment, Renderer};
use burnish::scene::Scene;
use burnish::vk::Binding;
use common::Gpu;

fn sphere(width: u32, height: u32) -> Scene {
    let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::Lambert))).unwrap();
    (scene.width, scene.height) = (width, height);
    scene
}

fn error_text<T>(r: burnish::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn image_sizes_beyond_the_supported_range_are_refused() {
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let max_dim = gpu.limits().max_image_dimension2_d;
    for (w, h) in [
        (max_dim.max(16384) + 1, 8),
        (8, max_dim.max(16384) + 1),
        (0, 8),
    ] {
        let msg = error_text(renderer.render(&gpu, &sphere(w, h)));
        assert!(
            msg.contains(&format!("{w}x{h}"))
                && (msg.contains("16384x16384") || msg.contains("maxImageDimension2D")),
            "{msg}"
        );
    }
    renderer.destroy(&gpu);
}

/// Worst |a − b| / max(|a|, |b|, 1e-6) over the colour channels.
fn worst_relative(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            (0..3).map(move |c| (x[c] - y[c]).abs() / x[c].abs().max(y[c].abs()).max(1e-6))
        })
        .fold(0.0, f32::max)
}

#[test]
fn a_tile_list_longer_than_one_dispatch_row_runs_in_rows() {
    // A Lambert square filling the view and a small Ward sphere in front of it: the
    // plan bins tiles, and the Lambert list holds every tile of the frame but the few
    // the sphere covers. At 2056² that is nearly 257² = 66,049 tiles, more than
    // lavapipe's maxComputeWorkGroupCount.x and the 65,535 every device has, so a one-row indirect dispatch would be out of range; the list runs
    // as rows of TILE_GROUPS_X workgroups and must shade exactly what the uber plan does.
    let gpu = Gpu::new();
    let side_tiles = 257u32;
    let pixels = side_tiles * burnish::gpu::TILE_SIZE;
    let mut scene = sphere(pixels, pixels);
    scene.materials.push(Material::new(BrdfKind::Ward));
    scene.primitives = vec![
        burnish::scene::Primitive::Square {
            center: glam::Vec3::new(0.0, 0.0, -1.0),
            normal: glam::Vec3::Z,
            tangent: glam::Vec3::X,
            half_size: 2.0,
            material: 0,
        },
        burnish::scene::Primitive::Sphere {
            center: glam::Vec3::new(0.5, 0.5, 0.0),
            radius: 0.05,
            material: 1,
        },
    ];
    let planned = Renderer::with_mode(&gpu, PlanMode::Planned).unwrap();
    assert!(planned
        .plan(&scene, None)
        .passes
        .iter()
        .flat_map(|p| &p.dispatches)
        .any(|d| d.tiled));
    let a = planned.render(&gpu, &scene).unwrap();
    let tiles = a.tiles.as_ref().unwrap();
    let lambert = tiles
        .per_kind
        .iter()
        .find(|(k, _)| *k == BrdfKind::Lambert)
        .unwrap()
        .1;
    assert!(
        lambert > 65_535 && lambert < side_tiles * side_tiles,
        "{lambert} Lambert tiles: not beyond one dispatch row of 65,535 groups"
    );
    planned.destroy(&gpu);
    let uber = Renderer::with_mode(&gpu, PlanMode::Uber).unwrap();
    let b = uber.render(&gpu, &scene).unwrap();
    uber.destroy(&gpu);
    let worst = worst_relative(&a.frame.pixels, &b.frame.pixels);
    println!("{pixels}x{pixels}: {lambert} Lambert tiles, planned vs uber worst {worst:.2e}");
    assert!(worst <= 1e-5, "planned vs uber differ by {worst:e}");
}

#[test]
fn dispatches_beyond_the_workgroup_count_limit_are_refused() {
    let gpu = Gpu::new();
    let max = gpu.limits().max_compute_work_group_count;
    let bins = TileBins::new(&gpu, 64, 64).unwrap();
    let compact = tiles::compact_pipeline(&gpu).unwrap();
    let push = vec![0u8; std::mem::size_of::<burnish::gpu::GpuTileParams>()];
    for axis in 0..3 {
        let mut groups = [1u32; 3];
        groups[axis] = max[axis].saturating_add(1);
        if groups[axis] == max[axis] {
            continue; // u32::MAX: no count beyond it exists
        }
        let r = gpu.one_shot("too many groups", |cmd| {
            compact.dispatch(&gpu, cmd, &[Binding::Buffer(bins.buffer())], &push, groups)
        });
        let msg = error_text(r);
        assert!(
            msg.contains(&format!(
                "{groups:?} workgroups exceed the device limit {max:?}"
            )),
            "{msg}"
        );
    }
    compact.destroy(&gpu);
    bins.destroy(&gpu);
}

#[test]
fn environment_maps_too_large_for_the_device_are_refused() {
    let gpu = Gpu::new();
    let max_dim = gpu.limits().max_image_dimension2_d;
    let (w, h) = (max_dim + 1, 2);
    let map = EnvMap::constant([1.0; 3], w, h).unwrap();
    let msg = error_text(GpuEnvironment::upload(&gpu, &map));
    assert!(
        msg.contains(&format!("{w}x{h} exceeds the device maximum")),
        "{msg}"
    );
}

#[test]
fn sample_counts_beyond_the_supported_range_are_refused() {
    let gpu = Gpu::new();
    let map = EnvMap::constant([1.0; 3], 32, 16).unwrap();
    let env = GpuEnvironment::upload(&gpu, &map).unwrap();
    for strategy in [Strategy::Mc, Strategy::Fis, Strategy::Mis, Strategy::Grid] {
        let renderer = Renderer::with_environment(&gpu, strategy).unwrap();
        for n in [0, MAX_SAMPLES + 1, u32::MAX] {
            let settings = EnvSettings::new(strategy, n);
            let r = renderer.render_lit(
                &gpu,
                &sphere(16, 16),
                Some(Environment {
                    map: &env,
                    settings,
                }),
            );
            let msg = error_text(r);
            assert!(
                msg.contains(&format!(
                    "--samples {n} must be between 1 and {MAX_SAMPLES}"
                )),
                "{}, N = {n}: {msg}",
                strategy.name()
            );
        }
        renderer.destroy(&gpu);
    }
    // The reference runs in batches: its total is bounded only by the batch size.
    let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
    let msg = error_text(renderer.render_reference(&gpu, &sphere(16, 16), &env, 8192, 3000));
    assert!(msg.contains("multiple of the batch size 3000"), "{msg}");
    let msg = error_text(renderer.render_reference(
        &gpu,
        &sphere(16, 16),
        &env,
        2 * (MAX_SAMPLES + 1),
        MAX_SAMPLES + 1,
    ));
    assert!(
        msg.contains(&format!("must be between 1 and {MAX_SAMPLES}")),
        "{msg}"
    );
    renderer.destroy(&gpu);
    env.destroy(&gpu);
}
