//! The `split` strategy (issue 15, docs/split.md): the split of a map into lights and a
//! residual is exact, the light sampler passes χ², the strategy passes the white
//! furnace and the energy bounds, equals `fis` on a map without bright regions, and on
//! the 2° sun over coloured patches beats `fis` and `mis` at N = 40 against the
//! converged reference, its error falling with N.
//!
//! The real maps are not in the repository: where they are missing the test that needs
//! them prints `SKIPPED: …` and returns, and when `CI` is set it fails instead.

mod common;

use burnish::bench::metrics;
use burnish::brdf::{BrdfKind, Material};
use burnish::env::split::{sample_counts, sample_counts_per_pixel, EnvSplit};
use burnish::env::{EnvMap, EnvSampling, GpuEnvironment};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::render::{Environment, Rendered, Renderer};
use burnish::scene::Scene;
use common::{data_file, Gpu};
use glam::{DVec2, DVec3};

#[path = "support/pooled_chi2.rs"]
mod pooled;

fn sphere(material: Material, size: u32) -> Scene {
    let mut scene = Scene::builtin("sphere", Some(material)).unwrap();
    scene.width = size;
    scene.height = size;
    scene.lights.clear();
    scene
}

fn ggx(alpha_x: f64, alpha_y: f64) -> Material {
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.alpha_x, m.params.alpha_y) = (alpha_x, alpha_y);
    m
}

fn render(gpu: &Gpu, scene: &Scene, env: &GpuEnvironment, strategy: Strategy, n: u32) -> Rendered {
    let renderer = Renderer::with_environment(gpu, strategy).unwrap();
    let settings = EnvSettings::new(strategy, n);
    let r = renderer
        .render_lit(gpu, scene, Some(Environment { map: env, settings }))
        .unwrap();
    renderer.destroy(gpu);
    r
}

fn rgb(p: &[f32; 4]) -> [f64; 3] {
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

/// Relative RMSE (the bench's `rel_rmse`, src/bench/metrics.rs) over the sphere.
fn rel_rmse(x: &Rendered, reference: &Rendered) -> f64 {
    let covered: Vec<bool> = reference
        .gbuffer
        .material
        .iter()
        .map(|&m| m != BACKGROUND_ID)
        .collect();
    let a: Vec<[f64; 3]> = x.frame.pixels.iter().map(rgb).collect();
    let b: Vec<[f64; 3]> = reference.frame.pixels.iter().map(rgb).collect();
    metrics::errors(&a, &b, &covered, 0.05).rel_rmse
}

/// light + residual = original, texel by texel, to 1e-6 relative (f32 rounding).
fn assert_exact(name: &str, map: &EnvMap) -> Option<EnvSplit> {
    let split = EnvSplit::build(map).unwrap();
    let Some(s) = &split else {
        println!("{name}: no bright region");
        return None;
    };
    let mut worst = 0.0f64;
    for (i, t) in map.texels().iter().enumerate() {
        let (r, l) = (s.residual.texels()[i], s.light_map.texels()[i]);
        for c in 0..3 {
            assert!(
                r[c] >= 0.0 && l[c] >= 0.0,
                "{name}: texel {i} negative part"
            );
            let sum = f64::from(r[c] + l[c]);
            let rel = (sum - f64::from(t[c])).abs() / f64::from(t[c]).max(1e-30);
            worst = worst.max(rel);
        }
    }
    let cells = burnish::env::split::LightCells::build(&s.light_map);
    println!(
        "{name}: {} light(s), {} texels, {:.4} of the power, threshold {:.3}; worst relative error of light + residual {worst:.2e}; per-pixel sampler: {} patches in {} blocks of {}², compact {}",
        s.lights.len(),
        s.lights.iter().map(|l| l.texels).sum::<usize>(),
        s.light_fraction,
        s.threshold,
        cells.patches().len(),
        cells.cells.len(),
        cells.block,
        cells.is_compact()
    );
    assert!(worst <= 1e-6, "{name}: light + residual off by {worst:e}");
    split
}

#[test]
fn split_is_exact_on_the_synthetic_suns() {
    let s = assert_exact("synthetic_sun", &EnvMap::synthetic_sun().unwrap()).unwrap();
    assert_eq!((s.lights.len(), s.lights[0].texels), (1, 1));
    let s = assert_exact("synthetic_sun_sky", &EnvMap::synthetic_sun_sky().unwrap()).unwrap();
    // The 2° disc: π (2°)² ≈ 3.8e-3 sr, about 22 texels of 256×128 at 37° from the pole.
    assert_eq!(s.lights.len(), 1);
    let omega = s.lights[0].solid_angle;
    assert!((3.0e-3..4.8e-3).contains(&omega), "{omega}");
    assert!(s.light_fraction > 0.8, "{}", s.light_fraction);
    // A constant map has no bright region.
    assert!(
        EnvSplit::build(&EnvMap::constant([1.0; 3], 64, 32).unwrap())
            .unwrap()
            .is_none()
    );
}

#[test]
fn split_is_exact_on_the_real_maps() {
    for name in [
        "chinese_garden_1k.hdr",
        "studio_small_05_1k.hdr",
        "brown_photostudio_02_1k.hdr",
        "kloppenheim_05_1k.hdr",
        "pmndrs_studio.hdr",
    ] {
        let Some(path) = data_file(name) else {
            return;
        };
        let (map, _) = EnvMap::load(&path).unwrap();
        let split = assert_exact(name, &map);
        if name == "chinese_garden_1k.hdr" {
            let s = split.expect("chinese_garden's sun is a bright region");
            assert!(s.light_fraction > 0.2, "{}", s.light_fraction);
            // Its sun runs the per-pixel sampler.
            assert!(burnish::env::split::LightCells::build(&s.light_map).is_compact());
        }
    }
}

/// The lights' sampler draws directions with the density its pdf states: χ² of the
/// directions over cells of 2×2 sub-texels (φ and cos θ halves of every texel) with
/// positive probability, against N · P(texel) · (sub-cell's share of the texel's solid
/// angle) — the sampler is uniform in solid angle within a texel.
#[test]
fn light_sampler_passes_chi2_against_its_pdf() {
    let map = EnvMap::synthetic_sun_sky().unwrap();
    let s = EnvSplit::build(&map).unwrap().unwrap();
    let table = EnvSampling::build_bilinear(&s.light_map);
    let (w, h) = (s.light_map.width(), s.light_map.height());
    let cells: Vec<(u32, u32)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| table.texel_probability(x, y) > 0.0)
        .collect();
    assert!(cells.len() < 200, "{} texels carry the lights", cells.len());
    let index = |x: u32, y: u32| cells.iter().position(|&c| c == (x, y));
    // Sub-cells: 2 in φ × 2 in cos θ per texel (equal solid angle halves).
    let samples = 400_000usize;
    let mut expected = vec![0.0; cells.len() * 4];
    for (k, &(x, y)) in cells.iter().enumerate() {
        for q in 0..4 {
            expected[4 * k + q] = samples as f64 * table.texel_probability(x, y) / 4.0;
        }
    }
    let mut observed = vec![0usize; cells.len() * 4];
    let mut rng = common::Rng::new(15);
    let mut pdf_err = 0.0f64;
    for _ in 0..samples {
        let e = table.sample(DVec2::new(rng.uniform(), rng.uniform()));
        let (x, y) = s.light_map.texel_of(e.direction);
        let k = index(x, y).expect("a sample outside the lights' texels");
        let uv = burnish::env::direction_to_uv(e.direction);
        let fx = uv.x * w as f64 - x as f64;
        let t0 = std::f64::consts::PI * y as f64 / h as f64;
        let t1 = std::f64::consts::PI * (y + 1) as f64 / h as f64;
        let mid = (t0.cos() + t1.cos()) / 2.0;
        let q = usize::from(fx >= 0.5) + 2 * usize::from(e.direction.y < mid);
        observed[4 * k + q] += 1;
        // The returned pdf is the density of the direction (as env_pdf computes it).
        pdf_err = pdf_err.max((e.pdf - table.pdf(e.direction)).abs() / e.pdf);
    }
    let (chi2, dof, p, impossible) = pooled::pooled_chi2(&expected, &observed);
    println!("light sampler: χ² {chi2:.1}, dof {dof}, p {p:.3}; pdf mismatch {pdf_err:.1e}");
    assert_eq!(impossible, 0);
    assert!(p > 0.01, "χ² rejects the light sampler: p = {p}");
    assert!(pdf_err < 1e-5, "{pdf_err}");
    // The same statistic rejects a sampler whose pdf is off by 5% in half the cells.
    let wrong: Vec<f64> = expected
        .iter()
        .enumerate()
        .map(|(i, e)| e * if (i / 4) % 2 == 0 { 1.05 } else { 0.95 })
        .collect();
    assert!(pooled::pooled_chi2(&wrong, &observed).2 < 1e-3);
}

fn furnace_materials() -> Vec<Material> {
    let mut out = Vec::new();
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.8);
    out.push(m);
    let mut m = ggx(0.3, 0.5);
    (m.params.kd, m.params.f0) = (DVec3::splat(0.1), DVec3::splat(0.8));
    out.push(m);
    let mut m = Material::new(BrdfKind::Ward);
    (m.params.kd, m.params.ks) = (DVec3::splat(0.2), DVec3::splat(0.7));
    (m.params.alpha_x, m.params.alpha_y) = (0.1, 0.4);
    out.push(m);
    out
}

/// A constant map has no bright region, so `split` is `fis` there, bit for bit; the
/// white furnace (albedo within 2% at N = 256, as fis in tests/environment.rs) follows.
#[test]
fn split_equals_fis_without_bright_regions() {
    let gpu = Gpu::new();
    let white = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let env = GpuEnvironment::upload(&gpu, &white).unwrap();
    assert!(env.split.is_none());
    for m in furnace_materials() {
        let scene = sphere(m, 32);
        let split = render(&gpu, &scene, &env, Strategy::Split, 40);
        let fis = render(&gpu, &scene, &env, Strategy::Fis, 40);
        assert_eq!(split.frame.pixels, fis.frame.pixels, "{}", m.kind.name());
        let split = render(&gpu, &scene, &env, Strategy::Split, 256);
        // Lambert's albedo is kd for every view; the other lobes are held to theirs
        // through fis (tests/environment.rs), which split equals bit for bit.
        let mut worst = 0.0f64;
        if m.kind == BrdfKind::Lambert {
            for (i, p) in split.frame.pixels.iter().enumerate() {
                if split.gbuffer.material[i] != BACKGROUND_ID {
                    worst = worst.max((p[0] as f64 - 0.8).abs() / 0.8);
                }
            }
        }
        println!("{}: split white furnace worst {worst:.2e}", m.kind.name());
        assert!(worst < 0.02, "{}: {worst}", m.kind.name());
    }
    env.destroy(&gpu);
}

/// On the sun maps, split's output is finite, ≥ 0, below kd · max L (Lambert, as every
/// estimator in tests/environment.rs), and its mean over the sphere within 3% of the
/// reference's (unbiased lights, a blurred residual).
#[test]
fn split_on_the_sun_maps_is_bounded() {
    let gpu = Gpu::new();
    for map in [
        EnvMap::synthetic_sun().unwrap(),
        EnvMap::synthetic_sun_sky().unwrap(),
    ] {
        let peak = map.texels().iter().map(|t| t[0]).fold(0.0f32, f32::max) as f64;
        let env = GpuEnvironment::upload(&gpu, &map).unwrap();
        // The uploaded split divides N as the plan's resolve_split says (the bench
        // plans from the first, `render --explain` from the second).
        for strategy in [Strategy::Split, Strategy::SplitTable] {
            let (_, _, shape) =
                burnish::plan::resolve_split(EnvSettings::new(strategy, 40), &map).unwrap();
            assert!(shape.is_some());
            assert_eq!(strategy.split_shape_on(&env), shape, "{}", strategy.name());
        }
        let mut m = Material::new(BrdfKind::Lambert);
        m.params.kd = DVec3::splat(0.9);
        for n in [1, 4, 40] {
            let r = render(&gpu, &sphere(m, 32), &env, Strategy::Split, n);
            for p in &r.frame.pixels {
                for &v in &p[..3] {
                    assert!(v.is_finite() && v >= 0.0, "N={n}: {v}");
                    assert!((v as f64) <= 0.9 * peak * 1.0001, "N={n}: {v}");
                }
            }
        }
        let scene = sphere(m, 32);
        let r = render(&gpu, &scene, &env, Strategy::Split, 256);
        let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
        let reference = renderer
            .render_reference(&gpu, &scene, &env, 8192, 4096)
            .unwrap();
        renderer.destroy(&gpu);
        let mean = |x: &Rendered| {
            x.frame
                .pixels
                .iter()
                .zip(&x.gbuffer.material)
                .filter(|(_, &id)| id != BACKGROUND_ID)
                .map(|(p, _)| p[0] as f64)
                .sum::<f64>()
        };
        let ratio = mean(&r) / mean(&reference);
        println!(
            "{}x{}: split N=256 / reference mean {ratio:.4}",
            map.width(),
            map.height()
        );
        assert!((ratio - 1.0).abs() < 0.03, "{ratio}");
        env.destroy(&gpu);
    }
}

/// Issue 15's case: GGX αx 0.05 αy 0.3 under a 2° sun of 1e4 over coloured patches.
#[test]
fn split_beats_fis_and_mis_on_the_sun_map() {
    let gpu = Gpu::new();
    let map = EnvMap::synthetic_sun_sky().unwrap();
    let env = GpuEnvironment::upload(&gpu, &map).unwrap();
    let frac = env.split.as_ref().unwrap().light_fraction;
    let scene = sphere(ggx(0.05, 0.3), 64);
    let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
    let reference = renderer
        .render_reference(&gpu, &scene, &env, 16384, 4096)
        .unwrap();
    renderer.destroy(&gpu);
    let err = |s: Strategy, n: u32| rel_rmse(&render(&gpu, &scene, &env, s, n), &reference);
    let (fis, mis, table) = (
        err(Strategy::Fis, 40),
        err(Strategy::Mis, 40),
        err(Strategy::SplitTable, 40),
    );
    let split: Vec<(u32, f64)> = [4, 16, 40, 160]
        .iter()
        .map(|&n| (n, err(Strategy::Split, n)))
        .collect();
    println!(
        "rel. RMSE at N = 40: fis {fis:.4}, mis {mis:.4}, split_table {table:.4} ({:?} BRDF/light samples), split {:.4} ({:?}); split by N: {split:?}",
        sample_counts(40, frac),
        split[2].1,
        sample_counts_per_pixel(40, frac)
    );
    // The per-pixel light sampler: ≥ 4× below the table's error at the same N.
    assert!(
        split[2].1 * 4.0 < table,
        "split {} vs split_table {table}",
        split[2].1
    );
    assert!(table < fis && table < mis * 1.05, "split_table {table}");
    assert!(split[2].1 < fis, "split {} vs fis {fis}", split[2].1);
    assert!(split[2].1 < mis, "split {} vs mis {mis}", split[2].1);
    for w in split.windows(2) {
        assert!(
            w[1].1 < w[0].1,
            "split's error does not fall with N: {split:?}"
        );
    }
    env.destroy(&gpu);
}

/// The frame plan runs `split` only where the map has bright regions, `fis` otherwise,
/// and says why (`burnish render --explain` prints the note with the plan).
#[test]
fn plan_picks_split_only_with_bright_regions() {
    let scene = sphere(ggx(0.05, 0.3), 16);
    let asked = EnvSettings::new(Strategy::Split, 40);
    let flat = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let (s, note, _) = burnish::plan::resolve_split(asked, &flat).unwrap();
    let note = note.unwrap();
    assert_eq!(s, EnvSettings::new(Strategy::Fis, 40));
    assert!(
        note.contains("plain 'fis' runs") && note.contains("no bright region"),
        "{note}"
    );
    let mut plan = burnish::plan::FramePlan::new(&scene, Some(&s));
    plan.note_environment(&note);
    let text = plan.to_string();
    println!("{text}");
    assert!(
        text.contains("env_fis.comp") && text.contains("no bright region"),
        "{text}"
    );

    let sun = EnvMap::synthetic_sun_sky().unwrap();
    let (s, note, shape) = burnish::plan::resolve_split(asked, &sun).unwrap();
    let note = note.unwrap();
    assert_eq!(s, asked);
    // The shape the cost model counts with says what the note says.
    let shape = shape.unwrap();
    assert!(shape.per_pixel && shape.cells == 18, "{shape:?}");
    assert_eq!(shape.sample_counts(40), (10, 30));
    assert!(
        note.contains("1 light(s)")
            && note.contains("10 BRDF sample(s)")
            && note.contains("per pixel in proportion to the lobe at 18 block(s) of 1²"),
        "{note}"
    );
    let mut plan = burnish::plan::FramePlan::new(&scene, Some(&s));
    plan.note_environment(&note);
    let text = plan.to_string();
    println!("{text}");
    assert!(
        text.contains("env_split.comp") && text.contains("30 light sample(s)"),
        "{text}"
    );
    // The cost model counts what the shape says runs: without it every estimator.
    let ops =
        |plan: burnish::plan::FramePlan| plan.environment().unwrap().pixel_ops(0).unwrap().unwrap();
    let unknown = ops(burnish::plan::FramePlan::new(&scene, Some(&s)));
    let known = ops(burnish::plan::FramePlan::new(&scene, Some(&s)).with_split(Some(shape)));
    assert!(known.arith < 0.5 * unknown.arith, "{known:?} {unknown:?}");
    // Over a map without lights split is the fis estimator, and counted as fis is.
    let absent = ops(burnish::plan::FramePlan::new(&scene, Some(&asked)).with_split(None));
    let fis = ops(burnish::plan::FramePlan::new(
        &scene,
        Some(&EnvSettings::new(Strategy::Fis, 40)),
    ));
    assert_eq!(
        (absent.arith, absent.texture_samples, absent.transcendental),
        (fis.arith, fis.texture_samples, fis.transcendental)
    );
    // The table estimator, kept as `split_table`: the per-map split of N.
    let table = EnvSettings::new(Strategy::SplitTable, 40);
    let (s, note, table_shape) = burnish::plan::resolve_split(table, &sun).unwrap();
    let note = note.unwrap();
    assert_eq!(s, table);
    let table_shape = table_shape.unwrap();
    assert!(
        !table_shape.per_pixel && table_shape.cells == 0,
        "{table_shape:?}"
    );
    assert_eq!(table_shape.sample_counts(40), (5, 35));
    assert!(
        note.contains("5 BRDF sample(s)")
            && note.contains("35 light sample(s); light samples from the lights' table"),
        "{note}"
    );
    let (s, note, none) = burnish::plan::resolve_split(table, &flat).unwrap();
    assert_eq!(s, EnvSettings::new(Strategy::Fis, 40));
    assert_eq!(none, None);
    assert!(note
        .unwrap()
        .contains("'split_table' asked for, plain 'fis' runs"));
    // Other strategies are left alone.
    let mis = EnvSettings::new(Strategy::Mis, 40);
    assert_eq!(
        burnish::plan::resolve_split(mis, &sun).unwrap(),
        (mis, None, None)
    );
}

/// Where split's error comes from (docs/split.md, "Diagnosis"): the pass run with one
/// part of the split zeroed, against that part's own converged reference, for the
/// lights' table (`split_table`) and the per-pixel sampler (`split`). GGX αx 0.05 αy 0.3
/// on the 2° sun over patches, 64×64, as in `split_beats_fis_and_mis_on_the_sun_map`.
/// Errors are RMSE over the full image's RMS, so the parts' squares add (but for the
/// cross term) to the full error's square.
#[test]
fn split_error_by_part() {
    use burnish::env::GpuEnvMap;
    let gpu = Gpu::new();
    let map = EnvMap::synthetic_sun_sky().unwrap();
    let s = EnvSplit::build(&map).unwrap().unwrap();
    let scene = sphere(ggx(0.05, 0.3), 64);
    let zero = EnvMap::constant([0.0; 3], map.width(), map.height()).unwrap();
    let reference_of = |m: &EnvMap| {
        let env = GpuEnvironment::upload(&gpu, m).unwrap();
        let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
        let r = renderer
            .render_reference(&gpu, &scene, &env, 16384, 4096)
            .unwrap();
        renderer.destroy(&gpu);
        env.destroy(&gpu);
        r
    };
    let full_ref = reference_of(&map);
    let parts = [
        ("lights", reference_of(&s.light_map)),
        ("residual", reference_of(&s.residual)),
    ];
    let covered = |r: &Rendered| -> Vec<[f64; 3]> {
        r.frame
            .pixels
            .iter()
            .zip(&r.gbuffer.material)
            .filter(|(_, &id)| id != BACKGROUND_ID)
            .map(|(p, _)| rgb(p))
            .collect()
    };
    let norm: f64 = covered(&full_ref).iter().flatten().map(|v| v * v).sum();
    let ns = [4, 16, 40, 160];
    let mut errs = std::collections::HashMap::new();
    for strategy in [Strategy::SplitTable, Strategy::Split] {
        for (part, reference) in &parts {
            let mut env = GpuEnvironment::upload(&gpu, &map).unwrap();
            let mut split = env.split.take().unwrap();
            let slot = if *part == "lights" {
                &mut split.residual
            } else {
                &mut split.lights
            };
            std::mem::replace(slot, GpuEnvMap::upload(&gpu, &zero).unwrap()).destroy(&gpu);
            env.split = Some(split);
            let e: Vec<f64> = ns
                .iter()
                .map(|&n| {
                    let r = render(&gpu, &scene, &env, strategy, n);
                    let se: f64 = covered(&r)
                        .iter()
                        .zip(covered(reference))
                        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>())
                        .sum();
                    (se / norm).sqrt()
                })
                .collect();
            println!(
                "{}, {part} alone: error at N = {ns:?}: {e:.4?}",
                strategy.name()
            );
            errs.insert((strategy, *part), e);
            env.destroy(&gpu);
        }
    }
    let at40 = |s, p: &str| errs[&(s, p)][2];
    // The table: the lights carry > 90% of the squared error at N = 40.
    let (l, r) = (
        at40(Strategy::SplitTable, "lights"),
        at40(Strategy::SplitTable, "residual"),
    );
    assert!(
        l * l > 0.9 * (l * l + r * r),
        "split_table: lights {l}, residual {r}"
    );
    // The per-pixel sampler: the lights' error at N = 40 ≥ 5× lower than the table's;
    // the residual's lower too (more BRDF samples); each part's error falls with N.
    let lp = at40(Strategy::Split, "lights");
    assert!(lp * 5.0 < l, "split's lights {lp} vs split_table's {l}");
    assert!(at40(Strategy::Split, "residual") < r, "{errs:?}");
    for e in errs.values() {
        assert!(e.windows(2).all(|w| w[1] < w[0]), "{errs:?}");
    }
}

/// The per-pixel light sampler (`LightCells`, the CPU twin of
/// `shaders/include/split_lights.glsl`) draws directions with the density its pdf
/// states, for per-pixel weights that vary over four orders of magnitude and are 0 in
/// some blocks (the defensive share keeps those reachable): χ² over 2×2 sub-rectangles
/// of every bilinear patch of positive mass (expected: the sampler's mass there, a
/// bilinear function's mean over a rectangle being its value at the centre), on the 2°
/// sun (one patch per block) and on a 6° sun (blocks of several patches).
#[test]
fn per_pixel_light_sampler_passes_chi2_against_its_pdf() {
    use burnish::env::split::{LightCells, MAX_CELLS};
    let six = EnvMap::sun(
        256,
        128,
        DVec3::new(-0.4, 0.5, 0.7),
        6f64.to_radians(),
        [5e3; 3],
        [0.1; 3],
    )
    .unwrap();
    for (name, map, block) in [
        ("2° sun", EnvMap::synthetic_sun_sky().unwrap(), 1),
        ("6° sun", six, 2),
    ] {
        let s = EnvSplit::build(&map).unwrap().unwrap();
        let lc = LightCells::build(&s.light_map);
        let (w, h) = (s.light_map.width(), s.light_map.height());
        assert!(lc.cells.len() <= MAX_CELLS && lc.is_compact());
        assert_eq!(lc.block, block, "{name}");
        // A lobe-like weight: large towards `axis`, 0 for a third of the blocks.
        let axis = lc.centre(lc.cells[0].0, lc.cells[0].1);
        let weights: Vec<f64> = lc
            .cells
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let d = lc.centre(c.0, c.1);
                if k % 3 == 2 {
                    0.0
                } else {
                    (2000.0 * (d.dot(axis) - 1.0)).exp().max(1e-4)
                }
            })
            .collect();
        let p = lc.probabilities(&weights);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let patches = lc.patches();
        let samples = 400_000usize;
        let mut expected = vec![0.0; patches.len() * 4];
        for (k, &(i, j)) in patches.iter().enumerate() {
            for q in 0..4 {
                let (u0, v0) = (0.5 * (q % 2) as f64, 0.5 * (q / 2) as f64);
                expected[4 * k + q] =
                    samples as f64 * lc.patch_mass(&weights, i, j, [u0, u0 + 0.5], [v0, v0 + 0.5]);
            }
        }
        let total: f64 = expected.iter().sum::<f64>() / samples as f64;
        assert!(
            (total - 1.0).abs() < 1e-9,
            "{name}: the patches' masses sum to {total}"
        );
        let mut observed = vec![0usize; patches.len() * 4];
        let mut rng = common::Rng::new(16);
        let mut pdf_err = 0.0f64;
        for _ in 0..samples {
            let (d, pdf) = lc.sample(&weights, DVec2::new(rng.uniform(), rng.uniform()));
            let uv = burnish::env::direction_to_uv(d);
            let (x, y) = (uv.x * w as f64 - 0.5, uv.y * h as f64 - 0.5);
            let i = (x.floor() as i64).rem_euclid(w as i64) as u32;
            let j = y.floor() as u32;
            let k = patches
                .iter()
                .position(|&c| c == (i, j))
                .expect("a sample outside the lights' patches");
            let q = usize::from(x - x.floor() >= 0.5) + 2 * usize::from(y - y.floor() >= 0.5);
            observed[4 * k + q] += 1;
            pdf_err = pdf_err.max((pdf - lc.pdf(&weights, d)).abs() / pdf);
        }
        let (chi2, dof, pv, impossible) = pooled::pooled_chi2(&expected, &observed);
        println!(
            "{name}: per-pixel light sampler, {} blocks of {}² patches, χ² {chi2:.1}, dof {dof}, p {pv:.3}; pdf mismatch {pdf_err:.1e}",
            lc.cells.len(),
            lc.block
        );
        assert_eq!(impossible, 0, "{name}");
        assert!(pv > 0.01, "{name}: χ² rejects the sampler: p = {pv}");
        assert!(pdf_err < 1e-6, "{name}: {pdf_err}");
        let wrong: Vec<f64> = expected
            .iter()
            .enumerate()
            .map(|(i, e)| e * if (i / 4) % 2 == 0 { 1.05 } else { 0.95 })
            .collect();
        assert!(pooled::pooled_chi2(&wrong, &observed).2 < 1e-3, "{name}");
    }
}
