//! The GLSL samplers on the GPU (lavapipe in CI): sequences bit for bit equal to the CPU's,
//! samples equal to the f64 reference's for the same sequence index and seed, the eval
//! pass's pdf column against the reference, and the χ² goodness of fit of GPU samples.

#[path = "support/chi2.rs"]
mod chi2;
mod common;

use burnish::brdf::Material;
use burnish::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use burnish::pass::brdf_sample::{BrdfSamplePass, SampleQuery, UniformSource};
use burnish::sampling::{Sequence, SequenceKind};
use common::Gpu;
use glam::{DVec2, DVec3};

fn f32x3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn f64x3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// Samples the GPU's sequence `seq` at `(index, seed)` pairs and the same points given
/// explicitly from the CPU, and asserts identical bits (direction and pdf); `what`
/// names query k in a failure.
fn assert_sequence_is_explicit(
    gpu: &Gpu,
    pass: &BrdfSamplePass,
    seq: Sequence,
    points: &[(u32, u32)],
    what: &dyn Fn(usize) -> String,
) {
    let m = [Material::new(burnish::brdf::BrdfKind::GgxAniso)];
    let queries: Vec<SampleQuery> = points
        .iter()
        .map(|&(i, seed)| SampleQuery {
            wo: [0.3, 0.4, 0.8660254],
            material: 0,
            index: i,
            seed,
            u: seq.point(i, seed),
        })
        .collect();
    let a = pass
        .sample(gpu, &queries, &m, UniformSource::Sequence(seq))
        .unwrap();
    let b = pass
        .sample(gpu, &queries, &m, UniformSource::Explicit)
        .unwrap();
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            x.wi.map(f32::to_bits) == y.wi.map(f32::to_bits) && x.pdf.to_bits() == y.pdf.to_bits(),
            "{}: {x:?} vs {y:?}",
            what(k)
        );
    }
}

/// The GPU's sequence points are bit for bit the CPU's: sampling with the sequence and
/// with the CPU-computed points given explicitly yields identical bits.
#[test]
fn gpu_sequences_bit_exact() {
    let gpu = Gpu::new();
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    for kind in SequenceKind::ALL {
        for rotate in [false, true] {
            let seq = Sequence {
                kind,
                count: 4099,
                rotate,
            };
            let points: Vec<(u32, u32)> = (0..4099u32).map(|i| (i, i / 7)).collect();
            assert_sequence_is_explicit(&gpu, &pass, seq, &points, &|i| {
                format!("{kind:?} rotate={rotate} point {i}")
            });
        }
    }
    pass.destroy(&gpu);
}

/// The GPU's i/N quotient (`frac24` in sequence.glsl: the loop-free f32-estimate path for
/// i < N ≤ 65,535, the long division otherwise) is bit for bit the CPU's at the counts
/// and indices where it is most fragile: small N, N at and past 65,535, i = N − 1
/// (the largest i·r), and i ≥ N.
#[test]
fn gpu_frac24_edge_counts_bit_exact() {
    let gpu = Gpu::new();
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    for count in [
        1u32, 2, 3, 5, 6, 7, 40, 1000, 4097, 65_521, 65_535, 65_536, 100_003,
    ] {
        let seq = Sequence {
            kind: SequenceKind::Hammersley,
            count,
            rotate: false,
        };
        let mut idx: Vec<u32> = (0..64u32.min(count)).collect();
        idx.extend((0..64u32).map(|k| count - 1 - (k * 977) % count));
        idx.extend([count, count + 1, 3 * count + 2, u32::MAX - 1]);
        let points: Vec<(u32, u32)> = idx.iter().map(|&i| (i, 0)).collect();
        assert_sequence_is_explicit(&gpu, &pass, seq, &points, &|k| {
            format!("N = {count}, i = {}", idx[k])
        });
    }
    pass.destroy(&gpu);
}

/// GPU samples equal CPU samples for the same sequence index and seed: direction within
/// 1e-5 (plus the reference's own sensitivity to a 3e-7 change of u.x, which is what
/// the f32-vs-f64 lobe probability amounts to), pdf and weight within 1e-3 relative
/// (1e-5 absolute below 1e-4) evaluated at the GPU's direction, same success except at
/// the horizon or where ill-conditioned (bounded), and no successful GPU sample at or
/// below the horizon.
#[test]
fn gpu_samples_match_cpu() {
    let gpu = Gpu::new();
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    let cases = chi2::cases();
    let materials: Vec<Material> = cases.iter().map(|c| c.material).collect();
    let per_case = 4000u32;
    let seq = Sequence {
        kind: SequenceKind::Hammersley,
        count: per_case,
        rotate: true,
    };
    let mut queries = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        for i in 0..per_case {
            queries.push(SampleQuery {
                wo: f32x3(c.wo),
                material: k as u32,
                index: i,
                seed: k as u32 * 31 + 5,
                u: [0.0; 2],
            });
        }
    }
    let got = pass
        .sample(&gpu, &queries, &materials, UniformSource::Sequence(seq))
        .unwrap();
    pass.destroy(&gpu);
    let mut failures = Vec::new();
    let (mut compared, mut worst_dir, mut widened) = (0usize, 0.0f64, 0usize);
    let mut one_sided = 0usize;
    for (q, g) in queries.iter().zip(&got) {
        let c = &cases[q.material as usize];
        let m = &c.material;
        let u = seq.point(q.index, q.seed);
        let u = DVec2::new(u[0] as f64, u[1] as f64);
        let wo = f64x3(q.wo);
        let cpu = m.sample(wo, u);
        // Conditioning: the reference's direction moved by perturbing u.x by ±EPS_U
        // (what a few-ulp f32 difference in the lobe probability p_s does to the
        // remapped number). Where the map is steep (lobe thresholds, inverse-CDF tails,
        // the GGX disk rim at α = 0.01) this widens the direction tolerance.
        let moved = |du: f64| match (m.sample(wo, DVec2::new(u.x + du, u.y)), cpu) {
            (Some(a), Some(b)) => (a.wi - b.wi).length(),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        };
        let sens = moved(EPS_U).max(moved(-EPS_U));
        if sens > 1e-5 {
            widened += 1;
        }
        if g.ok && (g.wi[2].is_nan() || g.wi[2] <= 0.0) {
            failures.push(format!(
                "{} i={}: GPU sample at or below the horizon {g:?}",
                c.label, q.index
            ));
            continue;
        }
        if cpu.is_some() != g.ok {
            one_sided += 1;
        }
        let ok = match (cpu, g.ok) {
            (None, false) => g.pdf == 0.0 && g.weight == [0.0; 3],
            (Some(s), true) => {
                compared += 1;
                let d = (f64x3(g.wi) - s.wi).length();
                worst_dir = worst_dir.max(d);
                // pdf and weight of the reference at the GPU's own direction: the
                // direction's f32 error (≤ 1e-5 here) is checked above; near the horizon
                // it is a large relative error in cos θi, which the weight carries.
                let wi = f64x3(g.wi);
                let pdf = m.pdf(wo, wi);
                let s = burnish::brdf::Sample {
                    wi,
                    pdf,
                    weight: m.eval(wi, wo) * wi.z / pdf,
                };
                let rel = |a: f64, b: f64| {
                    if b.abs() >= 1e-4 {
                        (a - b).abs() <= 1e-3 * b.abs()
                    } else {
                        (a - b).abs() <= 1e-5
                    }
                };
                d <= 1e-5 + sens
                    && rel(g.pdf as f64, s.pdf)
                    && (0..3).all(|i| rel(g.weight[i] as f64, s.weight[i]))
            }
            // A sample right at the horizon (or an ill-conditioned one) may succeed on
            // one side only (the GPU's z > 0 is checked above).
            (Some(s), false) => s.wi.z < 1e-5 || sens.is_infinite(),
            (None, true) => g.wi[2] < 1e-5 || sens.is_infinite(),
        };
        if !ok && failures.len() < 10 {
            failures.push(format!(
                "{} i={} u={u}: gpu {g:?} vs cpu {cpu:?}",
                c.label, q.index
            ));
        }
    }
    let total = queries.len();
    println!(
        "{compared} of {total} samples compared, worst direction difference {worst_dir:.2e}, \
         {widened} ({:.3} %) with the tolerance widened by their conditioning, \
         {one_sided} successful on one side only",
        100.0 * widened as f64 / total as f64
    );
    // docs/brdf.md: the widened tolerance is the exception (lobe thresholds, steep
    // tails), not the rule; bounded at the measured share with a margin.
    assert!(
        widened as f64 <= WIDENED_MAX * total as f64,
        "{widened} of {total} samples needed the widened tolerance (bound {WIDENED_MAX})"
    );
    assert!(
        one_sided as f64 <= ONE_SIDED_MAX * total as f64,
        "{one_sided} of {total} samples succeeded on one side only (bound {ONE_SIDED_MAX})"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Largest share of samples whose direction tolerance is widened by their conditioning
/// (measured on lavapipe: 1 784 of 580 000, 0.31 %).
const WIDENED_MAX: f64 = 0.005;
/// Largest share of samples that succeed on the GPU or in the reference only (at the
/// horizon or ill-conditioned; measured on lavapipe: none of 580 000).
const ONE_SIDED_MAX: f64 = 1e-4;

/// Perturbation of u.x for the conditioning estimate: ~3 f32 ulps of p_s ≈ 0.7.
const EPS_U: f64 = 3e-7;

/// The eval pass's pdf column (`--with-pdf`) matches the reference pdf.
#[test]
fn gpu_eval_pdf_matches_cpu() {
    let gpu = Gpu::new();
    let pass = BrdfEvalPass::new(&gpu).unwrap();
    let cases = chi2::cases();
    let materials: Vec<Material> = cases.iter().map(|c| c.material).collect();
    let mut rng = chi2::Uniform(5);
    let mut queries = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        for _ in 0..500 {
            // Half the pairs from the sampler itself, so sharp lobes are probed at their peak.
            let wi = match c.material.sample(c.wo, rng.next2()) {
                Some(s) if rng.next() < 0.5 => s.wi,
                _ => burnish::brdf::warp::cosine_hemisphere(rng.next2()),
            };
            queries.push(EvalQuery {
                wi: f32x3(wi),
                wo: f32x3(c.wo),
                material: k as u32,
            });
        }
    }
    let got = pass.eval_with_pdf(&gpu, &queries, &materials).unwrap();
    pass.destroy(&gpu);
    let mut failures = Vec::new();
    for (q, g) in queries.iter().zip(&got) {
        let m = &materials[q.material as usize];
        let want = m.pdf(f64x3(q.wo), f64x3(q.wi));
        let ok = if want >= 1e-4 {
            ((g[3] as f64 - want) / want).abs() <= 1e-3
        } else {
            (g[3] as f64 - want).abs() <= 1e-5
        };
        if !ok && failures.len() < 10 {
            failures.push(format!("{:?} {:?}: gpu pdf {} vs {want}", m.kind, q, g[3]));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// χ² of 10⁶ GPU samples per case (hashed random sequence), same harness, level and
/// checks as the CPU test (a successful GPU sample at or below the horizon fails it).
#[test]
fn chi2_every_brdf_gpu() {
    let gpu = Gpu::new();
    let pass = BrdfSamplePass::new(&gpu).unwrap();
    let cases = chi2::cases();
    let level = chi2::sidak(cases.len());
    let seq = Sequence {
        kind: SequenceKind::Random,
        count: 1,
        rotate: false,
    };
    let t0 = std::time::Instant::now();
    let mut samples = Vec::new();
    let mut gpu_time = 0.0;
    for (k, c) in cases.iter().enumerate() {
        let t = std::time::Instant::now();
        let queries: Vec<SampleQuery> = (0..chi2::SAMPLES as u32)
            .map(|i| SampleQuery {
                wo: f32x3(c.wo),
                material: 0,
                index: i,
                seed: 0x1000 + k as u32,
                u: [0.0; 2],
            })
            .collect();
        let got = pass
            .sample(&gpu, &queries, &[c.material], UniformSource::Sequence(seq))
            .unwrap();
        gpu_time += t.elapsed().as_secs_f64();
        samples.push(
            got.into_iter()
                .map(|s| s.ok.then(|| f64x3(s.wi)))
                .collect::<Vec<_>>(),
        );
    }
    pass.destroy(&gpu);
    let jobs: Vec<usize> = (0..cases.len()).collect();
    let outcomes = chi2::parallel_map(&jobs, |&k| {
        let c = &cases[k];
        let pilot = chi2::cpu_samples(&c.material, c.wo, 20_000, 0xC0FFEE);
        chi2::chi2(&c.material, c.wo, &c.label, &pilot, &samples[k])
    });
    let mut failures = Vec::new();
    let mut min_p = 1.0f64;
    for (c, o) in cases.iter().zip(&outcomes) {
        min_p = min_p.min(o.p_value);
        // The CPU test's checks: p, nothing below the horizon or where the pdf is 0,
        // and the GPU's failure rate equal to the pdf's lost mass.
        failures.extend(chi2::verdict(
            o,
            chi2::lossless(c.material.kind),
            level,
            chi2::SAMPLES,
        ));
    }
    println!(
        "GPU: {} cases, min p = {min_p:.3e}, Šidák level {level:.3e}, sampling {gpu_time:.1} s, total {:.1} s",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
