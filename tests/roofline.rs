//! The same-run roofline: the FMA microbenchmark really does the work it is credited
//! with, and the op-count model read from the naga IR behaves.

mod common;

use burnish::bench::roofline::{self, Roofline};
use burnish::brdf::BrdfKind;
use burnish::pass::environment::Strategy;
use burnish::shader::{self, Variant};
use common::Gpu;

#[test]
fn roofline_measures_finite_flops_and_the_chains_ran() {
    let gpu = Gpu::new();
    let r = roofline::measure(&gpu).unwrap();
    assert_eq!(r.runs.len(), roofline::RUNS);
    assert!(
        r.runs.iter().all(|g| g.is_finite() && *g > 0.0),
        "{:?}",
        r.runs
    );
    assert!(r.gflops.is_finite() && r.gflops > 0.0, "{}", r.gflops);
    let (lo, hi) = r
        .runs
        .iter()
        .fold((f64::MAX, 0.0f64), |(lo, hi), &g| (lo.min(g), hi.max(g)));
    assert!(lo <= r.gflops && r.gflops <= hi, "median outside the runs");
    assert_eq!(
        r.flops_per_dispatch,
        u64::from(r.invocations) * roofline::FLOPS_PER_INVOCATION
    );
    // Every invocation's output is the f32 chain computed on the CPU, step by step:
    // x_0 + 1024 c per chain, summed over the 8 chains (an invocation that skipped a
    // step, or a loop that lavapipe cut short, would differ by at least 1).
    assert_eq!(r.output.len(), r.invocations as usize);
    for (i, got) in r.output.iter().enumerate() {
        assert_eq!(*got, roofline::expected_output(i as u32), "invocation {i}");
    }
    // The closed form, independently of the CPU simulation: invocation 5 of lane 0
    // (c = 1) holds Σ_k (5 + 1024 k + 1024) = 8·5 + 1024·28 + 8·1024.
    assert_eq!(
        r.output[5][0],
        (8 * 5 + 1024 * 28 + 8 * 1024) as f32,
        "closed form of the chains"
    );
    eprintln!(
        "roofline on {}: {:.1} GFLOP/s, runs {:?}",
        gpu.device_name(),
        r.gflops,
        r.runs
    );
}

fn fake(gflops: f64) -> Roofline {
    Roofline {
        gflops,
        runs: vec![gflops],
        run_ms: vec![1.0],
        flops_per_dispatch: 1,
        invocations: 1,
        output: Vec::new(),
    }
}

#[test]
fn fraction_of_peak_is_attained_over_measured_rate() {
    // 1e6 pixels × 1000 FLOPs in 100 ms = 10 GFLOP/s, a quarter of 40.
    let f = roofline::fraction_of_peak(100.0, 1_000_000, 1000.0, &fake(40.0));
    assert!((f - 0.25).abs() < 1e-12, "{f}");
}

#[test]
fn op_count_model_is_positive_and_grows_with_samples() {
    for strategy in [Strategy::Grid, Strategy::Mc, Strategy::Fis, Strategy::Mis] {
        for brdf in [BrdfKind::GgxAniso, BrdfKind::Ward] {
            let f1 = roofline::flops_per_pixel(strategy, 1, brdf).unwrap();
            let f40 = roofline::flops_per_pixel(strategy, 40, brdf).unwrap();
            let f256 = roofline::flops_per_pixel(strategy, 256, brdf).unwrap();
            assert!(f1 > 0.0, "{strategy:?} {brdf:?}: {f1}");
            assert!(
                f1 < f40 && f40 < f256,
                "{strategy:?} {brdf:?}: {f1} {f40} {f256}"
            );
            // Linear in the sample count: fixed + N × per-sample.
            let per_sample = (f256 - f40) / 216.0;
            assert!(((f40 - f1) / 39.0 - per_sample).abs() < 1e-9 * f256);
            eprintln!(
                "{strategy:?} {brdf:?}: {:.0} FLOPs/pixel + {per_sample:.0} per sample",
                f1 - per_sample
            );
        }
    }
    // MIS takes a BRDF sample and an environment sample per N: it costs more per
    // sample than MC, which costs more than … nothing (prefiltered).
    let per = |s| {
        roofline::flops_per_pixel(s, 2, BrdfKind::GgxAniso).unwrap()
            - roofline::flops_per_pixel(s, 1, BrdfKind::GgxAniso).unwrap()
    };
    assert!(per(Strategy::Mis) > per(Strategy::Mc));
    assert!(
        per(Strategy::Fis) > per(Strategy::Mc),
        "FIS adds the lod computation"
    );
    assert_eq!(per(Strategy::Prefiltered), 0.0);
}

#[test]
fn op_counts_follow_the_specialization() {
    // The uber shader counts the largest BRDF arm of the switch on m.kind; a
    // specialized variant counts its own model only, so Lambert is cheaper than GGX
    // and no variant exceeds the uber shader.
    let pass = Strategy::Mc.shader();
    let uber = roofline::pass_ops(pass, &Variant::default()).unwrap();
    let ops = |k: BrdfKind| {
        roofline::pass_ops(
            pass,
            &Variant::default().with(shader::BRDF_CONSTANT_ID, k as u32),
        )
        .unwrap()
        .in_loops
        .flops()
    };
    assert!(ops(BrdfKind::Lambert) < ops(BrdfKind::GgxAniso));
    for k in BrdfKind::ALL {
        assert!(ops(k) <= uber.in_loops.flops() + 1e-9, "{k:?}");
    }
}

#[test]
fn fma_microbenchmark_counts_what_the_shader_says() {
    // The IR walk, applied to the roofline shader itself, finds CHAINS × UNROLL vec4
    // FMAs (8 FLOPs each) in the loop: the constants in roofline.rs match the GLSL.
    let ops = roofline::pass_ops(roofline::SHADER, &Variant::default()).unwrap();
    let per_iteration = (roofline::CHAINS * roofline::UNROLL * 8) as f64;
    assert_eq!(ops.in_loops.arith, per_iteration, "{ops:?}");
    assert_eq!(
        roofline::FLOPS_PER_INVOCATION as f64,
        per_iteration * roofline::ITERATIONS as f64
    );
}

#[test]
fn op_count_of_lambert_matches_a_hand_count() {
    // brdf_eval.comp specialized to Lambert evaluates f = diffuse.rgb * INV_PI (3
    // multiplies, shaders/brdf/lambert.glsl) and pdf = max(wi.z, 0) * INV_PI (a max
    // and a multiply, cosine_pdf in shaders/include/warp.glsl): 5 FLOPs, nothing else
    // in floating point. The uber shader counts its most expensive arm instead.
    let v = Variant::default().with(shader::BRDF_CONSTANT_ID, BrdfKind::Lambert as u32);
    let ops = roofline::pass_ops("pass/brdf_eval.comp", &v).unwrap();
    assert_eq!(ops.fixed.arith, 5.0, "{ops:?}");
    assert_eq!(ops.fixed.transcendental, 0.0, "{ops:?}");
    assert_eq!(ops.in_loops, Default::default());
    let uber = roofline::pass_ops("pass/brdf_eval.comp", &Variant::default()).unwrap();
    assert!(uber.fixed.flops() > 5.0 * ops.fixed.flops(), "{uber:?}");
}
