//! The error of a factorization: the relative, cosine-weighted L2 distance
//!
//! E = √(∫∫ (f̃ − f)² cos θi cos θo dωi dωo / ∫∫ f² cos θi cos θo dωi dωo),
//!
//! estimated by Monte Carlo over direction pairs drawn from a **mixture** of densities,
//! with its standard error.
//!
//! # Why a mixture
//! Drawing both directions from the cosine density (what this estimator replaced) gives
//! weights (f̃ − f)² and f², whose variance needs ∫∫ f⁴ cos θi cos θo: finite, but huge
//! for models whose values grow towards grazing (Ward–GMD, Ashikhmin–Shirley) and for a
//! factored p that spikes at the horizon. There the estimate had not converged at 2¹⁸
//! pairs (Ward–GMD 32²: 0.26, 1.19 and 0.80 with 2¹⁸, 2²² and 2²⁴ pairs). Here each pair
//! is drawn by one of several strategies and weighted by the whole mixture's density
//! (the one-sample balance heuristic; Veach 1997, §9.2.2), so a region that any one
//! strategy covers well is estimated well:
//!
//! - ωo: ½ cosine, ½ ∝ p(ωo)² cos θo (a tabulated density over p's cells);
//! - ωi given ωo, equal parts of: cosine; ∝ p(ωi)² cos θi; the half-vector ∝ q(ωh)
//!   and ∝ q(ωh)², ωi its reflection of ωo; and the source's own sampler where it has
//!   one ([`Source::sample`]: every analytic model).
//!
//! The squared factors follow the integrand, whose dominant terms are f̃² and f².
//! Both integrals are estimated from the same pairs and the ratio taken; its standard
//! error comes from the delta method, Var(N̂/D̂) ≈ Var(x − R y)/(n ȳ²), x and y the two
//! per-pair estimates and R the ratio (Owen 2013, *Monte Carlo theory, methods and
//! examples*, §9.2), and se(E) = se(R)/(2E).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::{param, uniform, Factorization, Source};
use crate::brdf::warp::{cosine_hemisphere as cosine, cosine_pdf, reflect};

/// The error estimate and its standard error (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorEstimate {
    /// E.
    pub value: f64,
    /// The standard error of [`ErrorEstimate::value`] (delta method).
    pub std_error: f64,
    /// Pairs drawn.
    pub pairs: usize,
}

/// A piecewise-constant density over the cells of the hemi-octahedral square, the
/// cells those of a size-`n` grid, with weights ∝ the mass of each cell in solid angle.
struct SquareDensity {
    /// Cells per side.
    m: usize,
    /// Cumulative cell masses, last 1.
    cdf: Vec<f64>,
    /// Density of c in each cell (∫ dc = 1 over the square, of area 4).
    density: Vec<f64>,
}

impl SquareDensity {
    /// Cell weights from `weight(ω, s)` at each cell centre (ω the unit direction,
    /// s = |x| + |y| + z of it) times the cell's solid angle ½ s³ · area; `None` when
    /// they have no positive finite total.
    fn new(m: usize, weight: impl Fn(DVec3) -> f64) -> Option<SquareDensity> {
        let area = (2.0 / m as f64).powi(2);
        let w: Vec<f64> = (0..m * m)
            .map(|k| {
                let d = param::from_square(param::cell_centre(k % m, k / m, m));
                let x = weight(d) * param::solid_angle_per_area(d) * area;
                if x.is_finite() && x > 0.0 {
                    x
                } else {
                    0.0
                }
            })
            .collect();
        let total: f64 = w.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let mut acc = 0.0;
        let cdf = w
            .iter()
            .map(|&x| {
                acc += x;
                acc / total
            })
            .collect();
        let density = w.iter().map(|&x| x / total / area).collect();
        Some(SquareDensity { m, cdf, density })
    }

    fn sample(&self, u: DVec2) -> DVec3 {
        let k = self
            .cdf
            .partition_point(|&c| c <= u.x)
            .min(self.cdf.len() - 1);
        let step = 2.0 / self.m as f64;
        let (i, j) = (k % self.m, k / self.m);
        // u.x picks the cell and, remapped within its CDF step, places the point in j's
        // direction; u.y in i's.
        let lo = if k > 0 { self.cdf[k - 1] } else { 0.0 };
        let hi = self.cdf[k];
        let fy = if hi > lo {
            ((u.x - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let fx = u.y;
        param::from_square(DVec2::new(
            -1.0 + (i as f64 + fx) * step,
            -1.0 + (j as f64 + fy) * step,
        ))
    }

    /// Solid-angle density at ω (z > 0): p_c(c) / (½ s³).
    fn pdf(&self, w: DVec3) -> f64 {
        if w.z.is_nan() || w.z <= 0.0 {
            return 0.0;
        }
        let k = param::cell_index(param::to_square(w), self.m);
        self.density[k] / param::solid_angle_per_area(w.normalize())
    }
}

/// [`estimate`]'s value alone.
pub fn relative_error(source: &dyn Source, fact: &Factorization, pairs: usize) -> f64 {
    estimate(source, fact, pairs).value
}

/// E with its standard error from `pairs` pairs (a fixed point set, independent of the
/// fitting pairs; see the module docs).
pub fn estimate(source: &dyn Source, fact: &Factorization, pairs: usize) -> ErrorEstimate {
    estimate_seeded(source, fact, pairs, 0xe44)
}

/// [`estimate`] with another point set.
pub fn estimate_seeded(
    source: &dyn Source,
    fact: &Factorization,
    pairs: usize,
    seed: u32,
) -> ErrorEstimate {
    PairSet::draw(source, fact, pairs, seed).error(fact)
}

/// Direction pairs drawn from the mixture built from one factorization, with the source's
/// values and the importance weights cos θi cos θo / density: they estimate the error of
/// *any* factorization without bias (a fixed proposal), the source evaluated once. The
/// refinement's validation ([`super::factor`]) evaluates its candidates on one set.
pub struct PairSet {
    /// (ωi, ωo, f(ωi, ωo), weight) of each drawn pair; failed draws are left out but
    /// counted in `drawn`.
    pairs: Vec<(DVec3, DVec3, f64, f64)>,
    drawn: usize,
}

impl PairSet {
    /// `pairs` pairs from the mixture of the module docs, its table densities from `fact`.
    pub fn draw(source: &dyn Source, fact: &Factorization, pairs: usize, seed: u32) -> PairSet {
        let n = fact.size;
        let m = (n - 1).max(1);
        let sq = |x: f64| x * x;
        let p2 = SquareDensity::new(m, |w| sq(fact.p(w)) * w.z);
        let q1 = SquareDensity::new(m, |h| fact.q(h));
        let q2 = SquareDensity::new(m, |h| sq(fact.q(h)));
        let own = source.can_sample();
        // Strategies for ωi: 0 cosine, 1 p², 2 q, 3 q², 4 the source's sampler.
        let strategies = 4 + own as usize;
        let pdf_o = |wo: DVec3| {
            0.5 * cosine_pdf(wo) + 0.5 * p2.as_ref().map_or(cosine_pdf(wo), |d| d.pdf(wo))
        };
        let pdf_i = |wo: DVec3, wi: DVec3| {
            let half = |d: &Option<SquareDensity>| {
                let h = (wi + wo).normalize();
                let hw = h.dot(wo);
                match d {
                    Some(d) if hw > 0.0 => d.pdf(h) * 0.25 / hw,
                    Some(_) => 0.0,
                    None => cosine_pdf(wi),
                }
            };
            let mut p = cosine_pdf(wi)
                + p2.as_ref().map_or(cosine_pdf(wi), |d| d.pdf(wi))
                + half(&q1)
                + half(&q2);
            if own {
                p += source.pdf(wo, wi);
            }
            p / strategies as f64
        };
        let per_pair = |k: u32| -> Option<(DVec3, DVec3, f64, f64)> {
            let u = |d: u32| uniform(k, d, seed);
            let u2 = |d: u32| DVec2::new(u(d), u(d + 1));
            let wo = match (u(0) < 0.5, &p2) {
                (false, Some(d)) => d.sample(u2(1)),
                _ => cosine(u2(1)),
            };
            if wo.z.is_nan() || wo.z <= 0.0 {
                return None;
            }
            let pick = ((u(3) * strategies as f64) as usize).min(strategies - 1);
            let ui = u2(4);
            let from_half = |d: &Option<SquareDensity>| match d {
                Some(d) => reflect(wo, d.sample(ui)),
                None => Some(cosine(ui)),
            };
            let wi = match pick {
                0 => Some(cosine(ui)),
                1 => Some(p2.as_ref().map_or(cosine(ui), |d| d.sample(ui))),
                2 => from_half(&q1),
                3 => from_half(&q2),
                _ => source.sample(wo, ui),
            }?;
            if wi.z.is_nan() || wi.z <= 0.0 {
                return None;
            }
            let density = pdf_o(wo) * pdf_i(wo, wi);
            if !(density > 0.0 && density.is_finite()) {
                return None;
            }
            Some((wi, wo, source.eval(wi, wo), wi.z * wo.z / density))
        };
        PairSet {
            pairs: (0..pairs as u32)
                .into_par_iter()
                .filter_map(per_pair)
                .collect(),
            drawn: pairs,
        }
    }

    /// The error of `fact` on these pairs, with its standard error.
    pub fn error(&self, fact: &Factorization) -> ErrorEstimate {
        let sq = |x: f64| x * x;
        let pairs = self.drawn;
        let sums = self
            .pairs
            .par_iter()
            .map(|&(wi, wo, f, w)| {
                let g = fact.eval(wi, wo);
                (sq(g - f) * w, sq(f) * w)
            })
            .map(|(x, y)| [x, y, x * x, y * y, x * y])
            .reduce(
                || [0.0; 5],
                |a, b| {
                    [
                        a[0] + b[0],
                        a[1] + b[1],
                        a[2] + b[2],
                        a[3] + b[3],
                        a[4] + b[4],
                    ]
                },
            );
        let t = pairs as f64;
        let (mx, my) = (sums[0] / t, sums[1] / t);
        if my.is_nan() || my <= 0.0 {
            return ErrorEstimate {
                value: f64::INFINITY,
                std_error: f64::INFINITY,
                pairs,
            };
        }
        let r = mx / my;
        // Var(x − R y) = E[x²] − 2R E[xy] + R² E[y²] − (E[x] − R E[y])², the last term 0.
        let var = (sums[2] / t - 2.0 * r * sums[4] / t + r * r * sums[3] / t).max(0.0);
        let se_r = (var / t).sqrt() / my;
        let value = r.sqrt();
        ErrorEstimate {
            value,
            std_error: if value > 0.0 {
                se_r / (2.0 * value)
            } else {
                se_r.sqrt()
            },
            pairs,
        }
    }
}
