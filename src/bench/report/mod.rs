//! What a suite run leaves under `--out`, one module per product: [`tables`]
//! (`results.csv` and the Markdown tables), [`figures`] (`plots/*.png`, `grids/*.png`),
//! [`findings`] (what the run shows, each computed once), [`fis`] (the FIS variants'
//! section), [`markdown`] (`report.md`
//! and, with `--write-docs`, `docs/results.md`), [`html`] (`index.html`) and
//! [`compare`] (`--compare`: this run against an earlier one).

pub mod compare;
pub mod figures;
pub mod findings;
pub mod fis;
pub mod html;
pub mod markdown;
pub mod tables;

use std::path::{Path, PathBuf};

pub use figures::Figure;

use super::harness::{CaseResult, Images, Results};
use crate::pass::environment::Strategy;
use crate::{Error, Result};

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Cases whose lod bias is the default (or not applicable), for the strategy figures.
fn default_bias(c: &CaseResult) -> bool {
    c.lod_bias
        .is_none_or(|b| b == crate::pass::environment::DEFAULT_LOD_BIAS)
}

/// (matrix, scene, lighting, brdf_label) → its cases, in first-seen order.
fn groups(results: &Results) -> Vec<(String, Vec<&CaseResult>)> {
    let mut out: Vec<(String, Vec<&CaseResult>)> = Vec::new();
    for c in &results.cases {
        let k = super::harness::group_key(&c.matrix, &c.scene, &c.lighting, &c.brdf_label);
        match out.iter_mut().find(|(g, _)| *g == k) {
            Some((_, v)) => v.push(c),
            None => out.push((k, vec![c])),
        }
    }
    out
}

/// The cases of `strategy` at the default lod bias, by N.
fn find<'a>(cases: &[&'a CaseResult], strategy: Strategy) -> Vec<&'a CaseResult> {
    let mut v: Vec<&CaseResult> = cases
        .iter()
        .copied()
        .filter(|c| c.strategy == Some(strategy) && default_bias(c))
        .collect();
    v.sort_by_key(|c| c.samples);
    v
}

/// A figure with about four significant digits, for tables and sentences.
fn sig(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 0.01 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// Writes `results.csv`, the figures, `report.md` and `index.html` under `out`.
pub fn write_all(results: &Results, images: &Images, out: &Path) -> Result<Vec<Figure>> {
    tables::write_csv(results, &out.join("results.csv"))?;
    let figures = figures::write(results, images, out)?;
    let md = markdown::report(results, &figures, "");
    let p = out.join("report.md");
    std::fs::write(&p, &md).map_err(io(&p))?;
    let p = out.join("index.html");
    std::fs::write(
        &p,
        html::page(&md, &format!("burnish bench: {}", results.suite.name)),
    )
    .map_err(io(&p))?;
    Ok(figures)
}

/// Writes `docs/results.md` (findings and figures of this run) and copies the figures
/// it shows into `docs/results/`. Returns the paths written.
pub fn write_docs(
    results: &Results,
    figures: &[Figure],
    out: &Path,
    docs: &Path,
    command: &str,
) -> Result<Vec<PathBuf>> {
    let fig_dir = docs.join("results");
    std::fs::create_dir_all(&fig_dir).map_err(io(&fig_dir))?;
    let mut written = Vec::new();
    let shown: Vec<Figure> = figures.iter().filter(|f| !f.detail).cloned().collect();
    let mut copied = Vec::new();
    for f in &shown {
        let name = Path::new(&f.path)
            .file_name()
            .map_or_else(|| f.path.clone(), |n| n.to_string_lossy().into_owned());
        let dst = fig_dir.join(&name);
        std::fs::copy(out.join(&f.path), &dst).map_err(io(&dst))?;
        written.push(dst);
        copied.push(Figure {
            path: name,
            ..f.clone()
        });
    }
    let p = docs.join("results.md");
    let mut doc = markdown::docs(results, &copied, "results/", command);
    // `burnish bench factor` owns one section of the file; the suite keeps it.
    if let Some(kept) = std::fs::read_to_string(&p)
        .ok()
        .as_deref()
        .and_then(crate::bench::factor::keep_section)
    {
        doc = crate::bench::factor::splice(&doc, kept);
    }
    std::fs::write(&p, doc).map_err(io(&p))?;
    written.push(p);
    Ok(written)
}
