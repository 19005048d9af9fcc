//! Filtered importance sampling's variants (issue 14): the anisotropic footprint
//! reduces to the isotropic one on isotropic lobes, beats it on anisotropic lobes
//! against the converged reference on the studio map, and the shared sample set's
//! error is bias where the rotated set's is noise (a 3×3 box filter tells them apart),
//! and the set computed once per material and frame gives the image of the set
//! regenerated in every pixel.
//! fis = mc on a constant map and the white furnace of every variant are in
//! tests/environment.rs.
//!
//! The studio map is not in the repository: where it is missing the tests that need
//! it print `SKIPPED: …` and return, and when `CI` is set they fail instead.

mod common;

use burnish::bench::metrics;
use burnish::brdf::{BrdfKind, Material};
use burnish::env::{EnvMap, GpuEnvironment};
use burnish::gbuffer::BACKGROUND_ID;
use burnish::pass::environment::{EnvSettings, Strategy, FIS_CONSTANT_ID};
use burnish::pass::ShaderSource;
use burnish::render::{Environment, Rendered, Renderer};
use burnish::scene::Scene;
use burnish::shader::Variant;
use common::{data_file, Gpu};
use glam::DVec3;

const SIZE: u32 = 64;
/// Samples per pixel of the converged reference: its own relative error (≈ 1e-2 at
/// most on this map) is far below the FIS errors compared (≥ 0.1).
const REFERENCE_SAMPLES: u32 = 8192;

fn sphere(material: Material) -> Scene {
    let mut scene = Scene::builtin("sphere", Some(material)).unwrap();
    scene.width = SIZE;
    scene.height = SIZE;
    scene.lights.clear();
    scene
}

fn material(kind: BrdfKind, alpha_x: f64, alpha_y: f64) -> Material {
    let mut m = Material::new(kind);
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

/// `fis_shared` with FIS_VARIANT 3: the shared points generated in each pixel (the
/// path before the set pass; still what the wo-dependent samplers run).
fn render_shared_per_pixel(gpu: &Gpu, scene: &Scene, env: &GpuEnvironment, n: u32) -> Rendered {
    let source = ShaderSource::Naga(Variant::default().with(FIS_CONSTANT_ID, 3));
    let renderer = Renderer::with_environment_source(gpu, Strategy::FisShared, &source).unwrap();
    let settings = EnvSettings::new(Strategy::FisShared, n);
    let r = renderer
        .render_lit(gpu, scene, Some(Environment { map: env, settings }))
        .unwrap();
    renderer.destroy(gpu);
    r
}

fn reference(gpu: &Gpu, scene: &Scene, env: &GpuEnvironment) -> Rendered {
    let renderer = Renderer::with_environment(gpu, Strategy::Reference).unwrap();
    let r = renderer
        .render_reference(gpu, scene, env, REFERENCE_SAMPLES, 4096)
        .unwrap();
    renderer.destroy(gpu);
    r
}

/// Pixels whose 3×3 neighbourhood is all surface.
fn interior(r: &Rendered) -> Vec<usize> {
    let (w, h) = (SIZE as usize, SIZE as usize);
    let surface = |x: usize, y: usize| r.gbuffer.material[y * w + x] != BACKGROUND_ID;
    let mut out = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if (0..3).all(|dy| (0..3).all(|dx| surface(x + dx - 1, y + dy - 1))) {
                out.push(y * w + x);
            }
        }
    }
    out
}

fn rgb(p: [f32; 4]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Relative RMSE sqrt(Σ (x − ref)² / Σ ref²) over `pixels` (docs/bench.md's rel_rmse).
fn rel_rmse(x: &[DVec3], reference: &[DVec3]) -> f64 {
    let (num, den) = x.iter().zip(reference).fold((0.0, 0.0), |(n, d), (a, b)| {
        (n + (*a - *b).length_squared(), d + b.length_squared())
    });
    (num / den).sqrt()
}

fn load_studio(gpu: &Gpu) -> Option<GpuEnvironment> {
    let path = data_file("studio_small_05_1k.hdr")?;
    let (map, _) = EnvMap::load(&path).unwrap();
    Some(GpuEnvironment::upload(gpu, &map).unwrap())
}

/// A smooth map with structure at every scale (sky gradient, horizon band, a soft
/// blob and a fine checker), so that different footprints read different values.
fn structured_map() -> EnvMap {
    let (width, height) = (256u32, 128u32);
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
            let checker = if (x / 4 + y / 4) % 2 == 0 { 0.4 } else { 0.0 };
            texels.push([
                (sky + band + spot + checker) as f32,
                (sky + 0.6 * band + spot) as f32,
                (sky * 1.2 + 0.2 * band + spot + checker) as f32,
            ]);
        }
    }
    EnvMap::from_texels(width, height, texels).unwrap().0
}

fn worst_relative_difference(a: &[[f32; 4]], b: &[[f32; 4]], pixels: &[usize]) -> f64 {
    pixels
        .iter()
        .flat_map(|&i| (0..3).map(move |c| (a[i][c] as f64, b[i][c] as f64)))
        .map(|(x, y)| (x - y).abs() / x.abs().max(1e-6))
        .fold(0.0, f64::max)
}

#[test]
fn anisotropic_footprint_reduces_to_the_isotropic_one_when_alpha_x_equals_alpha_y() {
    let gpu = Gpu::new();
    let map = GpuEnvironment::upload(&gpu, &structured_map()).unwrap();
    for kind in [BrdfKind::GgxAniso, BrdfKind::Ward] {
        // Isotropic: the images agree. Anisotropic (4:1): they must differ, or the
        // comparison could not fail.
        for (ax, ay, same) in [(0.15, 0.15, true), (0.3, 0.075, false)] {
            let scene = sphere(material(kind, ax, ay));
            let iso = render(&gpu, &scene, &map, Strategy::Fis, 40);
            let aniso = render(&gpu, &scene, &map, Strategy::FisAniso, 40);
            let px = interior(&iso);
            let worst = worst_relative_difference(&iso.frame.pixels, &aniso.frame.pixels, &px);
            println!(
                "{} αx {ax} αy {ay}: fis_aniso vs fis worst relative difference {worst:.2e} over {} pixels",
                kind.name(),
                px.len()
            );
            if same {
                assert!(
                    worst <= 1e-4,
                    "{}: isotropic lobe, images differ by {worst:e}",
                    kind.name()
                );
            } else {
                assert!(
                    worst > 1e-2,
                    "{}: anisotropic lobe, images differ by only {worst:e}",
                    kind.name()
                );
            }
        }
    }
    map.destroy(&gpu);
}

#[test]
fn anisotropic_fis_beats_isotropic_fis_on_anisotropic_lobes_on_the_studio_map() {
    let gpu = Gpu::new();
    let Some(map) = load_studio(&gpu) else {
        return;
    };
    let mut failures = Vec::new();
    // αy/αx = 4 and 6 (the lobe), for GGX and Ward.
    for kind in [BrdfKind::GgxAniso, BrdfKind::Ward] {
        for (ax, ay) in [(0.3, 0.075), (0.05, 0.3)] {
            let scene = sphere(material(kind, ax, ay));
            let r = reference(&gpu, &scene, &map);
            let px = interior(&r);
            let want: Vec<DVec3> = px.iter().map(|&i| rgb(r.frame.pixels[i])).collect();
            let err = |s: Strategy| {
                let img = render(&gpu, &scene, &map, s, 40).frame.pixels;
                let got: Vec<DVec3> = px.iter().map(|&i| rgb(img[i])).collect();
                rel_rmse(&got, &want)
            };
            let (iso, aniso, mc) = (
                err(Strategy::Fis),
                err(Strategy::FisAniso),
                err(Strategy::Mc),
            );
            println!(
                "{} αx {ax} αy {ay}, N = 40, lod bias {}: rel. RMSE fis {iso:.4}, fis_aniso {aniso:.4} ({:.2}×), mc {mc:.4}",
                kind.name(),
                EnvSettings::new(Strategy::Fis, 40).lod_bias,
                aniso / iso
            );
            if aniso >= iso {
                failures.push(format!(
                    "{} {ax}/{ay}: aniso {aniso:.4} ≥ iso {iso:.4}",
                    kind.name()
                ));
            }
        }
    }
    map.destroy(&gpu);
    assert!(
        failures.is_empty(),
        "anisotropic FIS not better: {failures:?}"
    );
}

#[test]
fn shared_set_error_is_bias_and_rotated_set_error_is_noise() {
    let gpu = Gpu::new();
    let Some(map) = load_studio(&gpu) else {
        return;
    };
    let scene = sphere(material(BrdfKind::GgxAniso, 0.05, 0.3));
    let r = reference(&gpu, &scene, &map);
    // The bench's figures (src/bench/metrics.rs) over the sphere's pixels: rel. RMSE,
    // and rel. RMSE after a 3×3 box filter of both images over sphere pixels only.
    let covered: Vec<bool> = r
        .gbuffer
        .material
        .iter()
        .map(|&m| m != BACKGROUND_ID)
        .collect();
    let f64s = |img: &[[f32; 4]]| -> Vec<[f64; 3]> {
        img.iter()
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect()
    };
    let want = f64s(&r.frame.pixels);
    let mut figures = Vec::new();
    for s in [Strategy::FisAniso, Strategy::FisShared] {
        let got = f64s(&render(&gpu, &scene, &map, s, 40).frame.pixels);
        let e = metrics::image_errors(&got, &want, &covered, SIZE as usize, 0.05);
        let (raw, boxed) = (e.rel_rmse, e.rel_rmse_box3.unwrap());
        println!(
            "{}: N = 40 rel. RMSE {raw:.4}, after a 3×3 box filter (of both) {boxed:.4} ({:.2}× left)",
            s.name(),
            boxed / raw
        );
        figures.push((raw, boxed));
    }
    map.destroy(&gpu);
    let (rotated, shared) = (figures[0], figures[1]);
    // Noise averages away under the box filter; a bias shared by neighbours does not.
    assert!(
        rotated.1 / rotated.0 < 0.8,
        "the rotated set's error should be mostly noise: {rotated:?}"
    );
    assert!(
        shared.1 / shared.0 > rotated.1 / rotated.0,
        "the shared set's error should survive the box filter more than the rotated set's: shared {shared:?}, rotated {rotated:?}"
    );
}

/// The set computed once per material (pass/fis_set.comp) against the same points
/// generated per pixel: the same image to f32 rounding. Not bit-exact for the lobes
/// with a half vector: the set's pdf is p_s p_h(h)/(4 wo.h) from the sampled h, where
/// the per-pixel path evaluates the kind's pdf at wi (from the rounded wi + wo); the
/// cosine-sampled Lambert stores wi itself and is exact. ggx_aniso (visible normals,
/// view-dependent) generates per pixel in both and must be bit-exact.
#[test]
fn shared_set_computed_once_gives_the_per_pixel_shared_image() {
    let gpu = Gpu::new();
    let map = GpuEnvironment::upload(&gpu, &structured_map()).unwrap();
    let mut blinn = Material::new(BrdfKind::BlinnPhong);
    (blinn.params.kd, blinn.params.n) = (DVec3::splat(0.2), 200.0);
    let mut defaults = Scene::builtin("default", None).unwrap();
    defaults.lights.clear();
    (defaults.width, defaults.height) = (96, 64);
    let cases = [
        (
            "ward 0.05/0.3",
            sphere(material(BrdfKind::Ward, 0.05, 0.3)),
            Some(true),
        ),
        (
            "ward_gmd 0.3/0.05",
            sphere(material(BrdfKind::WardGmd, 0.3, 0.05)),
            Some(true),
        ),
        ("blinn_phong n 200", sphere(blinn), Some(true)),
        (
            "lambert",
            sphere(Material::new(BrdfKind::Lambert)),
            Some(false),
        ),
        (
            "ggx_aniso 0.05/0.3",
            sphere(material(BrdfKind::GgxAniso, 0.05, 0.3)),
            Some(false),
        ),
        // Every BRDF, one material each: the set's per-material indexing and the
        // per-kind dispatches.
        ("default scene", defaults, None),
    ];
    for (name, scene, differs) in cases {
        let set = render(&gpu, &scene, &map, Strategy::FisShared, 40);
        let per_pixel = render_shared_per_pixel(&gpu, &scene, &map, 40);
        let px: Vec<usize> = (0..set.gbuffer.material.len())
            .filter(|&i| set.gbuffer.material[i] != BACKGROUND_ID)
            .collect();
        let a: Vec<DVec3> = px.iter().map(|&i| rgb(set.frame.pixels[i])).collect();
        let b: Vec<DVec3> = px.iter().map(|&i| rgb(per_pixel.frame.pixels[i])).collect();
        let rel = rel_rmse(&a, &b);
        let worst = worst_relative_difference(&per_pixel.frame.pixels, &set.frame.pixels, &px);
        println!(
            "{name}: set vs per-pixel shared set, N = 40: rel. RMSE {rel:.2e}, worst relative difference {worst:.2e} over {} pixels",
            px.len()
        );
        assert!(rel <= 1e-6, "{name}: rel. RMSE {rel:e}");
        assert!(worst <= 1e-5, "{name}: worst relative difference {worst:e}");
        match differs {
            // Rounding differs only where the set was read: proof that it was.
            Some(true) => assert!(worst > 0.0, "{name}: bit-identical, the set was not read"),
            Some(false) => assert_eq!(worst, 0.0, "{name}: should be bit-identical"),
            None => {}
        }
    }
    map.destroy(&gpu);
}

/// `fis_baseline` (BASELINE_KERNELS = 1: the 24-step long division of every Hammersley
/// point, the kernel before issue 16) and `fis` (the loop-free i/N) render the same
/// image bit for bit, at a power-of-two N and at counts where i·2²⁴/N is not exact.
#[test]
fn fis_baseline_renders_the_fis_image_bit_for_bit() {
    let gpu = Gpu::new();
    let map = GpuEnvironment::upload(&gpu, &structured_map()).unwrap();
    for kind in [BrdfKind::GgxAniso, BrdfKind::Ward] {
        let scene = sphere(material(kind, 0.3, 0.075));
        for n in [7, 40, 64] {
            let new = render(&gpu, &scene, &map, Strategy::Fis, n);
            let old = render(&gpu, &scene, &map, Strategy::FisBaseline, n);
            let bits = |r: &Rendered| -> Vec<u32> {
                r.frame
                    .pixels
                    .iter()
                    .flatten()
                    .map(|v| v.to_bits())
                    .collect()
            };
            let differing = bits(&new)
                .iter()
                .zip(bits(&old))
                .filter(|(a, b)| **a != *b)
                .count();
            let covered = interior(&new).len();
            println!(
                "{} N = {n}: fis vs fis_baseline, {differing} differing channels, {covered} interior pixels",
                kind.name()
            );
            assert!(covered > 0);
            assert_eq!(differing, 0, "{} N = {n}", kind.name());
        }
    }
    map.destroy(&gpu);
}
