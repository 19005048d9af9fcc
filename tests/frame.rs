//! Whole frames on lavapipe: the analytic sphere against an f64 CPU shading of the
//! same G-buffer, naga against glslang, and invalid G-buffer pixels.

mod common;

use burnish::brdf::{BrdfKind, Material};
use burnish::gbuffer::{CpuGBuffer, BACKGROUND_ID};
use burnish::pass::{direct, ShaderSource};
use burnish::render::Renderer;
use burnish::scene::{showcase_material, Light, Scene};
use common::{write_artifact, Gpu};
use glam::DVec3;

/// RMS over surface pixels and channels of |gpu − ref| / max(ref, floor), with the
/// floor at 1e-3 of the frame's peak so that pixels at the terminator, where both
/// are ~0, do not dominate.
fn rms_relative(gpu: &[[f32; 4]], reference: &[DVec3], mask: &[bool]) -> (f64, f64) {
    let peak = reference
        .iter()
        .map(|r| r.max_element())
        .fold(0.0, f64::max);
    let floor = 1e-3 * peak;
    let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
    for ((g, r), &m) in gpu.iter().zip(reference).zip(mask) {
        if !m {
            continue;
        }
        for c in 0..3 {
            let rel = (g[c] as f64 - r[c]).abs() / r[c].abs().max(floor);
            sum += rel * rel;
            worst = worst.max(rel);
            n += 1;
        }
    }
    ((sum / n.max(1) as f64).sqrt(), worst)
}

/// Renders `scene` and shades its G-buffer in f64 with the same lights: the frame, the
/// reference and the surface mask.
fn render_against_f64(
    gpu: &Gpu,
    renderer: &Renderer,
    scene: &Scene,
) -> (burnish::render::Rendered, Vec<DVec3>, Vec<bool>) {
    let r = renderer.render(gpu, scene).unwrap();
    let reference = direct::reference(&scene.materials, &scene.lights, &scene.view(), &r.gbuffer);
    let mask = r
        .gbuffer
        .material
        .iter()
        .map(|&m| m != BACKGROUND_ID)
        .collect();
    (r, reference, mask)
}

/// Bounds of [`rms_relative`]'s two figures for the sphere frames.
const RMS_BOUND: f64 = 1e-5;
const WORST_BOUND: f64 = 1e-4;

#[test]
fn sphere_frame_matches_f64_shading_for_every_brdf() {
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    for kind in BrdfKind::ALL {
        let mut scene = Scene::builtin("sphere", Some(showcase_material(kind))).unwrap();
        scene.width = 192;
        scene.height = 192;
        // A directional light too, so both light kinds are covered.
        scene.lights.push(Light::Directional {
            direction: DVec3::new(0.3, 0.8, 0.5),
            irradiance: DVec3::new(0.5, 0.4, 0.3),
        });
        let (r, reference, mask) = render_against_f64(&gpu, &renderer, &scene);
        assert!(
            mask.iter().filter(|&&m| m).count() > 192 * 192 / 2,
            "sphere covers the frame"
        );
        let (rms, worst) = rms_relative(&r.frame.pixels, &reference, &mask);
        println!(
            "{:>18}: RMS relative error {rms:.2e}, worst {worst:.2e}",
            kind.name()
        );
        // Both are f32 rounding against f64: on lavapipe at most 3.4e-7 (RMS) and 6.7e-6
        // (worst, ashikhmin_shirley) over the BRDFs; the bounds leave 30× and 15× for
        // other devices' transcendentals, while a wrong term shows as > 1e-3.
        if rms > RMS_BOUND || worst > WORST_BOUND {
            let diff: Vec<[f32; 4]> = r
                .frame
                .pixels
                .iter()
                .zip(&reference)
                .map(|(g, r)| {
                    let d = |c: usize| (g[c] as f64 - r[c]).abs() as f32;
                    [d(0), d(1), d(2), 1.0]
                })
                .collect();
            let a = write_artifact(
                &format!("sphere_{}_gpu", kind.name()),
                192,
                192,
                &r.frame.pixels,
            );
            let d = write_artifact(&format!("sphere_{}_diff", kind.name()), 192, 192, &diff);
            panic!(
                "{}: RMS relative error {rms:.3e} (bound {RMS_BOUND:e}), worst {worst:.3e} \
                 (bound {WORST_BOUND:e}) (actual: {}, difference: {})",
                kind.name(),
                a.display(),
                d.display()
            );
        }
    }
    renderer.destroy(&gpu);
}

/// Seven different lights of all three kinds, each lighting part of the sphere.
fn light_pool() -> Vec<Light> {
    let mut pool = burnish::scene::default_lights();
    pool.push(Light::Directional {
        direction: DVec3::new(0.3, 0.8, 0.5),
        irradiance: DVec3::new(0.5, 0.4, 0.3),
    });
    pool.push(Light::Spot {
        position: DVec3::new(0.5, 0.5, 4.0),
        direction: DVec3::new(-0.1, -0.1, -1.0).normalize(),
        intensity: DVec3::new(40.0, 30.0, 10.0),
        inner_cone: 0.1,
        outer_cone: 0.3,
    });
    pool.push(Light::Point {
        position: DVec3::new(2.0, -2.0, 5.0),
        intensity: DVec3::new(3.0, 9.0, 27.0),
    });
    pool.push(Light::Directional {
        direction: DVec3::new(-0.6, 0.1, 0.8).normalize(),
        irradiance: DVec3::new(0.1, 0.3, 0.2),
    });
    pool
}

// The current direct kernel takes its first four lights and material 0 from values
// read before the light loop (shaders/pass/direct.comp, PRELOADED) and the rest from
// the tables; the baseline (BASELINE_KERNELS = 1) reads each where it is used. Both,
// at every light count around that split (a wrong index counts a light twice or drops
// one), on the sphere (material 0) and on the default scene (materials 0 to 7),
// against the f64 shading of the same lights.
#[test]
fn direct_kernels_match_f64_shading_at_every_light_count() {
    let gpu = Gpu::new();
    let current = Renderer::new(&gpu).unwrap();
    let mut baseline = Renderer::new(&gpu).unwrap();
    baseline.set_direct_baseline();
    let pool = light_pool();
    for (scene_name, count) in (0..=pool.len())
        .map(|n| ("sphere", n))
        .chain([("default", 3), ("default", 6)])
    {
        let mut scene = if scene_name == "sphere" {
            Scene::builtin("sphere", Some(showcase_material(BrdfKind::GgxAniso))).unwrap()
        } else {
            Scene::builtin(scene_name, None).unwrap()
        };
        (scene.width, scene.height) = (128, 64);
        scene.lights = pool[..count].to_vec();
        for (name, r) in [("current", &current), ("baseline", &baseline)] {
            let (r, reference, mask) = render_against_f64(&gpu, r, &scene);
            if count == 0 {
                let lit = r
                    .frame
                    .pixels
                    .iter()
                    .zip(&mask)
                    .filter(|(p, &m)| m && p[..3] != [0.0; 3])
                    .count();
                assert_eq!(
                    lit, 0,
                    "{name}, {scene_name}: no lights, yet {lit} lit pixels"
                );
                continue;
            }
            let (rms, worst) = rms_relative(&r.frame.pixels, &reference, &mask);
            assert!(
                rms <= RMS_BOUND && worst <= WORST_BOUND,
                "{name}, {scene_name}, {count} lights: RMS relative error {rms:.3e}, worst {worst:.3e}"
            );
        }
    }
    current.destroy(&gpu);
    baseline.destroy(&gpu);
}

#[test]
fn naga_and_glslang_builds_of_the_shading_pass_agree() {
    let gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let glslang = burnish::shader::tools::glslang_compile(direct::SHADER, dir.path()).unwrap();
    let naga_renderer = Renderer::new(&gpu).unwrap();
    let glslang_renderer =
        Renderer::with_direct_source(&gpu, &ShaderSource::Spirv(&glslang)).unwrap();
    let mut scene = Scene::builtin("default", None).unwrap();
    scene.width = 256;
    scene.height = 128;
    let a = naga_renderer.render(&gpu, &scene).unwrap().frame;
    let b = glslang_renderer.render(&gpu, &scene).unwrap().frame;
    let peak = a
        .pixels
        .iter()
        .flat_map(|p| p[..3].iter())
        .fold(0.0f32, |m, &v| m.max(v));
    let mut worst = 0.0f32;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..4 {
            // Relative to the larger value, floored at 1e-6 of the peak for pixels near 0.
            let rel = (x[c] - y[c]).abs() / x[c].abs().max(y[c].abs()).max(1e-6 * peak);
            worst = worst.max(rel);
        }
    }
    println!("naga vs glslang: worst relative difference {worst:.2e}");
    naga_renderer.destroy(&gpu);
    glslang_renderer.destroy(&gpu);
    assert!(
        worst <= 1e-5,
        "naga and glslang builds differ by {worst:e} (relative)"
    );
}

/// A 6×6 G-buffer of a flat square facing +Z, material 0, for invalid-pixel tests.
fn flat_gbuffer() -> CpuGBuffer {
    let (w, h) = (6u32, 6u32);
    let mut g = CpuGBuffer::background(w, h);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            g.position[i] = [x as f32 * 0.1 - 0.3, 0.3 - y as f32 * 0.1, 0.0, 1.0];
            g.normal[i] = [0.0, 0.0, 1.0, 0.0];
            g.tangent[i] = [1.0, 0.0, 0.0, 1.0];
            g.material[i] = 0;
        }
    }
    g
}

fn flat_scene() -> Scene {
    let mut s = Scene::builtin("sphere", Some(Material::new(BrdfKind::Ward))).unwrap();
    s.lights = vec![Light::Point {
        position: DVec3::new(0.2, 0.4, 2.0),
        intensity: DVec3::splat(3.0),
    }];
    s
}

#[test]
fn invalid_gbuffer_pixels_shade_to_zero_and_leave_neighbours_alone() {
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let scene = flat_scene();
    let clean = flat_gbuffer();
    let mut bad = clean.clone();
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    // (pixel, what is wrong with it)
    let poisoned: Vec<(usize, &str)> = vec![
        (7, "NaN position"),
        (9, "infinite normal"),
        (14, "zero normal"),
        (16, "zero tangent"),
        (26, "NaN tangent handedness"),
        (28, "denormal-length normal"),
    ];
    bad.position[7] = [nan, 0.0, 0.0, 1.0];
    bad.normal[9] = [0.0, inf, 1.0, 0.0];
    bad.normal[14] = [0.0; 4];
    bad.tangent[16] = [0.0; 4];
    bad.tangent[26] = [1.0, 0.0, 0.0, nan];
    bad.normal[28] = [0.0, 0.0, 1e-40, 0.0];
    // Valid but degenerate: tangent parallel to the normal gets the fallback frame.
    bad.tangent[21] = [0.0, 0.0, 2.0, 1.0];
    // A material id the table does not have.
    bad.material[33] = 5;

    let a = renderer.shade(&gpu, &scene, &clean).unwrap();
    let b = renderer.shade(&gpu, &scene, &bad).unwrap();
    renderer.destroy(&gpu);

    for (i, what) in &poisoned {
        assert_eq!(
            &b.pixels[*i][..3],
            &[0.0; 3],
            "pixel {i} ({what}) must shade to 0"
        );
    }
    let fallback = b.pixels[21];
    assert!(
        fallback[..3].iter().all(|v| v.is_finite() && *v > 0.0),
        "fallback frame shades: {fallback:?}"
    );
    assert_eq!(
        &b.pixels[33][..3],
        &[1.0, 0.0, 1.0],
        "unknown material id shows the error colour"
    );
    for i in 0..a.pixels.len() {
        if poisoned.iter().any(|(p, _)| *p == i) || i == 21 || i == 33 {
            continue;
        }
        assert_eq!(a.pixels[i], b.pixels[i], "neighbour pixel {i} changed");
        assert!(a.pixels[i][..3].iter().all(|v| v.is_finite() && *v > 0.0));
    }
    assert!(
        b.pixels.iter().flatten().all(|v| v.is_finite()),
        "no NaN or Inf in the output"
    );
}

#[test]
fn default_scene_renders_every_brdf_visibly() {
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let mut scene = Scene::builtin("default", None).unwrap();
    scene.width = 256;
    scene.height = 128;
    let r = renderer.render(&gpu, &scene).unwrap();
    renderer.destroy(&gpu);
    // Each sphere's material id appears, and each is lit somewhere.
    for id in 0..8u32 {
        let lit = r
            .gbuffer
            .material
            .iter()
            .zip(&r.frame.pixels)
            .filter(|(m, p)| **m == id && p[0] + p[1] + p[2] > 0.01)
            .count();
        assert!(
            lit > 50,
            "sphere {id} ({}) has {lit} lit pixels",
            BrdfKind::ALL[id as usize].name()
        );
    }
    assert!(r.frame.pixels.iter().flatten().all(|v| v.is_finite()));
    assert!(
        r.frame.shading_ns > 0.0,
        "timestamps measured the shading pass"
    );
}

#[test]
fn frames_over_kept_images_match_a_fresh_renderer_bit_for_bit() {
    // The renderer keeps a frame's G-buffer and output for the next frame of its size,
    // so every plan must write every pixel of both: a bright lit frame first, then a
    // frame whose plan writes least (no lights, no environment: black surfaces), then a
    // supplied G-buffer, each against a renderer that has drawn nothing before.
    let gpu = Gpu::new();
    let sized = |name: &str| {
        let mut s = Scene::builtin(name, None).unwrap();
        (s.width, s.height) = (96, 64);
        s
    };
    let lit = sized("default");
    let mut dark = sized("sphere");
    dark.lights.clear();
    let kept = Renderer::new(&gpu).unwrap();
    let first = kept.render(&gpu, &lit).unwrap();
    let fresh = |f: &dyn Fn(&Renderer) -> Vec<[f32; 4]>| {
        let r = Renderer::new(&gpu).unwrap();
        let pixels = f(&r);
        r.destroy(&gpu);
        pixels
    };
    let dark_kept = kept.render(&gpu, &dark).unwrap();
    let dark_fresh = Renderer::new(&gpu).unwrap();
    let dark_alone = dark_fresh.render(&gpu, &dark).unwrap();
    dark_fresh.destroy(&gpu);
    assert_eq!(
        dark_kept.frame.pixels, dark_alone.frame.pixels,
        "unlit frame"
    );
    assert_eq!(dark_kept.gbuffer.material, dark_alone.gbuffer.material);
    assert_eq!(dark_kept.gbuffer.position, dark_alone.gbuffer.position);
    // A supplied G-buffer (the lit scene's) shaded by the dark scene's lights: none.
    let shaded = kept.shade(&gpu, &dark, &first.gbuffer).unwrap().pixels;
    let shaded_alone = fresh(&|r| r.shade(&gpu, &dark, &first.gbuffer).unwrap().pixels);
    assert_eq!(shaded, shaded_alone, "supplied G-buffer");
    let again = kept.render(&gpu, &lit).unwrap();
    assert_eq!(again.frame.pixels, first.frame.pixels, "lit frame again");
    assert!(gpu.validation_messages().is_empty());
    kept.destroy(&gpu);
}
