//! Environment lighting on lavapipe: white furnace for every strategy, fis = mc on a
//! constant map, and robustness on a sun-dominated map. (Tests on the real maps of
//! ../shared/data live in tests/env_data.rs.)

mod common;

use burnish::brdf::frame::Frame;
use burnish::brdf::{BrdfKind, Material};
use burnish::env::{EnvMap, GpuEnvironment};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::render::{Environment, Renderer};
use burnish::scene::Scene;
use common::Gpu;
use glam::{DVec2, DVec3, DVec4};

/// The strategies rendered in one dispatch (the reference has its own tests, in
/// tests/environment_reference.rs).
const ESTIMATORS: [Strategy; 7] = [
    Strategy::Grid,
    Strategy::Mc,
    Strategy::Fis,
    Strategy::FisAniso,
    Strategy::FisShared,
    Strategy::Mis,
    Strategy::MisAlias,
];

/// Energy-conserving materials (kd + ks ≤ 1 where both appear), moderately rough so
/// that a 256-direction grid also resolves them.
fn furnace_materials() -> Vec<Material> {
    let mut out = Vec::new();
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.8);
    out.push(m);
    let mut m = Material::new(BrdfKind::Phong);
    (m.params.kd, m.params.ks, m.params.n) = (DVec3::splat(0.3), DVec3::splat(0.6), 20.0);
    out.push(m);
    let mut m = Material::new(BrdfKind::WardGmd);
    (m.params.kd, m.params.ks) = (DVec3::splat(0.2), DVec3::splat(0.7));
    (m.params.alpha_x, m.params.alpha_y) = (0.25, 0.45);
    out.push(m);
    let mut m = Material::new(BrdfKind::AshikhminShirley);
    (m.params.rd, m.params.rs, m.params.nu, m.params.nv) =
        (DVec3::splat(0.3), DVec3::splat(0.4), 10.0, 40.0);
    out.push(m);
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.kd, m.params.f0) = (DVec3::splat(0.1), DVec3::splat(0.8));
    (m.params.alpha_x, m.params.alpha_y) = (0.3, 0.5);
    out.push(m);
    out
}

/// Directional albedo ∫ f cos θi dωi in f64: importance sampling on a 256×256
/// stratified grid of u (cell centres), 65,536 samples.
fn albedo(m: &Material, wo: DVec3) -> DVec3 {
    let k = 256;
    let mut sum = DVec3::ZERO;
    for i in 0..k {
        for j in 0..k {
            let u = DVec2::new((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
            if let Some(s) = m.sample(wo, u) {
                sum += s.weight;
            }
        }
    }
    sum / (k * k) as f64
}

struct Furnace {
    /// (pixel index, local wo, material) of the checked pixels.
    pixels: Vec<(usize, DVec3)>,
    frame: Vec<[f32; 4]>,
}

fn render_sphere(
    gpu: &Gpu,
    material: Material,
    map: &GpuEnvironment,
    settings: EnvSettings,
    size: u32,
) -> Furnace {
    let mut scene = Scene::builtin("sphere", Some(material)).unwrap();
    scene.width = size;
    scene.height = size;
    scene.lights.clear();
    let renderer = Renderer::with_environment(gpu, settings.strategy).unwrap();
    let r = renderer
        .render_lit(gpu, &scene, Some(Environment { map, settings }))
        .unwrap();
    renderer.destroy(gpu);
    let eye = scene.view().eye;
    let to3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let mut pixels = Vec::new();
    for (i, &id) in r.gbuffer.material.iter().enumerate() {
        if id == BACKGROUND_ID || (i % 37 != 0 && size > 8) {
            continue;
        }
        let t = r.gbuffer.tangent[i];
        let frame = Frame::new(
            to3(r.gbuffer.normal[i]),
            DVec4::new(t[0] as f64, t[1] as f64, t[2] as f64, t[3] as f64),
        )
        .unwrap();
        let wo = frame.to_local(to3(eye));
        if wo.z > 0.05 {
            pixels.push((i, wo));
        }
    }
    Furnace {
        pixels,
        frame: r.frame.pixels,
    }
}

/// Sample counts and documented tolerances of the white furnace (relative to the
/// f64 albedo): mc and fis at N = 256 carry the error of 256 Hammersley samples;
/// grid needs N = 4096 fixed directions before its quadrature error on these lobes
/// falls to a few percent: measured ≤ 0.5% except Ashikhmin–Shirley at grazing
/// view, 5.0% (at N = 256 it is off by up to 127% there).
fn furnace_case(strategy: Strategy) -> (u32, f64) {
    match strategy {
        Strategy::Mc
        | Strategy::Fis
        | Strategy::FisAniso
        | Strategy::FisShared
        | Strategy::FisBaseline
        | Strategy::Mis
        | Strategy::MisAlias
        | Strategy::MisGuided => (256, 0.02),
        Strategy::Grid => (4096, 0.06),
        Strategy::Reference | Strategy::Prefiltered | Strategy::Split | Strategy::SplitTable => {
            unreachable!(
                "the reference, prefiltering and split (tests/split.rs) have their own tests"
            )
        }
    }
}

#[test]
fn white_furnace_gives_the_directional_albedo_for_every_strategy() {
    let gpu = Gpu::new();
    let white = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let map = GpuEnvironment::upload(&gpu, &white).unwrap();
    let mut failures = Vec::new();
    for m in furnace_materials() {
        for strategy in ESTIMATORS {
            let (n, tolerance) = furnace_case(strategy);
            let furnace = render_sphere(&gpu, m, &map, EnvSettings::new(strategy, n), 48);
            assert!(furnace.pixels.len() >= 20, "enough sphere pixels checked");
            let mut worst = 0.0f64;
            for &(i, wo) in &furnace.pixels {
                let want = albedo(&m, wo);
                let got = furnace.frame[i];
                for c in 0..3 {
                    let rel = (got[c] as f64 - want[c]).abs() / want[c];
                    worst = worst.max(rel);
                }
            }
            println!(
                "{:>18} {:>5}: worst relative error vs f64 albedo {worst:.2e} over {} pixels",
                m.kind.name(),
                strategy.name(),
                furnace.pixels.len()
            );
            if worst > tolerance {
                failures.push(format!(
                    "{} {}: {worst:.3e}",
                    m.kind.name(),
                    strategy.name()
                ));
            }
        }
    }
    map.destroy(&gpu);
    assert!(failures.is_empty(), "white furnace failures: {failures:?}");
}

#[test]
fn fis_equals_mc_on_a_constant_map() {
    let gpu = Gpu::new();
    let white = EnvMap::constant([0.7, 0.5, 0.3], 64, 32).unwrap();
    let map = GpuEnvironment::upload(&gpu, &white).unwrap();
    for m in furnace_materials() {
        let mc = render_sphere(&gpu, m, &map, EnvSettings::new(Strategy::Mc, 40), 32).frame;
        // The shared set is a different set of samples, so it equals mc with the same
        // (shared) points only; it is held to the albedo by the white furnace.
        for strategy in [Strategy::Fis, Strategy::FisAniso] {
            let fis = render_sphere(&gpu, m, &map, EnvSettings::new(strategy, 40), 32).frame;
            let worst = mc
                .iter()
                .zip(&fis)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs() / a[c].abs().max(1e-20)))
                .fold(0.0f32, f32::max);
            println!(
                "{:>18}: {} vs mc worst relative difference {worst:.2e}",
                m.kind.name(),
                strategy.name()
            );
            // Every mip level of a constant map holds the same value, so only the
            // rounding of trilinear filtering (and, anisotropic, of averaging up to
            // four equal probes) can differ: a few ulps.
            assert!(
                worst <= 1e-6,
                "{}: {} and mc differ by {worst:e}",
                m.kind.name(),
                strategy.name()
            );
        }
    }
    map.destroy(&gpu);
}

#[test]
fn sun_map_output_is_finite_non_negative_and_bounded() {
    let gpu = Gpu::new();
    let sun = common::sun_map();
    // A Lambertian surface of albedo kd reflects at most kd · max L under this map:
    // the exact integral kd/π ∫ L cos dω is below it, and so is every estimator
    // here (importance-sampled Lambert weights are exactly kd, grid weights sum to
    // at most kd, filtered reads average texels). The tighter bound of the exact
    // integral, kd/π times the map's total energy, is not one a few-sample
    // estimator can keep: one unbiased sample that hits the 6.8e4 sun exceeds it
    // by π/Ω_sun. The converged reference is held to it (tests/environment_reference.rs).
    let peak = sun.texels().iter().map(|t| t[0]).fold(0.0f32, f32::max) as f64;
    let map = GpuEnvironment::upload(&gpu, &sun).unwrap();
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.9);
    let bound = 0.9 * peak;
    for strategy in ESTIMATORS {
        for n in [1, 4, 40] {
            let f = render_sphere(&gpu, m, &map, EnvSettings::new(strategy, n), 32).frame;
            for p in &f {
                for &v in &p[..3] {
                    assert!(v.is_finite() && v >= 0.0, "{} N={n}: {v}", strategy.name());
                    assert!(
                        (v as f64) <= bound * 1.0001,
                        "{} N={n}: {v} exceeds the bound {bound}",
                        strategy.name()
                    );
                }
            }
        }
    }
    // A sharp GGX lobe on the sun: still finite and non-negative everywhere.
    let mut g = Material::new(BrdfKind::GgxAniso);
    (g.params.alpha_x, g.params.alpha_y) = (0.01, 0.05);
    for strategy in ESTIMATORS {
        let f = render_sphere(&gpu, g, &map, EnvSettings::new(strategy, 16), 32).frame;
        assert!(
            f.iter()
                .flat_map(|p| p[..3].iter())
                .all(|v| v.is_finite() && *v >= 0.0),
            "{}",
            strategy.name()
        );
    }
    map.destroy(&gpu);
}

/// lavapipe silently ends an invocation's loops after 65,535 iterations in total; a
/// data-dependent inner loop (once the environment table's binary search) made long
/// sample loops stop early and darken the image. The longest allowed dispatch of the
/// strategies with the most inner work must still give the albedo.
#[test]
fn longest_sample_loops_run_to_the_end() {
    let gpu = Gpu::new();
    let white = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let map = GpuEnvironment::upload(&gpu, &white).unwrap();
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.5);
    let n = burnish::pass::environment::MAX_SAMPLES;
    for strategy in [
        Strategy::Mc,
        Strategy::Mis,
        Strategy::MisAlias,
        Strategy::MisGuided,
    ] {
        let f = render_sphere(&gpu, m, &map, EnvSettings::new(strategy, n), 8);
        for &(i, _) in &f.pixels {
            let v = f.frame[i][0];
            assert!(
                (v - 0.5).abs() < 1e-3,
                "{} at N = {n}: {v} instead of the albedo 0.5",
                strategy.name()
            );
        }
    }
    map.destroy(&gpu);
}
