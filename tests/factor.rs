//! BRDF factorization (src/factor): recovery of an exactly factored BRDF, convergence
//! with map size for every analytic BRDF and Poulin–Fournier, reciprocity, zeros,
//! the cache, the MERL table format and the `brdf factor` command.

use std::process::Command;

use burnish::brdf::merl::{self, Merl};
use burnish::brdf::poulin_fournier::PoulinFournier;
use burnish::brdf::{BrdfKind, Material, ParamName};
use burnish::factor::{self, param, Factorization, Options, Source};
use glam::DVec3;

/// α p(ωi) q(ωh) p(ωo) with ln p, ln q bilinear in the hemi-octahedral square, which
/// the maps represent exactly at any size.
struct Exact;

const A: f64 = 0.37;
fn ln_p(w: DVec3) -> f64 {
    let c = param::to_square(w);
    0.8 * c.x - 0.5 * c.y + 0.3 * c.x * c.y
}
fn ln_q(h: DVec3) -> f64 {
    let c = param::to_square(h);
    -1.2 * c.x + 0.9 * c.y - 0.6 * c.x * c.y
}

impl Source for Exact {
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        A * (ln_p(wi) + ln_q((wi + wo).normalize()) + ln_p(wo)).exp()
    }
    fn key(&self) -> String {
        "exact".into()
    }
}

fn dirs(k: u32) -> (DVec3, DVec3) {
    let t = k as f64;
    let d = |a: f64, b: f64| {
        let ct = (t * a).fract().max(1e-4);
        let st = (1.0 - ct * ct).sqrt();
        let phi = t * b;
        DVec3::new(st * phi.cos(), st * phi.sin(), ct)
    };
    (d(0.618_033_99, 2.399_96), d(0.414_213_56, 1.234_57))
}

/// With the default options (CG's default stopping rule included, so loosening it past
/// what an exact form needs fails here), at 8², 16² and 64² (above the size where the
/// band preconditioner's coarse-grid correction starts).
#[test]
fn an_exactly_factored_brdf_is_recovered() {
    for size in [8, 16, 64] {
        let f = factor::factor(&Exact, &Options::new(size)).unwrap();
        let e = factor::relative_error(&Exact, &f, 1 << 16);
        println!("{size}²: relative error {e:e}, {} iterations", f.iterations);
        assert!(
            e < 1e-4,
            "size {size}: relative error {e} (iterations {})",
            f.iterations
        );
        // Gauge: max p = max q = 1, so α = A · max p² · max q of the true maps, whose
        // maxima are at corners of the square (vertices): ln p at c = (1, −1) is
        // 0.8 + 0.5 − 0.3 = 1, ln q at (−1, 1) is 1.2 + 0.9 + 0.6 = 2.7.
        let want = A * (2.0f64 + 2.7).exp();
        assert!(
            (f.alpha() / want - 1.0).abs() < 1e-4,
            "α {} vs {want}",
            f.alpha()
        );
    }
}

fn analytic() -> Vec<Material> {
    BrdfKind::ALL.iter().map(|&k| Material::new(k)).collect()
}

/// The error (the mixture estimate of `factor::error`, 2²⁰ pairs, with its standard error)
/// falls as the map size grows, 8² → 16² → 32², for every analytic BRDF and for
/// Poulin–Fournier: no step rises by more than twice the two estimates' combined
/// standard error, and 32² is below 8² by more than that. Lambert is exact at every size
/// (to CG's tolerance). The defaults (scaled smoothness, three validated Gauss–Newton
/// steps from the coarser level) are what makes this hold; the plain log fit rose for
/// Phong, Ward–GMD and Ashikhmin–Shirley (docs/factorization.md).
#[test]
fn error_falls_with_map_size_for_every_analytic_brdf_and_poulin_fournier() {
    let mut sources: Vec<Box<dyn Source>> = analytic()
        .into_iter()
        .map(|m| Box::new(m) as Box<dyn Source>)
        .collect();
    sources.push(Box::new(PoulinFournier::default()));
    for s in &sources {
        let errs: Vec<factor::ErrorEstimate> = [8, 16, 32]
            .iter()
            .map(|&n| {
                let f = factor::factor(s.as_ref(), &Options::new(n)).unwrap();
                let o = Options::new(n);
                assert!(
                    f.iterations < o.max_iterations * (1 + o.refine) && f.residual <= o.tolerance,
                    "{}: CG stopped early at {n}² ({} iterations, residual {:e})",
                    s.key(),
                    f.iterations,
                    f.residual
                );
                // Poulin–Fournier's integral is slow and its estimate settled at 2¹⁸.
                let pairs = if s.key().contains("PoulinFournier") {
                    1 << 18
                } else {
                    1 << 20
                };
                factor::estimate(s.as_ref(), &f, pairs)
            })
            .collect();
        let shown: Vec<String> = errs
            .iter()
            .map(|e| format!("{:.4} ± {:.4}", e.value, e.std_error))
            .collect();
        println!("{}: {shown:?}", s.key());
        if s.key().contains("Lambert") {
            // A constant: exact at every size, up to CG's stopping point.
            assert!(errs.iter().all(|e| e.value < 1e-5), "{shown:?}");
            continue;
        }
        let margin = |a: &factor::ErrorEstimate, b: &factor::ErrorEstimate| {
            2.0 * a.std_error.hypot(b.std_error)
        };
        for k in 0..2 {
            assert!(
                errs[k + 1].value < errs[k].value + margin(&errs[k], &errs[k + 1]),
                "{}: rises from {}² to {}²: {shown:?}",
                s.key(),
                8 << k,
                16 << k
            );
        }
        assert!(
            errs[2].value < errs[0].value - margin(&errs[0], &errs[2]),
            "{}: 32² not below 8²: {shown:?}",
            s.key()
        );
        assert!(errs[2].value < 0.6, "{}: {shown:?}", s.key());
    }
}

#[test]
fn reciprocal_exactly_and_nothing_negative_or_nan_where_f_is_zero() {
    // Specular-only Phong: f = 0 wherever r·ωo ≤ 0, so much of the domain is a zero.
    let mut m = Material::new(BrdfKind::Phong);
    m.params.set(ParamName::Kd, 0.0).unwrap();
    m.params.set(ParamName::N, 20.0).unwrap();
    let f = factor::factor(&m, &Options::new(16)).unwrap();
    let mut zeros = 0;
    for k in 0..20_000 {
        let (wi, wo) = dirs(k);
        let (a, b) = (f.eval(wi, wo), f.eval(wo, wi));
        assert_eq!(a, b, "not reciprocal at {wi} {wo}");
        assert!(a.is_finite() && a >= 0.0, "{a} at {wi} {wo}");
        if Source::eval(&m, wi, wo) == 0.0 {
            // Without the floor, ln 0 = −∞ would make the maps non-finite (an error).
            zeros += 1;
        }
        // Below the horizon: exactly 0.
        let below = DVec3::new(wi.x, wi.y, -wi.z);
        assert_eq!(f.eval(below, wo), 0.0);
        assert_eq!(f.eval(wo, below), 0.0);
    }
    assert!(
        zeros > 1000,
        "only {zeros} pairs with f = 0: the test checks nothing"
    );
}

#[test]
fn cache_round_trips_and_bad_options_are_named() {
    let dir = tempfile::tempdir().unwrap();
    // Only this test in this process uses the cache directory.
    burnish::cache::set_cache_dir(Some(dir.path().to_path_buf()));
    let m = Material::new(BrdfKind::Ward);
    let opt = Options::new(8);
    let (a, cached_a) = factor::factor_cached(&m, &opt).unwrap();
    let (b, cached_b) = factor::factor_cached(&m, &opt).unwrap();
    assert!(!cached_a && cached_b);
    assert_eq!(
        (a.ln_alpha, &a.ln_p, &a.ln_q),
        (b.ln_alpha, &b.ln_p, &b.ln_q)
    );
    assert!(factor::cache_path(&m, &opt)
        .unwrap()
        .starts_with(dir.path()));
    burnish::cache::set_cache_dir(None);
    assert_eq!(factor::cache_path(&m, &opt), None, "no directory, no cache");
    let e = factor::factor(&m, &Options::new(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("map size 1"), "{e}");
    let e = factor::factor(
        &m,
        &Options {
            smoothness: f64::NAN,
            ..opt
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("smoothness"), "{e}");
    struct Zero;
    impl Source for Zero {
        fn eval(&self, _: DVec3, _: DVec3) -> f64 {
            0.0
        }
        fn key(&self) -> String {
            "zero".into()
        }
    }
    let e = factor::factor(&Zero, &opt).unwrap_err().to_string();
    assert!(e.contains("zero at every sampled pair"), "{e}");
}

fn iso_blinn() -> Material {
    let mut m = Material::new(BrdfKind::BlinnPhong);
    m.params.set(ParamName::N, 40.0).unwrap();
    m
}

#[test]
fn merl_tables_round_trip_and_factor() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("blinn.binary");
    let m = iso_blinn();
    let table = Merl::tabulate(|wi, wo| m.eval(wi, wo), "blinn");
    table.write(&path).unwrap();
    let read = Merl::read(&path).unwrap();
    assert_eq!(read.data, table.data);
    assert_eq!(
        std::fs::metadata(&path).unwrap().len() as usize,
        12 + 3 * merl::LEN * 8
    );
    // Bin centres look up their own bin: the analytic value, per channel.
    for (ih, id, ip) in [
        (0, 0, 0),
        (3, 10, 17),
        (40, 60, 179),
        (89, 5, 90),
        (12, 80, 44),
    ] {
        let (wi, wo) = merl::bin_centre(ih, id, ip);
        if wi.z <= 0.0 || wo.z <= 0.0 {
            continue;
        }
        assert_eq!(merl::index(wi, wo), ip + 180 * (id + 90 * ih));
        let (got, want) = (read.eval(wi, wo), m.eval(wi, wo));
        assert!(
            (got - want).abs().max_element() <= 1e-12 * want.max_element(),
            "{got} vs {want}"
        );
    }
    // Nearest-bin lookup of an isotropic BRDF stays close to it away from the bins.
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..20_000 {
        let (wi, wo) = dirs(k);
        let (a, b) = (read.eval(wi, wo).x, m.eval(wi, wo).x);
        num += (a - b) * (a - b) * wi.z * wo.z;
        den += b * b * wi.z * wo.z;
    }
    let e = (num / den).sqrt();
    assert!(e < 0.1, "nearest-bin error {e}");
    // And it factors (an isotropic lobe about ωh is nearly q(ωh) alone).
    let f: Factorization = factor::factor(&read, &Options::new(16)).unwrap();
    let e = factor::relative_error(&read, &f, 1 << 16);
    assert!(e < 0.2, "factoring the table: {e}");

    // Bad files are named.
    let short = dir.path().join("short.binary");
    std::fs::write(
        &short,
        [90i32, 90, 180]
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let e = Merl::read(&short).unwrap_err().to_string();
    assert!(e.contains("short.binary") && e.contains("expected"), "{e}");
    let dims = dir.path().join("dims.binary");
    std::fs::write(
        &dims,
        [90i32, 90, 360]
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let e = Merl::read(&dims).unwrap_err().to_string();
    assert!(e.contains("dimensions [90, 90, 360]"), "{e}");
}

fn burnish(args: &[&str], cache: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_burnish"))
        .args(args)
        .env("BURNISH_CACHE_DIR", cache)
        .output()
        .unwrap()
}

#[test]
fn cli_writes_the_maps_scale_and_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ward8");
    let o = burnish(
        &[
            "brdf",
            "factor",
            "--brdf",
            "ward",
            "--param",
            "alpha_x=0.2",
            "--size",
            "8",
            "--output",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for map in ["p.exr", "q.exr"] {
        let img = image::open(out.join(map)).unwrap().into_rgba32f();
        assert_eq!(img.dimensions(), (8, 8));
        let max = img.pixels().map(|p| p.0[0]).fold(0.0f32, f32::max);
        assert!((max - 1.0).abs() < 1e-6, "{map}: max {max}");
        assert!(img.pixels().all(|p| p.0[0] > 0.0 && p.0[0].is_finite()));
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("factor.json")).unwrap()).unwrap();
    let (alpha, err) = (
        json["alpha"].as_f64().unwrap(),
        json["relative_error"].as_f64().unwrap(),
    );
    assert!(alpha > 0.0 && err > 0.0 && err < 1.0, "{json}");
    assert!(
        stdout.contains(&format!("relative error {err:.4e}")),
        "{stdout}"
    );
    // The same factorization again comes from the cache.
    let o = burnish(
        &[
            "brdf",
            "factor",
            "--brdf",
            "ward",
            "--param",
            "alpha_x=0.2",
            "--size",
            "8",
            "--output",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("(cached)"));

    for (args, word) in [
        (vec!["--brdf", "ward", "--size", "1"], "map size 1"),
        (
            vec!["--brdf", "nope", "--size", "8"],
            "poulin_fournier, merl",
        ),
        (vec!["--brdf", "merl", "--size", "8"], "--table"),
        (
            vec!["--brdf", "poulin_fournier", "--param", "h=2", "--size", "8"],
            "parameter h = 2",
        ),
    ] {
        let mut a = vec!["brdf", "factor", "--output", out.to_str().unwrap()];
        a.extend(args);
        let o = burnish(&a, dir.path());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(word),
            "{a:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// The band/two-level preconditioner of the solver (src/factor/mod.rs) on the case that
/// made the Jacobi-preconditioned CG slow: Ward–GMD, whose weighted highlight pairs and
/// steep horizon leave CG thousands of iterations at 128² (1408 at 64² with Jacobi). At
/// 64² the preconditioned solve must reach the default tolerance (10⁻⁷) in at most 200:
/// measured 186 with p's mirror band two rows wide, 214 with the one-row band it
/// replaced, so a return to that fails here.
#[test]
fn preconditioned_cg_needs_few_iterations_for_ward_gmd() {
    let m = Material::new(BrdfKind::WardGmd);
    // The log-space solve alone, with the smoothness weight it was measured with (10⁻³
    // before the weight was scaled by ((N − 1)/7)²).
    let o = Options {
        refine: 0,
        smoothness: 1e-3 / (63.0f64 / 7.0).powi(2),
        ..Options::new(64)
    };
    let f = factor::factor(&m, &o).unwrap();
    assert!(
        f.residual <= o.tolerance && f.iterations <= 200,
        "{} iterations, residual {:e}",
        f.iterations,
        f.residual
    );
}

/// The Gauss–Newton refinement (`Options::refine`) aims at the linear cos-weighted
/// error: measured on independent pairs (not the fit's own), three steps lower it for
/// Ward (measured 0.1195 → 0.1039 at 16², 2¹⁶ error pairs) and Poulin–Fournier
/// (0.358 → 0.222), and an exactly factored BRDF stays recovered to 1e-4.
#[test]
fn refinement_lowers_the_linear_error_on_independent_pairs() {
    let refined = Options::new;
    let plain = |n| Options {
        refine: 0,
        ..Options::new(n)
    };
    let exact = factor::factor(&Exact, &refined(16)).unwrap();
    let e = factor::relative_error(&Exact, &exact, 1 << 16);
    assert!(e < 1e-4, "exact form refined: {e}");
    let ward = Material::new(BrdfKind::Ward);
    let pf = PoulinFournier::default();
    for (name, s, ratio) in [
        ("ward", &ward as &dyn Source, 0.95),
        ("poulin_fournier", &pf as &dyn Source, 0.8),
    ] {
        let plain = factor::factor(s, &plain(16)).unwrap();
        let better = factor::factor(s, &refined(16)).unwrap();
        let (e0, e1) = (
            factor::relative_error(s, &plain, 1 << 16),
            factor::relative_error(s, &better, 1 << 16),
        );
        println!("{name} 16²: error {e0:.4} → {e1:.4} refined");
        assert!(e1 < ratio * e0, "{name}: {e0} → {e1}");
    }
}

/// The mixture estimate of the error (`factor::error`) against an independent method: a
/// deterministic product midpoint rule in (cos θ, φ) for both directions (96 × 96 per
/// direction, 85 million pairs), on Ward with broad lobes (αx 0.4, αy 0.5, so the rule
/// resolves them) factored at 8². They must agree within three standard errors plus 1 %
/// of the rule's own error.
#[test]
fn error_estimate_matches_a_product_quadrature() {
    let mut m = Material::new(BrdfKind::Ward);
    m.params.set(ParamName::AlphaX, 0.4).unwrap();
    m.params.set(ParamName::AlphaY, 0.5).unwrap();
    let f = factor::factor(&m, &Options::new(8)).unwrap();
    let k = 96usize;
    let dirs: Vec<DVec3> = (0..k * k)
        .map(|j| {
            // cos θ uniform: dω = d(cos θ) dφ, and the cos θ weight is the midpoint's.
            let c = ((j / k) as f64 + 0.5) / k as f64;
            let phi = std::f64::consts::TAU * ((j % k) as f64 + 0.5) / k as f64;
            let s = (1.0 - c * c).sqrt();
            DVec3::new(s * phi.cos(), s * phi.sin(), c)
        })
        .collect();
    let (mut num, mut den) = (0.0, 0.0);
    for wo in &dirs {
        for wi in &dirs {
            let (a, b) = (m.eval(*wi, *wo).x, f.eval(*wi, *wo));
            let w = wi.z * wo.z;
            num += (b - a) * (b - a) * w;
            den += a * a * w;
        }
    }
    let rule = (num / den).sqrt();
    let e = factor::estimate(&m, &f, 1 << 18);
    println!(
        "quadrature {rule:.5}, estimate {:.5} ± {:.5}",
        e.value, e.std_error
    );
    assert!(
        (e.value - rule).abs() < 3.0 * e.std_error + 0.01 * rule,
        "estimate {} ± {} against the quadrature's {rule}",
        e.value,
        e.std_error
    );
}

/// For Ward–GMD, whose values grow without bound towards grazing, the estimate
/// converges: four independent point sets of 2¹⁸ pairs agree with each other within
/// four combined standard errors, and the standard error is below 5 % of the value. (The
/// cosine-pair estimate it replaced read 0.26, 1.19 and 0.80 for one 32² fit with 2¹⁸,
/// 2²² and 2²⁴ pairs.)
#[test]
fn error_estimate_converges_for_ward_gmd() {
    let m = Material::new(BrdfKind::WardGmd);
    let f = factor::factor(&m, &Options::new(32)).unwrap();
    let e: Vec<factor::ErrorEstimate> = (1..=4)
        .map(|seed| factor::error::estimate_seeded(&m, &f, 1 << 18, seed))
        .collect();
    println!("{e:?}");
    for a in &e {
        assert!(a.std_error < 0.05 * a.value, "{a:?}");
        for b in &e {
            assert!(
                (a.value - b.value).abs() < 4.0 * a.std_error.hypot(b.std_error),
                "{a:?} vs {b:?}"
            );
        }
    }
}
