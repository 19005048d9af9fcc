//! Relative error and time of factoring each BRDF against map size (docs/factorization.md).
//! `cargo run --release --example factor_sweep -- [SIZES] [NAMES]`, env `SMOOTH`, `VW`, `TOL` (CG tolerance), `PAIRS` (pairs per texel),
//! `TRACE` (set: also the error at the first iterate below each relative residual 10^(−k/2), one line per case).

use std::time::Instant;

use burnish::factor::{self, Options};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let sizes: Vec<usize> = args
        .get(1)
        .map(|s| s.split(',').map(|v| v.parse().unwrap_or(8)).collect())
        .unwrap_or_else(|| vec![8, 16, 32, 64, 128]);
    let names: Vec<String> = args
        .get(2)
        .map(|s| s.split(',').map(String::from).collect())
        .unwrap_or_else(|| {
            let mut v: Vec<String> = burnish::brdf::BrdfKind::ALL
                .iter()
                .map(|k| k.name().to_string())
                .collect();
            v.push("poulin_fournier".into());
            v
        });
    let smooth: Option<f64> = std::env::var("SMOOTH").ok().and_then(|v| v.parse().ok());
    let vw: Option<i32> = std::env::var("VW").ok().and_then(|v| v.parse().ok());
    let tol: Option<f64> = std::env::var("TOL").ok().and_then(|v| v.parse().ok());
    let pairs: Option<usize> = std::env::var("PAIRS").ok().and_then(|v| v.parse().ok());
    println!(
        "| BRDF | {} |",
        sizes
            .iter()
            .map(|n| format!("{n}²"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    for name in &names {
        let src = factor::source_from_cli(name, &[], None)?;
        let mut cells = Vec::new();
        for &n in &sizes {
            let mut opt = Options::new(n);
            if let Some(t) = tol {
                opt.tolerance = t;
            }
            if let Some(p) = pairs {
                // Pairs per texel: M = PAIRS · N², at least 65,536.
                opt.pairs = (p * n * n).max(1 << 16);
            }
            if let Some(s) = smooth {
                opt.smoothness = s;
            }
            if let Some(v) = vw {
                opt.value_weight = v;
            }
            let trace = std::env::var_os("TRACE").is_some();
            let mut next = 1;
            let mut points = Vec::new();
            let mut monitor = |it: usize, x: &[f64], res: f64| {
                if !trace || res > 10f64.powf(-(next as f64) / 2.0) {
                    return;
                }
                while res <= 10f64.powf(-(next as f64) / 2.0) {
                    next += 1;
                }
                let nn = n * n;
                let f = factor::Factorization {
                    size: n,
                    ln_alpha: 0.0,
                    ln_p: x[..nn].to_vec(),
                    ln_q: x[nn..].to_vec(),
                    iterations: it,
                    residual: res,
                };
                let e = factor::relative_error(src.as_ref(), &f, factor::ERROR_PAIRS);
                points.push(format!("{res:.0e}: {it} it {e:.5}"));
            };
            let t = Instant::now();
            let f = factor::factor_monitored(src.as_ref(), &opt, &mut monitor)?;
            let secs = t.elapsed().as_secs_f64();
            let e = factor::relative_error(src.as_ref(), &f, factor::ERROR_PAIRS);
            if trace {
                println!("trace {name} {n}²: {}", points.join(", "));
            }
            cells.push(format!("{e:.4} ({secs:.1} s, {} it)", f.iterations));
        }
        println!("| {name} | {} |", cells.join(" | "));
    }
    Ok(())
}
