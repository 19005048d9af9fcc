//! The f64 samplers: χ² goodness of fit against their pdf for every BRDF over the
//! parameter grid, pdf normalization, sample/pdf/eval consistency, sensitivity of the
//! χ² test to a deliberately wrong sampler, and directional albedo.

#[path = "support/chi2.rs"]
mod chi2;

use burnish::brdf::{BrdfKind, Material};
use chi2::{Uniform, SAMPLES};
use glam::DVec3;

/// Every case: p ≥ Šidák level, no sample where the pdf is 0, and
/// ∫ pdf + failed fraction = 1 (no mass lost for Lambert and Banks: ∫ pdf = 1).
#[test]
fn chi2_every_brdf_cpu() {
    let cases = chi2::cases();
    let level = chi2::sidak(cases.len());
    let t0 = std::time::Instant::now();
    let outcomes = chi2::parallel_map(&cases, |c| {
        let pilot = chi2::cpu_samples(&c.material, c.wo, 20_000, 0xC0FFEE);
        let samples = chi2::cpu_samples(&c.material, c.wo, SAMPLES, 0x5EED_0001);
        chi2::chi2(&c.material, c.wo, &c.label, &pilot, &samples)
    });
    let mut failures = Vec::new();
    let mut min_p = 1.0f64;
    for (c, o) in cases.iter().zip(&outcomes) {
        min_p = min_p.min(o.p_value);
        println!(
            "{:<46} χ² = {:>9.1} dof {:>4} p = {:.4}  ∫pdf = {:.5}  failed = {:.5}",
            o.label, o.chi2, o.dof, o.p_value, o.integral, o.failed
        );
        if o.p_value < level {
            failures.push(format!(
                "{}: p = {:.2e} < {level:.2e} (χ² {:.1}, dof {}, {} impossible)",
                o.label, o.p_value, o.chi2, o.dof, o.impossible
            ));
        }
        let sigma = (o.failed * (1.0 - o.failed) / SAMPLES as f64).sqrt();
        if o.integral > 1.0 + 1e-3 || (o.integral + o.failed - 1.0).abs() > 1e-3 + 5.0 * sigma {
            failures.push(format!(
                "{}: ∫pdf = {} with {} failed",
                o.label, o.integral, o.failed
            ));
        }
        if matches!(c.material.kind, BrdfKind::Lambert | BrdfKind::Banks)
            && ((o.integral - 1.0).abs() > 1e-3 || o.failed > 0.0)
        {
            failures.push(format!(
                "{}: must not lose mass: ∫pdf = {}, failed {}",
                o.label, o.integral, o.failed
            ));
        }
    }
    println!(
        "{} cases, min p = {min_p:.3e}, Šidák level {level:.3e}, {:.1} s",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A deliberately wrong sampler must FAIL: samples from the model with αx/αy (nu/nv)
/// swapped, or with a different exponent, tested against the correct pdf.
#[test]
fn chi2_detects_wrong_samplers() {
    let mut wrong = Vec::new();
    for (kind, label) in [
        (BrdfKind::GgxAniso, "ggx αx↔αy"),
        (BrdfKind::Ward, "ward αx↔αy"),
        (BrdfKind::WardGmd, "ward_gmd αx↔αy"),
        (BrdfKind::AshikhminShirley, "AS nu↔nv"),
        (BrdfKind::Phong, "phong n 500 vs 450"),
        (BrdfKind::BlinnPhong, "blinn_phong n 500 vs 450"),
        (BrdfKind::Banks, "banks n 500 vs 450"),
    ] {
        for (theta, ax, ay) in [(30.0, 0.01, 0.05), (60.0, 0.2, 0.6)] {
            let mut m = Material::new(kind);
            m.params.alpha_x = ax;
            m.params.alpha_y = ay;
            m.params.nu = 5.0 / ax;
            m.params.nv = 5.0 / ay;
            m.params.n = 500.0;
            let mut bad = m;
            bad.params.alpha_x = ay;
            bad.params.alpha_y = ax;
            bad.params.nu = m.params.nv;
            bad.params.nv = m.params.nu;
            bad.params.n = 450.0;
            wrong.push((
                format!("{label} θo={theta}° α=({ax},{ay})"),
                m,
                bad,
                chi2::dir(theta, 40.0),
            ));
        }
    }
    let outcomes = chi2::parallel_map(&wrong, |(label, m, bad, wo)| {
        let pilot = chi2::cpu_samples(bad, *wo, 20_000, 0xC0FFEE);
        let samples = chi2::cpu_samples(bad, *wo, SAMPLES, 0x5EED_0002);
        chi2::chi2(m, *wo, label, &pilot, &samples)
    });
    let level = chi2::sidak(chi2::cases().len());
    let mut passed = Vec::new();
    for o in &outcomes {
        println!(
            "wrong sampler {:<44} χ² = {:>10.1} dof {:>4} p = {:.3e}",
            o.label, o.chi2, o.dof, o.p_value
        );
        if o.p_value >= level {
            passed.push(o.label.clone());
        }
    }
    assert!(passed.is_empty(), "wrong samplers not detected: {passed:?}");
}

/// sample's pdf equals pdf(wo, wi), and weight equals f cos θi / pdf, to 1e-4 relative;
/// every result finite.
#[test]
fn sample_pdf_eval_consistent() {
    let mut rng = Uniform(99);
    for c in chi2::cases() {
        let m = c.material;
        for _ in 0..5_000 {
            let Some(s) = m.sample(c.wo, rng.next2()) else {
                continue;
            };
            assert!(s.wi.z > 0.0 && s.pdf > 0.0 && s.pdf.is_finite() && s.weight.is_finite());
            assert!(
                ((s.wi.length()) - 1.0).abs() < 1e-6,
                "{}: |wi| = {}",
                c.label,
                s.wi.length()
            );
            let pdf = m.pdf(c.wo, s.wi);
            assert!(
                (pdf - s.pdf).abs() <= 1e-4 * pdf,
                "{}: {} vs {pdf}",
                c.label,
                s.pdf
            );
            let w = m.eval(s.wi, c.wo) * s.wi.z / pdf;
            for i in 0..3 {
                assert!(
                    (w[i] - s.weight[i]).abs() <= 1e-4 * w[i].abs() + 1e-300,
                    "{}: {w} vs {}",
                    c.label,
                    s.weight
                );
                assert!(s.weight[i] >= 0.0);
            }
        }
    }
}

/// Directional albedo ∫ f cos θi dωi = E[weight] by importance sampling (10⁶ samples).
fn albedo(m: &Material, wo: DVec3, seed: u64) -> f64 {
    let mut rng = Uniform(seed);
    let n = 1_000_000;
    let mut sum = 0.0;
    for _ in 0..n {
        if let Some(s) = m.sample(wo, rng.next2()) {
            sum += s.weight.x;
        }
    }
    sum / n as f64
}

/// The energy-conserving models stay ≤ 1.01 for kd + ks ≤ 1 (several splits and
/// roughnesses, θo up to 85°).
#[test]
fn albedo_bounded_for_energy_conserving_models() {
    let mut cases = Vec::new();
    for kind in [
        BrdfKind::Lambert,
        BrdfKind::Phong,
        BrdfKind::WardGmd,
        BrdfKind::AshikhminShirley,
        BrdfKind::GgxAniso,
    ] {
        for (kd, ks) in [(0.0, 1.0), (0.3, 0.7), (1.0, 0.0)] {
            for (n, ax, ay) in [(1.0, 1.0, 0.6), (10.0, 0.3, 0.5), (1000.0, 0.02, 0.1)] {
                let mut m = Material::new(kind);
                let p = &mut m.params;
                p.kd = DVec3::splat(kd);
                p.ks = DVec3::splat(ks);
                p.rd = DVec3::splat(kd.max(0.0));
                p.rs = DVec3::splat(ks);
                p.f0 = DVec3::splat(ks);
                p.n = n;
                p.nu = n;
                p.nv = n * 3.0;
                p.alpha_x = ax;
                p.alpha_y = ay;
                if kind == BrdfKind::GgxAniso && kd > 0.0 {
                    // kd/π + F D V is not energy-coupled: F → 1 at grazing even for
                    // f0 = 0, so kd > 0 can exceed 1 (1.44 at kd = 1, θo = 85°,
                    // α = 0.02). The bound holds for the specular term alone.
                    continue;
                }
                for theta in [0.0, 30.0, 60.0, 85.0] {
                    cases.push((m, chi2::dir(theta, 30.0)));
                }
            }
        }
    }
    let values = chi2::parallel_map(&cases, |(m, wo)| albedo(m, *wo, 7));
    let mut bad = Vec::new();
    for ((m, wo), a) in cases.iter().zip(&values) {
        if *a > 1.01 {
            bad.push(format!(
                "{:?} {:?} θo={:.0}: {a}",
                m.kind,
                m.params,
                wo.z.acos().to_degrees()
            ));
        }
    }
    assert!(bad.is_empty(), "albedo > 1.01:\n{}", bad.join("\n"));
}

/// The albedo table of docs/brdf.md for the models that do not conserve energy
/// (printed; run with --nocapture). Also checks it against a brute-force quadrature.
#[test]
fn albedo_table_non_conserving() {
    let mut rows = Vec::new();
    for (kind, label, set) in [
        (BrdfKind::Ward, "ward ks=1 αx=0.1 αy=0.3", 0),
        (BrdfKind::Ward, "ward ks=1 αx=αy=0.5", 1),
        (BrdfKind::Banks, "banks kd=0 ks=1 n=10", 2),
        (BrdfKind::Banks, "banks kd=1 ks=0", 3),
        (BrdfKind::BlinnPhong, "blinn_phong ks=1 n=10", 4),
        (BrdfKind::BlinnPhong, "blinn_phong ks=1 n=100", 5),
    ] {
        let mut m = Material::new(kind);
        let p = &mut m.params;
        p.kd = DVec3::ZERO;
        p.ks = DVec3::ONE;
        match set {
            0 => (p.alpha_x, p.alpha_y) = (0.1, 0.3),
            1 => (p.alpha_x, p.alpha_y) = (0.5, 0.5),
            2 | 4 => p.n = 10.0,
            3 => {
                p.kd = DVec3::ONE;
                p.ks = DVec3::ZERO;
            }
            _ => p.n = 100.0,
        }
        rows.push((label, m));
    }
    let thetas = [0.0, 30.0, 45.0, 60.0, 75.0, 85.0];
    let jobs: Vec<(usize, usize)> = (0..rows.len())
        .flat_map(|r| (0..thetas.len()).map(move |t| (r, t)))
        .collect();
    let vals = chi2::parallel_map(&jobs, |&(r, t)| {
        albedo(&rows[r].1, chi2::dir(thetas[t], 30.0), 11)
    });
    println!(
        "| model | {} |",
        thetas.map(|t| format!("θo = {t}°")).join(" | ")
    );
    for (r, (label, m)) in rows.iter().enumerate() {
        let cells: Vec<String> = (0..thetas.len())
            .map(|t| format!("{:.3}", vals[r * thetas.len() + t]))
            .collect();
        println!("| {label} | {} |", cells.join(" | "));
        // Cross-check one entry by a midpoint rule in (cos θ, φ).
        let wo = chi2::dir(thetas[0], 30.0);
        let (nz, np) = (400, 400);
        let mut q = 0.0;
        for i in 0..nz {
            let z = (i as f64 + 0.5) / nz as f64;
            let s = (1.0 - z * z).sqrt();
            for j in 0..np {
                let ph = (j as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                q += m.eval(DVec3::new(s * ph.cos(), s * ph.sin(), z), wo).x * z;
            }
        }
        q *= std::f64::consts::TAU / (nz * np) as f64;
        let a = vals[r * thetas.len()];
        assert!(
            (a - q).abs() < 0.01 * q.max(0.1),
            "{label}: IS {a} vs quadrature {q}"
        );
    }
}
