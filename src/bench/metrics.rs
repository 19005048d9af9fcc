//! Error figures of a frame against its reference, and timing statistics.

use serde::{Deserialize, Serialize};

/// Floor of a pixel's reference magnitude in its relative error, so that black
/// reference pixels do not divide by zero.
pub const REL_FLOOR: f64 = 1e-3;

/// How far a frame is from its reference, over the pixels the object covers.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Errors {
    /// sqrt(mean over covered pixels and rgb channels of (x − ref)²), linear radiance.
    pub rmse: f64,
    /// Relative MSE: Σ (x − ref)² / Σ ref².
    pub rel_mse: f64,
    /// sqrt(rel_mse), the figure the plots use.
    pub rel_rmse: f64,
    /// PSNR in dB of the tone-mapped images (the PNG tone map, exposure 1, peak 1);
    /// `None` when they are identical.
    pub psnr_db: Option<f64>,
    /// Largest |x − ref| of any covered channel, linear radiance.
    pub max_abs: f64,
    /// Fraction of covered pixels whose relative error ‖x − ref‖ / max(‖ref‖, 1e-3)
    /// (rgb Euclidean norms) exceeds `threshold`.
    pub frac_above: f64,
    /// The threshold of `frac_above`.
    pub threshold: f64,
    /// Covered pixels.
    pub pixels: usize,
    /// Relative RMSE after a 3×3 box filter of both images ([`box3_rel_rmse`]): noise
    /// averages away, a bias shared by neighbours stays. `None` where the image's
    /// width was not known (results written before this figure existed).
    #[serde(default)]
    pub rel_rmse_box3: Option<f64>,
}

/// A pixel's relative error (see [`Errors::frac_above`]).
pub fn pixel_rel_error(x: [f64; 3], r: [f64; 3]) -> f64 {
    let d = ((x[0] - r[0]).powi(2) + (x[1] - r[1]).powi(2) + (x[2] - r[2]).powi(2)).sqrt();
    let n = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    d / n.max(REL_FLOOR)
}

/// The error figures of `x` against `reference` over the `covered` pixels.
pub fn errors(x: &[[f64; 3]], reference: &[[f64; 3]], covered: &[bool], threshold: f64) -> Errors {
    let tm = |v: f64| f64::from(crate::output::tone_map(v as f32, 1.0));
    let (mut se, mut sr, mut se_tm, mut max_abs) = (0.0, 0.0, 0.0, 0.0f64);
    let (mut n, mut above) = (0usize, 0usize);
    for ((a, r), &c) in x.iter().zip(reference).zip(covered) {
        if !c {
            continue;
        }
        n += 1;
        for k in 0..3 {
            let d = a[k] - r[k];
            se += d * d;
            sr += r[k] * r[k];
            max_abs = max_abs.max(d.abs());
            se_tm += (tm(a[k]) - tm(r[k])).powi(2);
        }
        if pixel_rel_error(*a, *r) > threshold {
            above += 1;
        }
    }
    let channels = (3 * n).max(1) as f64;
    let mse_tm = se_tm / channels;
    let rel_mse = se / sr.max(f64::MIN_POSITIVE);
    Errors {
        rmse: (se / channels).sqrt(),
        rel_mse,
        rel_rmse: rel_mse.sqrt(),
        psnr_db: (mse_tm > 0.0).then(|| -10.0 * mse_tm.log10()),
        max_abs,
        frac_above: above as f64 / n.max(1) as f64,
        threshold,
        pixels: n,
        rel_rmse_box3: None,
    }
}

/// [`errors`] of an image `width` pixels wide, with [`Errors::rel_rmse_box3`].
pub fn image_errors(
    x: &[[f64; 3]],
    reference: &[[f64; 3]],
    covered: &[bool],
    width: usize,
    threshold: f64,
) -> Errors {
    Errors {
        rel_rmse_box3: Some(box3_rel_rmse(x, reference, covered, width)),
        ..errors(x, reference, covered, threshold)
    }
}

/// The mean of `img` over the covered pixels of the 3×3 neighbourhood of pixel `i`
/// (itself covered) in an image `width` pixels wide.
fn box3_at(img: &[[f64; 3]], covered: &[bool], width: usize, i: usize) -> [f64; 3] {
    let (x, y) = ((i % width) as isize, (i / width) as isize);
    let height = (img.len() / width) as isize;
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (u, v) = (x + dx, y + dy);
            if u < 0 || v < 0 || u >= width as isize || v >= height {
                continue;
            }
            let j = (v * width as isize + u) as usize;
            if covered[j] {
                for k in 0..3 {
                    sum[k] += img[j][k];
                }
                n += 1.0;
            }
        }
    }
    sum.map(|s| s / n)
}

/// Relative RMSE sqrt(Σ (x̄ − r̄)² / Σ r̄²) over the covered pixels after a 3×3 box
/// filter of the estimate and of the reference (x̄, r̄: the means over the covered
/// pixels of each 3×3 neighbourhood, so the background never leaks in). Per-pixel
/// noise that is independent between neighbours falls by up to 3× (1/√9); a bias
/// that neighbours share stays, so its ratio to `rel_rmse` tells noise from bias.
pub fn box3_rel_rmse(
    x: &[[f64; 3]],
    reference: &[[f64; 3]],
    covered: &[bool],
    width: usize,
) -> f64 {
    if width == 0 {
        return f64::NAN;
    }
    let (mut se, mut sr) = (0.0, 0.0);
    for i in (0..x.len().min(reference.len()).min(covered.len())).filter(|&i| covered[i]) {
        let (a, r) = (
            box3_at(x, covered, width, i),
            box3_at(reference, covered, width, i),
        );
        for k in 0..3 {
            se += (a[k] - r[k]).powi(2);
            sr += r[k] * r[k];
        }
    }
    (se / sr.max(f64::MIN_POSITIVE)).sqrt()
}

/// Median, spread and the raw values of repeated measurements (ms).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Stats {
    /// Median.
    pub median: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub stdev: f64,
    /// Every value, in run order.
    pub runs: Vec<f64>,
}

impl Stats {
    /// Statistics of `v` (must not be empty; an empty list gives NaNs).
    pub fn of(v: &[f64]) -> Stats {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => s[n / 2],
            _ => 0.5 * (s[n / 2 - 1] + s[n / 2]),
        };
        let mean = s.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Stats {
            median,
            min: s.first().copied().unwrap_or(f64::NAN),
            max: s.last().copied().unwrap_or(f64::NAN),
            mean,
            stdev: var.sqrt(),
            runs: v.to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_of_a_known_difference() {
        let r = vec![[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [9.0, 9.0, 9.0]];
        // Pixel 0 off by 0.1 per channel, pixel 1 exact, pixel 2 not covered.
        let x = vec![[1.1, 1.1, 1.1], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]];
        let e = errors(&x, &r, &[true, true, false], 0.05);
        assert_eq!(e.pixels, 2);
        assert!((e.rmse - (0.03f64 / 6.0).sqrt()).abs() < 1e-12);
        assert!((e.rel_mse - 0.03 / 15.0).abs() < 1e-12);
        assert!((e.max_abs - 0.1).abs() < 1e-12);
        // Pixel 0's relative error is 0.1 > 0.05; pixel 1's is 0.
        assert_eq!(e.frac_above, 0.5);
        assert!(e.psnr_db.is_some_and(|p| p > 20.0 && p.is_finite()));
        assert_eq!(errors(&r, &r, &[true; 3], 0.05).psnr_db, None);
    }

    #[test]
    fn box_filter_removes_noise_and_keeps_a_constant_bias() {
        // 3×3 image, reference 1 everywhere; a fourth column is background holding
        // garbage that must not leak into the filter.
        let w = 4;
        let covered: Vec<bool> = (0..12).map(|i| i % w != 3).collect();
        let reference: Vec<[f64; 3]> = (0..12)
            .map(|i| if i % w == 3 { [0.0; 3] } else { [1.0; 3] })
            .collect();
        let with = |f: &dyn Fn(usize, usize) -> f64| -> Vec<[f64; 3]> {
            (0..12)
                .map(|i| match (i % w, i / w) {
                    (3, _) => [1e3; 3],
                    (x, y) => [f(x, y); 3],
                })
                .collect()
        };
        // Checkerboard noise ±0.1: raw rel. RMSE 0.1. After the box filter the corners'
        // (2 + and 2 − of 4) and edges' (3 and 3 of 6) means are exact, the centre's is
        // 1 + 0.1 (5 − 4)/9: rel. RMSE sqrt((0.1/9)² / 9) = 0.1/27.
        let d = 0.1;
        let noisy = with(&|x, y| if (x + y) % 2 == 0 { 1.0 + d } else { 1.0 - d });
        let raw = image_errors(&noisy, &reference, &covered, w, 0.05);
        assert!((raw.rel_rmse - d).abs() < 1e-12, "{raw:?}");
        let boxed = raw.rel_rmse_box3.unwrap();
        assert!((boxed - d / 27.0).abs() < 1e-12, "{boxed}");
        // A constant bias of 0.1 survives the filter whole.
        let biased = with(&|_, _| 1.0 + d);
        let b = image_errors(&biased, &reference, &covered, w, 0.05);
        assert!((b.rel_rmse - d).abs() < 1e-12 && (b.rel_rmse_box3.unwrap() - d).abs() < 1e-12);
        assert_eq!(
            errors(&biased, &reference, &covered, 0.05).rel_rmse_box3,
            None
        );
    }

    #[test]
    fn stats_median_and_spread() {
        let s = Stats::of(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!((s.median, s.min, s.max, s.mean), (2.5, 1.0, 10.0, 4.0));
        assert!((s.stdev - (50.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.runs, vec![3.0, 1.0, 2.0, 10.0]);
    }
}
