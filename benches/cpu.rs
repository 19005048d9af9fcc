//! Criterion benchmarks of the CPU-side hot code (issue #5): the f64 references the
//! tests integrate against, and the tables built on the host when a map is loaded.
//! Run with `cargo bench --bench cpu`; results are in docs/bench-cpu.md.
//!
//! Inputs are synthetic and deterministic (no GPU, no data files), except
//! `env/load_hdr`, which reads studio_small_05_1k.hdr from $BURNISH_DATA/env (default
//! ../shared/data/env) and is skipped when the file is absent.

use std::hint::black_box;
use std::path::PathBuf;

use burnish::brdf::{BrdfKind, Material};
use burnish::env::prefilter::{dfg, Irradiance, DFG_STRATA};
use burnish::env::sampling::EnvSampling;
use burnish::env::EnvMap;
use burnish::gbuffer::CpuGBuffer;
use burnish::pass::direct;
use burnish::scene::{default_lights, showcase_material, Scene};
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DVec2, DVec3};

/// A 1024×512 sky with a one-texel sun: the size of the 1k maps the project ships.
fn sun_map_1k() -> EnvMap {
    EnvMap::sun(
        1024,
        512,
        DVec3::new(0.3, 0.8, 0.5),
        0.01,
        [6.8e4; 3],
        [0.02, 0.03, 0.05],
    )
    .unwrap_or_else(|e| panic!("synthetic map: {e}"))
}

/// `n` stratified points of the unit square (a rotated lattice, deterministic).
fn points(n: u32) -> Vec<DVec2> {
    (0..n)
        .map(|i| {
            let u = (f64::from(i) + 0.5) / f64::from(n);
            DVec2::new(u, (f64::from(i) * 0.618_033_988_749_895).fract())
        })
        .collect()
}

fn env_tables(c: &mut Criterion) {
    let map = sun_map_1k();
    let mut g = c.benchmark_group("env");
    g.sample_size(20);
    g.bench_function("sampling_build_1024x512", |b| {
        b.iter(|| EnvSampling::build(black_box(&map)))
    });
    let sampling = EnvSampling::build(&map);
    let u = points(4096);
    g.bench_function("sampling_sample_4096", |b| {
        b.iter(|| {
            u.iter()
                .map(|&u| sampling.sample(black_box(u)).pdf)
                .sum::<f64>()
        })
    });
    g.bench_function("irradiance_sh_1024x512", |b| {
        b.iter(|| Irradiance::from_map(black_box(&map)))
    });
    g.bench_function("mip_chain_reference_1024x512", |b| {
        b.iter(|| black_box(&map).mip_chain_reference())
    });
    let data = std::env::var_os("BURNISH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    let hdr = data.join("env/studio_small_05_1k.hdr");
    if hdr.exists() {
        g.bench_function("load_hdr_studio_small_05_1k", |b| {
            b.iter(|| EnvMap::load(black_box(&hdr)).map(|(m, _)| m.width()))
        });
    } else {
        eprintln!("env/load_hdr skipped: {} not found", hdr.display());
    }
    g.finish();
}

fn dfg_entry(c: &mut Criterion) {
    // One texel of the 64×64 split-sum table, with the table's DFG_STRATA² samples;
    // the table (64² of these) is built once per process on first use.
    c.bench_function("prefilter/dfg_texel", |b| {
        b.iter(|| dfg(black_box(0.5), black_box(0.5), DFG_STRATA))
    });
}

fn brdf_reference(c: &mut Criterion) {
    // Directional albedo ∫ f cos dω by importance sampling, 4096 samples: the f64
    // integration the BRDF tests run per (material, wo).
    let u = points(4096);
    let wo = DVec3::new(0.6, 0.0, 0.8);
    let mut g = c.benchmark_group("brdf_albedo_4096");
    for kind in [BrdfKind::Lambert, BrdfKind::Ward, BrdfKind::GgxAniso] {
        let mut m = Material::new(kind);
        (m.params.alpha_x, m.params.alpha_y) = (0.05, 0.3);
        g.bench_function(kind.name(), |b| {
            b.iter(|| {
                u.iter()
                    .filter_map(|&u| m.sample(black_box(wo), u))
                    .map(|s| s.weight)
                    .sum::<DVec3>()
                    / 4096.0
            })
        });
    }
    g.finish();
    // f(wi, wo) alone, 4096 direction pairs, anisotropic GGX.
    let mut ggx = Material::new(BrdfKind::GgxAniso);
    (ggx.params.alpha_x, ggx.params.alpha_y) = (0.05, 0.3);
    let dirs: Vec<DVec3> = u
        .iter()
        .map(|p| {
            let (phi, z) = (std::f64::consts::TAU * p.x, p.y.max(1e-3));
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    c.bench_function("brdf_eval_4096/ggx_aniso", |b| {
        b.iter(|| {
            dirs.iter()
                .map(|&wi| ggx.eval(black_box(wi), wo))
                .sum::<DVec3>()
        })
    });
}

/// A 128×128 G-buffer of a plane z = 0 facing +z, eight BRDF columns (the default
/// scene's materials), seen from the default scene's camera.
fn plane_gbuffer(size: u32) -> CpuGBuffer {
    let mut g = CpuGBuffer::background(size, size);
    for y in 0..size {
        for x in 0..size {
            let i = (y * size + x) as usize;
            let (px, py) = (
                4.0 * x as f32 / size as f32 - 2.0,
                2.0 - 4.0 * y as f32 / size as f32,
            );
            g.position[i] = [px, py, 0.0, 1.0];
            g.normal[i] = [0.0, 0.0, 1.0, 0.0];
            g.tangent[i] = [1.0, 0.0, 0.0, 1.0];
            g.material[i] = x * 8 / size;
        }
    }
    g
}

fn direct_reference(c: &mut Criterion) {
    let mut scene =
        Scene::builtin("default", None).unwrap_or_else(|e| panic!("default scene: {e}"));
    scene.materials = BrdfKind::ALL
        .iter()
        .map(|&k| showcase_material(k))
        .collect();
    scene.lights = default_lights();
    (scene.width, scene.height) = (128, 128);
    let gbuffer = plane_gbuffer(128);
    let view = scene.view();
    let mut g = c.benchmark_group("direct");
    g.sample_size(20);
    g.bench_function("reference_128x128_3_lights", |b| {
        b.iter(|| direct::reference(&scene.materials, &scene.lights, &view, black_box(&gbuffer)))
    });
    g.finish();
}

criterion_group!(
    benches,
    env_tables,
    dfg_entry,
    brdf_reference,
    direct_reference
);
criterion_main!(benches);
