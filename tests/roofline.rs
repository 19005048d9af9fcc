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

#[test]
fn lookup_ceilings_are_measured_and_their_loops_count_what_the_shaders_say() {
    let gpu = Gpu::new();
    let r = roofline::measure(&gpu).unwrap();
    // Each benchmark checks its own output (a skipped read or call fails measure).
    let l = roofline::measure_lookups(&gpu, &r).unwrap();
    for (x, what, per_iteration) in [
        (
            &l.texture,
            "texture",
            l.texture.per_iteration.texture_samples,
        ),
        (
            &l.texture_lod0,
            "texture_lod0",
            l.texture_lod0.per_iteration.texture_samples,
        ),
        (&l.memory, "memory", l.memory.per_iteration.loads),
        (
            &l.memory_random,
            "memory_random",
            l.memory_random.per_iteration.loads,
        ),
        (
            &l.transcendental,
            "transcendental",
            l.transcendental.per_iteration.transcendental,
        ),
        (&l.integer, "integer", l.integer.per_iteration.int_ops),
        (
            &l.image_load,
            "image_load",
            l.image_load.per_iteration.image_loads,
        ),
        (
            &l.image_store,
            "image_store",
            l.image_store.per_iteration.image_stores,
        ),
    ] {
        assert_eq!(x.run_ms.len(), roofline::RUNS, "{what}");
        assert!(x.g_per_s.is_finite() && x.g_per_s > 0.0, "{what}: {x:?}");
        // The rate is at least what the raw median time gives (the loop's own
        // arithmetic comes off the time, never onto it).
        let median = burnish::bench::metrics::Stats::of(&x.run_ms).median;
        let raw = f64::from(roofline::LOOKUP_INVOCATIONS)
            * roofline::LOOKUP_ITERATIONS as f64
            * per_iteration
            / (median * 1e-3)
            * 1e-9;
        assert!(
            x.g_per_s >= raw * (1.0 - 1e-9),
            "{what}: {} < {raw}",
            x.g_per_s
        );
        eprintln!("{what}: {:.4} G/s (raw {raw:.4})", x.g_per_s);
    }
    // What one iteration of each loop does, by hand from the GLSL: one textureLod;
    // one table read; atan2, sqrt, inversesqrt, exp2, log2, sin, cos, acos.
    assert_eq!(l.texture.per_iteration.texture_samples, 1.0);
    assert_eq!(l.texture.per_iteration.loads, 0.0);
    assert_eq!(l.memory.per_iteration.loads, 1.0);
    assert_eq!(l.memory.per_iteration.texture_samples, 0.0);
    assert_eq!(l.memory_random.per_iteration.loads, 1.0);
    // The benchmarks' loops are not nested: their reads are not counted as chained
    // (the dependent one is measured as such, whatever the counter calls it).
    assert_eq!(l.memory_random.per_iteration.chained_loads, 0.0);
    assert_eq!(l.transcendental.per_iteration.transcendental, 8.0);
    // Two PCG steps on uvec4s (per component: multiply, add, two shifts, an add, a
    // xor, a multiply, a shift and a xor: 9, so 36 per step), `y ^ k` (4), the loop's
    // compare and increment (2); no float arithmetic.
    assert_eq!(l.integer.per_iteration.int_ops, 2.0 * 36.0 + 4.0 + 2.0);
    assert_eq!(l.integer.per_iteration.arith, 0.0);
    // One imageLoad, resp. one imageStore, and no buffer read per iteration: the image
    // accesses are counted apart from the buffer reads.
    assert_eq!(l.image_load.per_iteration.image_loads, 1.0);
    assert_eq!(l.image_load.per_iteration.image_stores, 0.0);
    assert_eq!(l.image_load.per_iteration.loads, 0.0);
    assert_eq!(l.image_store.per_iteration.image_stores, 1.0);
    assert_eq!(l.image_store.per_iteration.image_loads, 0.0);
    assert_eq!(l.image_store.per_iteration.loads, 0.0);
    // The invocation benchmark: one store per invocation, no loop, no buffer read.
    assert_eq!(l.invocation.per_iteration.image_stores, 1.0);
    assert_eq!(l.invocation.per_iteration.image_loads, 0.0);
    assert_eq!(l.invocation.per_iteration.loads, 0.0);
    assert_eq!(l.invocation.run_ms.len(), l.image_store.run_ms.len());
    let c = l.ceilings(&r, gpu.device_name());
    c.validate().unwrap();
    assert_eq!(c.gflops, r.gflops);
    assert_eq!(c.image_load_g, l.image_load.g_per_s);
    assert_eq!(c.image_store_g, l.image_store.g_per_s);
    assert_eq!(c.invocation_g, l.invocation.g_per_s);
    assert_eq!(c.integer_g, l.integer.g_per_s);
    assert_eq!(c.memory_random_g, l.memory_random.g_per_s);
}

#[test]
fn transcendental_reference_is_the_closed_form_at_one_point() {
    // Invocation 0, first term alone would be atan2(0.1, 0.9) + …; check the sum of
    // the x channel against a direct evaluation of its 64 terms.
    let want: f64 = (0..64)
        .map(|k| {
            let x = 0.1f32 as f64 + k as f64 * (0.005f32 as f64);
            x.atan2(1.0 - x)
        })
        .sum();
    let got = roofline::transcendental_expected(0)[0];
    assert!((got - want).abs() < 1e-9, "{got} {want}");
}

#[test]
fn image_store_benchmark_layout_by_hand() {
    // Invocation 0 of tile 0 writes texel (0, 0) at k = 0 and (128 · 7, 128 · 7) at
    // k = 63; invocation 65 (tile 1, lane 1) is at (9, 0) and writes (9 + 128, 0) at k = 1.
    assert_eq!(roofline::image_store_expected(0, 0), [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(
        roofline::image_store_expected(7 * 128, 7 * 128),
        [63.0, 0.0, 0.0, 1.0]
    );
    assert_eq!(
        roofline::image_store_expected(9 + 128, 0),
        [1.0, 9.0, 0.0, 1.0]
    );
    // 64 blocks of 8 × 8 per workgroup over LOOKUP_INVOCATIONS / 64 workgroups: the image once.
    assert_eq!(
        u64::from(roofline::LOOKUP_INVOCATIONS) * roofline::LOOKUP_ITERATIONS,
        u64::from(roofline::IMAGE_SIZE * roofline::IMAGE_SIZE)
    );
}

#[test]
fn invocation_benchmark_layout_by_hand() {
    // Texel (x, y) holds (x, y, its 8×8 workgroup's index, 1): (9, 0) is in group 1,
    // (0, 8) in group 128 (a row of 1024/8 groups above it), the last texel in the last.
    assert_eq!(roofline::invocation_expected(0, 0), [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(roofline::invocation_expected(9, 0), [9.0, 0.0, 1.0, 1.0]);
    assert_eq!(roofline::invocation_expected(0, 8), [0.0, 8.0, 128.0, 1.0]);
    let last = roofline::IMAGE_SIZE - 1;
    assert_eq!(
        roofline::invocation_expected(last, last),
        [last as f32, last as f32, 128.0 * 128.0 - 1.0, 1.0]
    );
}

#[test]
fn shading_passes_count_their_image_accesses() {
    use burnish::plan::shading_variant;
    let v = shading_variant(Some(BrdfKind::GgxAniso), false);
    // The direct pass reads material id, position, normal and tangent (and the output,
    // when accumulating) and stores the output once, on each of its two paths.
    let d = roofline::pass_ops(burnish::pass::direct::SHADER, &v).unwrap();
    assert!(d.fixed.image_loads >= 4.0, "{d:?}");
    assert!(d.fixed.image_stores >= 1.0, "{d:?}");
    assert_eq!(d.in_loops.image_loads, 0.0, "{d:?}");
    assert_eq!(d.in_loops.image_stores, 0.0, "{d:?}");
    let fis = Strategy::Fis.specialize(v);
    let f = roofline::pass_ops(Strategy::Fis.shader(), &fis).unwrap();
    assert!(f.fixed.image_loads >= 4.0, "{f:?}");
    assert_eq!(f.in_loops.image_loads, 0.0, "{f:?}");
}

#[test]
fn an_early_return_is_one_path_not_added_to_the_other() {
    use burnish::plan::shading_variant;
    // Every shading pass stores its pixel exactly once on each path: the environment
    // passes in `if (unshaded) { imageStore(…); return; }` or at the end, prefiltered
    // also on a third path; the direct pass at its end. Adding the paths (the
    // counter before) gave 2 or 3.
    let v = shading_variant(Some(BrdfKind::GgxAniso), false);
    let d = roofline::pass_ops(burnish::pass::direct::SHADER, &v).unwrap();
    assert_eq!(d.fixed.image_stores, 1.0, "direct: {d:?}");
    for s in Strategy::ALL {
        let o = roofline::pass_ops(s.shader(), &s.specialize(v.clone())).unwrap();
        assert_eq!(o.fixed.image_stores, 1.0, "{}: {o:?}", s.name());
        assert_eq!(o.in_loops.image_stores, 0.0, "{}: {o:?}", s.name());
    }
}

#[test]
fn fis_baseline_keeps_the_long_division() {
    use burnish::plan::shading_variant;
    let v = shading_variant(Some(BrdfKind::GgxAniso), false);
    let ops = |s: Strategy| {
        roofline::pass_ops(s.shader(), &s.specialize(v.clone()))
            .unwrap()
            .in_loops
    };
    let (new, old) = (ops(Strategy::Fis), ops(Strategy::FisBaseline));
    // The 24 counted steps of the long division (a shift, a shift, a compare, a
    // subtract and an or, at least, each) are in the baseline's per-sample integer
    // work and not in the current kernel's.
    assert!(
        old.int_ops >= new.int_ops + 24.0 * 5.0 - 30.0,
        "baseline {old:?}, current {new:?}"
    );
    assert_eq!(old.texture_samples, new.texture_samples);
}

#[test]
fn nested_constant_loops_count_every_trip() {
    use burnish::plan::shading_variant;
    // MIS draws an environment sample per N: two 24-step bisections of the CDF
    // tables (env_sampling.glsl), each step one table read, so at least 48 reads per
    // sample; MC reads no table.
    let v = |s: Strategy| s.specialize(shading_variant(Some(BrdfKind::GgxAniso), false));
    let mis = roofline::pass_ops(Strategy::Mis.shader(), &v(Strategy::Mis)).unwrap();
    let mc = roofline::pass_ops(Strategy::Mc.shader(), &v(Strategy::Mc)).unwrap();
    assert!(mis.in_loops.loads >= 48.0, "{mis:?}");
    assert!(mc.in_loops.loads < 48.0, "{mc:?}");
    // The bisections' reads are the chained ones (each address from the previous
    // read's comparison), 2 × 24 per sample; the alias draw has none, nor has MC.
    assert_eq!(mis.in_loops.chained_loads, 48.0, "{mis:?}");
    let alias = roofline::pass_ops(Strategy::MisAlias.shader(), &v(Strategy::MisAlias)).unwrap();
    assert_eq!(alias.in_loops.chained_loads, 0.0, "{alias:?}");
    assert!(alias.in_loops.loads > 0.0, "{alias:?}");
    assert_eq!(mc.in_loops.chained_loads, 0.0, "{mc:?}");
    // One texture read per MC sample, at level 0; at least two per MIS sample pair.
    assert_eq!(mc.in_loops.texture_samples, 1.0, "{mc:?}");
    assert_eq!(mc.in_loops.texture_lod0, 1.0, "{mc:?}");
    let fis = roofline::pass_ops(Strategy::Fis.shader(), &v(Strategy::Fis)).unwrap();
    assert_eq!(fis.in_loops.texture_samples, 1.0, "{fis:?}");
    assert_eq!(
        fis.in_loops.texture_lod0, 0.0,
        "FIS reads at its own level: {fis:?}"
    );
    assert!(mis.in_loops.texture_samples >= 2.0, "{mis:?}");
    // The FMA benchmark's own loop is top level, counted once (its test above).
}

mod cost {
    use burnish::brdf::{BrdfKind, Material};
    use burnish::pass::environment::{EnvSettings, Strategy};
    use burnish::plan::cost::{Ceiling, Ceilings};
    use burnish::plan::FramePlan;
    use burnish::scene::Scene;
    use burnish::shader::ops::OpCounts;

    fn ceilings() -> Ceilings {
        Ceilings {
            device: "test".into(),
            date: "2026-12-16".into(),
            gflops: 50.0,
            transcendental_g: 1.0,
            integer_g: 12.5,
            texture_g: 0.1,
            memory_g: 0.5,
            memory_random_g: 2.0,
            texture0_g: 0.2,
            image_load_g: 0.25,
            image_store_g: 0.125,
            invocation_g: 0.5,
            calibration: 1.0,
        }
    }

    #[test]
    fn terms_add_and_the_largest_binds() {
        let ops = OpCounts {
            arith: 100.0,
            transcendental: 10.0,
            texture_samples: 2.0,
            loads: 4.0,
            chained_loads: 4.0,
            int_ops: 0.0,
            texture_lod0: 0.0,
            ..OpCounts::default()
        };
        // 100 / 50 + 10 / 1 + 2 / 0.1 + 4 / 0.5 = 2 + 10 + 20 + 8 ns.
        let c = ceilings();
        assert!((c.predict_ns(&ops) - 40.0).abs() < 1e-9);
        // The same reads, none chained: at the independent rate, 4 / 2 = 2 ns.
        let independent = OpCounts {
            chained_loads: 0.0,
            ..ops
        };
        assert!((c.predict_ns(&independent) - 34.0).abs() < 1e-9);
        // Integer ops at their own rate: 25 of them at 12.5 G/s, 2 ns more.
        let with_int = OpCounts {
            int_ops: 25.0,
            ..ops
        };
        assert!((c.predict_ns(&with_int) - 42.0).abs() < 1e-9);
        let int_only = OpCounts {
            int_ops: 1000.0,
            ..OpCounts::default()
        };
        assert_eq!(c.binding(&int_only), (Ceiling::Integer, 80.0));
        // One of the two reads at level 0: 10 ns at 0.1 G/s becomes 5 at 0.2 G/s.
        let lod0 = OpCounts {
            texture_lod0: 1.0,
            ..ops
        };
        assert!((c.predict_ns(&lod0) - 35.0).abs() < 1e-9);
        let (bind, ns) = c.binding(&ops);
        assert_eq!(bind, Ceiling::Texture);
        assert!((ns - 20.0).abs() < 1e-9);
        let arith_only = OpCounts {
            arith: 1000.0,
            ..OpCounts::default()
        };
        assert_eq!(c.binding(&arith_only).0, Ceiling::Fma);
        // Image accesses at their own rates: 2 loads at 0.25 G/s and 1 store at
        // 0.125 G/s are 8 + 8 ns more; buffer reads stay at the memory rate.
        let images = OpCounts {
            image_loads: 2.0,
            image_stores: 1.0,
            ..ops
        };
        assert!((c.predict_ns(&images) - 56.0).abs() < 1e-9);
        let store_bound = OpCounts {
            image_stores: 10.0,
            ..OpCounts::default()
        };
        assert_eq!(c.binding(&store_bound), (Ceiling::ImageStore, 80.0));
        // A pass over the whole image also pays its background pixels' path: two
        // material-id loads and one store, 2 / 0.25 + 1 / 0.125 = 16 ns each.
        // Each pixel also pays its invocation's launch, 1/0.5 = 2 ns.
        assert!((c.predict_pass_ns(&ops, 10, 5) - (10.0 * 42.0 + 5.0 * 18.0)).abs() < 1e-9);
        assert!((c.predict_pass_ns(&ops, 10, 0) - 420.0).abs() < 1e-9);
    }

    #[test]
    fn plan_predicts_environment_and_direct_passes_only() {
        let mut scene = Scene::builtin("sphere", Some(Material::new(BrdfKind::GgxAniso))).unwrap();
        let env = EnvSettings::new(Strategy::Fis, 40);
        let plan = FramePlan::new(&scene, Some(&env));
        let ms = plan
            .predict_ms(&ceilings(), 1000, scene.lights.len())
            .unwrap();
        assert_eq!(ms.len(), plan.passes.len());
        assert!(ms[0].is_none(), "the G-buffer pass has no op model");
        // The environment pass's prediction.
        let env_ms = |plan: &FramePlan, pixels: u64| -> f64 {
            let ms = plan.predict_ms(&ceilings(), pixels, 0).unwrap();
            ms.iter()
                .zip(&plan.passes)
                .find(|(_, p)| matches!(p.kind, burnish::plan::PassKind::Environment(_)))
                .and_then(|(m, _)| *m)
                .unwrap()
        };
        let ms40 = env_ms(&plan, 1000);
        assert!(ms40 > 0.0);
        // Twice the samples cost more, less than twice (the fixed part).
        let plan80 = FramePlan::new(&scene, Some(&EnvSettings::new(Strategy::Fis, 80)));
        let ms80 = env_ms(&plan80, 1000);
        assert!(ms40 < ms80 && ms80 < 2.0 * ms40, "{ms40} {ms80}");
        // Twice the pixels cost twice.
        let ms2 = env_ms(&plan, 2000);
        assert!((ms2 - 2.0 * ms40).abs() < 1e-9 * ms2);
        // The direct pass: no environment; it loops over the lights.
        scene.lights.truncate(1);
        let direct = FramePlan::new(&scene, None);
        let d = direct.direct().unwrap().pixel_ops(1).unwrap().unwrap();
        let d3 = direct.direct().unwrap().pixel_ops(3).unwrap().unwrap();
        assert!(d.arith > 0.0 && d3.arith > d.arith, "{d:?} {d3:?}");
    }

    #[test]
    fn ceilings_at_both_ends_average_the_time_per_operation() {
        let a = ceilings();
        let mut b = ceilings();
        b.gflops = 150.0;
        b.memory_random_g = 2.0 / 3.0;
        let m = a.mean(&b);
        // 1 / 50 and 1 / 150 ns per FLOP average to 1 / 75.
        assert!((m.gflops - 75.0).abs() < 1e-9, "{m:?}");
        assert!((m.memory_random_g - 1.0).abs() < 1e-9, "{m:?}");
        assert_eq!(m.texture_g, a.texture_g);
        // A pass's predicted time is then the mean of its times at both ends.
        let ops = OpCounts {
            arith: 300.0,
            ..OpCounts::default()
        };
        let mean_ns = 0.5 * (a.predict_ns(&ops) + b.predict_ns(&ops));
        assert!((m.predict_ns(&ops) - mean_ns).abs() < 1e-9);
    }

    #[test]
    fn ceilings_round_trip_and_bad_files_are_named() {
        let dir = std::env::temp_dir().join(format!("burnish-ceilings-{}", std::process::id()));
        assert_eq!(Ceilings::load(&dir).unwrap(), None);
        ceilings().store(&dir).unwrap();
        assert_eq!(Ceilings::load(&dir).unwrap(), Some(ceilings()));
        std::fs::write(Ceilings::path(&dir), "{\"device\": 1}").unwrap();
        let e = Ceilings::load(&dir).unwrap_err().to_string();
        assert!(
            e.contains("ceilings.json") && e.contains("not a ceilings file"),
            "{e}"
        );
        let mut bad = ceilings();
        bad.texture_g = 0.0;
        bad.store(&dir).unwrap();
        let e = Ceilings::load(&dir).unwrap_err().to_string();
        assert!(e.contains("texture_g"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn gpu_bench_script_parses() {
    // scripts/gpu-bench.sh is run by hand on a machine with a GPU (and at its small
    // size on lavapipe, docs/roofline.md); here it must at least be valid bash.
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/gpu-bench.sh");
    let out = std::process::Command::new("bash")
        .args(["-n", script])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The FLOP table in docs/bench-cpu.md is what the counter gives today: a change to a
/// pass or to the counting rules that moves a count fails here until the doc follows
/// (the failure prints the table to paste).
#[test]
fn the_flop_table_in_the_docs_matches_the_counter() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/bench-cpu.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let brdfs = [BrdfKind::GgxAniso, BrdfKind::Ward];
    let mut expected = format!(
        "| strategy | {} |\n|---|{}\n",
        brdfs.map(|b| b.name()).join(" | "),
        "---|".repeat(brdfs.len())
    );
    for strategy in [Strategy::Grid, Strategy::Mc, Strategy::Fis, Strategy::Mis] {
        let cells = brdfs.map(|brdf| {
            let f0 = roofline::flops_per_pixel(strategy, 0, brdf).unwrap();
            let f1 = roofline::flops_per_pixel(strategy, 1, brdf).unwrap();
            format!("{:.0} + {:.0} N", f0, f1 - f0)
        });
        expected += &format!("| {} | {} |\n", strategy.name(), cells.join(" | "));
    }
    assert!(
        doc.contains(&expected),
        "{} is stale; its op-count table should read:\n\n{expected}",
        path.display()
    );
}

/// With the push constants the plan knows (RunValues), `split` counts the estimator
/// that runs, its two loops each by its own share of N, and its cell loop by the cells.
#[test]
fn split_counts_the_estimator_that_runs_and_each_loop_by_its_trips() {
    use burnish::plan::shading_variant;
    use burnish::shader::ops::{pass_ops_with, OpCounts, RunValues};
    let v = |s: Strategy| s.specialize(shading_variant(Some(BrdfKind::GgxAniso), false));
    let run = |lights: u64, kind: u64, cells: u64| RunValues {
        push_constants: vec![
            ("samples", 40),
            ("heuristic", 0),
            ("light_samples", lights),
            ("split_lights", kind),
            ("split_cells", cells),
        ],
        loop_count: 40,
    };
    let split = |r: &RunValues| {
        pass_ops_with(Strategy::Split.shader(), &v(Strategy::Split), r)
            .unwrap()
            .in_loops
    };
    // split_lights = 0 runs the fis estimator: counted as env_fis.comp's is.
    let fis = roofline::pass_ops(Strategy::Fis.shader(), &v(Strategy::Fis)).unwrap();
    assert_eq!(split(&run(0, 0, 0)), fis.in_loops);
    // Without the values every estimator counts, each loop once per sample.
    let unknown = roofline::pass_ops(Strategy::Split.shader(), &v(Strategy::Split)).unwrap();
    assert!(
        unknown.in_loops.arith > 3.0 * fis.in_loops.arith,
        "{unknown:?}"
    );
    let close = |a: OpCounts, b: OpCounts| {
        let (a, b) = (
            serde_json::to_value(a).unwrap(),
            serde_json::to_value(b).unwrap(),
        );
        for (k, x) in a.as_object().unwrap() {
            let (x, y) = (x.as_f64().unwrap(), b[k].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{k}: {x} vs {y}");
        }
    };
    for kind in [1, 2] {
        // By hand: a BRDF sample reads the residual (FIS, its own level) and the
        // lights (level 0), a light sample the lights: 30 and 10 of N = 40.
        let c = split(&run(10, kind, 4));
        assert_eq!(
            c.texture_samples,
            (30.0 * 2.0 + 10.0) / 40.0,
            "{kind}: {c:?}"
        );
        assert_eq!(c.texture_lod0, (30.0 + 10.0) / 40.0, "{kind}: {c:?}");
        // The loops weigh n_b / N and n_l / N: with B = the counts of 40 BRDF samples
        // and L found from 20 + 20, 30 + 10 is ¾ B + ¼ L.
        let b = split(&run(0, kind, 4));
        let l = split(&run(20, kind, 4)).scaled(2.0).plus_times(-1.0, b);
        close(c, b.scaled(0.75).plus_times(0.25, l));
    }
    // The product sampler's cell loop runs once per cell of the pushed count.
    let (c0, c8, c16) = (
        split(&run(10, 2, 0)),
        split(&run(10, 2, 8)),
        split(&run(10, 2, 16)),
    );
    assert!(c8.arith > c0.arith, "{c0:?} {c8:?}");
    close(c16, c8.scaled(2.0).plus_times(-1.0, c0));
}
