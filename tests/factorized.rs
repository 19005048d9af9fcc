//! The `factorized` material kind (src/brdf/factorized.rs, shaders/brdf/factorized.glsl):
//! GPU evaluation against the f64 factored form, its tabulated-CDF sampler by χ² (CPU
//! and GPU) and by quadrature of its pdf, and renders with point lights and with every
//! environment strategy that takes it.
//!
//! The installed table (Params::factor = 0) is the same in every test here, Ward
//! (default parameters) factored at 32², so that tests running in parallel threads
//! agree on it; the tests of several tables per frame add Poulin–Fournier at 16²,
//! registered.

#[path = "support/chi2.rs"]
mod chi2;
#[path = "common/cli.rs"]
mod cli_support;
mod common;

use std::sync::{Arc, OnceLock};

use burnish::brdf::factorized::{self, FactorTable};
use burnish::brdf::{BrdfKind, Material};
use burnish::factor::{self, Options};
use burnish::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use burnish::pass::brdf_sample::{BrdfSamplePass, SampleQuery, UniformSource};
use burnish::sampling::{Sequence, SequenceKind};
use common::{Gpu, Rng};
use glam::{DVec2, DVec3};

const SIZE: usize = 32;

/// The source factored: Ward, default parameters.
fn source() -> Material {
    Material::new(BrdfKind::Ward)
}

/// The installed table (factored once per process, through the disk cache).
fn table() -> Arc<FactorTable> {
    static TABLE: OnceLock<Arc<FactorTable>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            let (f, _) = factor::factor_cached(&source(), &Options::new(SIZE)).unwrap();
            let t = Arc::new(f.table().unwrap());
            factorized::install(t.clone());
            t
        })
        .clone()
}

fn factored() -> Material {
    table();
    Material::new(BrdfKind::Factorized)
}

fn direction(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

fn f32x3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn f64x3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// GPU f and pdf against the f64 factored evaluation on 12,000 (ωi, ωo) tuples: a third
/// uniform in cos θ, a third at grazing angles (80°–89.9°), a third uniform in θ, half
/// of the ωo near the mirror direction. Pass: relative error ≤ 1e-3 (1e-5 absolute
/// below 1e-4), all finite.
#[test]
fn gpu_matches_the_f64_factored_form() {
    let t = table();
    let m = factored();
    let mut rng = Rng::new(0xFAC7);
    let max = 89.9f64.to_radians();
    let random_dir = |rng: &mut Rng| {
        let theta = match rng.next_u64() % 3 {
            0 => rng.uniform().acos().min(max),
            1 => rng.range(80f64.to_radians(), max),
            _ => rng.range(0.0, max),
        };
        direction(theta, rng.range(0.0, std::f64::consts::TAU))
    };
    let mut pairs = Vec::new();
    while pairs.len() < 12_000 {
        let wi = random_dir(&mut rng);
        let wo = if pairs.len() % 2 == 0 {
            random_dir(&mut rng)
        } else {
            let j = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.0) * 0.3;
            (DVec3::new(-wi.x, -wi.y, wi.z) + j).normalize()
        };
        if wo.z > 1e-3 {
            // What the GPU sees.
            pairs.push((f64x3(f32x3(wi)), f64x3(f32x3(wo))));
        }
    }
    let grazing = pairs
        .iter()
        .filter(|(wi, wo)| wi.z.max(wo.z) < 80f64.to_radians().cos() || wi.z < 0.17)
        .count();
    assert!(grazing > 3000, "only {grazing} grazing tuples");
    let gpu = Gpu::new();
    let pass = BrdfEvalPass::new(&gpu).unwrap();
    let queries: Vec<EvalQuery> = pairs
        .iter()
        .map(|&(wi, wo)| EvalQuery {
            wi: f32x3(wi),
            wo: f32x3(wo),
            material: 0,
        })
        .collect();
    let got = pass.eval_with_pdf(&gpu, &queries, &[m]).unwrap();
    pass.destroy(&gpu);
    let (mut worst_f, mut worst_pdf) = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for (&(wi, wo), g) in pairs.iter().zip(&got) {
        let want_f = t.eval(wi, wo);
        let want_pdf = t.pdf(wo, wi);
        for (name, want, have, worst) in [
            ("f", want_f, g[0] as f64, &mut worst_f),
            ("pdf", want_pdf, g[3] as f64, &mut worst_pdf),
        ] {
            let err = (have - want).abs();
            let ok = have.is_finite()
                && if want >= 1e-4 {
                    err <= 1e-3 * want
                } else {
                    err <= 1e-5
                };
            if want >= 1e-4 {
                *worst = worst.max(err / want);
            }
            if !ok && failures.len() < 10 {
                failures.push(format!("{name}({wi}, {wo}) = {have} vs {want}"));
            }
        }
        // The channels are one grey value.
        assert_eq!(g[0], g[1]);
        assert_eq!(g[0], g[2]);
    }
    println!(
        "{} tuples ({grazing} grazing): worst relative error f {worst_f:.2e}, pdf {worst_pdf:.2e}",
        pairs.len()
    );
    assert!(failures.is_empty(), "{failures:?}");
    assert!(worst_f > 0.0, "the comparison compared something");
}

/// The f64 factored form is the factorization's own f̃ (src/factor) up to the f32
/// rounding of the maps, and exactly reciprocal.
#[test]
fn table_reproduces_the_factorization_and_is_reciprocal() {
    let t = table();
    let (f, _) = factor::factor_cached(&source(), &Options::new(SIZE)).unwrap();
    let mut rng = Rng::new(7);
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let wi = direction(rng.range(0.0, 1.55), rng.range(0.0, std::f64::consts::TAU));
        let wo = direction(rng.range(0.0, 1.55), rng.range(0.0, std::f64::consts::TAU));
        let (a, b) = (t.eval(wi, wo), f.eval(wi, wo));
        worst = worst.max((a - b).abs() / b);
        assert_eq!(t.eval(wi, wo), t.eval(wo, wi), "reciprocity at {wi}, {wo}");
    }
    println!("f32 maps vs f64 maps: worst relative difference {worst:.2e}");
    // ln values of magnitude ≤ ~20 rounded to f32: ≤ 3 · 20 · 6e-8 in the exponent.
    assert!(worst < 1e-5, "{worst}");
}

const OUTGOING_DEG: [f64; 5] = [0.0, 30.0, 60.0, 75.0, 85.0];

/// ∫ pdf(ωh) dωh = 1 over the hemisphere, by midpoint quadrature in (θ, φ) (independent
/// of the sampler's square parameterization), and for each ωo the mass of pdf(ωi)
/// equals the mass of the half-vectors that reflect above the horizon (a quadrature
/// over ωi against one over ωh: the 1/(4 ωo·ωh) Jacobian).
#[test]
fn pdf_integrates_to_one_by_quadrature() {
    let t = table();
    let (nt, np) = (1024, 2048);
    let quad = |g: &dyn Fn(DVec3) -> f64| -> f64 {
        let (dt, dp) = (
            std::f64::consts::FRAC_PI_2 / nt as f64,
            std::f64::consts::TAU / np as f64,
        );
        let mut sum = 0.0;
        for i in 0..nt {
            let th = (i as f64 + 0.5) * dt;
            let mut row = 0.0;
            for j in 0..np {
                row += g(direction(th, (j as f64 + 0.5) * dp));
            }
            sum += row * th.sin() * dt * dp;
        }
        sum
    };
    let total = quad(&|h| t.half_pdf(h));
    println!("∫ pdf(ωh) dωh = {total:.6}");
    assert!((total - 1.0).abs() < 2e-3, "{total}");
    for deg in OUTGOING_DEG {
        let wo = chi2::dir(deg, 40.0);
        let over_wi = quad(&|wi| t.pdf(wo, wi));
        let over_h = quad(&|h| {
            let hw = h.dot(wo);
            let wi = 2.0 * hw * h - wo;
            if hw > 0.0 && wi.z > 0.0 {
                t.half_pdf(h)
            } else {
                0.0
            }
        });
        println!("θo = {deg}°: ∫ pdf dωi = {over_wi:.5}, half-vector mass {over_h:.5}");
        assert!(over_wi <= 1.0 + 2e-3 && (over_wi - over_h).abs() < 3e-3);
    }
}

/// χ² of 10⁶ CPU samples for each of the χ² harness's outgoing directions, same level
/// (Šidák over these cases) and checks as every other sampler.
#[test]
fn chi2_factorized_cpu() {
    let m = factored();
    let wos: Vec<DVec3> = OUTGOING_DEG.iter().map(|&d| chi2::dir(d, 40.0)).collect();
    let level = chi2::sidak(wos.len());
    let outcomes = chi2::parallel_map(&wos, |&wo| {
        let pilot = chi2::cpu_samples(&m, wo, 20_000, 0xC0FFEE);
        let samples = chi2::cpu_samples(&m, wo, chi2::SAMPLES, 0x5EED_0001);
        chi2::chi2(
            &m,
            wo,
            &format!("factorized wo.z={:.3}", wo.z),
            &pilot,
            &samples,
        )
    });
    let mut failures = Vec::new();
    for o in &outcomes {
        println!(
            "{}: p = {:.3e}, χ² {:.1} / {} dof, ∫pdf {:.5}, failed {:.5}",
            o.label, o.p_value, o.chi2, o.dof, o.integral, o.failed
        );
        failures.extend(chi2::verdict(o, false, level, chi2::SAMPLES));
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// χ² of 10⁶ GPU samples (hashed random sequence) per outgoing direction, same checks.
#[test]
fn chi2_factorized_gpu() {
    let m = factored();
    let gpu = Gpu::new();
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    let seq = Sequence {
        kind: SequenceKind::Random,
        count: 1,
        rotate: false,
    };
    let wos: Vec<DVec3> = OUTGOING_DEG
        .iter()
        .map(|&d| f64x3(f32x3(chi2::dir(d, 40.0))))
        .collect();
    let mut samples = Vec::new();
    for (k, wo) in wos.iter().enumerate() {
        let queries: Vec<SampleQuery> = (0..chi2::SAMPLES as u32)
            .map(|i| SampleQuery {
                wo: f32x3(*wo),
                material: 0,
                index: i,
                seed: 0x2000 + k as u32,
                u: [0.0; 2],
            })
            .collect();
        let got = pass
            .sample(&gpu, &queries, &[m], UniformSource::Sequence(seq))
            .unwrap();
        samples.push(
            got.into_iter()
                .map(|s| s.ok.then(|| f64x3(s.wi)))
                .collect::<Vec<_>>(),
        );
    }
    pass.destroy(&gpu);
    let level = chi2::sidak(wos.len());
    let jobs: Vec<usize> = (0..wos.len()).collect();
    let outcomes = chi2::parallel_map(&jobs, |&k| {
        let pilot = chi2::cpu_samples(&m, wos[k], 20_000, 0xC0FFEE);
        let label = format!("factorized (GPU) wo.z={:.3}", wos[k].z);
        chi2::chi2(&m, wos[k], &label, &pilot, &samples[k])
    });
    let mut failures = Vec::new();
    for o in &outcomes {
        println!(
            "{}: p = {:.3e}, χ² {:.1} / {} dof, failed {:.5}",
            o.label, o.p_value, o.chi2, o.dof, o.failed
        );
        failures.extend(chi2::verdict(o, false, level, chi2::SAMPLES));
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// Ideal-sampler sanity: the sampler's weights estimate the directional albedo that a
/// dense quadrature of f cos θi gives (an error in the weight, not in the direction,
/// would pass χ²).
#[test]
fn sample_weights_estimate_the_albedo() {
    let t = table();
    for deg in [0.0, 45.0, 80.0] {
        let wo = chi2::dir(deg, 10.0);
        let k = 512;
        let mut est = 0.0;
        for i in 0..k {
            for j in 0..k {
                let u = DVec2::new((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
                if let Some(s) = t.sample(wo, u) {
                    est += s.weight.x;
                }
            }
        }
        est /= (k * k) as f64;
        let pilot = chi2::cpu_samples(&factored(), wo, 20_000, 0xA1BED0);
        let grid = chi2::Grid::from_pilot(&pilot);
        let quad: f64 = chi2::integrate_cells(&|wi| t.eval(wi, wo) * wi.z, &grid)
            .iter()
            .sum();
        println!("θo = {deg}°: albedo by sampling {est:.5}, by quadrature {quad:.5}");
        assert!((est - quad).abs() < 0.01 * quad, "{est} vs {quad}");
    }
}

/// Relative L2 difference √(Σ |a − b|² / Σ |b|²) over the pixels where `mask` holds.
fn image_error(a: &[DVec3], b: &[DVec3], mask: &[bool]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((a, b), &m) in a.iter().zip(b).zip(mask) {
        if m {
            num += (*a - *b).length_squared();
            den += b.length_squared();
        }
    }
    (num / den).sqrt()
}

/// The sphere under its point lights, factored Ward (32²) against Ward itself: the
/// GPU frame of the factored material equals the f64 direct-lighting reference of the
/// factored form (1e-3 relative where bright), and differs from the GPU frame of
/// Ward by the f64 references' own difference (the factorization's error at these
/// light/view pairs) to within 1e-3, which is below the factorization's measured
/// cos-weighted error.
#[test]
fn sphere_render_against_the_direct_brdf() {
    use burnish::pass::direct;
    use burnish::render::Renderer;
    use burnish::scene::Scene;
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let render = |m: Material| {
        let mut scene = Scene::builtin("sphere", Some(m)).unwrap();
        (scene.width, scene.height) = (96, 96);
        let r = renderer.render(&gpu, &scene).unwrap();
        let f64_ref = direct::reference(&scene.materials, &scene.lights, &scene.view(), &r.gbuffer);
        let px: Vec<DVec3> = r
            .frame
            .pixels
            .iter()
            .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        let mask: Vec<bool> = r
            .gbuffer
            .material
            .iter()
            .map(|&id| id != burnish::gbuffer::BACKGROUND_ID)
            .collect();
        (px, f64_ref, mask)
    };
    let (fac_gpu, fac_ref, mask) = render(factored());
    let (dir_gpu, dir_ref, mask2) = render(source());
    renderer.destroy(&gpu);
    assert_eq!(mask, mask2);
    assert!(mask.iter().filter(|&&m| m).count() > 3000);
    let peak = fac_ref.iter().map(|v| v.max_element()).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for ((g, r), &m) in fac_gpu.iter().zip(&fac_ref).zip(&mask) {
        if m && r.max_element() > 1e-3 * peak {
            for c in 0..3 {
                worst = worst.max((g[c] - r[c]).abs() / r[c].max(1e-3 * peak));
            }
        }
    }
    let (f, _) = factor::factor_cached(&source(), &Options::new(SIZE)).unwrap();
    let measured = factor::relative_error(&source(), &f, factor::ERROR_PAIRS);
    let gpu_err = image_error(&fac_gpu, &dir_gpu, &mask);
    let ref_err = image_error(&fac_ref, &dir_ref, &mask);
    println!(
        "factored vs f64 factored: worst {worst:.2e}; image error factored vs direct: GPU {gpu_err:.4}, f64 {ref_err:.4}; factorization's error {measured:.4}"
    );
    assert!(worst < 1e-3, "factored frame vs its f64 reference: {worst}");
    assert!((gpu_err - ref_err).abs() < 1e-3, "{gpu_err} vs {ref_err}");
    assert!(
        gpu_err < measured,
        "{gpu_err} ≥ the factorization's error {measured}"
    );
}

/// Every environment strategy renders a factorized material: a white
/// furnace (constant map, no lights) gives the factored BRDF's directional albedo
/// within 2 % (6 % for the 4096-direction grid, as in tests/environment.rs; the
/// sampling strategies use 1024 samples, since the q-only sampler, which ignores p,
/// measured 2.1 % at 256; 2 % for prefiltered too (measured 0.66 %), whose albedo is the table's 32² grid of
/// quadratures), and the reference shades every sphere pixel.
#[test]
fn environment_strategies_render_the_factored_brdf() {
    use burnish::brdf::frame::Frame;
    use burnish::env::{EnvMap, GpuEnvironment};
    use burnish::pass::environment::{EnvSettings, Strategy};
    use burnish::render::{Environment, Renderer};
    use burnish::scene::Scene;
    use glam::DVec4;
    let t = table();
    let gpu = Gpu::new();
    let white = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let map = GpuEnvironment::upload_with_prefiltered(&gpu, &white).unwrap();
    let mut scene = Scene::builtin("sphere", Some(factored())).unwrap();
    (scene.width, scene.height) = (32, 32);
    scene.lights.clear();
    // Directional albedo by the sampler's weights on a 256² stratified grid of u (the
    // estimator sample_weights_estimate_the_albedo checks against quadrature).
    let albedo = |wo: DVec3| {
        let k = 256;
        let mut sum = 0.0;
        for i in 0..k {
            for j in 0..k {
                let u = DVec2::new((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
                sum += t.sample(wo, u).map_or(0.0, |s| s.weight.x);
            }
        }
        sum / (k * k) as f64
    };
    let mut failures = Vec::new();
    for (strategy, n, tol) in [
        (Strategy::Mc, 1024, 0.02),
        (Strategy::Fis, 1024, 0.02),
        (Strategy::FisAniso, 1024, 0.02),
        (Strategy::FisShared, 1024, 0.02),
        (Strategy::Mis, 1024, 0.02),
        (Strategy::MisAlias, 1024, 0.02),
        (Strategy::MisGuided, 1024, 0.02),
        // A constant map has no bright regions to split off: fis's residual alone.
        (Strategy::Split, 1024, 0.02),
        (Strategy::SplitTable, 1024, 0.02),
        (Strategy::Grid, 4096, 0.06),
        // The table's albedo grid (32², midpoint rule over ωh), interpolated.
        (Strategy::Prefiltered, 1, 0.02),
    ] {
        let renderer = Renderer::with_environment(&gpu, strategy).unwrap();
        let r = renderer
            .render_lit(
                &gpu,
                &scene,
                Some(Environment {
                    map: &map,
                    settings: EnvSettings::new(strategy, n),
                }),
            )
            .unwrap();
        renderer.destroy(&gpu);
        let eye = scene.view().eye;
        let to3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let (mut worst, mut checked) = (0.0f64, 0);
        for (i, &id) in r.gbuffer.material.iter().enumerate() {
            if id == burnish::gbuffer::BACKGROUND_ID || i % 29 != 0 {
                continue;
            }
            let tg = r.gbuffer.tangent[i];
            let frame = Frame::new(
                to3(r.gbuffer.normal[i]),
                DVec4::new(tg[0] as f64, tg[1] as f64, tg[2] as f64, tg[3] as f64),
            )
            .unwrap();
            let wo = frame.to_local(to3(eye));
            if wo.z > 0.05 {
                let want = albedo(wo);
                let got = r.frame.pixels[i][0] as f64;
                worst = worst.max((got - want).abs() / want);
                checked += 1;
            }
        }
        println!(
            "{:>10}: worst relative error vs f64 albedo {worst:.2e} over {checked} pixels",
            strategy.name()
        );
        assert!(checked >= 10);
        if worst > tol {
            failures.push(format!("{}: {worst:.3e}", strategy.name()));
        }
    }
    // The reference strategy runs through render_reference.
    let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
    let r = renderer
        .render_reference(&gpu, &scene, &map, 8192, 4096)
        .unwrap();
    renderer.destroy(&gpu);
    let lit = r
        .frame
        .pixels
        .iter()
        .filter(|p| p[3] > 0.0 && p[0] > 0.0 && p[0].is_finite())
        .count();
    assert!(lit > 100, "the reference shaded {lit} pixels");
    map.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:?}");
}

/// `burnish render --brdf factorized:DIR` renders what `burnish brdf factor` wrote,
/// `factorized:NAME` factors on the fly, and bad directories and maps (missing, not
/// square, of different sizes, with a NaN or a zero) are errors naming the file.
#[test]
fn cli_reads_factored_directories_and_rejects_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = d.join("good");
    let good_s = good.to_str().unwrap();
    let o = cli_support::burnish(&[
        "brdf", "factor", "--brdf", "ward", "--size", "8", "--output", good_s,
    ]);
    assert!(o.status.success(), "{}", cli_support::stderr(&o));
    for spec in [
        format!("factorized:{good_s}"),
        "factorized:ward".to_string(),
    ] {
        let out = d.join("img.exr");
        let o = cli_support::burnish(&[
            "render",
            "--scene",
            "sphere",
            "--brdf",
            &spec,
            "--factor-size",
            "8",
            "--size",
            "16x16",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{spec}: {}", cli_support::stderr(&o));
        assert!(out.is_file());
    }
    // Broken copies of the good directory.
    let write = |dir: &std::path::Path, name: &str, w: u32, h: u32, v: f32| {
        std::fs::create_dir_all(dir).unwrap();
        for f in ["p.exr", "q.exr", "factor.json"] {
            std::fs::copy(good.join(f), dir.join(f)).unwrap();
        }
        let mut data = vec![1.0f32; (w * h * 4) as usize];
        data[4] = v;
        image::Rgba32FImage::from_raw(w, h, data)
            .unwrap()
            .save_with_format(dir.join(name), image::ImageFormat::OpenExr)
            .unwrap();
    };
    let cases = [
        ("square", "q.exr", 8, 6, 1.0, "not square"),
        ("size", "q.exr", 9, 9, 1.0, "same size"),
        ("nan", "p.exr", 8, 8, f32::NAN, "positive and finite"),
        ("zero", "q.exr", 8, 8, 0.0, "positive and finite"),
    ];
    for (label, file, w, h, v, why) in cases {
        let bad = d.join(label);
        write(&bad, file, w, h, v);
        let e = burnish::factor::read_dir(&bad).unwrap_err().to_string();
        assert!(e.contains(file) && e.contains(why), "{label}: {e}");
    }
    std::fs::remove_file(d.join("zero").join("factor.json")).unwrap();
    let e = burnish::factor::read_dir(&d.join("zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("factor.json"), "{e}");
    let missing = d.join("missing");
    let o = cli_support::burnish(&[
        "render",
        "--scene",
        "sphere",
        "--brdf",
        &format!("factorized:{}", missing.display()),
        "-o",
        d.join("x.exr").to_str().unwrap(),
    ]);
    cli_support::assert_clean_failure(&o, "missing: not found");
}

/// A second factored BRDF, of another source and map size: Poulin–Fournier at 16²,
/// registered (not installed), so it can share a frame with the installed Ward.
fn second_table() -> Arc<FactorTable> {
    use burnish::brdf::poulin_fournier::PoulinFournier;
    static TABLE: OnceLock<Arc<FactorTable>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            let (f, _) =
                factor::factor_cached(&PoulinFournier::default(), &Options::new(16)).unwrap();
            Arc::new(f.table().unwrap())
        })
        .clone()
}

/// Two factored BRDFs in one material table: the second one's maps sit at a nonzero
/// offset of the packed buffer, and the GPU's f, pdf and samples of both match their
/// own f64 tables (the tolerance of `gpu_matches_the_f64_factored_form`).
#[test]
fn two_tables_in_one_frame_match_their_f64_forms() {
    let (t1, t2) = (table(), second_table());
    let materials = [
        Material::new(BrdfKind::Lambert),
        factorized::material(t1.clone()),
        factorized::material(t2.clone()),
        // The same table again: packed once.
        factorized::material(t2.clone()),
    ];
    let (words, offsets) = factorized::pack(&materials).unwrap();
    assert_eq!(offsets[0], 0);
    assert_eq!(offsets[1], 0);
    assert_eq!(
        offsets[2] as usize,
        t1.words().len(),
        "the second table follows the first"
    );
    assert_eq!(offsets[3], offsets[2]);
    assert_eq!(words.len(), t1.words().len() + t2.words().len());
    assert_ne!(materials[1].params.factor, materials[2].params.factor);
    let mut rng = Rng::new(0x2FAC);
    let max = 89.5f64.to_radians();
    let mut pairs = Vec::new();
    while pairs.len() < 12_000 {
        let theta_i = if pairs.len() % 3 == 0 {
            rng.range(80f64.to_radians(), max)
        } else {
            rng.range(0.0, max)
        };
        let wi = direction(theta_i, rng.range(0.0, std::f64::consts::TAU));
        let wo = direction(rng.range(0.0, max), rng.range(0.0, std::f64::consts::TAU));
        pairs.push((f64x3(f32x3(wi)), f64x3(f32x3(wo))));
    }
    let gpu = Gpu::new();
    let pass = BrdfEvalPass::new(&gpu).unwrap();
    let queries: Vec<EvalQuery> = pairs
        .iter()
        .enumerate()
        .map(|(k, &(wi, wo))| EvalQuery {
            wi: f32x3(wi),
            wo: f32x3(wo),
            material: 1 + (k % 2) as u32,
        })
        .collect();
    let got = pass.eval_with_pdf(&gpu, &queries, &materials).unwrap();
    pass.destroy(&gpu);
    let mut worst = [0.0f64; 2];
    let mut failures = Vec::new();
    for (k, (&(wi, wo), g)) in pairs.iter().zip(&got).enumerate() {
        let t = if k % 2 == 0 { &t1 } else { &t2 };
        for (want, have) in [(t.eval(wi, wo), g[0] as f64), (t.pdf(wo, wi), g[3] as f64)] {
            let err = (have - want).abs();
            let ok = have.is_finite() && err <= if want >= 1e-4 { 1e-3 * want } else { 1e-5 };
            if want >= 1e-4 {
                worst[k % 2] = worst[k % 2].max(err / want);
            }
            if !ok && failures.len() < 10 {
                failures.push(format!("table {}: ({wi}, {wo}): {have} vs {want}", k % 2));
            }
        }
    }
    // Samples of the second table (explicit u), against the f64 sampler.
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    let wo = f64x3(f32x3(direction(0.7, 0.4)));
    let us: Vec<DVec2> = (0..4096)
        .map(|_| DVec2::new(rng.range(0.001, 0.999), rng.range(0.001, 0.999)))
        .collect();
    let queries: Vec<SampleQuery> = us
        .iter()
        .enumerate()
        .map(|(i, u)| SampleQuery {
            wo: f32x3(wo),
            material: 2,
            index: i as u32,
            seed: 0,
            u: [u.x as f32, u.y as f32],
        })
        .collect();
    let samples = pass
        .sample(&gpu, &queries, &materials, UniformSource::Explicit)
        .unwrap();
    pass.destroy(&gpu);
    let (mut compared, mut worst_dir) = (0, 0.0f64);
    for (u, s) in us.iter().zip(&samples) {
        let u = DVec2::new(u.x as f32 as f64, u.y as f32 as f64);
        if let (Some(want), true) = (t2.sample(wo, u), s.ok) {
            worst_dir = worst_dir.max((f64x3(s.wi) - want.wi).length());
            let pdf_err = (s.pdf as f64 - want.pdf).abs() / want.pdf;
            if pdf_err > 1e-3 && failures.len() < 10 {
                failures.push(format!("sample pdf at u={u}: {} vs {}", s.pdf, want.pdf));
            }
            compared += 1;
        }
    }
    println!(
        "worst relative error f/pdf: table 1 {:.2e}, table 2 (offset {}) {:.2e}; {compared} samples, worst direction difference {worst_dir:.2e}",
        worst[0], offsets[2], worst[1]
    );
    assert!(failures.is_empty(), "{failures:?}");
    assert!(
        worst[0] > 0.0 && worst[1] > 0.0,
        "both tables were compared"
    );
    // About 60 % of this q-only sampler's half-vectors reflect below the horizon here.
    assert!(compared > 1000, "only {compared} samples compared");
    assert!(
        worst_dir < 1e-3,
        "GPU samples of table 2 differ from the f64 sampler by {worst_dir}"
    );
}

/// A frame with two different factored materials on two spheres equals, on the pixels
/// of each sphere, the frame in which that material is the only factored one (so its
/// table sits at offset 0): with the scene's point lights (direct pass) and under a
/// white environment with MIS (BRDF sampling and pdf) and the reference.
#[test]
fn two_factored_materials_in_one_frame_equal_each_alone() {
    use burnish::env::{EnvMap, GpuEnvironment};
    use burnish::pass::environment::{EnvSettings, Strategy};
    use burnish::render::{Environment, Renderer};
    use burnish::scene::Scene;
    let (a, b) = (
        factorized::material(table()),
        factorized::material(second_table()),
    );
    let other = Material::new(BrdfKind::Lambert);
    let scene = |materials: Vec<Material>| {
        let mut s = Scene::builtin("default", None).unwrap();
        // The first two spheres of the top row; material i on sphere i.
        s.primitives.truncate(2);
        s.materials = materials;
        (s.width, s.height) = (96, 48);
        s
    };
    let both = scene(vec![a, b]);
    let alone = [scene(vec![a, other]), scene(vec![other, b])];
    let gpu = Gpu::new();
    let white = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let map = GpuEnvironment::upload(&gpu, &white).unwrap();
    type Frames = (Vec<[f32; 4]>, Vec<u32>);
    let frames = |s: &Scene, strategy: Option<Strategy>| -> Frames {
        let r = match strategy {
            None => {
                let renderer = Renderer::new(&gpu).unwrap();
                let r = renderer.render(&gpu, s).unwrap();
                renderer.destroy(&gpu);
                r
            }
            Some(Strategy::Reference) => {
                let mut s = s.clone();
                s.lights.clear();
                let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
                let r = renderer.render_reference(&gpu, &s, &map, 256, 256).unwrap();
                renderer.destroy(&gpu);
                r
            }
            Some(st) => {
                let renderer = Renderer::with_environment(&gpu, st).unwrap();
                let r = renderer
                    .render_lit(
                        &gpu,
                        s,
                        Some(Environment {
                            map: &map,
                            settings: EnvSettings::new(st, 64),
                        }),
                    )
                    .unwrap();
                renderer.destroy(&gpu);
                r
            }
        };
        (r.frame.pixels, r.gbuffer.material)
    };
    let mut failures = Vec::new();
    for strategy in [None, Some(Strategy::Mis), Some(Strategy::Reference)] {
        let name = strategy.map_or("direct", |s| s.name());
        let (px, ids) = frames(&both, strategy);
        for (id, s) in alone.iter().enumerate() {
            let (want, ids2) = frames(s, strategy);
            assert_eq!(ids, ids2);
            let (mut worst, mut covered, mut lit) = (0.0f64, 0, 0);
            for ((p, w), &i) in px.iter().zip(&want).zip(&ids) {
                if i != id as u32 {
                    continue;
                }
                covered += 1;
                lit += (w[0] > 0.0) as usize;
                for c in 0..3 {
                    let d = (p[c] as f64 - w[c] as f64).abs() / (w[c].abs() as f64).max(1e-6);
                    worst = worst.max(d);
                }
            }
            println!("{name}: sphere {id}: {covered} pixels ({lit} lit), worst relative difference {worst:.2e}");
            if covered < 300 || lit < covered / 2 || worst.is_nan() || worst > 1e-6 {
                failures.push(format!(
                    "{name} sphere {id}: {covered} px, {lit} lit, {worst:e}"
                ));
            }
        }
    }
    map.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:?}");
}
