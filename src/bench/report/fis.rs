//! The FIS variants section (issue 14): isotropic and anisotropic footprints, shared
//! and rotated sample sets, lod biases, beside `mc` and `mis`, from the `fis_variants`
//! matrix (small images, many lobes) and the goal from the `fis_goal` matrix (the
//! issue's lobe at full size). Computed once by [`FisSection::of`], written by
//! [`FisSection::markdown`]; every number in it comes from the results.
//!
//! Conventions: errors are relative RMSE over the object's pixels (docs/bench.md);
//! "3×3 box" is the same after a 3×3 box filter of the estimate and of the reference
//! ([`crate::bench::metrics::box3_rel_rmse`]), which removes noise and keeps bias;
//! geometric means are over the lobes (and maps) a variant was measured on.

use std::fmt::Write as _;

use crate::bench::harness::{CaseResult, Results};
use crate::bench::suite::SUITE_STRATEGIES;
use crate::pass::environment::{Strategy, DEFAULT_LOD_BIAS};

/// The matrix of footprints × sample sets × lod biases × lobes × maps.
pub const VARIANTS: &str = "fis_variants";
/// The matrix of the goal: the lobe on the studio map at N = 40.
pub const GOAL: &str = "fis_goal";
/// Figure kind of the section's error-against-time plots.
pub const FIGURE_KIND: &str = "fis_pareto";
/// Anisotropy (larger over smaller roughness) from which a lobe counts as
/// anisotropic in the footprint comparison.
pub const ANISOTROPIC_FROM: f64 = 4.0;
/// The goal: FIS's error at most this fraction of MIS's at the same N …
pub const GOAL_ERROR: f64 = 0.5;
/// … in less than this fraction of MIS's GPU time.
pub const GOAL_TIME: f64 = 0.5;

/// Whether `matrix` is reported by this section rather than by the general findings.
pub fn owns(matrix: &str) -> bool {
    matrix == VARIANTS || matrix == GOAL
}

/// A column of the tables: a strategy, with its lod bias for the FIS strategies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// The strategy.
    pub strategy: Strategy,
    /// Its lod bias (FIS strategies).
    pub bias: Option<f32>,
}

impl Variant {
    fn of(c: &CaseResult) -> Option<Variant> {
        c.strategy.map(|strategy| Variant {
            strategy,
            bias: c.lod_bias,
        })
    }

    /// `fis` b 0.5, or `mc`.
    pub fn label(&self) -> String {
        match self.bias {
            Some(b) => format!("`{}` b {b}", self.strategy.name()),
            None => format!("`{}`", self.strategy.name()),
        }
    }

    /// FIS strategies first, then the others, each in the suites' order; biases rising.
    fn order(&self) -> (bool, usize, i64) {
        let pos = SUITE_STRATEGIES
            .iter()
            .position(|&s| s == self.strategy)
            .unwrap_or(usize::MAX);
        let bias = self.bias.map_or(0, |b| (f64::from(b) * 1e3).round() as i64);
        (!self.strategy.is_fis(), pos, bias)
    }
}

/// Geometric mean; `None` for no values or a non-positive one.
fn geomean(v: &[f64]) -> Option<f64> {
    (!v.is_empty() && v.iter().all(|&x| x > 0.0))
        .then(|| (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp())
}

/// Smallest and largest of `v`.
fn range(v: &[f64]) -> Option<(f64, f64)> {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

/// The lowest geometric-mean error over the lod biases of one FIS strategy at one N.
#[derive(Clone, Debug)]
pub struct BiasChoice {
    /// The strategy.
    pub strategy: Strategy,
    /// Samples per pixel.
    pub samples: u32,
    /// (bias, geometric mean of rel. RMSE) over the (map, lobe) pairs measured at every
    /// bias, biases rising.
    pub means: Vec<(f32, f64)>,
    /// How many (map, lobe) pairs.
    pub pairs: usize,
}

impl BiasChoice {
    /// The bias with the lowest geometric mean, and that mean.
    pub fn best(&self) -> Option<(f32, f64)> {
        self.means
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The geometric mean at `bias`.
    pub fn at(&self, bias: f32) -> Option<f64> {
        self.means.iter().find(|m| m.0 == bias).map(|m| m.1)
    }
}

/// `fis_aniso` / `fis` rel. RMSE on the anisotropic lobes of one map at the focus N,
/// each pair at the same bias.
#[derive(Clone, Debug)]
pub struct FootprintRatios {
    /// The map.
    pub lighting: String,
    /// One ratio per (lobe, bias).
    pub ratios: Vec<f64>,
}

/// How much of each sample set's error a 3×3 box filter leaves, on one map at the
/// focus N: box-filtered rel. RMSE / rel. RMSE per lobe.
#[derive(Clone, Debug)]
pub struct SetsKept {
    /// The map.
    pub lighting: String,
    /// The bias both were run at.
    pub bias: f32,
    /// `fis_shared` per lobe (one set for every pixel).
    pub shared: Vec<f64>,
    /// `fis_aniso` per lobe (the same footprint, the set rotated per pixel).
    pub rotated: Vec<f64>,
    /// rel. RMSE `fis_shared` / `fis_aniso` per lobe.
    pub error_ratio: Vec<f64>,
}

/// The goal, from the `fis_goal` matrix.
#[derive(Clone, Debug)]
pub struct Goal<'a> {
    /// MIS at the goal's N.
    pub mis: &'a CaseResult,
    /// Every FIS variant at that N, in table order.
    pub fis: Vec<&'a CaseResult>,
    /// The other cases (`mc`), for scale.
    pub others: Vec<&'a CaseResult>,
}

impl<'a> Goal<'a> {
    /// The FIS variant with the lowest error.
    pub fn best(&self) -> Option<&'a CaseResult> {
        self.fis
            .iter()
            .copied()
            .min_by(|a, b| a.errors.rel_rmse.total_cmp(&b.errors.rel_rmse))
    }

    /// The fastest FIS variant.
    pub fn fastest(&self) -> Option<&'a CaseResult> {
        self.fis
            .iter()
            .copied()
            .min_by(|a, b| a.gpu_ms.median.total_cmp(&b.gpu_ms.median))
    }

    /// (error, time) of `c` as multiples of MIS's.
    pub fn ratios(&self, c: &CaseResult) -> (f64, f64) {
        (
            c.errors.rel_rmse / self.mis.errors.rel_rmse,
            c.gpu_ms.median / self.mis.gpu_ms.median,
        )
    }

    /// Whether `c` meets the goal.
    pub fn met(&self, c: &CaseResult) -> bool {
        let (e, t) = self.ratios(c);
        e <= GOAL_ERROR && t < GOAL_TIME
    }
}

/// The section's data.
pub struct FisSection<'a> {
    /// The N of the tables (the suite's focus, or the nearest the matrix has).
    pub focus: u32,
    /// Maps of the variants matrix, first seen first.
    pub maps: Vec<String>,
    /// Lobes: (BRDF label, αx/αy), first seen first.
    pub lobes: Vec<(String, Option<f64>)>,
    /// The variants measured, in table order.
    pub variants: Vec<Variant>,
    /// Sample counts, rising.
    pub samples: Vec<u32>,
    /// Cases of the variants matrix.
    pub cases: Vec<&'a CaseResult>,
    /// Per FIS strategy with ≥ 2 biases and per N.
    pub biases: Vec<BiasChoice>,
    /// Per map.
    pub footprints: Vec<FootprintRatios>,
    /// Per map.
    pub sets: Vec<SetsKept>,
    /// The goal, if the run has its matrix with `mis` and a FIS variant.
    pub goal: Option<Goal<'a>>,
}

impl<'a> FisSection<'a> {
    /// The section of `results`; `None` when it has neither matrix.
    pub fn of(results: &'a Results) -> Option<FisSection<'a>> {
        let cases: Vec<&CaseResult> = results
            .cases
            .iter()
            .filter(|c| c.matrix == VARIANTS && c.strategy.is_some())
            .collect();
        let goal_cases: Vec<&CaseResult> = results
            .cases
            .iter()
            .filter(|c| c.matrix == GOAL && c.strategy.is_some())
            .collect();
        if cases.is_empty() && goal_cases.is_empty() {
            return None;
        }
        let mut maps: Vec<String> = Vec::new();
        let mut lobes: Vec<(String, Option<f64>)> = Vec::new();
        let mut variants: Vec<Variant> = Vec::new();
        let mut samples: Vec<u32> = Vec::new();
        for c in &cases {
            if !maps.contains(&c.lighting) {
                maps.push(c.lighting.clone());
            }
            if !lobes.iter().any(|l| l.0 == c.brdf_label) {
                lobes.push((c.brdf_label.clone(), c.anisotropy));
            }
            if let Some(v) = Variant::of(c).filter(|v| !variants.contains(v)) {
                variants.push(v);
            }
            if !samples.contains(&c.samples) {
                samples.push(c.samples);
            }
        }
        variants.sort_by_key(Variant::order);
        samples.sort_unstable();
        let want = results.suite.focus_samples;
        let focus = samples
            .iter()
            .copied()
            .min_by_key(|n| n.abs_diff(want))
            .unwrap_or(want);
        let mut s = FisSection {
            focus,
            maps,
            lobes,
            variants,
            samples,
            cases,
            biases: Vec::new(),
            footprints: Vec::new(),
            sets: Vec::new(),
            goal: None,
        };
        s.biases = s.bias_choices();
        s.footprints = s.footprint_ratios();
        s.sets = s.sets_kept();
        s.goal = goal(&goal_cases);
        Some(s)
    }

    /// The case of `v` on `map` for `lobe` at `n`.
    pub fn case(&self, map: &str, lobe: &str, v: Variant, n: u32) -> Option<&'a CaseResult> {
        self.cases.iter().copied().find(|c| {
            c.lighting == map && c.brdf_label == lobe && c.samples == n && Variant::of(c) == Some(v)
        })
    }

    /// Geometric means of (rel. RMSE, 3×3 box rel. RMSE) of `v` at `n` over the lobes
    /// of `map` (every map: `None`), with the number of cases.
    pub fn mean(&self, map: Option<&str>, v: Variant, n: u32) -> Option<(f64, Option<f64>, usize)> {
        let cs: Vec<&CaseResult> = self
            .cases
            .iter()
            .copied()
            .filter(|c| c.samples == n && Variant::of(c) == Some(v))
            .filter(|c| map.is_none_or(|m| c.lighting == m))
            .collect();
        let raw: Vec<f64> = cs.iter().map(|c| c.errors.rel_rmse).collect();
        let boxed: Option<Vec<f64>> = cs.iter().map(|c| c.errors.rel_rmse_box3).collect();
        Some((geomean(&raw)?, boxed.as_deref().and_then(geomean), cs.len()))
    }

    fn bias_choices(&self) -> Vec<BiasChoice> {
        let mut out = Vec::new();
        for strategy in SUITE_STRATEGIES.into_iter().filter(|s| s.is_fis()) {
            let biases: Vec<f32> = self
                .variants
                .iter()
                .filter(|v| v.strategy == strategy)
                .filter_map(|v| v.bias)
                .collect();
            if biases.len() < 2 {
                continue;
            }
            for &n in &self.samples {
                // Only the (map, lobe) pairs measured at every bias, so the means compare.
                let mut per_bias: Vec<Vec<f64>> = vec![Vec::new(); biases.len()];
                let mut pairs = 0;
                for map in &self.maps {
                    for (lobe, _) in &self.lobes {
                        let errs: Option<Vec<f64>> = biases
                            .iter()
                            .map(|&b| {
                                let v = Variant {
                                    strategy,
                                    bias: Some(b),
                                };
                                self.case(map, lobe, v, n).map(|c| c.errors.rel_rmse)
                            })
                            .collect();
                        if let Some(errs) = errs {
                            pairs += 1;
                            for (k, e) in errs.into_iter().enumerate() {
                                per_bias[k].push(e);
                            }
                        }
                    }
                }
                let means: Option<Vec<(f32, f64)>> = biases
                    .iter()
                    .zip(&per_bias)
                    .map(|(&b, v)| geomean(v).map(|g| (b, g)))
                    .collect();
                if let Some(means) = means {
                    out.push(BiasChoice {
                        strategy,
                        samples: n,
                        means,
                        pairs,
                    });
                }
            }
        }
        out
    }

    fn footprint_ratios(&self) -> Vec<FootprintRatios> {
        let mut out = Vec::new();
        for map in &self.maps {
            let mut ratios = Vec::new();
            for (lobe, a) in &self.lobes {
                if a.is_none_or(|a| a < ANISOTROPIC_FROM - 1e-9) {
                    continue;
                }
                for v in self.variants.iter().filter(|v| v.strategy == Strategy::Fis) {
                    let aniso = Variant {
                        strategy: Strategy::FisAniso,
                        bias: v.bias,
                    };
                    if let (Some(i), Some(a)) = (
                        self.case(map, lobe, *v, self.focus),
                        self.case(map, lobe, aniso, self.focus),
                    ) {
                        ratios.push(a.errors.rel_rmse / i.errors.rel_rmse);
                    }
                }
            }
            if !ratios.is_empty() {
                out.push(FootprintRatios {
                    lighting: map.clone(),
                    ratios,
                });
            }
        }
        out
    }

    fn sets_kept(&self) -> Vec<SetsKept> {
        let mut out = Vec::new();
        let kept = |c: &CaseResult| c.errors.rel_rmse_box3.map(|b| b / c.errors.rel_rmse);
        for map in &self.maps {
            for v in self
                .variants
                .iter()
                .filter(|v| v.strategy == Strategy::FisShared)
            {
                let Some(bias) = v.bias else { continue };
                let rotated_v = Variant {
                    strategy: Strategy::FisAniso,
                    bias: v.bias,
                };
                let mut k = SetsKept {
                    lighting: map.clone(),
                    bias,
                    shared: Vec::new(),
                    rotated: Vec::new(),
                    error_ratio: Vec::new(),
                };
                for (lobe, _) in &self.lobes {
                    let (Some(s), Some(r)) = (
                        self.case(map, lobe, *v, self.focus),
                        self.case(map, lobe, rotated_v, self.focus),
                    ) else {
                        continue;
                    };
                    if let (Some(ks), Some(kr)) = (kept(s), kept(r)) {
                        k.shared.push(ks);
                        k.rotated.push(kr);
                        k.error_ratio.push(s.errors.rel_rmse / r.errors.rel_rmse);
                    }
                }
                if !k.shared.is_empty() {
                    out.push(k);
                }
            }
        }
        out
    }

    /// The lobe the figures show: the goal's, else the most anisotropic.
    pub fn figure_lobe(&self) -> Option<String> {
        if let Some(g) = &self.goal {
            if self.lobes.iter().any(|l| l.0 == g.mis.brdf_label) {
                return Some(g.mis.brdf_label.clone());
            }
        }
        self.lobes
            .iter()
            .max_by(|a, b| a.1.unwrap_or(0.0).total_cmp(&b.1.unwrap_or(0.0)))
            .map(|l| l.0.clone())
    }

    /// The section's sentences, one bullet each.
    pub fn sentences(&self) -> String {
        let mut s = String::new();
        let default = DEFAULT_LOD_BIAS;
        if !self.biases.is_empty() {
            let mut parts = Vec::new();
            let (mut lowest, mut worst_excess) = (0, 0.0f64);
            for b in &self.biases {
                let Some((best, g)) = b.best() else { continue };
                let others: Vec<String> = b
                    .means
                    .iter()
                    .filter(|m| m.0 != best)
                    .map(|m| format!("{}: {:.3}", m.0, m.1))
                    .collect();
                parts.push(format!(
                    "N = {} `{}` b {best} ({g:.3}; {})",
                    b.samples,
                    b.strategy.name(),
                    others.join(", ")
                ));
                match b.at(default) {
                    Some(_) if best == default => lowest += 1,
                    Some(d) => worst_excess = worst_excess.max(d / g - 1.0),
                    None => {}
                }
            }
            let pairs = self.biases.iter().map(|b| b.pairs).max().unwrap_or(0);
            let n_with_default = self
                .biases
                .iter()
                .filter(|b| b.at(default).is_some())
                .count();
            let tail = if lowest == n_with_default {
                String::new()
            } else {
                format!(
                    " and within {:.0}% of the lowest at the others",
                    100.0 * worst_excess
                )
            };
            let _ = writeln!(
                s,
                "- **Lod bias.** The geometric mean of the rel. RMSE over {pairs} (map, lobe) pairs is lowest at: {} (table \"Geometric means\", figures below). The default, {default} (`DEFAULT_LOD_BIAS`), is the lowest at {lowest} of these {n_with_default} (strategy, N){tail}.",
                parts.join("; ")
            );
        }
        if !self.footprints.is_empty() {
            let per_map: Vec<String> = self
                .footprints
                .iter()
                .filter_map(|f| {
                    let (lo, hi) = range(&f.ratios)?;
                    let below = f.ratios.iter().filter(|&&r| r < 1.0).count();
                    Some(format!(
                        "{lo:.2}–{hi:.2} on {} ({below} of {} below 1)",
                        f.lighting,
                        f.ratios.len()
                    ))
                })
                .collect();
            let _ = writeln!(
                s,
                "- **Anisotropic against isotropic footprints.** On the lobes with αx/αy ≥ {ANISOTROPIC_FROM:.0}, at N = {} and the same bias, the rel. RMSE `fis_aniso` / `fis` is {}.",
                self.focus,
                per_map.join(", ")
            );
        }
        if !self.sets.is_empty() {
            let mut parts = Vec::new();
            let mut more_bias = Vec::new();
            for k in &self.sets {
                let (Some(gs), Some(gr), Some(ge)) = (
                    geomean(&k.shared),
                    geomean(&k.rotated),
                    geomean(&k.error_ratio),
                ) else {
                    continue;
                };
                let (Some((slo, shi)), Some((rlo, rhi))) = (range(&k.shared), range(&k.rotated))
                else {
                    continue;
                };
                parts.push(format!(
                    "on {} (b {}) `fis_shared` keeps {slo:.2}–{shi:.2} of its error (geometric mean {gs:.2}), the rotated `fis_aniso` {rlo:.2}–{rhi:.2} ({gr:.2}); unfiltered, `fis_shared`'s error is {ge:.2}× `fis_aniso`'s (geometric mean)",
                    k.lighting, k.bias
                ));
                more_bias.push((k.lighting.clone(), gs > gr));
            }
            let shared_more: Vec<&str> = more_bias
                .iter()
                .filter(|m| m.1)
                .map(|m| m.0.as_str())
                .collect();
            let verdict = if shared_more.len() == more_bias.len() {
                "so the shared set's error is more bias on every map, and the rotated set's more noise".to_string()
            } else if shared_more.is_empty() {
                "so in this run the shared set's error is not more bias than the rotated set's on any map".to_string()
            } else {
                format!(
                    "so the shared set's error is more bias on {} only",
                    shared_more.join(", ")
                )
            };
            let why = if shared_more.len() == more_bias.len() {
                "its error is noise, which any spatial or temporal filter removes, where the shared set's structured bias stays"
            } else {
                "its error is unbiased in the rotation (noise a filter removes); this run does not show the shared set's bias on every map"
            };
            let _ = writeln!(
                s,
                "- **Shared against rotated sample sets** (N = {}, after a 3×3 box filter of both images): {}; {verdict}. The plan's default is the rotated set (`fis`, `fis_aniso`; the shared set only where `fis_shared` is asked for): {why}.",
                self.focus,
                parts.join("; ")
            );
        }
        if let Some(g) = &self.goal {
            let _ = writeln!(s, "- {}", goal_sentence(g));
        }
        s
    }

    /// The section: sentences, the tables, and the figures among `figures` (at
    /// `prefix` + their paths).
    pub fn markdown(&self, figures: &[super::Figure], prefix: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "## FIS variants: footprints, sample sets, lod bias\n");
        let _ = writeln!(
            s,
            "Issue 14's measurement, from the `{VARIANTS}` and `{GOAL}` matrices of this run: isotropic (`fis`) and \
             anisotropic (`fis_aniso`) footprints at each lod bias b, the shared sample set (`fis_shared`), `mc` and \
             `mis`. Errors are rel. RMSE over the object's pixels; \"3×3 box\" is the rel. RMSE after a 3×3 box filter \
             of the estimate and of the reference over object pixels, which removes noise and keeps bias, so box / \
             rel. RMSE near 1 means the error is bias, near 1/3 independent noise. Geometric means are over the lobes \
             (and maps) each variant was measured on. GPU times are from this run only.\n"
        );
        s.push_str(&self.sentences());
        let _ = writeln!(s);
        for map in &self.maps {
            s.push_str(&self.focus_table(map));
        }
        s.push_str(&self.means_table());
        if let Some(g) = &self.goal {
            s.push_str(&goal_table(g));
        }
        for f in figures.iter().filter(|f| f.kind == FIGURE_KIND) {
            let _ = writeln!(s, "{}\n\n![{}]({prefix}{})\n", f.caption, f.caption, f.path);
        }
        s
    }

    /// Per lobe and variant at the focus N on `map`: rel. RMSE / 3×3 box / GPU ms.
    fn focus_table(&self, map: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "**{map}**, N = {}: each cell rel. RMSE / 3×3 box / GPU ms (median){}\n",
            self.focus,
            self.cases
                .iter()
                .find(|c| c.lighting == map)
                .map_or(String::new(), |c| format!(
                    "; {}×{}, reference {} samples",
                    c.size,
                    c.size,
                    c.reference_samples.unwrap_or(0)
                ))
        );
        let head: Vec<String> = self.variants.iter().map(Variant::label).collect();
        let _ = writeln!(
            s,
            "| lobe | αx/αy | {} |\n|---|---:|{}",
            head.join(" | "),
            "---:|".repeat(head.len())
        );
        for (lobe, a) in &self.lobes {
            let cells: Vec<String> = self
                .variants
                .iter()
                .map(|&v| {
                    self.case(map, lobe, v, self.focus).map_or("–".into(), |c| {
                        format!(
                            "{:.3} / {} / {:.1}",
                            c.errors.rel_rmse,
                            c.errors
                                .rel_rmse_box3
                                .map_or("–".into(), |b| format!("{b:.3}")),
                            c.gpu_ms.median
                        )
                    })
                })
                .collect();
            let _ = writeln!(
                s,
                "| {lobe} | {} | {} |",
                a.map_or("–".into(), |a| format!("{a:.0}")),
                cells.join(" | ")
            );
        }
        let _ = writeln!(s);
        s
    }

    /// Geometric means over the lobes, per map (and over every map) and N.
    fn means_table(&self) -> String {
        let mut s = String::from(
            "**Geometric means** over the lobes: rel. RMSE (3×3 box), per map and over every map, each N\n\n",
        );
        let head: Vec<String> = self.variants.iter().map(Variant::label).collect();
        let _ = writeln!(
            s,
            "| map | N | {} |\n|---|---:|{}",
            head.join(" | "),
            "---:|".repeat(head.len())
        );
        let mut rows: Vec<(String, Option<&str>)> = self
            .maps
            .iter()
            .map(|m| (m.clone(), Some(m.as_str())))
            .collect();
        if self.maps.len() > 1 {
            rows.push(("every map".into(), None));
        }
        for (name, map) in rows {
            for &n in &self.samples {
                let cells: Vec<String> = self
                    .variants
                    .iter()
                    .map(|&v| {
                        self.mean(map, v, n).map_or("–".into(), |(g, b, _)| {
                            format!("{g:.3} ({})", b.map_or("–".into(), |b| format!("{b:.3}")))
                        })
                    })
                    .collect();
                let _ = writeln!(s, "| {name} | {n} | {} |", cells.join(" | "));
            }
        }
        let _ = writeln!(s);
        s
    }
}

/// The goal's cases: `mis` and the FIS variants at the first N that has both.
fn goal<'a>(cases: &[&'a CaseResult]) -> Option<Goal<'a>> {
    let mut ns: Vec<u32> = cases.iter().map(|c| c.samples).collect();
    ns.sort_unstable();
    ns.dedup();
    ns.into_iter().find_map(|n| {
        let at: Vec<&CaseResult> = cases.iter().copied().filter(|c| c.samples == n).collect();
        let mis = at
            .iter()
            .copied()
            .find(|c| c.strategy == Some(Strategy::Mis))?;
        let mut fis: Vec<&CaseResult> = at
            .iter()
            .copied()
            .filter(|c| c.strategy.is_some_and(Strategy::is_fis))
            .collect();
        if fis.is_empty() {
            return None;
        }
        let order = |c: &&CaseResult| Variant::of(c).map(|v| v.order());
        fis.sort_by_key(order);
        let others = at
            .iter()
            .copied()
            .filter(|c| {
                c.strategy
                    .is_some_and(|s| !s.is_fis() && s != Strategy::Mis)
            })
            .collect();
        Some(Goal { mis, fis, others })
    })
}

fn variant_label(c: &CaseResult) -> String {
    Variant::of(c).map_or_else(|| c.strategy_name().to_string(), |v| v.label())
}

/// (bias, noise) of an error `raw` that keeps `boxed` under the 3×3 box filter,
/// taking the noise as independent between pixels (its variance falls 9×) and the
/// bias as smooth over 3×3 pixels (kept whole): bias² + noise² = raw², bias² +
/// noise²/9 = boxed².
pub fn bias_and_noise(raw: f64, boxed: f64) -> (f64, f64) {
    let (r2, b2) = (raw * raw, boxed * boxed);
    (
        ((9.0 * b2 - r2) / 8.0).max(0.0).sqrt(),
        (9.0 / 8.0 * (r2 - b2)).max(0.0).sqrt(),
    )
}

/// The goal line: the best FIS variant against MIS, met or not, and what stands in
/// the way as far as the figures say.
fn goal_sentence(g: &Goal) -> String {
    let m = g.mis;
    let Some(best) = g.best() else {
        return String::new();
    };
    let (e, t) = g.ratios(best);
    let met = |ok: bool| if ok { "met" } else { "not met" };
    let mut s = format!(
        "**The goal** ({} map, {}, {}×{}, N = {}: FIS at ≤ {GOAL_ERROR}× MIS-{}'s error in < {GOAL_TIME}× its time): the most accurate FIS variant, {}, has {e:.3}× MIS-{}'s error (rel. RMSE {:.4} against {:.4}; {:.2}× the goal's bound) in {t:.3}× its GPU time ({:.1} against {:.1} ms): **{}** (error half {}, time half {}).",
        m.lighting,
        m.brdf_label,
        m.size,
        m.size,
        m.samples,
        m.samples,
        variant_label(best),
        m.samples,
        best.errors.rel_rmse,
        m.errors.rel_rmse,
        e / GOAL_ERROR,
        best.gpu_ms.median,
        m.gpu_ms.median,
        met(g.met(best)),
        met(e <= GOAL_ERROR),
        met(t < GOAL_TIME),
    );
    if let Some(f) = g.fastest().filter(|f| f.index != best.index) {
        let (fe, ft) = g.ratios(f);
        let _ = write!(
            s,
            " The fastest, {}, takes {ft:.3}× MIS's time at {fe:.3}× its error ({}).",
            variant_label(f),
            met(g.met(f))
        );
    }
    if let Some(b) = best.errors.rel_rmse_box3 {
        let raw = best.errors.rel_rmse;
        let (bias, noise) = bias_and_noise(raw, b);
        let bound = GOAL_ERROR * m.errors.rel_rmse;
        let _ = write!(
            s,
            " After a 3×3 box filter {} keeps {b:.4} ({:.2} of its error); taking the noise as independent between pixels and the bias as smooth over 3×3 pixels, its error is bias ≈ {bias:.3} ({:.2}× MIS-{}'s error) and noise ≈ {noise:.3}: {}.",
            variant_label(best),
            b / raw,
            bias / m.errors.rel_rmse,
            m.samples,
            if bias > bound {
                "what stands in the way is the bias alone, above the goal's bound; more samples at this bias remove the noise, not the bias (the blur of the footprint)"
            } else {
                "the bias is within the goal's bound; what stands in the way is the noise, which more samples or a filter remove"
            }
        );
    }
    if let Some(n) = m.reference_noise {
        let _ = write!(
            s,
            " The reference ({} samples) has an own noise of {:.4} rel. RMSE, {:.0}× below MIS-{}'s error.",
            m.reference_samples.unwrap_or(0),
            n,
            m.errors.rel_rmse / n,
            m.samples
        );
    }
    s
}

fn goal_table(g: &Goal) -> String {
    let m = g.mis;
    let mut s = format!(
        "**The goal** ({} map, {}, {}×{}, N = {}, reference {} samples)\n\n\
         | strategy | rel. RMSE | 3×3 box | × MIS error | GPU ms (min–max) | × MIS time | goal |\n|---|---:|---:|---:|---:|---:|---|\n",
        m.lighting,
        m.brdf_label,
        m.size,
        m.size,
        m.samples,
        m.reference_samples.unwrap_or(0)
    );
    let mut rows: Vec<&CaseResult> = vec![m];
    rows.extend(&g.fis);
    rows.extend(&g.others);
    for c in rows {
        let (e, t) = g.ratios(c);
        let _ = writeln!(
            s,
            "| {} | {:.4} | {} | {e:.3} | {:.1} ({:.1}–{:.1}) | {t:.3} | {} |",
            variant_label(c),
            c.errors.rel_rmse,
            c.errors
                .rel_rmse_box3
                .map_or("–".into(), |b| format!("{b:.4}")),
            c.gpu_ms.median,
            c.gpu_ms.min,
            c.gpu_ms.max,
            if c.index == m.index {
                "–"
            } else if g.met(c) {
                "met"
            } else {
                "not met"
            }
        );
    }
    let _ = writeln!(s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::report::findings::tests::{case, results};

    /// A case of `matrix` on `map` for `lobe` (αx/αy `a`) with rel. RMSE `e`, box `b`.
    #[allow(clippy::too_many_arguments)]
    fn c(
        matrix: &str,
        map: &str,
        lobe: &str,
        a: f64,
        s: Strategy,
        bias: Option<f32>,
        n: u32,
        ms: f64,
        e: f64,
        b: f64,
    ) -> CaseResult {
        let mut c = case(s, n, ms, e);
        c.matrix = matrix.into();
        c.lighting = map.into();
        c.brdf_label = lobe.into();
        c.anisotropy = Some(a);
        c.lod_bias = bias;
        c.errors.rel_rmse_box3 = Some(b);
        c
    }

    /// Two maps × two lobes (αx/αy 1 and 6) × fis, fis_aniso at b 0, 0.5, 1, fis_shared
    /// at 0.5, mc, mis × N 16, 40; and the goal at N = 40.
    fn synthetic() -> Results {
        let mut r = results(40);
        r.cases.clear();
        let lobes = [("round", 1.0), ("long", 6.0)];
        for map in ["sun", "studio"] {
            for (lobe, a) in lobes {
                for n in [16u32, 40] {
                    // fis: at N = 16 bias 0 is best (0.2 against 0.25, 0.4); at N = 40, 0.5 (0.1).
                    let fis = |b: f32| match (n, b) {
                        (16, 0.0) => 0.2,
                        (16, 0.5) => 0.25,
                        (16, _) => 0.4,
                        (_, 0.0) => 0.15,
                        (_, 0.5) => 0.1,
                        _ => 0.12,
                    };
                    for b in [0.0f32, 0.5, 1.0] {
                        let e = fis(b);
                        r.cases.push(c(
                            VARIANTS,
                            map,
                            lobe,
                            a,
                            Strategy::Fis,
                            Some(b),
                            n,
                            10.0,
                            e,
                            0.5 * e,
                        ));
                        // fis_aniso: the same on the round lobe; on the long one 0.6× on
                        // the studio map, 0.8× under the sun.
                        let k = match (lobe, map) {
                            ("round", _) => 1.0,
                            (_, "studio") => 0.6,
                            _ => 0.8,
                        };
                        r.cases.push(c(
                            VARIANTS,
                            map,
                            lobe,
                            a,
                            Strategy::FisAniso,
                            Some(b),
                            n,
                            20.0,
                            k * e,
                            0.5 * k * e,
                        ));
                    }
                    // fis_shared: 1.2× fis_aniso's error at b 0.5, N = 40, keeping 0.9 of it
                    // in the box filter (bias) where fis_aniso keeps 0.5 (noise).
                    let aniso = match (lobe, map) {
                        ("round", _) => 0.1,
                        (_, "studio") => 0.06,
                        _ => 0.08,
                    };
                    let e = 1.2 * aniso;
                    r.cases.push(c(
                        VARIANTS,
                        map,
                        lobe,
                        a,
                        Strategy::FisShared,
                        Some(0.5),
                        n,
                        25.0,
                        e,
                        0.9 * e,
                    ));
                    r.cases.push(c(
                        VARIANTS,
                        map,
                        lobe,
                        a,
                        Strategy::Mc,
                        None,
                        n,
                        8.0,
                        0.5,
                        0.2,
                    ));
                    r.cases.push(c(
                        VARIANTS,
                        map,
                        lobe,
                        a,
                        Strategy::Mis,
                        None,
                        n,
                        50.0,
                        0.05,
                        0.02,
                    ));
                }
            }
        }
        // The goal: mis 0.04 in 400 ms; fis_aniso 0.06 (box 0.046) in 240 ms; fis 0.1 in 40 ms.
        let g = |s: Strategy, bias: Option<f32>, ms: f64, e: f64, b: f64| {
            let mut x = c(GOAL, "studio", "long", 6.0, s, bias, 40, ms, e, b);
            x.size = 256;
            x.reference_samples = Some(8192);
            x.reference_noise = Some(0.004);
            x
        };
        r.cases.push(g(Strategy::Mis, None, 400.0, 0.04, 0.02));
        r.cases.push(g(Strategy::Fis, Some(0.5), 40.0, 0.1, 0.08));
        r.cases
            .push(g(Strategy::FisAniso, Some(0.5), 240.0, 0.06, 0.046));
        r.cases.push(g(Strategy::Mc, None, 30.0, 0.3, 0.1));
        for (i, c) in r.cases.iter_mut().enumerate() {
            c.index = i;
        }
        r.total_cases = r.cases.len();
        r
    }

    #[test]
    fn the_sections_sentences_state_the_measured_figures() {
        let r = synthetic();
        let f = FisSection::of(&r).unwrap();
        assert_eq!(f.focus, 40);
        assert_eq!(f.variants.len(), 9);
        assert_eq!(f.variants[0].label(), "`fis` b 0");
        let s = f.sentences();
        // fis: bias 0 best at N = 16, 0.5 at 40; fis_aniso's geometric mean at N = 16,
        // bias 0, is 0.2 × (1 · 0.8 · 1 · 0.6)^¼ = 0.1665.
        assert!(
            s.contains("N = 16 `fis` b 0 (0.200; 0.5: 0.250, 1: 0.400)"),
            "{s}"
        );
        assert!(
            s.contains("N = 40 `fis` b 0.5 (0.100; 0: 0.150, 1: 0.120)"),
            "{s}"
        );
        assert!(s.contains("N = 16 `fis_aniso` b 0 (0.166;"), "{s}");
        assert!(s.contains("over 4 (map, lobe) pairs"), "{s}");
        // The default 0.5 is lowest at N = 40 for both, 25% above the lowest at N = 16.
        assert!(s.contains("is the lowest at 2 of these 4 (strategy, N) and within 25% of the lowest at the others"), "{s}");
        // Only the long lobe counts (αx/αy 6 ≥ 4); ratios at the three biases.
        assert!(s.contains("the rel. RMSE `fis_aniso` / `fis` is 0.80–0.80 on sun (3 of 3 below 1), 0.60–0.60 on studio (3 of 3 below 1)."), "{s}");
        // Shared keeps 0.9, rotated 0.5; shared 1.2× rotated's error.
        assert!(s.contains("on sun (b 0.5) `fis_shared` keeps 0.90–0.90 of its error (geometric mean 0.90), the rotated `fis_aniso` 0.50–0.50 (0.50); unfiltered, `fis_shared`'s error is 1.20× `fis_aniso`'s (geometric mean)"), "{s}");
        assert!(s.contains("more bias on every map"), "{s}");
        // Goal: fis_aniso 0.06 / 0.04 = 1.5× (3× the bound 0.5×), 240 / 400 = 0.6×;
        // fis 0.1× the time at 2.5× the error.
        assert!(s.contains("the most accurate FIS variant, `fis_aniso` b 0.5, has 1.500× MIS-40's error (rel. RMSE 0.0600 against 0.0400; 3.00× the goal's bound) in 0.600× its GPU time (240.0 against 400.0 ms): **not met** (error half not met, time half not met)"), "{s}");
        assert!(
            s.contains(
                "The fastest, `fis` b 0.5, takes 0.100× MIS's time at 2.500× its error (not met)"
            ),
            "{s}"
        );
        // 0.06 keeping 0.046: bias² = (9 · 0.046² − 0.06²)/8, bias 0.0439 (1.10× 0.04),
        // noise² = 9/8 (0.06² − 0.046²), noise 0.0409.
        assert!(s.contains("keeps 0.0460 (0.77 of its error)"), "{s}");
        assert!(s.contains("its error is bias ≈ 0.044 (1.10× MIS-40's error) and noise ≈ 0.041: what stands in the way is the bias alone"), "{s}");
        assert!(
            s.contains("own noise of 0.0040 rel. RMSE, 10× below MIS-40's error"),
            "{s}"
        );
        let md = f.markdown(&[], "results/");
        assert!(
            md.contains("| long | 6 | 0.150 / 0.075 / 10.0 | 0.100 / 0.050 / 10.0 |"),
            "{md}"
        );
        assert!(md.contains("| `fis_aniso` b 0.5 | 0.0600 | 0.0460 | 1.500 | 240.0 (240.0–240.0) | 0.600 | not met |"), "{md}");
        // Every map, N = 40, fis b 0.5: all four 0.1.
        assert!(
            md.contains("| every map | 40 | 0.150 (0.075) | 0.100 (0.050) |"),
            "{md}"
        );
    }

    #[test]
    fn a_met_goal_says_so_and_no_matrix_gives_no_section() {
        let mut r = synthetic();
        // fis_aniso at 0.5× MIS's error in 0.4× its time meets it.
        for c in r.cases.iter_mut().filter(|c| c.matrix == GOAL) {
            if c.strategy == Some(Strategy::FisAniso) {
                c.errors.rel_rmse = 0.02;
                c.errors.rel_rmse_box3 = Some(0.01);
                c.gpu_ms = crate::bench::metrics::Stats::of(&[160.0; 5]);
            }
        }
        let s = FisSection::of(&r).unwrap().sentences();
        assert!(s.contains("has 0.500× MIS-40's error (rel. RMSE 0.0200 against 0.0400; 1.00× the goal's bound) in 0.400× its GPU time (160.0 against 400.0 ms): **met** (error half met, time half met)"), "{s}");
        // 0.02 keeping 0.01: bias 0.0079 (0.20×), noise 0.0184.
        assert!(s.contains("bias ≈ 0.008 (0.20× MIS-40's error) and noise ≈ 0.018: the bias is within the goal's bound"), "{s}");
        let mut r = synthetic();
        r.cases.retain(|c| !owns(&c.matrix));
        assert!(FisSection::of(&r).is_none());
    }
}
