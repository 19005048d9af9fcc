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

#[path = "support/pooled_chi2.rs"]
mod pooled;

/// `ENV_SAMPLER` values (`shaders/include/env_sampling.glsl`).
const BISECT: u32 = 0;
const ALIAS: u32 = 1;
/// The bisection within the guide tables' bracket (`mis_guided`); `BISECT` searches
/// the whole CDFs.
const GUIDED: u32 = 2;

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

/// Runs `env_sample_test.comp` with `ENV_SAMPLER = sampler` on `queries` (two vec4
/// each) and returns four vec4 per query.
fn run_sample_test(
    gpu: &Gpu,
    sampling: &EnvSampling,
    queries: &[[f32; 4]],
    sampler: u32,
) -> Vec<[f32; 4]> {
    let pass = "pass/env_sample_test.comp";
    let variant = match sampler {
        BISECT => Variant::default(),
        s => Variant::default().with(shader::ENV_SAMPLER_CONSTANT_ID, s),
    };
    let spirv = shader::compile(pass, &variant).unwrap();
    let kinds = [BindingKind::StorageBuffer; 3];
    let pipeline = ComputePipeline::new(gpu, pass, &spirv, "main", &kinds, 0, &[]).unwrap();
    let table = sampling.upload(gpu).unwrap();
    let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
    let qbuf = Buffer::from_slice(gpu, queries, usage, "env test queries").unwrap();
    let n = queries.len() / 2;
    let rbuf = Buffer::from_slice(gpu, &vec![[0f32; 4]; 4 * n], usage, "env test results").unwrap();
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
    results[..4 * n].to_vec()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-30)
}

fn check_sampler_against_cpu(map: &EnvMap, seed: u64, sampler: u32) {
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
    let results = run_sample_test(&gpu, &sampling, &queries, sampler);
    let f = |x: f32| f64::from(x);
    let mut pdf_texel_mismatches = 0;
    let mut threshold_flips = 0;
    let mut density_on_edge = 0;
    for (i, &(u, uv, d, row)) in inputs.iter().enumerate() {
        let [r0, r1, r2, r3] = [
            results[4 * i],
            results[4 * i + 1],
            results[4 * i + 2],
            results[4 * i + 3],
        ];
        let ud = DVec2::new(f(u[0]), f(u[1]));
        let cpu = match sampler {
            BISECT | GUIDED => sampling.sample(ud),
            _ => sampling.sample_alias(ud),
        };
        let gdir = DVec3::new(f(r0[0]), f(r0[1]), f(r0[2]));
        // The alias sampler compares a fraction with a threshold, which f32 and f64
        // may round to different sides (then the texel differs, each correctly).
        if sampler == ALIAS && (gdir - cpu.direction).length() >= 1e-5 {
            threshold_flips += 1;
        } else {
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
        }
        // Whatever the texel, the pdf returned is the CDFs' density there (but for a
        // direction within rounding of a texel edge), and the uv returned is the
        // direction's.
        let density = match sampler {
            BISECT | GUIDED => sampling.pdf(gdir),
            _ => sampling.pdf_alias(gdir),
        };
        if rel(f(r0[3]), density) >= 1e-5 {
            density_on_edge += 1;
        }
        let guv = env::direction_to_uv(gdir);
        let dx = (f(r3[0]) - guv.x).abs();
        assert!(
            dx.min(1.0 - dx) < 1e-5 && (f(r3[1]) - guv.y).abs() < 1e-5,
            "query {i}: sample uv ({}, {}) vs its direction's {guv}",
            r3[0],
            r3[1]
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
        let cpu_pdf = match sampler {
            BISECT | GUIDED => sampling.pdf(dd),
            _ => sampling.pdf_alias(dd),
        };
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
    eprintln!(
        "sampler {sampler}: {threshold_flips} of {n} alias threshold flips, {density_on_edge} on texel edges"
    );
    assert!(
        density_on_edge <= n / 500,
        "{density_on_edge} of {n} sample pdfs are not the density at their direction"
    );
    assert!(
        threshold_flips <= n / 500,
        "{threshold_flips} of {n} samples in another texel than the CPU's"
    );
}

fn check_gpu_against_cpu(map: &EnvMap, seed: u64) {
    check_sampler_against_cpu(map, seed, BISECT);
    check_sampler_against_cpu(map, seed, GUIDED);
    check_sampler_against_cpu(map, seed, ALIAS);
}

#[test]
fn gpu_sampling_matches_cpu_on_a_random_map() {
    check_gpu_against_cpu(&random_map(64, 32, 5), 1);
}

/// The gradient map of `src/env/sampling.rs`'s tests with black texels (a checker in
/// rows 2–5, all of row 9) and one bright texel, so zero-probability texels and a
/// heavy alias entry are both exercised.
fn holes_map(brighter_row: Option<u32>) -> EnvMap {
    let (w, h) = (32u32, 16u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let hole = y == 9 || ((2..6).contains(&y) && (x + y) % 3 == 0);
            let mut v = 0.1 + (x as f32 * 0.37).sin().abs() * (1.0 + y as f32);
            if (x, y) == (20, 12) {
                v *= 300.0;
            }
            if brighter_row == Some(y) {
                v *= 1.25;
            }
            if hole {
                [0.0; 3]
            } else {
                [v, 0.5 * v, 2.0 * v]
            }
        })
        .collect();
    EnvMap::from_texels(w, h, texels).unwrap().0
}

/// Texel counts of `n` GPU samples (`ENV_SAMPLER = sampler`) from `sampling` against
/// the texel probabilities of `want`, by the pooled χ² of the BRDF samplers; also
/// checks every sample's pdf against `sampling`'s density of its texel.
fn gpu_texel_chi2(
    gpu: &Gpu,
    sampling: &EnvSampling,
    want: &EnvSampling,
    map: &EnvMap,
    sampler: u32,
    n: usize,
) -> (f64, usize, f64, usize) {
    let mut rng = Rng::new(17);
    let queries: Vec<[f32; 4]> = (0..n)
        .flat_map(|_| {
            [
                [rng.uniform() as f32, rng.uniform() as f32, 0.5, 0.5],
                [0.0, 1.0, 0.0, 0.0],
            ]
        })
        .collect();
    let results = run_sample_test(gpu, sampling, &queries, sampler);
    let (w, h) = (map.width(), map.height());
    let probability = |s: &EnvSampling, x: u32, y: u32| match sampler {
        BISECT | GUIDED => s.texel_probability(x, y),
        _ => s.alias_texel_probability(x, y),
    };
    let density = |x: u32, y: u32| probability(sampling, x, y) / env::texel_solid_angle(y, w, h);
    let mut counts = vec![0usize; (w * h) as usize];
    let mut on_edge = 0;
    for i in 0..n {
        let r = results[4 * i];
        let d = DVec3::new(f64::from(r[0]), f64::from(r[1]), f64::from(r[2]));
        let pdf = f64::from(r[3]);
        let (mut x, mut y) = map.texel_of(d);
        if rel(pdf, density(x, y)) >= 1e-5 {
            // A direction within f32 rounding of a texel edge: the neighbour whose
            // density is the sample's pdf is the texel it was drawn in.
            let near = (-1i64..=1)
                .flat_map(|dy| (-1i64..=1).map(move |dx| (dx, dy)))
                .map(|(dx, dy)| {
                    let nx = (i64::from(x) + dx).rem_euclid(i64::from(w)) as u32;
                    let ny = (i64::from(y) + dy).clamp(0, i64::from(h) - 1) as u32;
                    (nx, ny)
                })
                .find(|&(nx, ny)| rel(pdf, density(nx, ny)) < 1e-5);
            let Some((nx, ny)) = near else {
                panic!("sample {i}: pdf {pdf} is no density near texel ({x}, {y})");
            };
            (x, y) = (nx, ny);
            on_edge += 1;
        }
        counts[(y * w + x) as usize] += 1;
    }
    assert!(
        on_edge * 1000 <= n,
        "{on_edge} of {n} samples on texel edges"
    );
    let expected: Vec<f64> = (0..w * h)
        .map(|i| probability(want, i % w, i / w) * n as f64)
        .collect();
    pooled::pooled_chi2(&expected, &counts)
}

/// The GPU's alias sampler draws the CDFs' distribution (χ² of texel counts against
/// the texel probabilities, as the CPU sampler is tested in `src/env/sampling.rs`),
/// and the same χ² rejects the alias tables of a map whose row 7 is 25% brighter.
#[test]
fn gpu_alias_sampler_passes_chi2() {
    const LEVEL: f64 = 1e-4;
    let gpu = Gpu::new();
    let map = holes_map(None);
    let sampling = EnvSampling::build_bilinear(&map);
    let n = 400_000;
    for sampler in [ALIAS, BISECT, GUIDED] {
        let (chi2, dof, p, impossible) =
            gpu_texel_chi2(&gpu, &sampling, &sampling, &map, sampler, n);
        eprintln!(
            "sampler {sampler}: χ² {chi2:.1} over {dof} dof, p = {p:.3}, {impossible} impossible"
        );
        assert!(
            p >= LEVEL && impossible == 0,
            "sampler {sampler}: χ² {chi2:.1} over {dof} dof, p = {p:.2e}, {impossible} in zero-probability texels"
        );
    }
    let wrong = EnvSampling::build_bilinear(&holes_map(Some(7)));
    let (chi2, dof, p, _) = gpu_texel_chi2(&gpu, &wrong, &sampling, &map, ALIAS, n);
    eprintln!("row 7 × 1.25: χ² {chi2:.1} over {dof} dof, p = {p:.2e}");
    assert!(
        p < LEVEL,
        "not detected: χ² {chi2:.1} over {dof} dof, p = {p:.2e}"
    );
}

/// The alias tables' probabilities, summed from their thresholds and aliases in f64,
/// are the values their entries store (the pdf the sampler returns) and within
/// `ALIAS_TOLERANCE` of the CDFs' texel probabilities.
#[test]
fn alias_tables_give_the_cdf_probabilities() {
    for map in [holes_map(None), random_map(64, 32, 9), common::sun_map()] {
        let s = EnvSampling::build_bilinear(&map);
        let a = s.alias_floats();
        let (w, h) = (map.width() as usize, map.height() as usize);
        let effective = |base: usize, n: usize| {
            let mut p = vec![0.0f64; n];
            for i in 0..n {
                let e = &a[base + 4 * i..][..4];
                let q = f64::from(e[0]);
                let k = e[1].to_bits() as usize;
                assert!(
                    (0.0..=1.0).contains(&q) && k < n,
                    "entry {i}: q {q}, alias {k}"
                );
                p[i] += q / n as f64;
                p[k] += (1.0 - q) / n as f64;
            }
            p
        };
        let rows = effective(0, h);
        let mut worst = 0.0f64;
        for y in 0..h {
            let cols = effective(4 * (h + y * w), w);
            let omega = env::texel_solid_angle(y as u32, w as u32, h as u32);
            let e = &a[4 * y..][..4];
            assert!(rel(f64::from(e[2]) * omega, rows[y]) < 1e-6 || rows[y] < 1e-12);
            for x in 0..w {
                let (xu, yu) = (x as u32, y as u32);
                let want = s.texel_probability(xu, yu);
                let got = rows[y] * cols[x];
                let stored = s.alias_texel_probability(xu, yu);
                assert!(
                    (stored - got).abs() <= 1e-6 * got + 1e-12 / (w * h) as f64,
                    "texel ({x}, {y}): stored {stored} vs drawn {got}"
                );
                let k = &a[4 * (h + y * w + x)..][..4];
                let alias = k[1].to_bits() as usize;
                assert_eq!(
                    k[3],
                    a[4 * (h + y * w + alias) + 2],
                    "texel ({x}, {y}): alias value"
                );
                // Relative to the texel, with a floor far below any texel that matters.
                let err = (got - want).abs() / (want + 1e-9 / (w * h) as f64);
                worst = worst.max(err);
            }
        }
        eprintln!("{}x{}: worst relative probability error {worst:e}", w, h);
        let bound = 2.0 * burnish::env::sampling::ALIAS_TOLERANCE;
        assert!(
            worst < bound,
            "alias probabilities off by {worst:e} (bound {bound:e})"
        );
    }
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

/// The alias tables of a real 1k map (the studio map: `mis`'s case in the roofline
/// suite): their probabilities, and the GPU's samples against the CPU mirror.
#[test]
fn alias_tables_of_a_1k_map() {
    let Some(path) = common::data_file("studio_small_05_1k.hdr") else {
        return;
    };
    let map = EnvMap::load(&path).unwrap().0;
    let s = EnvSampling::build_bilinear(&map);
    let (w, h) = (map.width(), map.height());
    let mut worst = 0.0f64;
    let mut total = 0.0;
    for y in 0..h {
        for x in 0..w {
            let want = s.texel_probability(x, y);
            let got = s.alias_texel_probability(x, y);
            total += got;
            worst = worst.max((got - want).abs() / (want + 1e-9 / f64::from(w * h)));
        }
    }
    eprintln!("1k map: worst relative probability error {worst:e}, total {total}");
    assert!(
        (total - 1.0).abs() < 1e-5,
        "alias probabilities sum to {total}"
    );
    assert!(
        worst < 2.0 * burnish::env::sampling::ALIAS_TOLERANCE,
        "{worst:e}"
    );
    check_sampler_against_cpu(&map, 4, ALIAS);
    // The guide tables on a real map: the CPU mirror, and the full bisection bit for bit.
    check_sampler_against_cpu(&map, 4, BISECT);
    check_guided_is_full(&Gpu::new(), &s);
}

/// u for the guide tables' edge cases: random points, and for the marginal and some
/// rows every cell boundary k/m and every CDF entry, each with the f32 on either side.
fn guide_edge_queries(sampling: &EnvSampling, seed: u64) -> Vec<[f32; 4]> {
    let (w, h) = (sampling.width(), sampling.height());
    let t = sampling.table();
    let marginal = &t[..=h as usize];
    let row = |y: u32| &t[(h + 1 + y * (w + 1)) as usize..][..=w as usize];
    let around = |x: f32| [x.next_down(), x, x.next_up()];
    let edges = |cdf: &[f32], n: u32| -> Vec<f32> {
        let m = env::sampling::guide_cells(n);
        let cells = (0..=m).map(move |k| k as f32 / m as f32);
        cdf.iter().copied().chain(cells).flat_map(around).collect()
    };
    let ys = edges(marginal, h);
    let mut xs = Vec::new();
    for y in [0, h / 3, h / 2, h - 1] {
        xs.extend(edges(row(y), w));
    }
    let mut rng = Rng::new(seed);
    let mut queries = Vec::new();
    let mut push = |u: [f32; 2]| {
        queries.push([u[0], u[1], 0.5, 0.5]);
        queries.push([0.0, 1.0, 0.0, 0.0]);
    };
    for (i, &y) in ys.iter().enumerate() {
        push([rng.uniform() as f32, y]);
        push([xs[i % xs.len()], y]);
    }
    for &x in &xs {
        push([x, rng.uniform() as f32]);
    }
    for _ in 0..4096 {
        push([rng.uniform() as f32, rng.uniform() as f32]);
    }
    queries
}

/// The GPU's guided search (`ENV_SAMPLER = 2`, `mis_guided`) returns exactly what its
/// full bisection (`ENV_SAMPLER = 0`, the default) does: direction, pdf and uv, bit for
/// bit, for every query of `guide_edge_queries`.
fn check_guided_is_full(gpu: &Gpu, sampling: &EnvSampling) {
    let queries = guide_edge_queries(sampling, 31);
    let guided = run_sample_test(gpu, sampling, &queries, GUIDED);
    let full = run_sample_test(gpu, sampling, &queries, BISECT);
    for i in 0..queries.len() / 2 {
        let q = queries[2 * i];
        for k in [0, 3] {
            let (g, f) = (guided[4 * i + k], full[4 * i + k]);
            assert_eq!(
                g.map(f32::to_bits),
                f.map(f32::to_bits),
                "{}x{} u ({}, {}): guided {g:?} vs full {f:?}",
                sampling.width(),
                sampling.height(),
                q[0],
                q[1]
            );
        }
    }
}

#[test]
fn gpu_guided_search_is_the_full_bisection_bit_for_bit() {
    let gpu = Gpu::new();
    let peaky = {
        let (w, h) = (64u32, 32u32);
        let texels = (0..w * h)
            .map(|i| if i == 17 * w + 40 { [1e6; 3] } else { [1.0; 3] })
            .collect();
        EnvMap::from_texels(w, h, texels).unwrap().0
    };
    let sun = common::sun_map();
    let black = EnvMap::constant([0.0; 3], 16, 8).unwrap();
    for map in [holes_map(None), random_map(37, 19, 8), peaky, sun, black] {
        for sampling in [EnvSampling::build(&map), EnvSampling::build_bilinear(&map)] {
            check_guided_is_full(&gpu, &sampling);
        }
    }
}
