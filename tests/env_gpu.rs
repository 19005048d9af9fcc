//! Environment maps on the GPU: the mip chain built by `env_downsample.comp` against
//! its f64 reference, and the GLSL convention / sampling functions
//! (`env.glsl`, `env_sampling.glsl`, through the `env_sample_test.comp` pass) against
//! their Rust mirrors for the same inputs.

mod common;

use burnish::env::{self, EnvMap, EnvSampling, GpuEnvMap, MipLevel};
use burnish::shader::{self, Variant};
use burnish::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline};
use common::{Gpu, Rng};
use glam::{DVec2, DVec3};

fn assert_level_close(gpu: &[[f32; 4]], cpu: &MipLevel, what: &str) {
    let scale = cpu
        .texels
        .iter()
        .flatten()
        .fold(0.0f64, |m, &v| m.max(v.abs()));
    for (i, (g, c)) in gpu.iter().zip(&cpu.texels).enumerate() {
        for ch in 0..3 {
            let (g, c) = (f64::from(g[ch]), c[ch]);
            // 1e-5 relative, with a floor far below any texel that matters.
            let tol = 1e-5 * c.abs() + 1e-9 * scale;
            assert!(
                (g - c).abs() <= tol,
                "{what}: texel {i} ch {ch}: gpu {g} vs cpu {c} ({}x{})",
                cpu.width,
                cpu.height
            );
        }
    }
}

fn random_map(w: u32, h: u32, seed: u64) -> EnvMap {
    let mut rng = Rng::new(seed);
    let texels = (0..w * h)
        .map(|_| {
            let s = rng.log_range(1e-3, 1e3) as f32;
            [
                s,
                s * rng.range(0.2, 1.0) as f32,
                rng.range(0.0, 5.0) as f32,
            ]
        })
        .collect();
    EnvMap::from_texels(w, h, texels).unwrap().0
}

#[test]
fn mip_chain_matches_cpu_reference() {
    let gpu = Gpu::new();
    for (w, h) in [(64, 32), (37, 19), (5, 8), (1, 1)] {
        let map = random_map(w, h, u64::from(w * 100 + h));
        let started = std::time::Instant::now();
        let env = GpuEnvMap::upload(&gpu, &map).unwrap();
        eprintln!("{w}x{h}: upload + mip chain {:?}", started.elapsed());
        let chain = map.mip_chain_reference();
        assert_eq!(env.levels as usize, chain.len());
        assert_eq!(env.size, (w, h));
        for (k, level) in chain.iter().enumerate() {
            let texels = env.download_level(&gpu, k as u32).unwrap();
            assert_level_close(&texels, level, &format!("{w}x{h} level {k}"));
        }
        env.destroy(&gpu);
    }
}

#[test]
fn power_of_two_levels_are_footprint_averages_of_level_0() {
    // For power-of-two sizes footprints nest exactly: level k texel (i, j) is the
    // solid-angle-weighted mean of the 2^k × 2^k level-0 block under it.
    let gpu = Gpu::new();
    let (w, h) = (32u32, 16u32);
    let map = random_map(w, h, 99);
    let env = GpuEnvMap::upload(&gpu, &map).unwrap();
    for k in 1..env.levels {
        let (lw, lh) = burnish::vk::Image::mip_extent(w, h, k);
        let (bx, by) = (w / lw, h / lh);
        let texels: Vec<[f64; 3]> = (0..lw * lh)
            .map(|i| {
                let (i, j) = (i % lw, i / lw);
                let mut sum = [0.0; 3];
                let mut wsum = 0.0;
                for y in j * by..(j + 1) * by {
                    let omega = env::texel_solid_angle(y, w, h);
                    for x in i * bx..(i + 1) * bx {
                        let t = map.texel(x, y);
                        for c in 0..3 {
                            sum[c] += omega * f64::from(t[c]);
                        }
                        wsum += omega;
                    }
                }
                sum.map(|s| s / wsum)
            })
            .collect();
        let want = MipLevel {
            width: lw,
            height: lh,
            texels,
        };
        let got = env.download_level(&gpu, k).unwrap();
        assert_level_close(&got, &want, &format!("footprint level {k}"));
    }
    env.destroy(&gpu);
}

#[test]
fn constant_map_is_the_same_constant_at_every_level() {
    let gpu = Gpu::new();
    let value = [0.731f32, 1.9e4, 3.0e-3];
    for (w, h) in [(64, 32), (37, 19)] {
        let map = EnvMap::constant(value, w, h).unwrap();
        let env = GpuEnvMap::upload(&gpu, &map).unwrap();
        for k in 0..env.levels {
            for t in env.download_level(&gpu, k).unwrap() {
                assert_eq!([t[0], t[1], t[2]], value, "{w}x{h} level {k}");
            }
        }
        env.destroy(&gpu);
    }
}

/// Runs `env_sample_test.comp` on `queries` (two vec4 each) and returns three vec4 per query.
fn run_sample_test(gpu: &Gpu, sampling: &EnvSampling, queries: &[[f32; 4]]) -> Vec<[f32; 4]> {
    let pass = "pass/env_sample_test.comp";
    let spirv = shader::compile(pass, &Variant::default()).unwrap();
    let kinds = [BindingKind::StorageBuffer; 3];
    let pipeline = ComputePipeline::new(gpu, pass, &spirv, "main", &kinds, 0, &[]).unwrap();
    let table = sampling.upload(gpu).unwrap();
    let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
    let qbuf = Buffer::from_slice(gpu, queries, usage, "env test queries").unwrap();
    let n = queries.len() / 2;
    let rbuf = Buffer::from_slice(gpu, &vec![[0f32; 4]; 3 * n], usage, "env test results").unwrap();
    gpu.one_shot("env sample test", |cmd| {
        pipeline.dispatch(
            gpu,
            cmd,
            &[
                Binding::Buffer(&table),
                Binding::Buffer(&qbuf),
                Binding::Buffer(&rbuf),
            ],
            &[],
            [(n as u32).div_ceil(64), 1, 1],
        )?;
        gpu.transfer_to_host_barrier(cmd);
        Ok(())
    })
    .unwrap();
    let results = rbuf.read::<[f32; 4]>().unwrap();
    rbuf.destroy(gpu);
    qbuf.destroy(gpu);
    table.destroy(gpu);
    pipeline.destroy(gpu);
    results[..3 * n].to_vec()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-30)
}

fn check_gpu_against_cpu(map: &EnvMap, seed: u64) {
    let gpu = Gpu::new();
    let sampling = EnvSampling::build(map);
    let mut rng = Rng::new(seed);
    let n = 4096;
    let mut queries = Vec::with_capacity(2 * n);
    let mut inputs = Vec::with_capacity(n);
    for i in 0..n {
        let u = [rng.uniform() as f32, rng.uniform() as f32];
        let uv = [rng.uniform() as f32, rng.range(0.001, 0.999) as f32];
        // Directions: random, plus the axes and poles for the first few.
        let d = match i {
            0 => [0.0, 0.0, -1.0],
            1 => [1.0, 0.0, 0.0],
            2 => [0.0, 1.0, 0.0],
            3 => [0.0, -1.0, 0.0],
            _ => {
                let d = DVec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                )
                .normalize();
                [d.x as f32, d.y as f32, d.z as f32]
            }
        };
        let row = (i as u32) % map.height();
        queries.push([u[0], u[1], uv[0], uv[1]]);
        queries.push([d[0], d[1], d[2], row as f32]);
        inputs.push((u, uv, d, row));
    }
    let results = run_sample_test(&gpu, &sampling, &queries);
    let f = |x: f32| f64::from(x);
    let mut pdf_texel_mismatches = 0;
    for (i, &(u, uv, d, row)) in inputs.iter().enumerate() {
        let [r0, r1, r2] = [results[3 * i], results[3 * i + 1], results[3 * i + 2]];
        let cpu = sampling.sample(DVec2::new(f(u[0]), f(u[1])));
        let gdir = DVec3::new(f(r0[0]), f(r0[1]), f(r0[2]));
        assert!(
            (gdir - cpu.direction).length() < 1e-5,
            "query {i} u {u:?}: gpu {gdir} vs cpu {}",
            cpu.direction
        );
        assert!(
            rel(f(r0[3]), cpu.pdf) < 1e-5,
            "query {i}: pdf gpu {} vs cpu {}",
            r0[3],
            cpu.pdf
        );

        let dd = DVec3::new(f(d[0]), f(d[1]), f(d[2]));
        let cpu_uv = env::direction_to_uv(dd);
        let du = (f(r1[1]) - cpu_uv.x).abs();
        assert!(
            du.min(1.0 - du) < 1e-5 && (f(r1[2]) - cpu_uv.y).abs() < 1e-5,
            "query {i} d {d:?}: uv gpu ({}, {}) vs cpu {cpu_uv}",
            r1[1],
            r1[2]
        );
        // env_pdf agrees unless d lies within f32 rounding of a texel edge (then the two
        // may pick neighbouring texels, each correctly).
        let cpu_pdf = sampling.pdf(dd);
        if rel(f(r1[0]), cpu_pdf) > 1e-5 {
            pdf_texel_mismatches += 1;
        }
        let omega = env::texel_solid_angle(row, map.width(), map.height());
        assert!(
            rel(f(r1[3]), omega) < 1e-5,
            "row {row}: solid angle {} vs {omega}",
            r1[3]
        );
        let cpu_dir = env::uv_to_direction(DVec2::new(f(uv[0]), f(uv[1])));
        let gdir2 = DVec3::new(f(r2[0]), f(r2[1]), f(r2[2]));
        assert!(
            (gdir2 - cpu_dir).length() < 1e-5,
            "uv {uv:?}: {gdir2} vs {cpu_dir}"
        );
    }
    assert!(
        pdf_texel_mismatches <= n / 500,
        "{pdf_texel_mismatches} of {n} env_pdf values disagree"
    );
}

#[test]
fn gpu_sampling_matches_cpu_on_a_random_map() {
    check_gpu_against_cpu(&random_map(64, 32, 5), 1);
}

#[test]
fn gpu_sampling_matches_cpu_on_a_sun_map() {
    let map = EnvMap::sun(
        128,
        64,
        DVec3::new(0.2, 0.9, -0.3),
        0.02,
        [6.8e4; 3],
        [0.02, 0.03, 0.05],
    )
    .unwrap();
    check_gpu_against_cpu(&map, 2);
}

#[test]
fn gpu_sampling_matches_cpu_on_a_black_map() {
    let map = EnvMap::constant([0.0; 3], 16, 8).unwrap();
    assert!(EnvSampling::build(&map).is_uniform_fallback());
    check_gpu_against_cpu(&map, 3);
}

#[test]
fn sample_test_pass_compiles_with_glslang_too() {
    let dir = tempfile::tempdir().unwrap();
    burnish::shader::tools::glslang_compile("pass/env_sample_test.comp", dir.path()).unwrap();
}
