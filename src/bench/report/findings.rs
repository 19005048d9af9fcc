//! The findings of a run: each computed once, by [`Findings::of`], from the same cases
//! as the tables, and then written both as one sentence per group ([`Findings::summary`])
//! and as its table ([`Findings::markdown`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{default_bias, find, groups, sig};
use crate::bench::harness::{CaseResult, Results};
use crate::pass::environment::Strategy;

/// What the findings compare at: named here, set by the suite.
#[derive(Clone, Debug)]
pub struct Params {
    /// FIS is compared to MC at each group's N nearest this, and beside prefiltering
    /// at exactly this N (the suite's `focus_samples`, default 40).
    pub focus_samples: u32,
    /// MIS is compared to FIS in the groups whose lighting name contains this.
    pub sun_lighting: &'static str,
}

impl Params {
    /// The parameters `results` was run with.
    pub fn of(results: &Results) -> Params {
        Params {
            focus_samples: results.suite.focus_samples,
            sun_lighting: "sun",
        }
    }
}

/// FIS at the focus N against MC in one group.
pub struct FisVsMc<'a> {
    /// The group key.
    pub key: String,
    /// Its lighting and BRDF.
    pub short: String,
    /// FIS at the N nearest the focus.
    pub fis: &'a CaseResult,
    /// MC's largest N.
    pub mc_last: &'a CaseResult,
    /// (N, GPU ms) where MC first reaches FIS's error, log–log interpolated.
    pub crossing: Option<(f64, f64)>,
}

/// Prefiltering's error as αx/αy grows, per (matrix, lighting, BRDF).
pub struct Sweep<'a> {
    /// Matrix, lighting, BRDF name.
    pub matrix: String,
    /// The lighting.
    pub lighting: String,
    /// The BRDF.
    pub brdf: &'static str,
    /// The prefiltered cases by anisotropy, each with FIS at the focus N if measured.
    pub points: Vec<(&'a CaseResult, Option<&'a CaseResult>)>,
}

/// `grid` against N in one group, with `mc` at the same N.
pub struct GridVsN<'a> {
    /// The group key.
    pub key: String,
    /// Its lighting and BRDF.
    pub short: String,
    /// grid by N, each with mc at that N.
    pub rows: Vec<(&'a CaseResult, Option<&'a CaseResult>)>,
}

/// MIS against FIS in one group under the sun.
pub struct MisVsFis<'a> {
    /// The group key.
    pub key: String,
    /// Its lighting and BRDF.
    pub short: String,
    /// MIS by N, with FIS at the same N and FIS's error interpolated at MIS's time.
    pub rows: Vec<(&'a CaseResult, Option<&'a CaseResult>, Option<f64>)>,
}

/// The errors `split` and `mis` are timed to (issue 15's 5% and 2% relative RMSE).
pub const SPLIT_TARGETS: [f64; 2] = [0.05, 0.02];

/// Where a strategy's error first falls to a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToError {
    /// N there, log–log interpolated between measured N.
    pub n: f64,
    /// GPU ms there, interpolated the same way.
    pub ms: f64,
    /// Its smallest measured N was already at or below the target, so `n` and `ms`
    /// are upper bounds.
    pub at_first: bool,
}

/// One target of [`SplitVsMis`]: the relative RMSE, then where `mis`, `split` and
/// `split_table` reach it.
pub type SplitRow = (f64, Option<ToError>, Option<ToError>, Option<ToError>);

/// `split` against `mis` (and `split_table`, its table estimator, where measured) in
/// one group: the N and time each needs to reach each of [`SPLIT_TARGETS`].
pub struct SplitVsMis<'a> {
    /// The group key.
    pub key: String,
    /// Its lighting and BRDF.
    pub short: String,
    /// `mis`'s largest N (what "not reached" means).
    pub mis_last: &'a CaseResult,
    /// `split`'s largest N.
    pub split_last: &'a CaseResult,
    /// Whether the group has `split_table` cases (else its columns are empty).
    pub table_measured: bool,
    /// Per target: the target, then `mis`, `split` and `split_table` there.
    pub rows: Vec<SplitRow>,
}

impl SplitVsMis<'_> {
    /// How many times faster `split` reaches `row`'s target than `mis`: `(ratio, bound)`
    /// with bound `">"` when `mis` does not reach it (its last time is a lower bound) or
    /// `"≥"` when `split` was below it at its smallest N; `None` when `split` does not
    /// reach it.
    pub fn speedup(&self, mis: Option<ToError>, split: Option<ToError>) -> Option<(f64, &str)> {
        let split = split?;
        Some(match mis {
            Some(m) => (m.ms / split.ms, if split.at_first { "≥ " } else { "" }),
            None => (self.mis_last.gpu_ms.median / split.ms, "> "),
        })
    }
}

/// Where `cases` (one strategy, by N) first reach `target`.
fn to_error(cases: &[&CaseResult], target: f64) -> Option<ToError> {
    let pts: Vec<(f64, f64, f64)> = cases
        .iter()
        .map(|c| (f64::from(c.samples), c.errors.rel_rmse, c.gpu_ms.median))
        .collect();
    let at_first = pts.first().is_some_and(|p| p.1 <= target);
    crossing(&pts, target).map(|(n, ms)| ToError { n, ms, at_first })
}

/// Every finding of a run.
pub struct Findings<'a> {
    /// What they compare at.
    pub params: Params,
    /// Per group with FIS and ≥ 2 MC cases.
    pub fis_vs_mc: Vec<FisVsMc<'a>>,
    /// Per anisotropy sweep (≥ 2 distinct αx/αy).
    pub sweeps: Vec<Sweep<'a>>,
    /// Every prefiltered case, with FIS at the focus N if measured.
    pub per_brdf: Vec<(&'a CaseResult, Option<&'a CaseResult>)>,
    /// Per group with ≥ 2 grid cases.
    pub grid: Vec<GridVsN<'a>>,
    /// Per sun group with ≥ 2 MIS and FIS cases.
    pub mis_vs_fis: Vec<MisVsFis<'a>>,
    /// Per group with ≥ 2 split and ≥ 2 MIS cases.
    pub split_vs_mis: Vec<SplitVsMis<'a>>,
}

/// Log–log interpolation of (N, time) at the point where `pts` = (N, error, time),
/// sorted by N, first falls to `target`; the first point if it is already there.
fn crossing(pts: &[(f64, f64, f64)], target: f64) -> Option<(f64, f64)> {
    if let Some(first) = pts.first() {
        if first.1 <= target {
            return Some((first.0, first.2));
        }
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b.1 <= target {
            let t = (target.ln() - a.1.ln()) / (b.1.ln() - a.1.ln());
            let lerp = |u: f64, v: f64| (u.ln() + t * (v.ln() - u.ln())).exp();
            return Some((lerp(a.0, b.0), lerp(a.2, b.2)));
        }
    }
    None
}

/// y at x on the log–log polyline `pts`, `None` outside its range.
fn interp_loglog(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = pts.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (a.0 <= x && x <= b.0 && a.0 > 0.0 && b.0 > a.0).then(|| {
            let t = (x.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
            (a.1.ln() + t * (b.1.ln() - a.1.ln())).exp()
        })
    })
}

fn short_group(cases: &[&CaseResult]) -> String {
    cases.first().map_or_else(String::new, |c| {
        format!("{} / {}", c.lighting, c.brdf_label)
    })
}

fn param(label: &str, key: &str) -> String {
    label
        .split_whitespace()
        .find_map(|kv| kv.strip_prefix(&format!("{key}=")))
        .unwrap_or("–")
        .to_string()
}

fn psnr(c: &CaseResult) -> String {
    c.errors.psnr_db.map_or("∞".into(), |p| format!("{p:.1}"))
}

impl<'a> Findings<'a> {
    /// Computes every finding of `results`.
    pub fn of(results: &'a Results) -> Findings<'a> {
        let params = Params::of(results);
        let focus = params.focus_samples;
        // The FIS variants' matrices have their own section (super::fis).
        let gs: Vec<(String, Vec<&CaseResult>)> = groups(results)
            .into_iter()
            .filter(|(_, cases)| cases.iter().all(|c| !super::fis::owns(&c.matrix)))
            .collect();
        // FIS at exactly the focus N in the same matrix, lighting and BRDF as `c`.
        let fis_at_focus = |c: &CaseResult| {
            results.cases.iter().find(|d| {
                d.strategy == Some(Strategy::Fis)
                    && d.samples == focus
                    && default_bias(d)
                    && d.matrix == c.matrix
                    && d.lighting == c.lighting
                    && d.brdf_label == c.brdf_label
            })
        };
        let mut fis_vs_mc = Vec::new();
        for (key, cases) in &gs {
            let (fis, mc) = (find(cases, Strategy::Fis), find(cases, Strategy::Mc));
            let Some(&f) = fis.iter().min_by_key(|c| c.samples.abs_diff(focus)) else {
                continue;
            };
            let (true, Some(&mc_last)) = (mc.len() >= 2, mc.last()) else {
                continue;
            };
            let pts: Vec<(f64, f64, f64)> = mc
                .iter()
                .map(|c| (f64::from(c.samples), c.errors.rel_rmse, c.gpu_ms.median))
                .collect();
            fis_vs_mc.push(FisVsMc {
                key: key.clone(),
                short: short_group(cases),
                fis: f,
                mc_last,
                crossing: crossing(&pts, f.errors.rel_rmse),
            });
        }
        let mut by_sweep: BTreeMap<(String, String, &'static str), Vec<&CaseResult>> =
            BTreeMap::new();
        for c in results
            .cases
            .iter()
            .filter(|c| c.strategy == Some(Strategy::Prefiltered) && c.anisotropy.is_some())
        {
            by_sweep
                .entry((c.matrix.clone(), c.lighting.clone(), c.brdf.name()))
                .or_default()
                .push(c);
        }
        let mut sweeps = Vec::new();
        for ((matrix, lighting, brdf), mut v) in by_sweep {
            let mut ratios: Vec<u64> = v
                .iter()
                .filter_map(|c| c.anisotropy.map(|a| (a * 1e6) as u64))
                .collect();
            ratios.sort_unstable();
            ratios.dedup();
            if ratios.len() < 2 {
                continue;
            }
            v.sort_by(|a, b| {
                a.anisotropy
                    .unwrap_or(0.0)
                    .total_cmp(&b.anisotropy.unwrap_or(0.0))
            });
            sweeps.push(Sweep {
                matrix,
                lighting,
                brdf,
                points: v.into_iter().map(|c| (c, fis_at_focus(c))).collect(),
            });
        }
        let per_brdf = results
            .cases
            .iter()
            .filter(|c| c.strategy == Some(Strategy::Prefiltered))
            .map(|c| (c, fis_at_focus(c)))
            .collect();
        let mut grid = Vec::new();
        let mut mis_vs_fis = Vec::new();
        let mut split_vs_mis = Vec::new();
        for (key, cases) in &gs {
            let (mis, split) = (find(cases, Strategy::Mis), find(cases, Strategy::Split));
            let table = find(cases, Strategy::SplitTable);
            if let (Some(&mis_last), Some(&split_last)) = (mis.last(), split.last()) {
                if mis.len() >= 2 && split.len() >= 2 {
                    split_vs_mis.push(SplitVsMis {
                        key: key.clone(),
                        short: short_group(cases),
                        mis_last,
                        split_last,
                        table_measured: table.len() >= 2,
                        rows: SPLIT_TARGETS
                            .iter()
                            .map(|&t| {
                                let tab = (table.len() >= 2).then(|| to_error(&table, t)).flatten();
                                (t, to_error(&mis, t), to_error(&split, t), tab)
                            })
                            .collect(),
                    });
                }
            }
        }
        for (key, cases) in &gs {
            let (g, mc) = (find(cases, Strategy::Grid), find(cases, Strategy::Mc));
            if g.len() >= 2 {
                grid.push(GridVsN {
                    key: key.clone(),
                    short: short_group(cases),
                    rows: g
                        .iter()
                        .map(|&c| (c, mc.iter().copied().find(|m| m.samples == c.samples)))
                        .collect(),
                });
            }
            if !cases
                .iter()
                .any(|c| c.lighting.contains(params.sun_lighting))
            {
                continue;
            }
            let (mis, fis) = (find(cases, Strategy::Mis), find(cases, Strategy::Fis));
            if mis.len() < 2 || fis.len() < 2 {
                continue;
            }
            let fpts: Vec<(f64, f64)> = fis
                .iter()
                .map(|c| (c.gpu_ms.median, c.errors.rel_rmse))
                .collect();
            mis_vs_fis.push(MisVsFis {
                key: key.clone(),
                short: short_group(cases),
                rows: mis
                    .iter()
                    .map(|&m| {
                        (
                            m,
                            fis.iter().copied().find(|f| f.samples == m.samples),
                            interp_loglog(&fpts, m.gpu_ms.median),
                        )
                    })
                    .collect(),
            });
        }
        Findings {
            params,
            fis_vs_mc,
            sweeps,
            per_brdf,
            grid,
            mis_vs_fis,
            split_vs_mis,
        }
    }

    /// One sentence per group and finding.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for x in &self.fis_vs_mc {
            let (f, g) = (x.fis, &x.short);
            match x.crossing {
                Some((n, t)) => {
                    let _ = writeln!(
                        s,
                        "- {g}: `mc` needs N ≈ {n:.0} to match `fis` at N = {} (rel. RMSE {}), {:.1}× its GPU time.",
                        f.samples,
                        sig(f.errors.rel_rmse),
                        t / f.gpu_ms.median
                    );
                }
                None => {
                    let last = x.mc_last;
                    let _ = writeln!(
                        s,
                        "- {g}: `mc` does not reach the error of `fis` at N = {} ({}) by N = {}: its error there is {} ({:.1}× larger), at {:.1}× the GPU time.",
                        f.samples,
                        sig(f.errors.rel_rmse),
                        last.samples,
                        sig(last.errors.rel_rmse),
                        last.errors.rel_rmse / f.errors.rel_rmse,
                        last.gpu_ms.median / f.gpu_ms.median
                    );
                }
            }
        }
        for w in &self.sweeps {
            let (Some((lo, flo)), Some((hi, fhi))) = (w.points.first(), w.points.last()) else {
                continue;
            };
            let fis = match (flo, fhi) {
                (Some(a), Some(b)) => format!(
                    " (`fis` at N = {}: {} → {})",
                    self.params.focus_samples,
                    sig(a.errors.rel_rmse),
                    sig(b.errors.rel_rmse)
                ),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "- {} / {} / {}: `prefiltered`'s error goes from {} at αx/αy = {:.0} to {} at {:.0}{fis}.",
                w.matrix,
                w.lighting,
                w.brdf,
                sig(lo.errors.rel_rmse),
                lo.anisotropy.unwrap_or(f64::NAN),
                sig(hi.errors.rel_rmse),
                hi.anisotropy.unwrap_or(f64::NAN),
            );
        }
        for x in self.grid.iter().filter(|x| x.rows.len() >= 3) {
            let rises = x
                .rows
                .windows(2)
                .filter(|w| w[1].0.errors.rel_rmse > w[0].0.errors.rel_rmse)
                .count();
            let Some((last, m)) = x.rows.last() else {
                continue;
            };
            let _ = writeln!(
                s,
                "- {}: `grid`'s error rises at {rises} of {} steps of N; at N = {} it is {}{}.",
                x.short,
                x.rows.len() - 1,
                last.samples,
                sig(last.errors.rel_rmse),
                m.map_or(String::new(), |m| format!(
                    " (`mc`: {})",
                    sig(m.errors.rel_rmse)
                ))
            );
        }
        for x in &self.mis_vs_fis {
            let same_n: Vec<String> = x
                .rows
                .iter()
                .filter(|(m, f, _)| f.is_some_and(|f| m.errors.rel_rmse < f.errors.rel_rmse))
                .map(|(m, _, _)| m.samples.to_string())
                .collect();
            let at_time: Vec<bool> = x
                .rows
                .iter()
                .filter_map(|(m, _, f)| f.map(|f| m.errors.rel_rmse < f))
                .collect();
            let wins = at_time.iter().filter(|&&w| w).count();
            let _ = writeln!(
                s,
                "- {}: at equal N, `mis` is more accurate than `fis` at N = {}; at equal GPU time it is more accurate at {wins} of the {} `mis` points that fall inside FIS's measured time range.",
                x.short,
                if same_n.is_empty() {
                    "none".to_string()
                } else {
                    same_n.join(", ")
                },
                at_time.len()
            );
        }
        for x in &self.split_vs_mis {
            let parts: Vec<String> = x
                .rows
                .iter()
                .map(|&(t, mis, split, _)| {
                    let at = |name: &str, e: Option<ToError>, last: &CaseResult| match e {
                        Some(e) if e.at_first => {
                            format!("`{name}` at its smallest N = {:.0} ({:.1} ms)", e.n, e.ms)
                        }
                        Some(e) => format!("`{name}` at N ≈ {:.0} ({:.1} ms)", e.n, e.ms),
                        None => format!(
                            "`{name}` not by N = {} ({})",
                            last.samples,
                            sig(last.errors.rel_rmse)
                        ),
                    };
                    let ratio = x.speedup(mis, split).map_or(String::new(), |(r, b)| {
                        format!(": `split` {b}{r:.1}× faster")
                    });
                    format!(
                        "{:.0}% {}, {}{ratio}",
                        t * 100.0,
                        at("mis", mis, x.mis_last),
                        at("split", split, x.split_last)
                    )
                })
                .collect();
            let _ = writeln!(
                s,
                "- {}: time to a relative RMSE of {}.",
                x.short,
                parts.join("; ")
            );
        }
        s
    }

    /// The summary and a table per finding.
    pub fn markdown(&self) -> String {
        let focus = self.params.focus_samples;
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.summary());
        let _ = writeln!(s, "### FIS at N ≈ {focus} against unfiltered MC\n");
        let _ = writeln!(
            s,
            "For each group: FIS's error at the N nearest {focus}, the N at which `mc` first reaches that error \
             (log–log interpolation between measured N), and the ratio of their GPU times.\n"
        );
        let _ = writeln!(
            s,
            "| group | FIS N | FIS rel. RMSE | FIS ms | mc N to match | mc ms there | time ratio mc/fis |\n|---|---:|---:|---:|---:|---:|---:|"
        );
        for x in &self.fis_vs_mc {
            let f = x.fis;
            let (n, t, ratio) = match x.crossing {
                Some((n, t)) => (
                    format!("{n:.0}"),
                    format!("{t:.2}"),
                    format!("{:.1}×", t / f.gpu_ms.median),
                ),
                None => (
                    format!(
                        "> {} (error there {})",
                        x.mc_last.samples,
                        sig(x.mc_last.errors.rel_rmse)
                    ),
                    "–".into(),
                    format!("> {:.1}×", x.mc_last.gpu_ms.median / f.gpu_ms.median),
                ),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2} | {n} | {t} | {ratio} |",
                x.key,
                f.samples,
                sig(f.errors.rel_rmse),
                f.gpu_ms.median
            );
        }
        if self.fis_vs_mc.is_empty() {
            let _ = writeln!(s, "| (no group has both fis and mc) | | | | | | |");
        }
        let _ = writeln!(s, "\n### Prefiltering against anisotropy\n");
        let _ = writeln!(
            s,
            "Relative RMSE of `prefiltered` (split-sum, bent normal) against the reference as αx/αy grows; \
             FIS at N = {focus} alongside where the suite has it.\n"
        );
        let _ = writeln!(
            s,
            "| matrix | lighting | BRDF | αx/αy | αx | αy | prefiltered rel. RMSE | prefiltered PSNR dB | fis N={focus} rel. RMSE |\n|---|---|---|---:|---:|---:|---:|---:|---:|"
        );
        for w in &self.sweeps {
            for (c, fis) in &w.points {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {} |",
                    c.matrix,
                    c.lighting,
                    w.brdf,
                    c.anisotropy.unwrap_or(f64::NAN),
                    param(&c.brdf_label, "alpha_x"),
                    param(&c.brdf_label, "alpha_y"),
                    sig(c.errors.rel_rmse),
                    psnr(c),
                    fis.map_or("–".into(), |f| sig(f.errors.rel_rmse))
                );
            }
        }
        if self.sweeps.is_empty() {
            let _ = writeln!(s, "| (no anisotropy sweep in this suite) | | | | | | | | |");
        }
        let _ = writeln!(s, "\n### Prefiltering per BRDF\n");
        let _ = writeln!(
            s,
            "| matrix | lighting | BRDF | prefiltered rel. RMSE | PSNR dB | frac > thr | fis N={focus} rel. RMSE |\n|---|---|---|---:|---:|---:|---:|"
        );
        for (c, fis) in &self.per_brdf {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.3} | {} |",
                c.matrix,
                c.lighting,
                c.brdf_label,
                sig(c.errors.rel_rmse),
                psnr(c),
                c.errors.frac_above,
                fis.map_or("–".into(), |f| sig(f.errors.rel_rmse))
            );
        }
        let _ = writeln!(s, "\n### Grid sampling against N\n");
        let _ = writeln!(
            s,
            "Relative RMSE of `grid` (N fixed stratified directions) and, for scale, `mc` at the same N.\n"
        );
        for x in &self.grid {
            let _ = writeln!(
                s,
                "{}:\n\n| N | grid rel. RMSE | grid ms | mc rel. RMSE |\n|---:|---:|---:|---:|",
                x.key
            );
            for (g, m) in &x.rows {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {} |",
                    g.samples,
                    sig(g.errors.rel_rmse),
                    g.gpu_ms.median,
                    m.map_or("–".into(), |m| sig(m.errors.rel_rmse))
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "### Time to an error: `split` against `mis`\n");
        let _ = writeln!(
            s,
            "For each group with both: the N at which each first reaches the relative RMSE (log–log \
             interpolation between measured N; \"≤\": already below it at its smallest N), its GPU time \
             there, and how many times faster `split` gets there than `mis`; `split_table` (the lights \
             sampled by their table) where the suite has it.\n"
        );
        let _ = writeln!(
            s,
            "| group | rel. RMSE | mis N | mis ms | split N | split ms | mis / split | split_table N | split_table ms |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        let cell = |e: Option<ToError>| match e {
            Some(e) => (
                format!("{}{:.0}", if e.at_first { "≤ " } else { "" }, e.n),
                format!("{}{:.2}", if e.at_first { "≤ " } else { "" }, e.ms),
            ),
            None => ("not reached".into(), "–".into()),
        };
        for x in &self.split_vs_mis {
            for &(t, mis, split, table) in &x.rows {
                let ((mn, mt), (sn, st)) = (cell(mis), cell(split));
                let (tn, tt) = if x.table_measured {
                    cell(table)
                } else {
                    ("–".into(), "–".into())
                };
                let ratio = x
                    .speedup(mis, split)
                    .map_or("–".into(), |(r, b)| format!("{b}{r:.1}×"));
                let _ = writeln!(
                    s,
                    "| {} | {:.0}% | {mn} | {mt} | {sn} | {st} | {ratio} | {tn} | {tt} |",
                    x.key,
                    t * 100.0
                );
            }
        }
        if self.split_vs_mis.is_empty() {
            let _ = writeln!(s, "| (no group has both split and mis) | | | | | | | | |");
        }
        let _ = writeln!(
            s,
            "\n### MIS against FIS on the {} map\n",
            self.params.sun_lighting
        );
        for x in &self.mis_vs_fis {
            let _ = writeln!(
                s,
                "{}:\n\n| N | fis rel. RMSE | fis ms | mis rel. RMSE | mis ms | fis error at mis's time |\n|---:|---:|---:|---:|---:|---:|",
                x.key
            );
            for (m, f, at_time) in &x.rows {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {:.2} | {} |",
                    m.samples,
                    f.map_or("–".into(), |f| sig(f.errors.rel_rmse)),
                    f.map_or("–".into(), |f| format!("{:.2}", f.gpu_ms.median)),
                    sig(m.errors.rel_rmse),
                    m.gpu_ms.median,
                    at_time.map_or("–".into(), sig)
                );
            }
            let _ = writeln!(s);
        }
        if self.mis_vs_fis.is_empty() {
            let _ = writeln!(
                s,
                "(no lighting named `{}` with both mis and fis in this suite)\n",
                self.params.sun_lighting
            );
        }
        s
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::bench::harness::{Machine, SuiteInfo};
    use crate::bench::metrics::{Errors, Stats};
    use crate::brdf::BrdfKind;

    /// A case of matrix `m`, studio, ggx_aniso (the other figures zero or absent).
    pub(crate) fn case(strategy: Strategy, samples: u32, ms: f64, rel_rmse: f64) -> CaseResult {
        let errors = Errors {
            rmse: rel_rmse,
            rel_mse: rel_rmse * rel_rmse,
            rel_rmse,
            psnr_db: None,
            max_abs: rel_rmse,
            frac_above: 0.0,
            threshold: 0.05,
            pixels: 100,
            rel_rmse_box3: None,
        };
        CaseResult {
            index: 0,
            matrix: "m".into(),
            scene: "sphere".into(),
            size: 16,
            brdf: BrdfKind::GgxAniso,
            brdf_label: "ggx_aniso".into(),
            anisotropy: Some(6.0),
            lighting: "studio".into(),
            lighting_source: "studio.hdr".into(),
            strategy: Some(strategy),
            direct_baseline: false,
            samples,
            lod_bias: (strategy == Strategy::Fis)
                .then_some(crate::pass::environment::DEFAULT_LOD_BIAS),
            reference_samples: Some(256),
            gpu_ms: Stats::of(&[ms; 5]),
            wall_ms: Stats::of(&[ms; 5]),
            pipeline_ms: None,
            setup_ms: 0.0,
            reference_ms: None,
            reference_cached: false,
            reference_noise: None,
            errors,
            roofline_gflops: None,
            flops_per_pixel: None,
            fraction_of_peak: None,
            ops_per_pixel: None,
            binding_ceiling: None,
            fraction_of_ceiling: None,
            predicted_ms: None,
            ceilings: None,
        }
    }

    /// Four cases (mc and fis at two N each) of a run with `focus_samples`.
    pub(crate) fn results(focus_samples: u32) -> Results {
        Results {
            schema: 1,
            suite: SuiteInfo {
                name: "t".into(),
                description: String::new(),
                source: "t".into(),
                runs: 5,
                threshold: 0.05,
                focus_samples,
                skipped: Vec::new(),
            },
            machine: Machine {
                device: "d".into(),
                driver: "d".into(),
                cpu: "c".into(),
                cores: 1,
                lp_num_threads: "default".into(),
                git_commit: None,
                git_dirty: None,
                date: "2026-01-01T00:00:00Z".into(),
                note: None,
            },
            total_cases: 4,
            complete: true,
            error: None,
            elapsed_s: 1.0,
            roofline: None,
            // mc: error 0.4 at N = 10, 0.1 at N = 1000 (slope −0.3 in log–log);
            // fis: 0.2 at N = 16 and 0.1 at N = 40.
            cases: vec![
                case(Strategy::Mc, 10, 1.0, 0.4),
                case(Strategy::Mc, 1000, 100.0, 0.1),
                case(Strategy::Fis, 16, 2.0, 0.2),
                case(Strategy::Fis, 40, 5.0, 0.1),
            ],
        }
    }

    #[test]
    fn fis_against_mc_is_one_finding_at_the_suites_focus_n() {
        // Focus 40: FIS's 0.1 is MC's error at its last point, N = 1000, 100 ms: 20× FIS's 5 ms.
        let r = results(40);
        let f = Findings::of(&r);
        assert_eq!(f.fis_vs_mc.len(), 1);
        assert_eq!(f.fis_vs_mc[0].fis.samples, 40);
        let (n, t) = f.fis_vs_mc[0].crossing.unwrap();
        assert!(
            (n - 1000.0).abs() < 1e-6 && (t - 100.0).abs() < 1e-6,
            "{n} {t}"
        );
        let md = f.markdown();
        assert!(md.contains("`mc` needs N ≈ 1000 to match `fis` at N = 40 (rel. RMSE 0.1000), 20.0× its GPU time."), "{md}");
        assert!(
            md.contains("| 40 | 0.1000 | 5.00 | 1000 | 100.00 | 20.0× |"),
            "{md}"
        );
        // Focus 16: FIS's 0.2 is reached halfway in log N (N = 100, 10 ms: 5× FIS's 2 ms).
        let r = results(16);
        let md = Findings::of(&r).markdown();
        assert!(
            md.contains("### FIS at N ≈ 16 against unfiltered MC"),
            "{md}"
        );
        assert!(md.contains("`mc` needs N ≈ 100 to match `fis` at N = 16 (rel. RMSE 0.2000), 5.0× its GPU time."), "{md}");
        assert!(
            md.contains("| 16 | 0.2000 | 2.00 | 100 | 10.00 | 5.0× |"),
            "{md}"
        );
    }

    #[test]
    fn split_against_mis_is_timed_to_five_and_two_percent() {
        let mut r = results(40);
        // mis: 0.1 at N = 10 (10 ms), 0.01 at N = 1000 (1000 ms), error ∝ N^−1/2: 5% at
        // N = 40 (40 ms), 2% at N = 250 (250 ms). split: 0.04 at N = 4 (2 ms), 0.01 at N = 64 (8 ms):
        // below 5% already at N = 4; 2% at N = 16 (4 ms).
        r.cases = vec![
            case(Strategy::Mis, 10, 10.0, 0.1),
            case(Strategy::Mis, 1000, 1000.0, 0.01),
            case(Strategy::Split, 4, 2.0, 0.04),
            case(Strategy::Split, 64, 8.0, 0.01),
        ];
        let f = Findings::of(&r);
        assert_eq!(f.split_vs_mis.len(), 1);
        let x = &f.split_vs_mis[0];
        let (t, mis, split, table) = x.rows[1];
        assert_eq!(t, 0.02);
        let (mis, split) = (mis.unwrap(), split.unwrap());
        assert!((mis.ms - 250.0).abs() < 1e-9, "{mis:?}");
        assert!(
            (split.n - 16.0).abs() < 1e-9 && (split.ms - 4.0).abs() < 1e-9,
            "{split:?}"
        );
        assert!(table.is_none());
        let md = f.markdown();
        assert!(md.contains("5% `mis` at N ≈ 40 (40.0 ms), `split` at its smallest N = 4 (2.0 ms): `split` ≥ 20.0× faster"), "{md}");
        assert!(
            md.contains(
                "2% `mis` at N ≈ 250 (250.0 ms), `split` at N ≈ 16 (4.0 ms): `split` 62.5× faster"
            ),
            "{md}"
        );
        assert!(
            md.contains("| 2% | 250 | 250.00 | 16 | 4.00 | 62.5× | – | – |"),
            "{md}"
        );
        // mis not reaching 2% by its last N: the ratio is a lower bound from its last time.
        r.cases[1] = case(Strategy::Mis, 1000, 1000.0, 0.03);
        let f = Findings::of(&r);
        let (_, mis, split, _) = f.split_vs_mis[0].rows[1];
        assert!(mis.is_none());
        let (ratio, bound) = f.split_vs_mis[0].speedup(mis, split).unwrap();
        assert_eq!(bound, "> ");
        assert!((ratio - 250.0).abs() < 1e-9);
    }

    #[test]
    fn crossing_interpolates_in_log_log() {
        let pts = [(10.0, 1.0, 1.0), (100.0, 0.1, 10.0)];
        let (n, t) = crossing(&pts, 0.316_227_766).unwrap();
        assert!((n - 31.622_776_6).abs() < 1e-3 && (t - 3.162_277_66).abs() < 1e-3);
        assert!(crossing(&pts, 0.01).is_none());
        assert_eq!(crossing(&pts, 2.0), Some((10.0, 1.0)));
    }
}
