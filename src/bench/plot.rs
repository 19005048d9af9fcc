//! The benchmark's figures: line charts drawn with `plotters` into an RGB buffer and
//! encoded as PNG by `image`, and the side-by-side image grids.
//!
//! Text needs a TrueType font, looked up at run time (`$BURNISH_FONT`, then DejaVu
//! Sans or Liberation Sans in the usual places); without one the figures are drawn
//! without any text rather than not at all.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use super::harness::ImageGroup;
use super::metrics::pixel_rel_error;
use crate::pass::environment::Strategy;
use crate::{Error, Result};

const FONT_PATHS: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
];

/// Whether text can be drawn: registers the first font found, once per process.
pub fn fonts_available() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let candidates = std::env::var_os("BURNISH_FONT")
            .map(PathBuf::from)
            .into_iter()
            .chain(FONT_PATHS.iter().map(PathBuf::from));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                // plotters keeps the font for the life of the process.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

/// The colour of a strategy (`None`: point lights) in every figure.
pub fn strategy_color(strategy: Option<Strategy>) -> RGBColor {
    match strategy {
        Some(Strategy::Prefiltered) => RGBColor(0, 0, 0),
        Some(Strategy::Grid) => RGBColor(230, 140, 0),
        Some(Strategy::Mc) => RGBColor(210, 30, 30),
        Some(Strategy::Fis) => RGBColor(30, 90, 220),
        Some(Strategy::FisAniso) => RGBColor(190, 40, 150),
        Some(Strategy::FisShared) => RGBColor(140, 90, 30),
        Some(Strategy::Mis) => RGBColor(20, 150, 60),
        Some(Strategy::MisAlias) => RGBColor(130, 200, 110),
        Some(Strategy::Split) => RGBColor(0, 150, 160),
        Some(Strategy::SplitTable) => RGBColor(120, 200, 210),
        None => RGBColor(140, 60, 170),
        Some(_) => RGBColor(100, 100, 100),
    }
}

/// A colour from a small palette, for series that are not strategies.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(30, 90, 220),
        RGBColor(210, 30, 30),
        RGBColor(20, 150, 60),
        RGBColor(230, 140, 0),
        RGBColor(140, 60, 170),
        RGBColor(0, 150, 160),
        RGBColor(120, 80, 40),
        RGBColor(0, 0, 0),
    ];
    P[i % P.len()]
}

/// A chart point: x, y and an optional label.
type Point = (f64, f64, Option<String>);

/// One line of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// (x, y, point label) in data units, sorted by x.
    pub points: Vec<Point>,
    /// Whether the points get markers (false: a wide light band, drawn first).
    pub markers: bool,
}

/// A chart of lines.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Caption.
    pub title: String,
    /// X axis description.
    pub x_desc: String,
    /// Y axis description.
    pub y_desc: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// The lines.
    pub series: Vec<Series>,
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::InvalidArgument(format!("drawing {}: {e}", path.display()))
}

/// Saves an RGB buffer as PNG.
pub fn save_rgb(path: &Path, w: u32, h: u32, buf: Vec<u8>) -> Result<()> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder as _;
    if buf.len() != (w * h * 3) as usize {
        return Err(plot_err(path, "buffer size does not match"));
    }
    let file = std::fs::File::create(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // Best compression: the figures are committed under docs/.
    PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    )
    .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
    .map_err(|source| Error::Image {
        path: path.to_path_buf(),
        source,
    })
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v:.p$}", p = (-a.log10()).ceil() as usize + 1)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// Draws `chart` as a `w`×`h` PNG at `path`. Points that a log axis cannot show
/// (≤ 0, non-finite) are left out.
pub fn line_chart(path: &Path, chart: &Chart, (w, h): (u32, u32)) -> Result<()> {
    let text = fonts_available();
    let tx = |v: f64, log: bool| if log { v.log10() } else { v };
    let series: Vec<(Series, Vec<Point>)> = chart
        .series
        .iter()
        .map(|s| {
            let pts = s
                .points
                .iter()
                .filter(|(x, y, _)| {
                    x.is_finite()
                        && y.is_finite()
                        && (!chart.x_log || *x > 0.0)
                        && (!chart.y_log || *y > 0.0)
                })
                .map(|(x, y, l)| (tx(*x, chart.x_log), tx(*y, chart.y_log), l.clone()))
                .collect();
            (s.clone(), pts)
        })
        .collect();
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|(x, y, _)| (*x, *y)))
        .collect();
    if all.is_empty() {
        return Err(plot_err(path, "no point to plot"));
    }
    let range = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.08).max(0.05);
        (lo - pad)..(hi + pad)
    };
    // The legend goes to the upper corner the first line leaves free.
    let rising = series
        .first()
        .and_then(|(_, p)| Some(p.last()?.1 > p.first()?.1))
        .unwrap_or(false);
    let legend_at = if rising {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    };
    let xr = range(all.iter().map(|p| p.0).collect());
    let yr = range(all.iter().map(|p| p.1).collect());
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        let mut builder = ChartBuilder::on(&root);
        builder.margin(12);
        if text {
            builder
                .caption(&chart.title, ("sans-serif", 18))
                .x_label_area_size(40)
                .y_label_area_size(60);
        }
        let mut c = builder
            .build_cartesian_2d(xr, yr)
            .map_err(|e| plot_err(path, e))?;
        // Log axes tick at round exponents; two significant digits read better there.
        let fx = |v: &f64| {
            if chart.x_log {
                fmt_num(round_sig(10f64.powf(*v), 2))
            } else {
                fmt_num(*v)
            }
        };
        let fy = |v: &f64| {
            if chart.y_log {
                fmt_num(round_sig(10f64.powf(*v), 2))
            } else {
                fmt_num(*v)
            }
        };
        let mut mesh = c.configure_mesh();
        mesh.light_line_style(WHITE);
        if text {
            mesh.x_desc(chart.x_desc.as_str())
                .y_desc(chart.y_desc.as_str())
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .label_style(("sans-serif", 13));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| plot_err(path, e))?;
        for (s, pts) in &series {
            let color = s.color;
            // A series without point markers (the Pareto front) is drawn as a wide,
            // light band under the others.
            let width = if s.markers { 2 } else { 7 };
            let line = c
                .draw_series(LineSeries::new(
                    pts.iter().map(|(x, y, _)| (*x, *y)),
                    color.stroke_width(width),
                ))
                .map_err(|e| plot_err(path, e))?;
            if text {
                line.label(s.name.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
            c.draw_series(
                pts.iter()
                    .filter(|_| s.markers)
                    .map(|(x, y, _)| Circle::new((*x, *y), 3, color.filled())),
            )
            .map_err(|e| plot_err(path, e))?;
            if text {
                c.draw_series(pts.iter().filter_map(|(x, y, l)| {
                    l.as_ref().map(|l| {
                        EmptyElement::at((*x, *y))
                            + Text::new(l.clone(), (4, -14), ("sans-serif", 11).into_font())
                    })
                }))
                .map_err(|e| plot_err(path, e))?;
            }
        }
        if text {
            c.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(legend_at)
                .draw()
                .map_err(|e| plot_err(path, e))?;
        }
        root.present().map_err(|e| plot_err(path, e))?;
    }
    save_rgb(path, w, h, buf)
}

fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let m = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * m).round() / m
}

/// The points of `pts` (x, y) that no other point beats in both coordinates
/// (lower is better in both), sorted by x: the Pareto front.
pub fn pareto_front(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in v {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// A false colour for t in [0, 1]: black → purple → orange → yellow (inferno-like).
fn false_colour(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.0, 0.0, 4.0],
        [87.0, 16.0, 110.0],
        [188.0, 55.0, 84.0],
        [249.0, 142.0, 9.0],
        [252.0, 255.0, 164.0],
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let c = |k: usize| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f) as u8;
    [c(0), c(1), c(2)]
}

/// Relative errors the error maps span, log scale.
pub const ERROR_MAP_RANGE: (f64, f64) = (1e-3, 1.0);

fn error_colour(e: f64) -> [u8; 3] {
    let (lo, hi) = ERROR_MAP_RANGE;
    false_colour((e.max(lo).log10() - lo.log10()) / (hi.log10() - lo.log10()))
}

/// Draws the image grid of a group: top row the reference and each strategy
/// (tone-mapped as the PNG output is), bottom row each strategy's per-pixel relative
/// error in false colour (log scale over [`ERROR_MAP_RANGE`]), with a colour bar.
pub fn image_grid(path: &Path, title: &str, g: &ImageGroup) -> Result<()> {
    let text = fonts_available();
    let scale = (192 / g.size.max(1)).max(1);
    let cell = g.size * scale;
    let pad = 6u32;
    let head = if text { 44 } else { pad };
    let cols = 1 + g.cases.len() as u32;
    let bar = 26u32;
    let w = cols * (cell + pad) + pad;
    let h = head + 2 * (cell + pad) + bar + if text { 18 } else { 0 } + pad;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut put = |x: u32, y: u32, c: [u8; 3]| {
        if x < w && y < h {
            let i = ((y * w + x) * 3) as usize;
            buf[i..i + 3].copy_from_slice(&c);
        }
    };
    let tm = |v: f64| (crate::output::tone_map(v as f32, 1.0) * 255.0 + 0.5) as u8;
    let checker = |x: u32, y: u32| {
        if (x / 8 + y / 8).is_multiple_of(2) {
            [200, 200, 200]
        } else {
            [230, 230, 230]
        }
    };
    let n = g.size as usize;
    let mut blit = |col: u32, row: u32, px: &dyn Fn(usize) -> Option<[u8; 3]>| {
        let (x0, y0) = (pad + col * (cell + pad), head + row * (cell + pad));
        for y in 0..cell {
            for x in 0..cell {
                let i = (y / scale) as usize * n + (x / scale) as usize;
                put(x0 + x, y0 + y, px(i).unwrap_or_else(|| checker(x, y)));
            }
        }
    };
    let cov = &g.covered;
    let rgb = |v: &Vec<[f64; 3]>, i: usize| {
        cov.get(i)
            .copied()
            .unwrap_or(false)
            .then(|| [tm(v[i][0]), tm(v[i][1]), tm(v[i][2])])
    };
    blit(0, 0, &|i| rgb(&g.reference, i));
    for (k, (_, _, frame)) in g.cases.iter().enumerate() {
        let col = k as u32 + 1;
        blit(col, 0, &|i| rgb(frame, i));
        blit(col, 1, &|i| {
            cov.get(i)
                .copied()
                .unwrap_or(false)
                .then(|| error_colour(pixel_rel_error(frame[i], g.reference[i])))
        });
    }
    // The colour bar under the error row.
    let by = head + 2 * (cell + pad);
    let bw = w - 2 * pad;
    for x in 0..bw {
        let t = f64::from(x) / f64::from(bw - 1).max(1.0);
        for y in 0..bar / 2 {
            put(pad + x, by + y, false_colour(t));
        }
    }
    if text {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let font = ("sans-serif", 14).into_font().color(&BLACK);
        let draw = |s: &str, x: u32, y: u32| {
            root.draw(&Text::new(
                s.to_string(),
                (x as i32, y as i32),
                font.clone(),
            ))
            .map_err(|e| plot_err(path, e))
        };
        draw(title, pad, 4)?;
        draw("reference", pad, 24)?;
        for (k, (strategy, samples, _)) in g.cases.iter().enumerate() {
            let label = if *samples > 0 {
                format!("{strategy} N={samples}")
            } else {
                strategy.to_string()
            };
            draw(&label, pad + (k as u32 + 1) * (cell + pad), 24)?;
        }
        let y = head + cell + pad + cell / 2 - 20;
        draw("below: relative error", pad, y)?;
        draw("per pixel, log scale", pad, y + 18)?;
        let (lo, hi) = ERROR_MAP_RANGE;
        draw(&fmt_num(lo), pad, by + bar / 2 + 2)?;
        draw(
            &format!("≥ {}", fmt_num(hi)),
            w - pad - 40,
            by + bar / 2 + 2,
        )?;
        root.present().map_err(|e| plot_err(path, e))?;
    }
    save_rgb(path, w, h, buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_only_undominated_points() {
        let pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (0.5, 9.0)];
        assert_eq!(
            pareto_front(&pts),
            vec![(0.5, 9.0), (1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]
        );
    }

    #[test]
    fn false_colour_ends() {
        assert_eq!(false_colour(0.0), [0, 0, 4]);
        assert_eq!(false_colour(1.0), [252, 255, 164]);
    }
}
