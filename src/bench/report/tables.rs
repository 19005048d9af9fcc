//! The tables: `results.csv` (every case, every figure a column) and the Markdown
//! tables of every case and of setup times.

use std::fmt::Write as _;
use std::path::Path;

use super::{io, sig};
use crate::bench::harness::{CaseResult, Results};
use crate::{Error, Result};

/// Every case as CSV, one row each, every figure a column.
pub fn write_csv(results: &Results, path: &Path) -> Result<()> {
    let csv_err = |e: csv::Error| Error::InvalidArgument(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    w.write_record([
        "index",
        "matrix",
        "scene",
        "size",
        "brdf",
        "brdf_label",
        "anisotropy",
        "lighting",
        "strategy",
        "samples",
        "lod_bias",
        "reference_samples",
        "gpu_ms_median",
        "gpu_ms_min",
        "gpu_ms_max",
        "gpu_ms_stdev",
        "wall_ms_median",
        "pipeline_ms",
        "setup_ms",
        "rmse",
        "rel_mse",
        "rel_rmse",
        "rel_rmse_box3",
        "reference_noise",
        "psnr_db",
        "max_abs",
        "frac_above",
        "threshold",
        "pixels",
        "roofline_gflops",
        "flops_per_pixel",
        "fraction_of_peak",
        "binding_ceiling",
        "fraction_of_ceiling",
        "predicted_ms",
    ])
    .map_err(csv_err)?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for c in &results.cases {
        let e = &c.errors;
        w.write_record([
            c.index.to_string(),
            c.matrix.clone(),
            c.scene.clone(),
            c.size.to_string(),
            c.brdf.name().to_string(),
            c.brdf_label.clone(),
            opt(c.anisotropy),
            c.lighting.clone(),
            c.strategy_name().to_string(),
            c.samples.to_string(),
            opt(c.lod_bias.map(f64::from)),
            c.reference_samples.map_or(String::new(), |v| v.to_string()),
            format!("{}", c.gpu_ms.median),
            format!("{}", c.gpu_ms.min),
            format!("{}", c.gpu_ms.max),
            format!("{}", c.gpu_ms.stdev),
            format!("{}", c.wall_ms.median),
            opt(c.pipeline_ms),
            format!("{}", c.setup_ms),
            format!("{}", e.rmse),
            format!("{}", e.rel_mse),
            format!("{}", e.rel_rmse),
            opt(e.rel_rmse_box3),
            opt(c.reference_noise),
            opt(e.psnr_db),
            format!("{}", e.max_abs),
            format!("{}", e.frac_above),
            format!("{}", e.threshold),
            e.pixels.to_string(),
            opt(c.roofline_gflops),
            opt(c.flops_per_pixel),
            opt(c.fraction_of_peak),
            c.binding_ceiling
                .map_or(String::new(), |b| b.name().to_string()),
            opt(c.fraction_of_ceiling),
            opt(c.predicted_ms),
        ])
        .map_err(csv_err)?;
    }
    w.flush().map_err(io(path))
}

/// N as the tables show it: `–` for cases that take no samples.
pub fn n_text(c: &CaseResult) -> String {
    if c.samples == 0 {
        "–".into()
    } else {
        c.samples.to_string()
    }
}

/// The table of every case.
pub fn cases_table(cases: &[&CaseResult]) -> String {
    let mut s = String::from(
        "| matrix | lighting | BRDF | strategy | N | bias | GPU ms (median) | min–max | wall ms | % of peak | bound by | % of it | predicted ms | RMSE | rel. MSE | rel. RMSE | rel. RMSE 3×3 box | ref. noise (⚠: rel. RMSE < 2×) | PSNR dB | max abs | frac > thr |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for c in cases {
        let e = &c.errors;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2}–{:.2} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3} |",
            c.matrix,
            c.lighting,
            c.brdf_label,
            c.strategy_name(),
            n_text(c),
            c.lod_bias.map_or("–".into(), |b| format!("{b}")),
            c.gpu_ms.median,
            c.gpu_ms.min,
            c.gpu_ms.max,
            c.wall_ms.median,
            c.fraction_of_peak
                .map_or("–".into(), |f| format!("{:.1}", 100.0 * f)),
            c.binding_ceiling.map_or("–", |b| b.name()),
            c.fraction_of_ceiling
                .map_or("–".into(), |f| format!("{:.1}", 100.0 * f)),
            c.predicted_ms.map_or("–".into(), |p| format!("{p:.2}")),
            sig(e.rmse),
            sig(e.rel_mse),
            sig(e.rel_rmse),
            e.rel_rmse_box3.map_or("–".into(), sig),
            // The reference's own noise: an error below twice it is not resolved.
            c.reference_noise.map_or("–".into(), |n| if e.rel_rmse < 2.0 * n {
                format!("{} ⚠", sig(n))
            } else {
                sig(n)
            }),
            e.psnr_db.map_or("∞".into(), |p| format!("{p:.1}")),
            sig(e.max_abs),
            e.frac_above
        );
    }
    s
}

/// Pipeline-creation and setup times, one row per strategy.
pub fn setup_table(results: &Results) -> String {
    let mut s = String::from(
        "| strategy | pipeline creation ms (driver) | renderer setup ms (compile + create) |\n|---|---:|---:|\n",
    );
    let mut seen = Vec::new();
    for c in &results.cases {
        if seen.contains(&c.strategy) {
            continue;
        }
        seen.push(c.strategy);
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} |",
            c.strategy_name(),
            c.pipeline_ms.map_or("–".into(), |p| format!("{p:.1}")),
            c.setup_ms
        );
    }
    s
}
