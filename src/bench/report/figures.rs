//! The figures: every plot is a `Plot` (axes, log scales, labels, legend, an
//! optional Pareto front) drawn by [`super::super::plot::line_chart`], so a new plot is
//! a few lines; the image grids come from [`super::super::plot::image_grid`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use super::fis::{self, FisSection};
use super::{default_bias, find, groups, io};
use crate::bench::harness::{group_key, CaseResult, Images, Results};
use crate::bench::plot::{self, Chart, Series};
use crate::bench::suite::SUITE_STRATEGIES;
use crate::pass::environment::Strategy;
use crate::{Error, Result};

/// A figure written by `write`.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Path relative to the output directory.
    pub path: String,
    /// What it shows.
    pub caption: String,
    /// Which kind: `pareto`, `error_vs_n`, `anisotropy`, `lod_bias`, `fis_pareto`
    /// ([`fis::FIGURE_KIND`]), `grid`.
    pub kind: &'static str,
    /// A detail that `docs/results.md` leaves to the run's output (error-vs-N plots,
    /// grids of fewer than three strategies).
    pub detail: bool,
}

/// Size of every plot, pixels.
const PLOT_SIZE: (u32, u32) = (900, 560);

/// One plot: `plots/KIND_NAME.png`, relative RMSE (log) against an x axis, one line
/// per series.
struct Plot {
    figure: Figure,
    chart: Chart,
}

impl Plot {
    /// A plot of kind `kind` for `name` (made file-name safe), titled `title`, with
    /// relative RMSE on a log y axis.
    fn new(kind: &'static str, name: &str, title: String, caption: String) -> Plot {
        Plot {
            figure: Figure {
                path: format!("plots/{kind}_{}.png", slug(name)),
                caption,
                kind,
                detail: false,
            },
            chart: Chart {
                title,
                x_desc: String::new(),
                y_desc: "relative RMSE".into(),
                x_log: true,
                y_log: true,
                series: Vec::new(),
            },
        }
    }

    /// The x axis.
    fn x(mut self, desc: &str, log: bool) -> Plot {
        self.chart.x_desc = desc.into();
        self.chart.x_log = log;
        self
    }

    /// Marks the plot as a detail left out of `docs/results.md`.
    fn detail(mut self) -> Plot {
        self.figure.detail = true;
        self
    }

    /// Adds a line with markers; points are (x, y, label).
    fn line(&mut self, name: String, color: RGBColor, points: Vec<(f64, f64, Option<String>)>) {
        self.chart.series.push(Series {
            name,
            color,
            points,
            markers: true,
        });
    }

    /// Adds a line of unlabelled points, sorted by x.
    fn points(&mut self, name: String, color: RGBColor, mut pts: Vec<(f64, f64)>) {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.line(
            name,
            color,
            pts.into_iter().map(|(x, y)| (x, y, None)).collect(),
        );
    }

    /// Puts the Pareto front of every point so far under the lines, as a light band.
    fn pareto_front(mut self) -> Plot {
        let all: Vec<(f64, f64)> = self
            .chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| (p.0, p.1)))
            .collect();
        self.chart.series.insert(
            0,
            Series {
                name: "Pareto front".into(),
                color: RGBColor(215, 215, 215),
                points: plot::pareto_front(&all)
                    .into_iter()
                    .map(|(x, y)| (x, y, None))
                    .collect(),
                markers: false,
            },
        );
        self
    }

    /// Draws it under `out`.
    fn draw(self, out: &Path) -> Result<Figure> {
        plot::line_chart(&out.join(&self.figure.path), &self.chart, PLOT_SIZE)?;
        Ok(self.figure)
    }
}

/// File-name-safe form of a group key.
fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() || c == '.' {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').chars().take(90).collect()
}

/// Writes every figure the results support; returns them in order.
pub fn write(results: &Results, images: &Images, out: &Path) -> Result<Vec<Figure>> {
    for d in [out.join("plots"), out.join("grids")] {
        std::fs::create_dir_all(&d).map_err(io(&d))?;
    }
    let mut figures = strategy_plots(results, out)?;
    figures.extend(anisotropy_plots(results, out)?);
    figures.extend(lod_bias_plots(results, out)?);
    figures.extend(fis_plots(results, out)?);
    figures.extend(grids(results, images, out)?);
    Ok(figures)
}

/// Per group comparing ≥ 2 sampled strategies: error against time (with the Pareto
/// front) and error against N.
fn strategy_plots(results: &Results, out: &Path) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for (key, cases) in groups(results) {
        let sampled = SUITE_STRATEGIES[1..]
            .iter()
            .filter(|&&s| find(&cases, s).len() >= 2)
            .count();
        // A group with one sampled strategy (a lod-bias sweep, say) has its own figures.
        if sampled < 2 {
            continue;
        }
        let mut pareto = Plot::new(
            "pareto",
            &key,
            format!("error vs GPU time: {key}"),
            format!("Error against GPU time, {key}; points labelled with N"),
        )
        .x("GPU time, ms (median)", true);
        // The FIS section's matrices show their own figures in docs/results.md.
        if owned(&cases) {
            pareto = pareto.detail();
        }
        let mut vs_n = Plot::new(
            "error_vs_n",
            &key,
            format!("error vs N: {key}"),
            format!("Error against N, {key}"),
        )
        .x("samples per pixel N", true)
        .detail();
        let ns: Vec<f64> = cases
            .iter()
            .filter(|c| c.samples > 0)
            .map(|c| f64::from(c.samples))
            .collect();
        let (lo, hi) = (
            ns.iter().copied().fold(f64::INFINITY, f64::min),
            ns.iter().copied().fold(0.0, f64::max),
        );
        for s in SUITE_STRATEGIES {
            let pts = find(&cases, s);
            let Some(first) = pts.first() else { continue };
            let (name, color) = (s.name().to_string(), plot::strategy_color(Some(s)));
            let label = |c: &CaseResult| (c.samples > 0).then(|| c.samples.to_string());
            pareto.line(
                name.clone(),
                color,
                pts.iter()
                    .map(|c| (c.gpu_ms.median, c.errors.rel_rmse, label(c)))
                    .collect(),
            );
            if s != Strategy::Prefiltered {
                let by_n = pts
                    .iter()
                    .map(|c| (f64::from(c.samples), c.errors.rel_rmse));
                vs_n.points(name, color, by_n.collect());
            } else if lo.is_finite() {
                // prefiltered takes no samples: a flat line across the N range.
                let e = first.errors.rel_rmse;
                vs_n.points(name, color, vec![(lo, e), (hi, e)]);
            }
        }
        figures.push(pareto.pareto_front().draw(out)?);
        figures.push(vs_n.draw(out)?);
    }
    Ok(figures)
}

/// Whether a group belongs to the FIS section ([`fis::owns`]).
fn owned(cases: &[&CaseResult]) -> bool {
    cases.iter().any(|c| fis::owns(&c.matrix))
}

/// The FIS section's figures: per map of its variants matrix, error against GPU time
/// for one lobe ([`FisSection::figure_lobe`]), a line per variant through its N, the
/// FIS strategies' biases in lighter shades of the strategy's colour.
fn fis_plots(results: &Results, out: &Path) -> Result<Vec<Figure>> {
    let Some(f) = FisSection::of(results) else {
        return Ok(Vec::new());
    };
    let Some(lobe) = f.figure_lobe() else {
        return Ok(Vec::new());
    };
    let mut figures = Vec::new();
    for map in &f.maps {
        let name = format!("{} / {map} / {lobe}", fis::VARIANTS);
        let mut p = Plot::new(
            fis::FIGURE_KIND,
            &name,
            format!("FIS variants, error vs GPU time: {map} / {lobe}"),
            format!(
                "Error against GPU time of each FIS variant (b: lod bias), `mc` and `mis`, {map} map, {lobe}; points labelled with N"
            ),
        )
        .x("GPU time, ms (median)", true);
        for v in &f.variants {
            let pts: Vec<(f64, f64, Option<String>)> = f
                .samples
                .iter()
                .filter_map(|&n| f.case(map, &lobe, *v, n))
                .map(|c| {
                    (
                        c.gpu_ms.median,
                        c.errors.rel_rmse,
                        Some(c.samples.to_string()),
                    )
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            // The k-th bias of a strategy, lightened towards white by a third per step.
            let k = f
                .variants
                .iter()
                .filter(|w| w.strategy == v.strategy)
                .position(|w| w == v)
                .unwrap_or(0);
            let RGBColor(r, g, b) = plot::strategy_color(Some(v.strategy));
            let mix = |c: u8| (f64::from(c) + (255.0 - f64::from(c)) * k as f64 / 3.0) as u8;
            let name = match v.bias {
                Some(b) => format!("{} b {b}", v.strategy.name()),
                None => v.strategy.name().to_string(),
            };
            p.line(name, RGBColor(mix(r), mix(g), mix(b)), pts);
        }
        figures.push(p.pareto_front().draw(out)?);
    }
    // The lod bias's justification: geometric-mean error against bias, a line per
    // (strategy, N).
    if !f.biases.is_empty() {
        let pairs = f.biases.iter().map(|b| b.pairs).max().unwrap_or(0);
        let mut p = Plot::new(
            fis::FIGURE_KIND,
            &format!("{} lod bias", fis::VARIANTS),
            "FIS variants: geometric-mean error vs lod bias".into(),
            format!(
                "Geometric mean of the rel. RMSE over {pairs} (map, lobe) pairs against the lod bias, per FIS strategy and N"
            ),
        )
        .x("lod bias", false);
        for (i, b) in f.biases.iter().enumerate() {
            let pts = b.means.iter().map(|&(x, y)| (f64::from(x), y)).collect();
            p.points(
                format!("{} N={}", b.strategy.name(), b.samples),
                plot::palette(i),
                pts,
            );
        }
        figures.push(p.draw(out)?);
    }
    Ok(figures)
}

/// Per (matrix, lighting) whose BRDFs vary αx/αy: error against anisotropy, one line
/// per (BRDF, strategy).
fn anisotropy_plots(results: &Results, out: &Path) -> Result<Vec<Figure>> {
    type Lines = BTreeMap<(&'static str, &'static str), Vec<(f64, f64)>>;
    let mut m: BTreeMap<(String, String), Lines> = BTreeMap::new();
    for c in results.cases.iter().filter(|c| default_bias(c)) {
        let (Some(r), Some(_)) = (c.anisotropy, c.strategy) else {
            continue;
        };
        m.entry((c.matrix.clone(), c.lighting.clone()))
            .or_default()
            .entry((c.brdf.name(), c.strategy_name()))
            .or_default()
            .push((r, c.errors.rel_rmse));
    }
    let mut figures = Vec::new();
    for ((matrix, lighting), lines) in m {
        let varied = lines.values().any(|pts| {
            let mut r: Vec<f64> = pts.iter().map(|p| p.0).collect();
            r.dedup();
            pts.len() >= 2 && r.len() >= 2
        });
        let prefiltered = Strategy::Prefiltered.name();
        if !varied || !lines.keys().any(|(_, s)| *s == prefiltered) {
            continue;
        }
        let mut p = Plot::new(
            "anisotropy",
            &format!("{matrix}_{lighting}"),
            format!("error vs anisotropy: {matrix} / {lighting}"),
            format!("Error against anisotropy αx/αy, {matrix} / {lighting}"),
        )
        .x("αx / αy", true);
        for (i, ((brdf, strategy), pts)) in lines.into_iter().enumerate() {
            p.points(format!("{brdf} {strategy}"), plot::palette(i), pts);
        }
        figures.push(p.draw(out)?);
    }
    Ok(figures)
}

/// Per group with a FIS lod-bias sweep: error against the bias, one line per N.
fn lod_bias_plots(results: &Results, out: &Path) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for (key, cases) in groups(results) {
        let mut by_n: BTreeMap<u32, Vec<(f64, f64)>> = BTreeMap::new();
        for c in cases.iter().filter(|c| c.strategy == Some(Strategy::Fis)) {
            if let Some(b) = c.lod_bias {
                by_n.entry(c.samples)
                    .or_default()
                    .push((f64::from(b), c.errors.rel_rmse));
            }
        }
        if !by_n.values().any(|v| v.len() >= 2) {
            continue;
        }
        let mut p = Plot::new(
            "lod_bias",
            &key,
            format!("FIS error vs lod bias: {key}"),
            format!("FIS error against lod bias, {key}"),
        )
        .x("lod bias", false);
        if owned(&cases) {
            p = p.detail();
        }
        for (i, (n, pts)) in by_n.into_iter().enumerate() {
            p.points(format!("fis N={n}"), plot::palette(i), pts);
        }
        figures.push(p.draw(out)?);
    }
    Ok(figures)
}

/// The image grid of each group with ≥ 2 strategies shown, and per anisotropy sweep
/// the grids stacked by αx/αy.
fn grids(results: &Results, images: &Images, out: &Path) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    // (matrix, lighting, BRDF) → [(αx/αy, grid file)].
    type Sweeps = BTreeMap<(String, String, &'static str), Vec<(f64, String)>>;
    let mut sweeps = Sweeps::new();
    for (key, g) in &images.groups {
        if g.cases.len() < 2 {
            continue;
        }
        let f = format!("grids/grid_{}.png", slug(key));
        plot::image_grid(&out.join(&f), key, g)?;
        let sweep = results.cases.iter().find(|c| {
            c.strategy == Some(Strategy::Prefiltered)
                && c.anisotropy.is_some()
                && group_key(&c.matrix, &c.scene, &c.lighting, &c.brdf_label) == *key
        });
        if let Some(c) = sweep {
            sweeps
                .entry((c.matrix.clone(), c.lighting.clone(), c.brdf.name()))
                .or_default()
                .push((c.anisotropy.unwrap_or(0.0), f.clone()));
        }
        figures.push(Figure {
            path: f,
            caption: format!("Reference and each strategy, with per-pixel error maps: {key}"),
            kind: "grid",
            detail: g.cases.len() < 3 || key.starts_with(&format!("{} / ", fis::VARIANTS)),
        });
    }
    for ((matrix, lighting, brdf), mut grids) in sweeps {
        if grids.len() < 2 {
            continue;
        }
        grids.sort_by(|a, b| a.0.total_cmp(&b.0));
        let f = format!(
            "grids/anisotropy_{}.png",
            slug(&format!("{matrix}_{lighting}_{brdf}"))
        );
        stack_vertically(
            &grids.iter().map(|(_, g)| out.join(g)).collect::<Vec<_>>(),
            &out.join(&f),
        )?;
        let ratios: Vec<String> = grids.iter().map(|(r, _)| format!("{r:.0}")).collect();
        figures.push(Figure {
            path: f,
            caption: format!(
                "{brdf} under {lighting} as αx/αy grows (top to bottom: {}): reference, each strategy, error maps",
                ratios.join(", ")
            ),
            kind: "grid",
            detail: false,
        });
    }
    Ok(figures)
}

/// Stacks PNGs of the same width into one, top to bottom.
fn stack_vertically(parts: &[PathBuf], dst: &Path) -> Result<()> {
    let mut imgs = Vec::new();
    for p in parts {
        let img = image::open(p)
            .map_err(|source| Error::Image {
                path: p.clone(),
                source,
            })?
            .into_rgb8();
        imgs.push(img);
    }
    let w = imgs.iter().map(|i| i.width()).max().unwrap_or(1);
    let h: u32 = imgs.iter().map(|i| i.height()).sum();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut y0 = 0;
    for img in &imgs {
        for (x, y, px) in img.enumerate_pixels() {
            let i = (((y0 + y) * w + x) * 3) as usize;
            buf[i..i + 3].copy_from_slice(&px.0);
        }
        y0 += img.height();
    }
    plot::save_rgb(dst, w, h, buf)
}
