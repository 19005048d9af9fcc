//! Hard cases for eval, sample and pdf, in f64 (property-based, proptest) and on the GPU
//! (fixed sweeps): α from 1e-4 to 1, exponents 1 to 1e6, angles to 89.99°, h·n → 0 and
//! → 1 (Ashikhmin–Shirley's 0/0 exponent at h = n), wo below the horizon, denormal
//! inputs, u at its extremes, exponent 0 (0⁰). Every result finite and ≥ 0; a
//! successful sample is above the horizon; the GPU succeeds exactly where the f64
//! reference does, except for samples at the horizon or ill-conditioned (counted and
//! bounded); where the f64 reference is finite the GPU's f and pdf at its own sampled
//! directions are within 1e-3 relative (1e-5 absolute below 1e-4).

mod common;

use burnish::brdf::{BrdfKind, Material, Params};
use burnish::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use burnish::pass::brdf_sample::{BrdfSamplePass, SampleQuery, UniformSource};
use burnish::sampling::{U_MAX, U_MIN};
use common::{Gpu, Rng};
use glam::{DVec2, DVec3};
use proptest::prelude::*;

fn dir(theta_deg: f64, phi_deg: f64) -> DVec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn r32(v: DVec3) -> DVec3 {
    DVec3::new(v.x as f32 as f64, v.y as f32 as f64, v.z as f32 as f64)
}

fn material(kind: BrdfKind, alpha: (f64, f64), e: (f64, f64), kd: f64, ks: f64) -> Material {
    let mut m = Material::new(kind);
    m.params = Params {
        kd: DVec3::splat(kd),
        ks: DVec3::splat(ks),
        n: e.0,
        alpha_x: alpha.0,
        alpha_y: alpha.1,
        nu: e.0,
        nv: e.1,
        rd: DVec3::splat(kd),
        rs: DVec3::splat(ks.min(1.0)),
        f0: DVec3::splat(ks.min(1.0)),
        factor: 0,
    }
    .rounded_to_f32();
    m
}

fn kind_strategy() -> impl Strategy<Value = BrdfKind> {
    (0usize..8).prop_map(|i| BrdfKind::ALL[i])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    /// f64: sample, pdf and eval are finite and ≥ 0 for any parameters, directions and u.
    #[test]
    fn f64_results_finite(
        kind in kind_strategy(),
        la in (-4.0f64..0.0, -4.0f64..0.0),
        le in (0.0f64..6.0, 0.0f64..6.0),
        kd in 0.0f64..1.0, ks in 0.0f64..1.0,
        theta in prop_oneof![0.0f64..89.99, 89.9f64..89.99, 0.0f64..1e-3, Just(0.0), Just(89.99)],
        phi in 0.0f64..360.0,
        wz in prop_oneof![Just(-0.5f64), Just(0.0), Just(-0.0), Just(1e-40), Just(1e-30), 1e-8f64..1.0],
        u in (prop_oneof![Just(U_MIN), Just(U_MAX), Just(0.5), U_MIN..U_MAX],
              prop_oneof![Just(U_MIN), Just(U_MAX), Just(0.25), U_MIN..U_MAX]),
        below in any::<bool>(),
    ) {
        let m = material(kind, (10f64.powf(la.0), 10f64.powf(la.1)), (10f64.powf(le.0), 10f64.powf(le.1)), kd, ks);
        let mut wo = r32(dir(theta, phi));
        if below {
            // wo at or below the horizon (and a denormal z): must fail / give 0, never NaN.
            wo = DVec3::new(wo.x, wo.y, wz);
        }
        let s = m.sample(wo, DVec2::new(u.0, u.1));
        if let Some(s) = s {
            prop_assert!(wo.z > 0.0);
            prop_assert!(s.wi.is_finite() && s.wi.z > 0.0);
            prop_assert!(s.pdf.is_finite() && s.pdf > 0.0);
            prop_assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0);
        }
        // pdf and eval at an arbitrary wi (including below the horizon and h = n).
        for wi in [r32(dir(theta, phi + 180.0)), DVec3::new(-wo.x, -wo.y, wo.z), wo, DVec3::new(0.3, 0.0, wz)] {
            let p = m.pdf(wo, wi);
            let f = m.eval(wi, wo);
            prop_assert!(p.is_finite() && p >= 0.0, "pdf {p}");
            prop_assert!(f.is_finite() && f.min_element() >= 0.0, "f {f}");
        }
    }
}

/// The fixed sweep run on the GPU and in f64.
fn sweep() -> Vec<(Material, DVec3, DVec2)> {
    let mut out = Vec::new();
    let mut rng = Rng::new(0x4A4D);
    let alphas = [
        (1e-4, 3e-4),
        (1e-3, 1e-2),
        (0.05, 0.02),
        (0.3, 1.0),
        (1.0, 1.0),
        (0.5, 0.5),
    ];
    // Exponent 0 reaches the e = 0 branches of pow1m / pow_xy (math.glsl).
    let exps = [
        (1.0, 3.0),
        (10.0, 1e3),
        (1e3, 1e5),
        (1e5, 1e6),
        (1e6, 1.0),
        (0.0, 0.0),
    ];
    let thetas = [0.0, 1e-3, 30.0, 60.0, 85.0, 89.0, 89.9, 89.99];
    let us = [U_MIN, 1e-4, 0.3, 0.5, 0.9, 1.0 - 1e-4, U_MAX];
    for kind in BrdfKind::ALL {
        for k in 0..alphas.len() {
            for (kd, ks) in [(0.2, 0.5), (0.0, 1.0), (1.0, 0.0), (0.0, 0.0)] {
                let m = material(kind, alphas[k], exps[k], kd, ks);
                for &t in &thetas {
                    let wo = r32(dir(t, 37.0));
                    for &a in &us {
                        for &b in &us {
                            out.push((m, wo, DVec2::new(a, b)));
                        }
                    }
                    for _ in 0..20 {
                        let u = DVec2::new(rng.range(U_MIN, U_MAX), rng.range(U_MIN, U_MAX));
                        out.push((m, wo, DVec2::new(u.x as f32 as f64, u.y as f32 as f64)));
                    }
                }
                // wo below and on the horizon, and denormal z.
                for wo in [
                    DVec3::new(0.6, 0.0, -0.8),
                    DVec3::new(1.0, 0.0, 0.0),
                    DVec3::new(1.0, 0.0, 1e-40),
                    DVec3::new(1.0, 0.0, -1e-40),
                ] {
                    out.push((m, wo, DVec2::new(0.5, 0.5)));
                }
            }
        }
    }
    out
}

fn within(g: f64, r: f64) -> bool {
    if r.abs() >= 1e-4 {
        (g - r).abs() <= 1e-3 * r.abs()
    } else {
        (g - r).abs() <= 1e-5
    }
}

/// GPU sample / pdf / eval on the fixed sweep: all finite and ≥ 0; a successful GPU
/// sample above the horizon; success where `Material::sample` succeeds at the same f32
/// inputs, except where the successful side's direction is within [`HORIZON_Z`] of the
/// horizon or the reference's success flips under a 3e-7 change of u.x (both counted,
/// at most [`ONE_SIDED_MAX`] of the sweep); pdf and f at the GPU's sampled directions
/// within tolerance of the f64 reference at the same f32 inputs.
#[test]
fn gpu_hard_cases() {
    let gpu = Gpu::new();
    let sp = BrdfSamplePass::new(&gpu).unwrap();
    let ep = BrdfEvalPass::new(&gpu).unwrap();
    let cases = sweep();
    let materials: Vec<Material> = cases.iter().map(|c| c.0).collect();
    let queries: Vec<SampleQuery> = cases
        .iter()
        .enumerate()
        .map(|(i, (_, wo, u))| SampleQuery {
            wo: [wo.x as f32, wo.y as f32, wo.z as f32],
            material: i as u32,
            index: 0,
            seed: 0,
            u: [u.x as f32, u.y as f32],
        })
        .collect();
    let got = sp
        .sample(&gpu, &queries, &materials, UniformSource::Explicit)
        .unwrap();
    let v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let mut failures = Vec::new();
    let mut evals = Vec::new();
    let (mut one_sided, mut same) = (0usize, 0usize);
    for (i, ((m, wo, u), g)) in cases.iter().zip(&got).enumerate() {
        let finite = g.wi.iter().chain(&g.weight).all(|v| v.is_finite()) && g.pdf.is_finite();
        if !finite || g.pdf < 0.0 || g.weight.iter().any(|&w| w < 0.0) {
            failures.push(format!(
                "{:?} wo={wo} u={u}: non-finite/negative {g:?}",
                m.kind
            ));
            continue;
        }
        if wo.z <= 0.0 {
            if g.ok {
                failures.push(format!("{:?} wo={wo}: below the horizon must fail", m.kind));
            }
            continue;
        }
        if g.ok && (g.wi[2].is_nan() || g.wi[2] <= 0.0) {
            failures.push(format!(
                "{:?} wo={wo} u={u}: successful sample at or below the horizon {g:?}",
                m.kind
            ));
            continue;
        }
        // The reference at the GPU's f32 inputs.
        let (wo32, u32) = (
            v(queries[i].wo),
            DVec2::new(queries[i].u[0] as f64, queries[i].u[1] as f64),
        );
        let cpu = m.sample(wo32, u32);
        if cpu.is_some() == g.ok {
            same += 1;
        } else {
            let flips = [EPS_U, -EPS_U]
                .iter()
                .any(|du| m.sample(wo32, DVec2::new(u32.x + du, u32.y)).is_some() != cpu.is_some());
            let z = cpu.map_or(g.wi[2] as f64, |s| s.wi.z);
            if z < HORIZON_Z || flips {
                one_sided += 1;
            } else if failures.len() < 20 {
                failures.push(format!(
                    "{:?} {:?} wo={wo32} u={u32}: gpu ok={} {g:?}, reference {cpu:?}",
                    m.kind, m.params, g.ok
                ));
            }
        }
        if g.ok {
            evals.push(EvalQuery {
                wi: g.wi,
                wo: queries[i].wo,
                material: i as u32,
            });
        } else if g.pdf != 0.0 || g.weight != [0.0; 3] {
            failures.push(format!("{:?}: failed sample with pdf/weight {g:?}", m.kind));
        }
    }
    let fp = ep.eval_with_pdf(&gpu, &evals, &materials).unwrap();
    sp.destroy(&gpu);
    ep.destroy(&gpu);
    let mut compared = 0;
    for (q, g) in evals.iter().zip(&fp) {
        let m = &materials[q.material as usize];
        let (wi, wo) = (v(q.wi), v(q.wo));
        let (f, pdf) = (m.eval(wi, wo), m.pdf(wo, wi));
        if !(f.is_finite() && pdf.is_finite()) {
            continue;
        }
        compared += 1;
        let ok = (0..3).all(|c| within(g[c] as f64, f[c])) && within(g[3] as f64, pdf);
        if !ok && failures.len() < 20 {
            failures.push(format!(
                "{:?} {:?} wi={wi} wo={wo}: gpu f,pdf {g:?} vs f64 {f} {pdf}",
                m.kind, m.params
            ));
        }
    }
    println!(
        "{} hard cases, {same} with the reference's success, {one_sided} on one side only \
         (at the horizon or ill-conditioned), {compared} GPU eval/pdf values compared",
        cases.len()
    );
    assert!(
        one_sided as f64 <= ONE_SIDED_MAX * cases.len() as f64,
        "{one_sided} of {} samples succeed on one side only (bound {ONE_SIDED_MAX})",
        cases.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A sample this close to the horizon may succeed on one side only (f32 vs f64 z).
const HORIZON_Z: f64 = 1e-5;
/// Perturbation of u.x for the conditioning estimate (as in `sampling_gpu.rs`).
const EPS_U: f64 = 3e-7;
/// Largest share of the sweep allowed to succeed on one side only (measured on
/// lavapipe: 131 of 106 752, 0.12 %).
const ONE_SIDED_MAX: f64 = 0.002;
