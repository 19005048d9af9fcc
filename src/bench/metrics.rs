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
    }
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
    fn stats_median_and_spread() {
        let s = Stats::of(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!((s.median, s.min, s.max, s.mean), (2.5, 1.0, 10.0, 4.0));
        assert!((s.stdev - (50.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.runs, vec![3.0, 1.0, 2.0, 10.0]);
    }
}
