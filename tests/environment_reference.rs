//! The converged reference against f64 CPU integrations (a smooth map, and a sharp
//! anisotropic lobe on a small bright source, within its own error estimate),
//! convergence of mc and fis towards it, and the energy bound on a sun-dominated map.

mod common;

use burnish::brdf::frame::Frame;
use burnish::brdf::{BrdfKind, Material};
use burnish::env::{EnvMap, GpuEnvMap, GpuEnvironment};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::render::{Environment, Rendered, Renderer};
use burnish::scene::Scene;
use common::Gpu;
use glam::{DVec3, DVec4};

const REFERENCE_SAMPLES: u32 = 65_536;

fn sphere(material: Material, size: u32) -> Scene {
    let mut scene = Scene::builtin("sphere", Some(material)).unwrap();
    scene.width = size;
    scene.height = size;
    scene.lights.clear();
    scene
}

/// A smooth map with some structure: a sky gradient, a warm horizon band and a
/// soft bright blob, so that lobes see variation but 65,536 samples converge.
fn structured_map(width: u32, height: u32) -> EnvMap {
    let blob = DVec3::new(0.5, 0.6, 0.62).normalize();
    let mut texels = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let uv = glam::DVec2::new(
                (x as f64 + 0.5) / width as f64,
                (y as f64 + 0.5) / height as f64,
            );
            let d = burnish::env::uv_to_direction(uv);
            let sky = 0.3 + 0.5 * d.y.max(0.0);
            let band = 0.6 * (-(d.y / 0.2).powi(2)).exp();
            let spot = 8.0 * (-(1.0 - d.dot(blob)) / 0.02).exp();
            texels.push([
                (sky + band + spot) as f32,
                (sky + 0.6 * band + spot) as f32,
                (sky * 1.2 + 0.2 * band + spot) as f32,
            ]);
        }
    }
    EnvMap::from_texels(width, height, texels).unwrap().0
}

fn reference(gpu: &Gpu, scene: &Scene, env: &GpuEnvironment) -> Rendered {
    let renderer = Renderer::with_environment(gpu, Strategy::Reference).unwrap();
    let r = renderer
        .render_reference(gpu, scene, env, REFERENCE_SAMPLES, 4096)
        .unwrap();
    renderer.destroy(gpu);
    r
}

fn estimate(
    gpu: &Gpu,
    scene: &Scene,
    env: &GpuEnvironment,
    strategy: Strategy,
    n: u32,
) -> Vec<[f32; 4]> {
    let renderer = Renderer::with_environment(gpu, strategy).unwrap();
    let settings = EnvSettings::new(strategy, n);
    let r = renderer
        .render_lit(gpu, scene, Some(Environment { map: env, settings }))
        .unwrap();
    renderer.destroy(gpu);
    r.frame.pixels
}

/// ∫ f cos θi L(ωi) dωi in f64 by the midpoint rule on a fine (cos θ, φ) grid of the
/// local hemisphere, with the CPU twin of the GPU's bilinear lookup.
fn integrate_f64(m: &Material, frame: &Frame, wo: DVec3, map: &EnvMap) -> DVec3 {
    let (rows, cols) = (384, 768);
    let d_omega = std::f64::consts::TAU / (rows * cols) as f64;
    let mut sum = DVec3::ZERO;
    for r in 0..rows {
        let ct = (r as f64 + 0.5) / rows as f64;
        let st = (1.0 - ct * ct).sqrt();
        for c in 0..cols {
            let phi = std::f64::consts::TAU * (c as f64 + 0.5) / cols as f64;
            let wi = DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            sum += m.eval(wi, wo) * ct * map.radiance(frame.to_world(wi));
        }
    }
    sum * d_omega
}

fn surface_pixels(r: &Rendered) -> Vec<usize> {
    (0..r.gbuffer.material.len())
        .filter(|&i| r.gbuffer.material[i] != BACKGROUND_ID)
        .collect()
}

#[test]
fn reference_matches_an_f64_integration() {
    let gpu = Gpu::new();
    let map = structured_map(128, 64);
    let env = GpuEnvironment::upload(&gpu, &map).unwrap();
    let mut ggx = Material::new(BrdfKind::GgxAniso);
    (ggx.params.alpha_x, ggx.params.alpha_y) = (0.3, 0.6);
    let mut lambert = Material::new(BrdfKind::Lambert);
    lambert.params.kd = DVec3::splat(0.7);
    let to3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    for m in [lambert, ggx] {
        let scene = sphere(m, 24);
        let r = reference(&gpu, &scene, &env);
        let pixels = surface_pixels(&r);
        let checked: Vec<usize> = pixels
            .iter()
            .copied()
            .step_by((pixels.len() / 64).max(1))
            .collect();
        assert!(checked.len() >= 64, "{} pixels checked", checked.len());
        let eye = to3(scene.view().eye);
        let mparams = Material {
            kind: m.kind,
            params: m.params.rounded_to_f32(),
        };
        let mut worst = 0.0f64;
        for &i in &checked {
            let t = r.gbuffer.tangent[i];
            let frame = Frame::new(
                to3(r.gbuffer.normal[i]),
                DVec4::new(t[0] as f64, t[1] as f64, t[2] as f64, t[3] as f64),
            )
            .unwrap();
            let wo = frame.to_local(eye);
            let want = integrate_f64(&mparams, &frame, wo, &map);
            for c in 0..3 {
                worst = worst.max((r.frame.pixels[i][c] as f64 - want[c]).abs() / want[c]);
            }
        }
        println!(
            "{:>10}: reference vs f64 integration, worst relative error {worst:.2e} over {} pixels",
            m.kind.name(),
            checked.len()
        );
        assert!(
            worst <= 1e-3,
            "{}: reference differs from the f64 integration by {worst:e}",
            m.kind.name()
        );
    }
    env.destroy(&gpu);
}

#[test]
fn mc_and_fis_converge_to_the_reference() {
    let gpu = Gpu::new();
    let map = structured_map(256, 128);
    let env = GpuEnvironment::upload(&gpu, &map).unwrap();
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.alpha_x, m.params.alpha_y) = (0.05, 0.3);
    let scene = sphere(m, 48);
    let r = reference(&gpu, &scene, &env);
    let pixels = surface_pixels(&r);
    let truth = &r.frame.pixels;
    let rmse = |est: &[[f32; 4]]| {
        let mut s = 0.0f64;
        for &i in &pixels {
            for c in 0..3 {
                s += (est[i][c] as f64 - truth[i][c] as f64).powi(2);
            }
        }
        (s / (3 * pixels.len()) as f64).sqrt()
    };
    let ns = [4u32, 16, 64, 256];
    // The rate each strategy measures here (lavapipe): mc N^-0.87, fis N^-0.69 and mis
    // N^-0.97, all faster than the N^-0.5 of independent random samples (the samples
    // are rotated Hammersley points). Each must stay within 0.12 of its own, so an
    // estimator degraded to independent samples fails.
    for (strategy, measured) in [
        (Strategy::Mc, -0.87),
        (Strategy::Fis, -0.69),
        (Strategy::Mis, -0.97),
    ] {
        let errors: Vec<f64> = ns
            .iter()
            .map(|&n| rmse(&estimate(&gpu, &scene, &env, strategy, n)))
            .collect();
        let rate = (errors[3] / errors[0]).ln() / (256f64 / 4.0).ln();
        println!(
            "{:>4}: RMSE vs reference at N = {ns:?}: {errors:?}; rate N^{rate:.2}",
            strategy.name()
        );
        for w in errors.windows(2) {
            assert!(
                w[1] < w[0],
                "{}: error must fall with N: {errors:?}",
                strategy.name()
            );
        }
        assert!(
            rate < measured + 0.12,
            "{}: convergence rate N^{rate:.2} is slower than the N^{measured} it measured",
            strategy.name()
        );
    }
    env.destroy(&gpu);
}

/// The reference of `scene` with its error estimate (per pixel and channel, the
/// standard error of its 16 independent batches).
fn reference_with_error(
    gpu: &Gpu,
    scene: &Scene,
    env: &GpuEnvironment,
) -> (Rendered, Vec<[f32; 3]>) {
    let renderer = Renderer::with_environment(gpu, Strategy::Reference).unwrap();
    let (r, stderr) = renderer
        .render_reference_with_error(gpu, scene, env, REFERENCE_SAMPLES, 4096)
        .unwrap();
    renderer.destroy(gpu);
    (r, stderr.expect("16 batches give an error estimate"))
}

/// The sun map's reference with the given sampling table: (its largest value over
/// the energy bound, the largest of (value − bound) / σ, the RMS σ over the bound).
fn sun_reference_excess(
    gpu: &Gpu,
    sun: &EnvMap,
    sampling: &burnish::env::EnvSampling,
    bound: f64,
) -> (f64, f64, f64) {
    let env = GpuEnvironment {
        map: GpuEnvMap::upload(gpu, sun).unwrap(),
        sampling: sampling.upload(gpu).unwrap(),
        prefiltered: None,
        split: None,
    };
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.9);
    let (r, stderr) = reference_with_error(gpu, &sphere(m, 24), &env);
    env.destroy(gpu);
    assert!(r
        .frame
        .pixels
        .iter()
        .flat_map(|p| p[..3].iter())
        .all(|v| v.is_finite() && *v >= 0.0));
    let (mut max, mut sigmas, mut var, mut n) = (0.0f64, f64::NEG_INFINITY, 0.0, 0usize);
    for i in surface_pixels(&r) {
        for (&v, &e) in r.frame.pixels[i].iter().zip(&stderr[i]) {
            let (v, e) = (v as f64, e as f64);
            max = max.max(v);
            if e > 0.0 {
                sigmas = sigmas.max((v - bound) / e);
            }
            var += e * e;
            n += 1;
        }
    }
    assert!(max > 0.2 * bound, "the sun lights the sphere");
    (max / bound - 1.0, sigmas, (var / n as f64).sqrt() / bound)
}

#[test]
fn reference_on_a_sun_map_respects_the_energy_bound() {
    let gpu = Gpu::new();
    let sun = common::sun_map();
    // Lambert: L_o = kd/π ∫ L cos dω ≤ kd/π · E, E = ∫ L dω the map's total energy.
    let energy: f64 = (0..sun.height())
        .flat_map(|y| (0..sun.width()).map(move |x| (x, y)))
        .map(|(x, y)| {
            sun.texel(x, y)[0] as f64
                * burnish::env::texel_solid_angle(y, sun.width(), sun.height())
        })
        .sum();
    let bound = 0.9 / std::f64::consts::PI * energy;
    // The bound holds for the exact integral; the reference may pass it by its own
    // noise only. Bilinear lookups spread 44% of a one-texel sun's energy over the
    // neighbouring texels, which a per-texel table samples at sky density; the table
    // the GPU uses is built from the bilinear footprint (EnvSampling::build_bilinear).
    // Measured: per-texel +10.4% over the bound (RMS σ 2.9% of it), footprint 0.40%
    // below it (RMS σ 0.019%).
    let (texel, texel_sigmas, texel_noise) =
        sun_reference_excess(&gpu, &sun, &burnish::env::EnvSampling::build(&sun), bound);
    let (footprint, footprint_sigmas, footprint_noise) = sun_reference_excess(
        &gpu,
        &sun,
        &burnish::env::EnvSampling::build_bilinear(&sun),
        bound,
    );
    println!(
        "sun map, max over the energy bound: per-texel table {:+.3}% ({texel_sigmas:.1} σ, RMS σ {:.3}% of the bound), \
         bilinear-footprint table {:+.3}% ({footprint_sigmas:.1} σ, RMS σ {:.3}%)",
        100.0 * texel,
        100.0 * texel_noise,
        100.0 * footprint,
        100.0 * footprint_noise
    );
    assert!(
        footprint <= 4.0 * footprint_noise,
        "the reference exceeds the energy bound by {:.3}%, more than 4 of its RMS σ ({:.3}%)",
        100.0 * footprint,
        100.0 * footprint_noise
    );
    assert!(
        footprint_sigmas <= 4.0,
        "the reference exceeds the energy bound by {footprint_sigmas:.1} of its own σ"
    );
    assert!(
        footprint_noise < 0.5 * texel_noise,
        "the footprint table must sample the sun's spread: RMS σ {footprint_noise:e} vs {texel_noise:e}"
    );
}

/// A reference of the bench's sharp anisotropic lobe (GGX αx 0.05, αy 0.3) under a
/// small bright source agrees with an f64 quadrature (measured: worst 2.3e-3
/// relative), and its own error estimate is honest where its noise dominates (the
/// errors are of its size, not far below or above).
#[test]
fn reference_of_a_sharp_lobe_on_a_small_source_matches_f64() {
    let gpu = Gpu::new();
    let sky = [0.02f32, 0.03, 0.05];
    let dir = DVec3::new(0.3, 0.8, 0.5).normalize();
    let radius = 0.06;
    let map = EnvMap::sun(256, 128, dir, radius, [2000.0; 3], sky).unwrap();
    let env = GpuEnvironment::upload(&gpu, &map).unwrap();
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.alpha_x, m.params.alpha_y) = (0.05, 0.3);
    let scene = sphere(m, 32);
    let (r, stderr) = reference_with_error(&gpu, &scene, &env);
    let pixels = surface_pixels(&r);
    let eye = {
        let e = scene.view().eye;
        DVec3::new(e[0] as f64, e[1] as f64, e[2] as f64)
    };
    let mp = Material {
        kind: m.kind,
        params: m.params.rounded_to_f32(),
    };
    let sky = DVec3::new(sky[0] as f64, sky[1] as f64, sky[2] as f64);
    // The source's bilinear footprint lies within this angle of its direction.
    let cap = radius + 4.0 * std::f64::consts::PI / 128.0;
    let (cu, cv) = {
        let u = dir.any_orthonormal_vector();
        (u, dir.cross(u))
    };
    // Per group (0: lit mostly by the sky, 1: mostly by the source): worst relative
    // error, Σ (error/σ)², Σ signed relative error, channels.
    let mut groups = [(0.0f64, 0.0f64, 0.0f64, 0usize); 2];
    for &i in pixels.iter().step_by(3) {
        let t = r.gbuffer.tangent[i];
        let to3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let frame = Frame::new(
            to3(r.gbuffer.normal[i]),
            DVec4::new(t[0] as f64, t[1] as f64, t[2] as f64, t[3] as f64),
        )
        .unwrap();
        let wo = frame.to_local(eye);
        // L = sky + (L − sky): the sky part is sky × the directional albedo (BRDF
        // sampling, 512² strata); the rest is non-zero only on a small cap around
        // the source, integrated by the midpoint rule on a (ψ, χ) grid of the cap.
        let k = 512;
        let mut albedo = DVec3::ZERO;
        for a in 0..k {
            for b in 0..k {
                let u = glam::DVec2::new((a as f64 + 0.5) / k as f64, (b as f64 + 0.5) / k as f64);
                if let Some(s) = mp.sample(wo, u) {
                    albedo += s.weight;
                }
            }
        }
        let sky_part = sky * albedo / (k * k) as f64;
        let mut truth = sky_part;
        let (np, nc) = (240, 480);
        let (dpsi, dchi) = (cap / np as f64, std::f64::consts::TAU / nc as f64);
        let mut source = DVec3::ZERO;
        for a in 0..np {
            let psi = (a as f64 + 0.5) * dpsi;
            let (sp, cp) = psi.sin_cos();
            for b in 0..nc {
                let chi = (b as f64 + 0.5) * dchi;
                let w = cp * dir + sp * (chi.cos() * cu + chi.sin() * cv);
                let wi = frame.to_local(w);
                if wi.z <= 0.0 {
                    continue;
                }
                source += mp.eval(wi, wo) * wi.z * (map.radiance(w) - sky) * sp;
            }
        }
        let source = source * dpsi * dchi;
        truth += source;
        let g = &mut groups[usize::from(source.x > sky_part.x)];
        for c in 0..3 {
            let (v, e) = (r.frame.pixels[i][c] as f64, stderr[i][c] as f64);
            let d = v - truth[c];
            g.0 = g.0.max(d.abs() / truth[c]);
            g.1 += (d / e.max(f64::MIN_POSITIVE)).powi(2);
            g.2 += d / truth[c];
            g.3 += 1;
        }
    }
    let stats =
        groups.map(|(worst, z2, signed, n)| (worst, (z2 / n as f64).sqrt(), signed / n as f64, n));
    for (name, (worst, z_rms, mean, n)) in ["sky", "source"].iter().zip(stats) {
        println!(
            "sharp lobe on a small source, pixels lit mostly by the {name}: {n} channels, \
             worst relative error {worst:.2e}, mean signed {mean:+.2e}, RMS error / σ {z_rms:.2}"
        );
    }
    let (sky_stats, source_stats) = (stats[0], stats[1]);
    assert!(source_stats.3 >= 15, "the source must light some pixels");
    // Where the source dominates, the error is the reference's noise and σ must be of
    // its size (measured 1.10). Where only the sky lights the lobe, σ is tiny and a
    // systematic error of ~1e-3 relative dominates (measured 9.5 σ, mean +2.4e-4):
    // σ estimates the noise, not that; the tolerance below bounds both.
    assert!(
        (0.5..=2.0).contains(&source_stats.1),
        "the error estimate is not of the errors' size: RMS error / σ = {:.2}",
        source_stats.1
    );
    let worst = sky_stats.0.max(source_stats.0);
    assert!(
        worst <= SHARP_LOBE_TOLERANCE,
        "reference differs from the f64 integration by {worst:e}"
    );
    env.destroy(&gpu);
}

/// Relative tolerance of the sharp-lobe reference against f64 (measured 2.3e-3).
const SHARP_LOBE_TOLERANCE: f64 = 4e-3;
