//! The Markdown documents: `report.md` (header, findings, figures, setup times, every
//! case) and `docs/results.md` (the same for the docs, with the figures it copies).

use std::fmt::Write as _;

use super::findings::Findings;
use super::fis::FisSection;
use super::tables::{cases_table, setup_table};
use super::Figure;
use crate::bench::harness::{CaseResult, Results};

/// How the figures were measured, for report headers.
pub fn method(results: &Results) -> String {
    format!(
        "GPU time: timestamps around the shading pass, median (and min–max) of {runs} runs after one warm-up; \
         wall time: the whole frame call (G-buffer, shading, read-back). Errors over the object's pixels against \
         each case's reference (environment: MIS with the suite's `reference_samples` per pixel, cached on disk; \
         point lights: the f64 CPU evaluation of the same lights): RMSE of linear radiance, relative MSE \
         Σ(x−ref)²/Σref² and its square root (relative RMSE, the plots' y axis), PSNR of the tone-mapped images \
         (the PNG tone map, Reinhard + sRGB), maximum absolute error, and the fraction of pixels whose relative \
         error ‖x−ref‖/max(‖ref‖, 10⁻³) exceeds {thr}. % of peak: the object's pixels × the pass's FLOPs per \
         pixel (counted from the naga IR of the specialized variant, src/bench/roofline.rs) / the median GPU time, \
         against the attainable FLOP/s of dependent FMA chains measured on the same device at the start of the \
         run ({peak}). Bound by, % of it, predicted ms: the cost model of the frame plan (src/plan/cost.rs, \
         docs/roofline.md): the pass's arithmetic, integer ops, transcendentals, texture samples and memory reads per pixel, \
         each at the rate its microbenchmark measured at the start of the run ({ceil}; where a case carries its own \
         ceilings in results.json, measured just before and after its frames, at their harmonic mean); the largest term is the \
         ceiling that binds, its share of the median GPU time the fraction attained, the sum of the terms over \
         the object's pixels the predicted time.",
        runs = results.suite.runs,
        thr = results.suite.threshold,
        peak = results
            .roofline
            .as_ref()
            .and_then(|r| r.get("gflops"))
            .and_then(|g| g.as_f64())
            .map_or("not measured".into(), |g| format!("{g:.1} GFLOP/s")),
        ceil = results
            .roofline
            .as_ref()
            .and_then(|r| r.get("ceilings"))
            .and_then(|c| serde_json::from_value::<crate::plan::cost::Ceilings>(c.clone()).ok())
            .map_or("not measured".into(), |c| format!(
                "{:.2} G transcendentals/s, {:.2} G integer ops/s, {:.3} G trilinear texture samples/s, {:.3} G level-0 texture samples/s, \
                 {:.3} G dependent and {:.3} G independent memory reads/s, {:.3} G storage-image loads/s, {:.3} G storage-image stores/s, {:.3} G invocations/s; \
                 calibration {:.2}",
                c.transcendental_g, c.integer_g, c.texture_g, c.texture0_g, c.memory_g, c.memory_random_g, c.image_load_g, c.image_store_g,
                c.invocation_g,
                c.calibration
            ))
    )
}

/// How many references the run computed and how long they took.
fn reference_note(results: &Results) -> String {
    let computed: Vec<f64> = results
        .cases
        .iter()
        .filter_map(|c| c.reference_ms)
        .collect();
    let cached = results.cases.iter().filter(|c| c.reference_cached).count();
    format!(
        "References: {} computed in this run ({:.0} s of the total), {cached} read from the disk cache.",
        computed.len(),
        computed.iter().sum::<f64>() * 1e-3
    )
}

/// The figures, each as its caption and the image at `prefix` + its path (except the
/// FIS section's, which it shows itself).
fn figure_list(figures: &[Figure], prefix: &str) -> String {
    let mut s = String::new();
    for f in figures.iter().filter(|f| f.kind != super::fis::FIGURE_KIND) {
        let _ = writeln!(s, "{}\n\n![{}]({prefix}{})\n", f.caption, f.caption, f.path);
    }
    s
}

/// `report.md`: header, findings, figures (at `figure_prefix` + their paths), setup
/// times, every case.
pub fn report(results: &Results, figures: &[Figure], figure_prefix: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# burnish bench: {}\n", results.suite.name);
    let _ = writeln!(s, "{}\n", results.suite.description);
    let _ = writeln!(
        s,
        "Suite `{}`, {} of {} cases{}, {:.0} s. Machine: {}.\n",
        results.suite.source,
        results.cases.len(),
        results.total_cases,
        if results.complete {
            ""
        } else {
            " (incomplete)"
        },
        results.elapsed_s,
        results.machine.line()
    );
    if let Some(n) = &results.machine.note {
        let _ = writeln!(s, "Note: {n}\n");
    }
    let _ = writeln!(s, "{}\n", reference_note(results));
    for sk in &results.suite.skipped {
        let _ = writeln!(s, "Skipped: {sk}\n");
    }
    if let Some(e) = &results.error {
        let _ = writeln!(s, "**The run stopped early:** {e}\n");
    }
    let _ = writeln!(s, "{}\n", method(results));
    let _ = writeln!(s, "## Findings\n\n{}", Findings::of(results).markdown());
    if let Some(f) = FisSection::of(results) {
        let _ = writeln!(s, "{}", f.markdown(figures, figure_prefix));
    }
    let _ = writeln!(s, "## Figures\n");
    s.push_str(&figure_list(figures, figure_prefix));
    let _ = writeln!(s, "## Setup times\n\n{}", setup_table(results));
    let _ = writeln!(s, "## Every case\n");
    let all: Vec<&CaseResult> = results.cases.iter().collect();
    let _ = writeln!(s, "{}", cases_table(&all));
    s
}

/// `docs/results.md`: made by `command`; `figures` are the ones it shows, at
/// `figure_prefix` + their paths.
pub fn docs(results: &Results, figures: &[Figure], figure_prefix: &str, command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# What accuracy costs: results\n\n\
         Generated by `{command}` (what `scripts/bench.sh` runs) from the `{}` suite ({} of {} cases{}, {:.0} s); do not edit by hand — \
         rerun the command. Measured on {}.{} On a CPU driver such as lavapipe, GPU times depend on \
         whatever else the CPU runs: compare times within one run, not across runs.\n",
        results.suite.name,
        results.cases.len(),
        results.total_cases,
        if results.complete { "" } else { ", incomplete" },
        results.elapsed_s,
        results.machine.line(),
        results
            .machine
            .note
            .as_ref()
            .map_or(String::new(), |n| format!(" {n}"))
    );
    let _ = writeln!(s, "{}\n", reference_note(results));
    let _ = writeln!(s, "{}\n", method(results));
    let _ = writeln!(
        s,
        "The full tables, every figure and the raw numbers are in the run's output directory \
         (`report.md`, `index.html`, `results.json`, `results.csv`); the format of suites is in \
         [bench.md](bench.md).\n"
    );
    let _ = writeln!(s, "## Findings\n\n{}", Findings::of(results).markdown());
    if let Some(f) = FisSection::of(results) {
        let _ = writeln!(s, "{}", f.markdown(figures, figure_prefix));
    }
    let _ = writeln!(s, "## Figures\n");
    s.push_str(&figure_list(figures, figure_prefix));
    let _ = writeln!(s, "## Setup times\n\n{}", setup_table(results));
    let all: Vec<&CaseResult> = results.cases.iter().collect();
    let _ = writeln!(
        s,
        "<details><summary>every case</summary>\n\n{}\n</details>",
        cases_table(&all)
    );
    s
}
