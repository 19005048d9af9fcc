//! Every GLSL BRDF against its f64 reference on ≥ 10,000 (wi, wo, params) tuples per
//! model: grazing angles to 89.9°, α from 1e-3 to 1, exponents from 1 to 1e4.
//! Pass: relative error ≤ 1e-3 where f ≥ 1e-4, absolute error ≤ 1e-5 below, and no
//! non-finite value.

mod common;

use burnish::brdf::{BrdfKind, Material};
use burnish::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use common::{Gpu, Rng};
use glam::DVec3;

const TUPLES_PER_BRDF: usize = 12_000;
const MAX_THETA_DEG: f64 = 89.9;

fn direction(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// A random direction in the upper hemisphere: a third uniform in cos θ, a third
/// at grazing angles (80°..89.9°), a third uniform in θ.
fn random_direction(rng: &mut Rng) -> DVec3 {
    let max = MAX_THETA_DEG.to_radians();
    let theta = match rng.next_u64() % 3 {
        0 => rng.uniform().acos().min(max),
        1 => rng.range(80f64.to_radians(), max),
        _ => rng.range(0.0, max),
    };
    direction(theta, rng.range(0.0, std::f64::consts::TAU))
}

/// Random parameters over the tested domain.
fn random_material(kind: BrdfKind, rng: &mut Rng) -> Material {
    let mut m = Material::new(kind);
    let p = &mut m.params;
    let color = |rng: &mut Rng| DVec3::new(rng.uniform(), rng.uniform(), rng.uniform());
    p.kd = color(rng);
    p.ks = color(rng);
    p.rd = color(rng);
    p.rs = color(rng);
    p.f0 = color(rng);
    p.n = rng.log_range(1.0, 1e4);
    p.nu = rng.log_range(1.0, 1e4);
    p.nv = rng.log_range(1.0, 1e4);
    p.alpha_x = rng.log_range(1e-3, 1.0);
    p.alpha_y = rng.log_range(1e-3, 1.0);
    m.params = p.rounded_to_f32();
    m
}

/// wo near the mirror direction of wi, perturbed on the scale of the lobe, so that
/// sharp lobes (α = 1e-3, n = 1e4) are sampled where they are large.
fn near_peak(wi: DVec3, m: &Material, rng: &mut Rng) -> DVec3 {
    let p = &m.params;
    let width = match m.kind {
        BrdfKind::Ward | BrdfKind::WardGmd | BrdfKind::GgxAniso => p.alpha_x.max(p.alpha_y),
        BrdfKind::AshikhminShirley => 1.0 / p.nu.min(p.nv).max(1.0).sqrt(),
        _ => 1.0 / p.n.max(1.0).sqrt(),
    };
    let mirror = DVec3::new(-wi.x, -wi.y, wi.z);
    let jitter = DVec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    let wo = (mirror + jitter * width * 2.0 * rng.uniform()).normalize();
    if wo.z <= 1e-3 {
        DVec3::new(wo.x, wo.y, 1e-3).normalize()
    } else {
        wo
    }
}

fn to_f32(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn to_f64(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

#[test]
fn every_glsl_brdf_matches_its_f64_reference() {
    let gpu = Gpu::new();
    let pass = BrdfEvalPass::new(&gpu).unwrap();
    let mut rng = Rng::new(0xB0B1_5E55);
    let mut failures = Vec::new();
    for kind in BrdfKind::ALL {
        let mut materials = Vec::new();
        let mut queries = Vec::new();
        for i in 0..TUPLES_PER_BRDF {
            let m = random_material(kind, &mut rng);
            let wi = random_direction(&mut rng);
            let wo = if i % 3 == 0 {
                near_peak(wi, &m, &mut rng)
            } else {
                random_direction(&mut rng)
            };
            // Swap roles sometimes, so grazing wo and grazing wi are both covered.
            let (wi, wo) = if i % 2 == 0 { (wi, wo) } else { (wo, wi) };
            materials.push(m);
            queries.push(EvalQuery {
                wi: to_f32(wi),
                wo: to_f32(wo),
                material: i as u32,
            });
        }
        let got = pass.eval(&gpu, &queries, &materials).unwrap();
        let (mut worst_rel, mut worst_abs, mut above) = (0.0f64, 0.0f64, 0usize);
        let mut bad = 0usize;
        for (q, g) in queries.iter().zip(&got) {
            let m = &materials[q.material as usize];
            let r = m.eval(to_f64(q.wi), to_f64(q.wo));
            for c in 0..3 {
                let (g, r) = (g[c] as f64, r[c]);
                let ok = if !g.is_finite() {
                    false
                } else if r.abs() >= 1e-4 {
                    above += 1;
                    let rel = (g - r).abs() / r.abs();
                    worst_rel = worst_rel.max(rel);
                    rel <= 1e-3
                } else {
                    let abs = (g - r).abs();
                    worst_abs = worst_abs.max(abs);
                    abs <= 1e-5
                };
                if !ok {
                    bad += 1;
                    if bad <= 5 {
                        failures.push(format!(
                            "{}: wi={:?} wo={:?} params={:?}: gpu {g:e} vs f64 {r:e}",
                            kind.name(),
                            q.wi,
                            q.wo,
                            m.params
                        ));
                    }
                }
            }
        }
        println!(
            "{:>18}: {} values ≥ 1e-4, worst relative error {worst_rel:.2e}; worst absolute error below {worst_abs:.2e}; {bad} failures",
            kind.name(),
            above
        );
        // A lobe test that never sees large values would prove nothing.
        assert!(
            above > TUPLES_PER_BRDF,
            "{}: too few values ≥ 1e-4 ({above})",
            kind.name()
        );
    }
    pass.destroy(&gpu);
    assert!(
        failures.is_empty(),
        "GPU vs f64 mismatches:\n{}",
        failures.join("\n")
    );
}
