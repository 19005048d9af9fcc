//! Homomorphic factorization of a BRDF into two maps over the hemisphere (McCool, Ang &
//! Ahmad 2001, "Homomorphic factorization of BRDFs for high-performance rendering",
//! SIGGRAPH 2001, §3–4), in f64.
//!
//! # What is factored
//! The BRDF itself, without the cosine (the crate's convention, see [`crate::brdf`]):
//!
//! f(ωi, ωo) ≈ f̃(ωi, ωo) = α · p(ωi) · q(ωh) · p(ωo),  ωh = (ωi + ωo)/|ωi + ωo|,
//!
//! the reciprocal form with one p for both directions, so f̃(ωi, ωo) = f̃(ωo, ωi) holds
//! exactly by construction (the sum ln p(ωi) + ln p(ωo) is evaluated in an
//! order-independent way). The cosine stays outside, as for every other model: the
//! reflected radiance is f̃ · L · cos θi. (McCool et al. fold cos θi into the factored
//! function; that product is not symmetric, so it would break the one-p form.) Both
//! directions are in the local (tangent) frame; f̃ = 0 at or below the horizon.
//!
//! # Maps
//! p and q are vertex-centred N × N grids over the hemi-octahedral square (see
//! [`param`], which says why that parameterization), interpolated bilinearly **in log
//! space**: ln p(ω) = Σ bilinear weights · P_k. The fit is therefore linear in the
//! unknowns, and a shader reproduces it exactly from linearly filtered textures of
//! ln p, ln q and three exponentials. The gauge (p → c p, q → q/c²) is fixed after the
//! solve by max p = max q = 1; α carries the scale.
//!
//! # The fit
//! Weighted linear least squares over M direction pairs k,
//! min Σ_k w_k (ln α + ln p(ωi,k) + ln q(ωh,k) + ln p(ωo,k) − ln f_k)² + λ Σ (Δ² ln p)² + λ Σ (Δ² ln q)²,
//! solved on the normal equations A x = b by preconditioned conjugate gradients
//! ([`solver::pcg_with`], A matrix-free, rayon-parallel over the pairs), stopping at the
//! relative residual ‖b − A x‖ ≤ [`Options::tolerance`] ‖b‖. The preconditioner (for
//! N ≤ [`BAND_MAX`]; Jacobi above) is two-level: per map a band matrix holding each
//! cell's own couplings, p's also the p(ωi)–p(ωo) couplings of near-mirror pairs, and
//! the smoothness term, Cholesky-factored ([`solver::Band`]), plus a coarse-grid
//! correction on a 16² grid per map for the smooth long-range couplings. The Jacobi
//! preconditioner this replaced needed 2,600–2,800 iterations at 128² for Ward–GMD and
//! Ashikhmin–Shirley (the smoothness term's N⁴ conditioning where pairs are sparse, and
//! the weighted highlight pairs, which fix p(ωi) + p(R ωi) but leave its R-odd part
//! loose). Details:
//! - **Pairs**: half with ωo and ωh uniform over the square and ωi the mirror of ωo about
//!   ωh (so every q texel is hit, highlights included), half with ωi and ωo uniform over
//!   the square; pairs with ωi at or below the horizon are dropped. M = 32 N²,
//!   at least 65,536 and at most 2²⁰.
//! - **Zeros**: ln f is taken of max(f, ε · max f) with ε = [`FLOOR`] = 10⁻⁶ (relative to
//!   the largest sampled value, since the BRDF's scale is arbitrary): a zero of f becomes
//!   a value 10⁶ below the peak, never −∞. f̃ is therefore positive wherever the
//!   directions are above the horizon, and finite.
//! - **Weights** w = cos θi cos θo (f/f̄ + 0.05)^e, e = [`Options::value_weight`] = 2, normalized to mean 1, f̄ the weighted
//!   mean of f: a log residual δ is a relative error, so f² δ² approximates the squared
//!   linear error that [`relative_error`] measures; the 0.05 keeps the tails in the fit.
//! - **Smoothness**: second differences Δ² along both grid axes of both maps, with
//!   λ = [`Options::smoothness`] × ((N − 1)/([`SMOOTHNESS_REFERENCE`] − 1))² × M / (number
//!   of difference terms). A smooth function's Δ² is O(1/(N − 1)²), so the factor
//!   (N − 1)² keeps the penalty's pull on the *function* the same at every size: the
//!   discrete problems approximate one continuous one, better as N grows (without it the
//!   pull faded with N and the finer maps were rough at the horizon, where pairs carry
//!   little weight: Ward–GMD's p spiked 2,000× there at 32²). It also fills texels no
//!   pair reaches.
//! - **Refinement** ([`Options::refine`] = [`DEFAULT_REFINE`] steps by default):
//!   Gauss–Newton on the linear error Σ cos θi cos θo (f̃ − f)² / ρ(pair), ρ the fitting
//!   pairs' density (so the sum estimates the integral [`relative_error`] measures).
//!   With f̃(x + δ) ≈ f̃ (1 + A δ) a step is the same weighted least-squares solve, targets
//!   (f − f̃)/f̃ clamped to [−1, 1], weights cos θi cos θo f̃²/ρ; its length is halved up
//!   to three times until the error on independent **validation** pairs
//!   ([`VALIDATION_PAIRS`], an [`error::PairSet`]) falls, and the refinement stops when a
//!   step gains less than [`REFINE_GAIN`]. **Coarse to fine**: above [`COARSEST`]² the
//!   fit starts from the refined fit at half the size, interpolated onto the grid (no log
//!   solve at that size), so a finer map starts from the coarser one's error and the
//!   validation keeps it from rising; the log fit is solved at the coarsest level, or at
//!   every size with `refine` 0.
//!
//! Factorizations are cached under [`crate::cache::cache_dir`]`/factor/`,
//! keyed by an FNV-1a hash of the source's description, the options and this format.

pub mod error;
pub mod param;
pub mod solver;

pub use error::{estimate, relative_error, ErrorEstimate};

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::brdf::merl::Merl;
use crate::brdf::poulin_fournier::{PoulinFournier, ARC_SAMPLES, FLOOR_SAMPLES};
use crate::brdf::{BrdfKind, Material};
use crate::cache::{cache_dir, Fnv64};
use crate::sampling::sequence::pcg_hash;
use crate::{Error, Result};

/// Floor of f relative to its sampled maximum before taking the log (see the module docs).
pub const FLOOR: f64 = 1e-6;
/// Smallest and largest map sizes accepted.
pub const SIZE_RANGE: (usize, usize) = (2, 512);

/// A scalar BRDF to factor: f(ωi, ωo) in 1/sr, without the cosine, 0 at or below the
/// horizon, finite and ≥ 0.
pub trait Source: Sync {
    /// f(ωi, ωo).
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64;
    /// A text that identifies the function completely (the cache key is its hash).
    fn key(&self) -> String;
    /// Whether [`Source::sample`] and [`Source::pdf`] are the source's own importance
    /// sampler (the error estimate uses it as one strategy; [`error`]).
    fn can_sample(&self) -> bool {
        false
    }
    /// ωi for ωo, drawn from the source's sampler; `None` for a failed sample.
    fn sample(&self, _wo: DVec3, _u: DVec2) -> Option<DVec3> {
        None
    }
    /// The density of [`Source::sample`] at ωi.
    fn pdf(&self, _wo: DVec3, _wi: DVec3) -> f64 {
        0.0
    }
}

/// An analytic material's **red** channel (the command line sets grey parameters).
impl Source for Material {
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        Material::eval(self, wi, wo).x
    }
    fn key(&self) -> String {
        format!("material {self:?}")
    }
    fn can_sample(&self) -> bool {
        true
    }
    fn sample(&self, wo: DVec3, u: DVec2) -> Option<DVec3> {
        Material::sample(self, wo, u).map(|s| s.wi)
    }
    fn pdf(&self, wo: DVec3, wi: DVec3) -> f64 {
        Material::pdf(self, wo, wi)
    }
}

/// The red channel of a MERL table.
impl Source for Merl {
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        Merl::eval(self, wi, wo).x
    }
    fn key(&self) -> String {
        self.name.clone()
    }
}

impl Source for PoulinFournier {
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        PoulinFournier::eval(self, wi, wo)
    }
    fn key(&self) -> String {
        format!("{self:?} arc {ARC_SAMPLES} floor {FLOOR_SAMPLES}")
    }
}

/// The source named on the command line: an analytic BRDF (`--param` as for `brdf
/// eval`), `poulin_fournier` (its own parameters, see [`PoulinFournier`]) or `merl`
/// (`table` the file).
pub fn source_from_cli(
    name: &str,
    params: &[String],
    table: Option<&Path>,
) -> Result<Box<dyn Source>> {
    match name {
        "poulin_fournier" => Ok(Box::new(PoulinFournier::from_key_values(params)?)),
        "merl" => {
            let path = table.ok_or_else(|| {
                Error::InvalidArgument("--brdf merl needs --table FILE (a MERL binary BRDF)".into())
            })?;
            if !params.is_empty() {
                return Err(Error::InvalidArgument(
                    "--brdf merl takes no --param (the table is the BRDF)".into(),
                ));
            }
            Ok(Box::new(Merl::read(path)?))
        }
        _ => {
            let kind = BrdfKind::from_name(name)
                .map_err(|e| Error::InvalidArgument(format!("{e}, poulin_fournier, merl")))?;
            Ok(Box::new(Material::from_key_values(kind, params)?))
        }
    }
}

/// Settings of a factorization.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Map size N (N × N vertices each for p and q).
    pub size: usize,
    /// Direction pairs; 0 picks 32 N² in [65,536, 2²⁰].
    pub pairs: usize,
    /// Smoothness weight (see the module docs).
    pub smoothness: f64,
    /// Relative residual ‖b − A x‖/‖b‖ at which CG stops: 10⁻⁷ by default, the loosest
    /// decade at which every source's error at 64² and 128² equals the converged one to
    /// three significant digits (Ashikhmin–Shirley and Ward–GMD need it; the others
    /// settle by 10⁻⁵; measured along the iterations, docs/factorization.md).
    pub tolerance: f64,
    /// Iteration limit of CG.
    pub max_iterations: usize,
    /// Seed of the pair set.
    pub seed: u32,
    /// Exponent e of the value weight (f/f̄ + 0.05)^e (2 by default; 0 is the plain
    /// log-space fit).
    pub value_weight: i32,
    /// Gauss–Newton steps on the linear cos-weighted error, validated on independent
    /// pairs, from the coarser level's fit (module docs, **Refinement**);
    /// [`DEFAULT_REFINE`] by default, 0 for the plain log-space fit at every size.
    pub refine: usize,
}

impl Options {
    /// Defaults for map size `size`.
    pub fn new(size: usize) -> Options {
        Options {
            size,
            pairs: 0,
            smoothness: 3e-3,
            tolerance: 1e-7,
            max_iterations: 3000,
            seed: 0x5eed,
            value_weight: 2,
            refine: DEFAULT_REFINE,
        }
    }

    fn pair_count(&self) -> usize {
        if self.pairs > 0 {
            self.pairs
        } else {
            (32 * self.size * self.size).clamp(1 << 16, 1 << 20)
        }
    }

    fn check(&self) -> Result<()> {
        let (lo, hi) = SIZE_RANGE;
        if !(lo..=hi).contains(&self.size) {
            return Err(Error::InvalidArgument(format!(
                "factorization map size {}: must be between {lo} and {hi}",
                self.size
            )));
        }
        if self.refine > MAX_REFINE {
            return Err(Error::InvalidArgument(format!(
                "factorization refinement steps {}: at most {MAX_REFINE}",
                self.refine
            )));
        }
        if !(self.smoothness >= 0.0 && self.smoothness.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "factorization smoothness {}: must be a finite number ≥ 0",
                self.smoothness
            )));
        }
        Ok(())
    }
}

/// A factored BRDF α p(ωi) q(ωh) p(ωo) (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Factorization {
    /// Map size N.
    pub size: usize,
    /// ln α.
    pub ln_alpha: f64,
    /// ln p at the N² vertices (index j·N + i), max 0.
    pub ln_p: Vec<f64>,
    /// ln q at the N² vertices, max 0.
    pub ln_q: Vec<f64>,
    /// CG iterations the solve took (0 when loaded from the cache).
    pub iterations: usize,
    /// CG's relative residual at exit.
    pub residual: f64,
}

impl Factorization {
    /// The scale α.
    pub fn alpha(&self) -> f64 {
        self.ln_alpha.exp()
    }

    /// p(ω), ω above the horizon.
    pub fn p(&self, w: DVec3) -> f64 {
        param::lookup(&self.ln_p, self.size, w).exp()
    }

    /// q(ωh), ωh above the horizon.
    pub fn q(&self, h: DVec3) -> f64 {
        param::lookup(&self.ln_q, self.size, h).exp()
    }

    /// The table the GPU's `factorized` material kind reads (maps rounded to f32,
    /// sampling tables built).
    pub fn table(&self) -> Result<crate::brdf::factorized::FactorTable> {
        crate::brdf::factorized::FactorTable::new(self.size, self.ln_alpha, &self.ln_p, &self.ln_q)
    }

    /// f̃(ωi, ωo) = α p(ωi) q(ωh) p(ωo), 0 when either is at or below the horizon.
    pub fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        let n = self.size;
        let h = (wi + wo).normalize();
        // (ln p(ωi) + ln p(ωo)) first: commutative, so f̃ is exactly reciprocal.
        let pp = param::lookup(&self.ln_p, n, wi) + param::lookup(&self.ln_p, n, wo);
        (self.ln_alpha + pp + param::lookup(&self.ln_q, n, h)).exp()
    }
}

/// A uniform number in (0, 1) from (index, dimension, seed).
fn uniform(k: u32, d: u32, seed: u32) -> f64 {
    let h = pcg_hash(pcg_hash(k ^ seed.wrapping_mul(0x9e37_79b9)).wrapping_add(d));
    ((h >> 8) as f64 + 0.5) / (1u32 << 24) as f64
}

fn square_point(k: u32, d: u32, seed: u32) -> DVec2 {
    DVec2::new(
        2.0 * uniform(k, d, seed) - 1.0,
        2.0 * uniform(k, d + 1, seed) - 1.0,
    )
}

/// The fitting pairs (see the module docs).
fn fit_pairs(m: usize, seed: u32) -> Vec<(DVec3, DVec3)> {
    (0..(2 * m) as u32)
        .into_par_iter()
        .filter_map(|k| {
            let wo = param::from_square(square_point(k, 0, seed));
            let wi = if k % 2 == 0 {
                let h = param::from_square(square_point(k, 2, seed));
                2.0 * wo.dot(h) * h - wo
            } else {
                param::from_square(square_point(k, 2, seed))
            };
            (wi.z > 1e-6 && wo.z > 1e-6).then(|| (wi.normalize(), wo))
        })
        .collect::<Vec<_>>()
        .into_iter()
        .take(m)
        .collect()
}

/// One fitting pair, independent of the map size: its three directions, ln f (floored)
/// and its weight (normalized to mean 1 over all pairs).
struct Sample {
    wi: DVec3,
    wo: DVec3,
    h: DVec3,
    y: f64,
    w: f64,
}

/// A sample's cells on one level's grid, packed in f32 (40 bytes a row against 80 in
/// f64): the product streams every row once per CG iteration and is memory-bound.
/// A and b are both built from these rounded cells and weights, so the system stays
/// consistent (it is the least-squares problem of pairs moved by ≤ 10⁻⁷ of a cell).
struct Row {
    base: [u32; 3],
    frac: [[f32; 2]; 3],
    w: f32,
}

impl Row {
    fn new(cells: [param::Cell; 3], w: f64) -> Row {
        Row {
            base: cells.map(|c| c.base),
            frac: cells.map(|c| [c.fx as f32, c.fy as f32]),
            w: w as f32,
        }
    }

    /// Cell `k` (0: ωi, 1: ωo, 2: ωh).
    #[inline(always)]
    fn cell(&self, k: usize) -> param::Cell {
        param::Cell {
            base: self.base[k],
            fx: self.frac[k][0] as f64,
            fy: self.frac[k][1] as f64,
        }
    }

    /// The pair's weight.
    #[inline(always)]
    fn weight(&self) -> f64 {
        self.w as f64
    }

    /// acc += w t (tᵀ v), t the 12 taps of [`Row::taps`]: the normal matrix's product,
    /// one pair at a time. Written out per cell (one slice of the 2 × 2 vertices each,
    /// weights computed in registers) since it is half of a solve's time (profile in
    /// docs/factorization.md).
    #[inline(always)]
    fn apply(&self, n: usize, v: &[f64], acc: &mut [f64]) {
        let nn = n * n;
        let (a, b, c) = (self.cell(0), self.cell(1), self.cell(2));
        let (ba, bb, bc) = (a.base as usize, b.base as usize, c.base as usize + nn);
        let (wa, wb, wc) = (bilinear(&a), bilinear(&b), bilinear(&c));
        let ws =
            self.weight() * (gather(v, ba, n, &wa) + gather(v, bb, n, &wb) + gather(v, bc, n, &wc));
        scatter(acc, ba, n, &wa, ws);
        scatter(acc, bb, n, &wb, ws);
        scatter(acc, bc, n, &wc, ws);
    }

    /// The 12 (unknown, weight) taps: ln p at ωi and ωo, ln q (offset `nn`) at ωh.
    fn taps(&self, n: usize) -> [(usize, f64); 12] {
        let nn = n * n;
        let [a, b, c] = [0, 1, 2].map(|k| self.cell(k).taps(n));
        let mut t = [(0usize, 0.0f64); 12];
        for k in 0..4 {
            t[k] = a[k];
            t[4 + k] = b[k];
            t[8 + k] = (c[k].0 + nn, c[k].1);
        }
        t
    }
}

/// acc += Σ_rows w t (tᵀ v) ([`Row::apply`]), compiled for AVX2 as well and picked at
/// run time (same arithmetic in each version).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn apply_rows(rows: &[Row], n: usize, v: &[f64], acc: &mut [f64]) {
    for r in rows {
        r.apply(n, v, acc);
    }
}

/// A cell's four bilinear weights, in the order of [`param::Cell::taps`].
#[inline(always)]
fn bilinear(c: &param::Cell) -> [f64; 4] {
    let (fx, fy) = (c.fx, c.fy);
    [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ]
}

/// Σ w_k v at the cell's four vertices (lower-left `b`, grid width `n`).
#[inline(always)]
fn gather(v: &[f64], b: usize, n: usize, w: &[f64; 4]) -> f64 {
    let s = &v[b..b + n + 2];
    w[0] * s[0] + w[1] * s[1] + w[2] * s[n] + w[3] * s[n + 1]
}

/// acc += x w_k at the cell's four vertices.
#[inline(always)]
fn scatter(acc: &mut [f64], b: usize, n: usize, w: &[f64; 4], x: f64) {
    let s = &mut acc[b..b + n + 2];
    s[0] += x * w[0];
    s[1] += x * w[1];
    s[n] += x * w[2];
    s[n + 1] += x * w[3];
}

/// Maps up to this size get the band-Cholesky preconditioner (its factorization costs
/// N² bw² / 2 multiply-adds per map, bw ≈ 2N for q and 3N for p: 1.7·10⁹ together at
/// 128², 2.8·10¹⁰ at 256²); larger ones fall back to Jacobi.
pub const BAND_MAX: usize = 256;

/// Factors `source` (see the module docs); no cache.
pub fn factor(source: &dyn Source, opt: &Options) -> Result<Factorization> {
    factor_monitored(source, opt, &mut |_, _, _| {})
}

/// [`factor`], calling `monitor(iteration, x, relative residual)` after every CG
/// iteration of the size-N log-space solve (there is one only when [`Options::refine`]
/// is 0 or N ≤ [`COARSEST`]; otherwise the fit starts from the coarser level's), x = [ln p | ln q] before the gauge is fixed (so α = 1:
/// a [`Factorization`] with `ln_alpha` 0 and these maps evaluates to the current f̃).
/// How the stopping rule was chosen (`examples/factor_sweep.rs`, docs/factorization.md).
pub fn factor_monitored(
    source: &dyn Source,
    opt: &Options,
    monitor: &mut dyn FnMut(usize, &[f64], f64),
) -> Result<Factorization> {
    opt.check()?;
    let n = opt.size;
    let nn = n * n;
    let mut spans = Spans::new();
    let pairs = fit_pairs(opt.pair_count(), opt.seed);
    spans.mark("pairs");
    let f: Vec<f64> = pairs
        .par_iter()
        .map(|&(wi, wo)| source.eval(wi, wo))
        .collect();
    spans.mark("brdf evaluation");
    if let Some(bad) = f.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(Error::InvalidArgument(format!(
            "cannot factor {}: it returned {bad} (a BRDF value must be finite and ≥ 0)",
            source.key()
        )));
    }
    let f_max = f.iter().copied().fold(0.0, f64::max);
    if f_max <= 0.0 {
        return Err(Error::InvalidArgument(format!(
            "cannot factor {}: it is zero at every sampled pair",
            source.key()
        )));
    }
    let floor = FLOOR * f_max;
    let cos: Vec<f64> = pairs.iter().map(|(wi, wo)| wi.z * wo.z).collect();
    let f_mean = f.iter().zip(&cos).map(|(f, c)| f * c).sum::<f64>() / cos.iter().sum::<f64>();
    let mut samples: Vec<Sample> = pairs
        .par_iter()
        .zip(f.par_iter())
        .map(|(&(wi, wo), &fv)| Sample {
            wi,
            wo,
            h: (wi + wo).normalize(),
            y: fv.max(floor).ln(),
            w: wi.z * wo.z * (fv / f_mean + 0.05).powi(opt.value_weight),
        })
        .collect();
    let w_mean = samples.iter().map(|r| r.w).sum::<f64>() / samples.len() as f64;
    samples.iter_mut().for_each(|r| r.w /= w_mean);

    spans.mark("samples");
    let (mut x, mut o) = if opt.refine > 0 && n > COARSEST {
        // Coarse to fine: the refined fit at about half the size, interpolated onto this
        // grid, starts the refinement, so a finer map starts from (nearly) the coarser
        // one's error; the log fit is solved at the coarsest level only (where both were
        // tried, the interpolated refined fit had the lower validation error: see
        // docs/factorization.md).
        let coarse = factor(
            source,
            &Options {
                size: (n / 2).max(COARSEST),
                pairs: 0,
                ..*opt
            },
        )?;
        spans.mark(&format!("coarse {}²", coarse.size));
        (
            upsample(&coarse, n),
            solver::Outcome {
                iterations: 0,
                relative_residual: 0.0,
            },
        )
    } else {
        solve(&samples, opt, &mut spans, monitor)
    };
    // One validation set per level, drawn from the start's densities.
    let check = if opt.refine > 0 {
        Some(error::PairSet::draw(
            source,
            &unscaled(&x, n),
            VALIDATION_PAIRS,
            VALIDATION_SEED,
        ))
    } else {
        None
    };
    let validation = |x: &[f64]| {
        check
            .as_ref()
            .map_or(0.0, |c| c.error(&unscaled(x, n)).value)
    };
    let mut e = if opt.refine > 0 { validation(&x) } else { 0.0 };
    for _ in 0..opt.refine {
        if e < REFINE_EXACT {
            break;
        }
        match refine_step(&mut x, e, &samples, &f, &cos, opt, &mut spans, &validation) {
            Some((step, e_new)) => {
                o.iterations += step.iterations;
                o.relative_residual = o.relative_residual.max(step.relative_residual);
                let gain = 1.0 - e_new / e;
                e = e_new;
                if gain < REFINE_GAIN {
                    break;
                }
            }
            None => break,
        }
    }
    let (mut ln_p, mut ln_q) = (x[..nn].to_vec(), x[nn..].to_vec());
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mp, mq) = (max(&ln_p), max(&ln_q));
    ln_p.iter_mut().for_each(|v| *v -= mp);
    ln_q.iter_mut().for_each(|v| *v -= mq);
    let fact = Factorization {
        size: n,
        ln_alpha: 2.0 * mp + mq,
        ln_p,
        ln_q,
        iterations: o.iterations,
        residual: o.relative_residual,
    };
    if !(fact.ln_alpha.is_finite() && fact.ln_p.iter().chain(&fact.ln_q).all(|v| v.is_finite())) {
        return Err(Error::InvalidArgument(format!(
            "factorization of {} did not converge to finite maps",
            source.key()
        )));
    }
    Ok(fact)
}

/// Sizes at or below this are fitted from the log fit alone; larger refined fits start
/// from the refined fit at half the size ([`Options::refine`]).
pub const COARSEST: usize = 8;

/// The map size at which [`Options::smoothness`] is the plain weight; at size N it is
/// scaled by ((N − 1)/(`SMOOTHNESS_REFERENCE` − 1))².
pub const SMOOTHNESS_REFERENCE: usize = 8;

/// `fact` as x = [ln p | ln q] (α = 1: ln α split over the two p's) on a size-`n` grid,
/// by bilinear interpolation of its ln maps at the new vertices.
fn upsample(fact: &Factorization, n: usize) -> Vec<f64> {
    let m = (n - 1) as f64;
    let at = |v: &[f64], k: usize| {
        let c = DVec2::new(
            -1.0 + 2.0 * (k % n) as f64 / m,
            -1.0 + 2.0 * (k / n) as f64 / m,
        );
        param::cell(c, fact.size).lerp(fact.size, v)
    };
    let nn = n * n;
    (0..nn)
        .map(|k| at(&fact.ln_p, k) + 0.5 * fact.ln_alpha)
        .chain((0..nn).map(|k| at(&fact.ln_q, k)))
        .collect()
}

/// The density of [`fit_pairs`]' pairs per dωi dωo (up to a constant): the mixture of
/// ωi, ωo uniform over the square and of ωo, ωh uniform with ωi the mirror, each square
/// point of solid-angle density 1/(2 s³) (dω = ½ s³ dc), the mirror's Jacobian 4 ωo·ωh.
fn pair_density(s: &Sample) -> f64 {
    let sq = |w: DVec3| {
        let t = w.x.abs() + w.y.abs() + w.z;
        1.0 / (2.0 * t * t * t)
    };
    let uniform = sq(s.wi) * sq(s.wo);
    let mirror = sq(s.wo) * sq(s.h) / (4.0 * s.wo.dot(s.h)).max(1e-9);
    0.5 * (uniform + mirror)
}

/// ln f̃ of a sample under x = [ln p | ln q] (before the gauge).
fn ln_fit(x: &[f64], n: usize, s: &Sample) -> f64 {
    let nn = n * n;
    let (p, q) = (&x[..nn], &x[nn..]);
    param::lookup(p, n, s.wi) + param::lookup(p, n, s.wo) + param::lookup(q, n, s.h)
}

/// Pairs of the refinement's validation error: the error [`error::estimate`] measures,
/// on a [`error::PairSet`] independent of the fitting pairs and of the reported error's,
/// drawn once per level from the start's densities. The refinement accepts a step only
/// when it lowers this, so it cannot fit the fitting pairs' noise (its Gauss–Newton
/// objective, over the fitting pairs, is heavy-tailed for models that grow towards
/// grazing: without the check Ward–GMD's and Ashikhmin–Shirley's error rose with the
/// steps, docs/factorization.md).
pub const VALIDATION_PAIRS: usize = 1 << 18;
/// Seed of the validation pairs (not that of [`error::estimate`]).
const VALIDATION_SEED: u32 = 0x7a11d;

/// x = [ln p | ln q] on a size-`n` grid as a [`Factorization`] with α = 1.
fn unscaled(x: &[f64], n: usize) -> Factorization {
    let nn = n * n;
    Factorization {
        size: n,
        ln_alpha: 0.0,
        ln_p: x[..nn].to_vec(),
        ln_q: x[nn..].to_vec(),
        iterations: 0,
        residual: 0.0,
    }
}

/// One Gauss–Newton step on Σ c (f̃ − f)²/ρ: with f̃(x + δ) ≈ f̃ (1 + A δ), the step
/// solves the weighted least squares A δ ≈ r, r = (f − f̃)/f̃ clamped to [−1, 1], with
/// weights c f̃²/ρ, by the same solver; halved up to three times until the `validation`
/// error (independent pairs, [`VALIDATION_PAIRS`]) falls. Returns whether a step was
/// taken: CG's outcome and the new validation error (`e0` the current one).
#[allow(clippy::too_many_arguments)]
fn refine_step(
    x: &mut Vec<f64>,
    e0: f64,
    samples: &[Sample],
    f: &[f64],
    cos: &[f64],
    opt: &Options,
    spans: &mut Spans,
    validation: &dyn Fn(&[f64]) -> f64,
) -> Option<(solver::Outcome, f64)> {
    let n = opt.size;
    let mut step: Vec<Sample> = samples
        .par_iter()
        .zip(f.par_iter().zip(cos.par_iter()))
        .map(|(s, (&fv, &c))| {
            let ft = ln_fit(x, n, s).exp();
            Sample {
                wi: s.wi,
                wo: s.wo,
                h: s.h,
                y: ((fv - ft) / ft).clamp(-1.0, 1.0),
                w: c * ft * ft / pair_density(s),
            }
        })
        .collect();
    let w_mean = step.iter().map(|r| r.w).sum::<f64>() / step.len() as f64;
    if !(w_mean > 0.0 && w_mean.is_finite()) {
        return None;
    }
    step.iter_mut().for_each(|r| r.w /= w_mean);
    let (delta, outcome) = solve(&step, opt, spans, &mut |_, _, _| {});
    let mut t = 1.0;
    for _ in 0..4 {
        let xt: Vec<f64> = x.iter().zip(&delta).map(|(a, d)| a + t * d).collect();
        if !xt.iter().all(|v| v.is_finite()) {
            t *= 0.5;
            continue;
        }
        let e = validation(&xt);
        if e < e0 {
            *x = xt;
            spans.mark(&format!(
                "refinement step ×{t}: validation error {e0:.4e} → {e:.4e}"
            ));
            return Some((outcome, e));
        }
        t *= 0.5;
    }
    None
}

/// The refinement stops after a step that lowers the validation error by less than this
/// fraction (an exact form, or a converged fit).
pub const REFINE_GAIN: f64 = 1e-3;

/// No refinement step is taken from a fit whose validation error is below this (an exact
/// form, to CG's tolerance).
pub const REFINE_EXACT: f64 = 1e-5;

/// Refinement steps by default ([`Options::refine`]; docs/factorization.md).
pub const DEFAULT_REFINE: usize = 3;

/// The most refinement steps [`Options::refine`] accepts (each is a full solve).
pub const MAX_REFINE: usize = 8;

/// The least-squares solve: [ln p | ln q] (before the gauge) and CG's outcome.
fn solve(
    samples: &[Sample],
    opt: &Options,
    spans: &mut Spans,
    monitor: &mut dyn FnMut(usize, &[f64], f64),
) -> (Vec<f64>, solver::Outcome) {
    let (n, tol) = (opt.size, opt.tolerance);
    let nn = n * n;
    let mut x = vec![0.0; 2 * nn];
    let rows: Vec<Row> = samples
        .par_iter()
        .map(|s| {
            let cell = |w| param::cell(param::to_square(w), n);
            Row::new([cell(s.wi), cell(s.wo), cell(s.h)], s.w)
        })
        .collect();
    spans.mark("rows");
    let smooth_terms = 4 * n * n.saturating_sub(2);
    // ((N − 1)/7)²: the discrete Δ² of a smooth map shrinks as 1/(N − 1)², so this keeps
    // the penalty's pull on the *function* the same at every size (module docs).
    let smoothness =
        opt.smoothness * ((n.max(2) - 1) as f64 / (SMOOTHNESS_REFERENCE - 1) as f64).powi(2);
    let lambda = if smooth_terms > 0 {
        smoothness * rows.len() as f64 / smooth_terms as f64
    } else {
        0.0
    };
    // Contiguous parts, a few per thread: one accumulator each, summed at the end.
    let part = rows.len().div_ceil(4 * rayon::current_num_threads()).max(1);
    let (t_apply, t_prec) = (std::cell::Cell::new(0.0), std::cell::Cell::new(0.0));
    let apply = |v: &[f64], out: &mut [f64]| {
        let t = Instant::now();
        let acc = rows
            .par_chunks(part)
            .map(|rs| {
                let mut acc = vec![0.0; 2 * nn];
                apply_rows(rs, n, v, &mut acc);
                acc
            })
            .reduce(
                || vec![0.0; 2 * nn],
                |mut a, b| {
                    a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                    a
                },
            );
        out.copy_from_slice(&acc);
        smooth_apply(v, out, n, lambda);
        t_apply.set(t_apply.get() + t.elapsed().as_secs_f64());
    };
    let mut b = vec![0.0; 2 * nn];
    for (r, s) in rows.iter().zip(samples) {
        for (k, w) in r.taps(n) {
            b[k] += r.weight() * w * s.y;
        }
    }
    let o = if n <= BAND_MAX {
        // Block-diagonal preconditioner: for each map, the part of the normal matrix that
        // lies inside a band, plus the smoothness term, factored exactly (see [`Block`]).
        // With only the cells' own couplings kept, (a + b + c)² ≤ 3 (a² + b² + c²) gives
        // 0 ≤ A ≤ 3 M; p's block also keeps the p(ωi)–p(ωo) coupling of the pairs whose
        // ωo lies near the mirror image R ωi (the highlight's pairs, which carry most of
        // the weight and leave R-odd changes of ln p almost free in A, but not in a
        // cell-local M).
        // Each part timed on its own (they overlap on the threads) for the profile.
        let timed = |f: &dyn Fn() -> Block| {
            let t = Instant::now();
            let b = f();
            (b, t.elapsed().as_secs_f64())
        };
        let (((mp, tp), (mq, tq)), (coarse, tc)) = rayon::join(
            || {
                rayon::join(
                    || timed(&|| Block::new(&rows, n, lambda, true)),
                    || timed(&|| Block::new(&rows, n, lambda, false)),
                )
            },
            || {
                let t = Instant::now();
                let c = Coarse::new(samples, n, smoothness);
                (c, t.elapsed().as_secs_f64())
            },
        );
        spans.mark(&format!(
            "preconditioner setup (p block {tp:.2} s, q block {tq:.2} s, coarse {tc:.2} s)"
        ));
        let precondition = |r: &[f64], z: &mut [f64]| {
            let t = Instant::now();
            let (zp, zq) = z.split_at_mut(nn);
            rayon::join(|| mp.solve(&r[..nn], zp), || mq.solve(&r[nn..], zq));
            if let Some(c) = &coarse {
                c.add_correction(r, z);
            }
            t_prec.set(t_prec.get() + t.elapsed().as_secs_f64());
        };
        solver::pcg_monitored(
            apply,
            precondition,
            &b,
            &mut x,
            tol,
            opt.max_iterations,
            monitor,
        )
    } else {
        let mut diag = vec![0.0; 2 * nn];
        for r in &rows {
            for (k, w) in r.taps(n) {
                diag[k] += r.weight() * w * w;
            }
        }
        smooth_diag(&mut diag, n, lambda);
        solver::pcg(apply, &diag, &b, &mut x, tol, opt.max_iterations)
    };
    spans.mark(&format!(
        "CG, {} iterations (products {:.2} s, preconditioner {:.2} s)",
        o.iterations,
        t_apply.get(),
        t_prec.get()
    ));
    (x, o)
}

/// Wall-clock spans of [`factor`], printed to stderr when `BURNISH_FACTOR_PROFILE` is set
/// (how the solver's time was profiled, docs/factorization.md).
struct Spans {
    on: bool,
    t: Instant,
}

impl Spans {
    fn new() -> Spans {
        Spans {
            on: std::env::var_os("BURNISH_FACTOR_PROFILE").is_some(),
            t: Instant::now(),
        }
    }

    fn mark(&mut self, what: &str) {
        if self.on {
            eprintln!("factor: {what}: {:.3} s", self.t.elapsed().as_secs_f64());
            self.t = Instant::now();
        }
    }
}

/// How far (in rows of the half square, i.e. cells) p's block reaches from a vertex's
/// mirror image R k: a pair whose ωo lies within about this many cells of R ωi keeps
/// its p(ωi)–p(ωo) coupling. 1 (half-bandwidth 4H + 3) until the highlight pairs of
/// Ward–GMD, which spread over more cells as N grows, were measured: 433 CG iterations
/// at 128² with 1, 266 with 2, 233 with 3, 229 with 6, at a factorization cost of
/// N² bw² / 2 (docs/factorization.md).
const MIRROR_ROWS: usize = 2;

/// One map's preconditioner block: a band matrix over the map's vertices in the order
/// `pos`, Cholesky-factored.
///
/// - q (`mirror` false): the natural order j·N + i, half-bandwidth 2N; each pair adds
///   w t tᵀ of its ωh cell's taps t, exact (a cell spans index offsets ≤ N + 1, a second
///   difference along j ≤ 2N).
/// - p (`mirror` true): vertex k and its mirror R k = N² − 1 − k (the direction rotated
///   by π about the normal, c → −c) side by side: position 2 (i·H + j) + layer on the
///   half square j < H = ⌈N/2⌉ (layer 1 holds R of the upper half), i slow, so a cell,
///   a second difference and the mirror cell all lie within 4H + 3; the half-bandwidth
///   is 2H ([`MIRROR_ROWS`] + 1) + 3. Each pair adds w (a + b)(a + b)ᵀ of its ωi and ωo
///   taps when that fits the band (ωo within about [`MIRROR_ROWS`] cells of R ωi, as for
///   the highlight's pairs), else w a aᵀ + w b bᵀ. Couplings
///   across the fold line j = H fall back to their diagonal
///   ([`solver::Band::add_outer`]).
struct Block {
    pos: Vec<usize>,
    band: solver::Band,
}

impl Block {
    fn new(rows: &[Row], n: usize, lambda: f64, mirror: bool) -> Block {
        let nn = n * n;
        let h = n.div_ceil(2);
        let (pos, size, bw): (Vec<usize>, usize, usize) = if mirror {
            let pos = (0..nn)
                .map(|k| {
                    let r = nn - 1 - k;
                    let (v, layer) = if k <= r { (k, 0) } else { (r, 1) };
                    2 * ((v % n) * h + v / n) + layer
                })
                .collect();
            (pos, 2 * n * h, 2 * h * (MIRROR_ROWS + 1) + 3)
        } else {
            ((0..nn).collect(), nn, 2 * n)
        };
        let mut band = solver::Band::new(size, bw);
        let map = |t: [(usize, f64); 4]| t.map(|(k, v)| (pos[k], v));
        // Rows in the order of their first cell's band position, so that the updates
        // sweep the band (tens of MB at 128²) instead of landing at random.
        let lead = if mirror { 0 } else { 2 };
        let mut order: Vec<(u32, u32)> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| (pos[r.base[lead] as usize] as u32, k as u32))
            .collect();
        order.sort_unstable();
        for r in order.iter().map(|&(_, k)| &rows[k as usize]) {
            if mirror {
                let (a, b) = (map(r.cell(0).taps(n)), map(r.cell(1).taps(n)));
                let ab = [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]];
                if !band.add_outer(&ab, r.weight()) {
                    band.add_outer(&a, r.weight());
                    band.add_outer(&b, r.weight());
                }
            } else {
                band.add_outer(&map(r.cell(2).taps(n)), r.weight());
            }
        }
        if lambda > 0.0 {
            for_each_difference(n, |k| {
                band.add_outer(
                    &[(pos[k[0]], 1.0), (pos[k[1]], -2.0), (pos[k[2]], 1.0)],
                    lambda,
                );
            });
        }
        // Positions no vertex uses (odd N's half square has a few): identity rows.
        let mut used = vec![false; size];
        pos.iter().for_each(|&p| used[p] = true);
        for (k, u) in used.iter().enumerate() {
            if !u {
                band.add(k, k, 1.0);
            }
        }
        band.cholesky();
        Block { pos, band }
    }

    /// z = M⁻¹ r for this map.
    fn solve(&self, r: &[f64], z: &mut [f64]) {
        let size = self.band.size();
        let mut rp = vec![0.0; size];
        for (k, &p) in self.pos.iter().enumerate() {
            rp[p] = r[k];
        }
        let mut zp = vec![0.0; size];
        self.band.solve(&rp, &mut zp);
        for (k, &p) in self.pos.iter().enumerate() {
            z[k] = zp[p];
        }
    }
}

/// Size of the coarse grid of the two-level preconditioner.
const COARSE: usize = 16;

/// The coarse-grid correction of the two-level (additive) preconditioner
/// M⁻¹ = B⁻¹ + P A_c⁻¹ Pᵀ (Toselli & Widlund 2005, "Domain Decomposition Methods",
/// §2.3): P the bilinear prolongation from a [`COARSE`]² grid per map to the N² one,
/// A_c the same least-squares problem assembled directly on the coarse grid (its
/// smoothness weight scaled by ((N_c − 1)/(N − 1))⁴, what PᵀDᵀDP gives for a smooth
/// map), plus one gauge term μ g gᵀ (g: ln p += 1, ln q −= 2, μ its mean diagonal) so
/// that A_c is definite. The blocks [`Block`] leave out couplings between distant
/// vertices (p(ωi)–p(ωo), p–q); their smooth part is what this corrects.
struct Coarse {
    nc: usize,
    /// For each fine vertex, its coarse cell.
    cells: Vec<param::Cell>,
    a: solver::Band,
}

impl Coarse {
    fn new(samples: &[Sample], n: usize, smoothness: f64) -> Option<Coarse> {
        let nc = COARSE;
        if n <= 2 * nc {
            return None;
        }
        let (nn, mc) = (n * n, nc * nc);
        let size = 2 * mc;
        // A few parts per thread, each summed into its own matrix (2 MB), then added.
        let part = samples
            .len()
            .div_ceil(2 * rayon::current_num_threads())
            .max(1);
        let mut a = samples
            .par_chunks(part)
            .map(|ss| {
                let mut a = solver::Band::new(size, size - 1);
                for s in ss {
                    let cell = |w| param::cell(param::to_square(w), nc);
                    let [ta, tb, tc] = [cell(s.wi), cell(s.wo), cell(s.h)].map(|c| c.taps(nc));
                    let mut t = [(0usize, 0.0f64); 12];
                    for k in 0..4 {
                        t[k] = ta[k];
                        t[4 + k] = tb[k];
                        t[8 + k] = (tc[k].0 + mc, tc[k].1);
                    }
                    a.add_outer(&t, s.w);
                }
                a
            })
            .reduce_with(|mut a, b| {
                a.add_matrix(&b);
                a
            })
            .unwrap_or_else(|| solver::Band::new(size, size - 1));
        let terms = 4 * nc * (nc - 2);
        let scale = ((nc - 1) as f64 / (n - 1) as f64).powi(4);
        let lambda = smoothness * samples.len() as f64 / terms as f64 * scale;
        for off in [0, mc] {
            for_each_difference(nc, |k| {
                let t = k.map(|k| k + off);
                a.add_outer(&[(t[0], 1.0), (t[1], -2.0), (t[2], 1.0)], lambda);
            });
        }
        let mu = (0..size).map(|k| a.diagonal(k)).sum::<f64>() / size as f64;
        let g: Vec<(usize, f64)> = (0..size)
            .map(|k| (k, if k < mc { 1.0 } else { -2.0 }))
            .collect();
        a.add_outer(&g, mu / (5 * mc) as f64);
        a.cholesky();
        let m = (n - 1) as f64;
        let cells = (0..nn)
            .map(|k| {
                let c = DVec2::new(
                    -1.0 + 2.0 * (k % n) as f64 / m,
                    -1.0 + 2.0 * (k / n) as f64 / m,
                );
                param::cell(c, nc)
            })
            .collect();
        Some(Coarse { nc, cells, a })
    }

    /// z += P A_c⁻¹ Pᵀ r.
    fn add_correction(&self, r: &[f64], z: &mut [f64]) {
        let (nn, mc) = (self.cells.len(), self.nc * self.nc);
        let mut rc = vec![0.0; 2 * mc];
        for (k, cell) in self.cells.iter().enumerate() {
            for (t, w) in cell.taps(self.nc) {
                rc[t] += w * r[k];
                rc[mc + t] += w * r[nn + k];
            }
        }
        let mut yc = vec![0.0; 2 * mc];
        self.a.solve(&rc, &mut yc);
        for (k, cell) in self.cells.iter().enumerate() {
            z[k] += cell.lerp(self.nc, &yc[..mc]);
            z[nn + k] += cell.lerp(self.nc, &yc[mc..]);
        }
    }
}

/// Calls `row` with the three vertex indices of every second difference of a size-`n` grid.
fn for_each_difference(n: usize, mut row: impl FnMut([usize; 3])) {
    for j in 0..n {
        for i in 1..n.saturating_sub(1) {
            row([j * n + i - 1, j * n + i, j * n + i + 1]);
            row([(i - 1) * n + j, i * n + j, (i + 1) * n + j]);
        }
    }
}

/// out += λ DᵀD v for both grids.
fn smooth_apply(v: &[f64], out: &mut [f64], n: usize, lambda: f64) {
    if lambda == 0.0 {
        return;
    }
    for off in [0, n * n] {
        for_each_difference(n, |k| {
            let s = lambda * (v[off + k[0]] - 2.0 * v[off + k[1]] + v[off + k[2]]);
            out[off + k[0]] += s;
            out[off + k[1]] -= 2.0 * s;
            out[off + k[2]] += s;
        });
    }
}

fn smooth_diag(diag: &mut [f64], n: usize, lambda: f64) {
    for off in [0, n * n] {
        for_each_difference(n, |k| {
            diag[off + k[0]] += lambda;
            diag[off + k[1]] += 4.0 * lambda;
            diag[off + k[2]] += lambda;
        });
    }
}

/// Pairs [`relative_error`] uses by default.
pub const ERROR_PAIRS: usize = 1 << 18;

// 02: the band-preconditioned solver (a different iterate within the same tolerance),
// so a cache written by the Jacobi-preconditioned one is not reused. 03: p's band two
// mirror rows wide and the product summed per cell (again another iterate).
// 04: CG stops at the relative residual 10⁻⁷ (was 10⁻⁸) and the rows are f32.
// 05: smoothness scaled with the resolution, three validated Gauss–Newton steps from a
// coarse start by default.
const MAGIC: &[u8; 8] = b"BRNFAC05";

/// The cache file of `source` under `opt` (`None` without a
/// [`cache_dir`]).
pub fn cache_path(source: &dyn Source, opt: &Options) -> Option<PathBuf> {
    let mut h = Fnv64::default();
    h.write(MAGIC)
        .write(source.key().as_bytes())
        .write(format!("{opt:?}").as_bytes());
    Some(
        cache_dir()?
            .join("factor")
            .join(format!("{:016x}.bin", h.finish())),
    )
}

fn load(path: &Path, size: usize) -> Option<Factorization> {
    let bytes = std::fs::read(path).ok()?;
    let nn = size * size;
    if bytes.len() != 8 + 8 + 8 + 16 * nn || &bytes[..8] != MAGIC {
        return None;
    }
    let f64_at = |k: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[k..k + 8]);
        f64::from_le_bytes(b)
    };
    if f64_at(8) as usize != size {
        return None;
    }
    let v: Vec<f64> = (0..2 * nn).map(|k| f64_at(24 + 8 * k)).collect();
    Some(Factorization {
        size,
        ln_alpha: f64_at(16),
        ln_p: v[..nn].to_vec(),
        ln_q: v[nn..].to_vec(),
        iterations: 0,
        residual: 0.0,
    })
}

fn store(path: &Path, fact: &Factorization) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut bytes = MAGIC.to_vec();
    bytes.extend((fact.size as f64).to_le_bytes());
    bytes.extend(fact.ln_alpha.to_le_bytes());
    for v in fact.ln_p.iter().chain(&fact.ln_q) {
        bytes.extend(v.to_le_bytes());
    }
    // Written to a temporary file, then renamed: a reader never sees half a file.
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// [`factor`] through the disk cache (when a [`cache_dir`] is
/// set): `(factorization, true)` when it was read from it.
/// A failure to store is reported on stderr, not returned.
pub fn factor_cached(source: &dyn Source, opt: &Options) -> Result<(Factorization, bool)> {
    opt.check()?;
    let Some(path) = cache_path(source, opt) else {
        return Ok((factor(source, opt)?, false));
    };
    if let Some(f) = load(&path, opt.size) {
        return Ok((f, true));
    }
    let f = factor(source, opt)?;
    if let Err(e) = store(&path, &f) {
        eprintln!("warning: could not cache the factorization: {e}");
    }
    Ok((f, false))
}

/// What `burnish brdf factor` reports (also written as `factor.json`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// The source's description.
    pub brdf: String,
    /// Map size N.
    pub size: usize,
    /// The scale α.
    pub alpha: f64,
    /// [`relative_error`] with [`ERROR_PAIRS`] pairs.
    pub relative_error: f64,
    /// Seconds the factorization took (0 when read from the cache).
    pub seconds: f64,
    /// Whether it came from the cache.
    pub cached: bool,
    /// CG iterations.
    pub iterations: usize,
    /// The form and maps, in words.
    pub form: &'static str,
}

/// The `form` text of a [`Report`].
pub const FORM: &str = "f(wi,wo) ~ alpha p(wi) q(h) p(wo), cosine not included; p.exr, q.exr: \
    N x N vertex grids over the hemi-octahedral square c = (ox+oy, ox-oy), \
    o = (x,y)/(|x|+|y|+z), pixel (i,j) at c = (-1+2i/(N-1), -1+2j/(N-1)), max 1, \
    interpolated bilinearly in log space";

/// Factors (through the cache), measures the error, and writes `p.exr`, `q.exr` and
/// `factor.json` into `dir`.
pub fn factor_to_dir(source: &dyn Source, opt: &Options, dir: &Path) -> Result<Report> {
    let t = Instant::now();
    let (fact, cached) = factor_cached(source, opt)?;
    let seconds = if cached {
        0.0
    } else {
        t.elapsed().as_secs_f64()
    };
    let report = Report {
        brdf: source.key(),
        size: fact.size,
        alpha: fact.alpha(),
        relative_error: relative_error(source, &fact, ERROR_PAIRS),
        seconds,
        cached,
        iterations: fact.iterations,
        form: FORM,
    };
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_map(&dir.join("p.exr"), &fact.ln_p, fact.size)?;
    write_map(&dir.join("q.exr"), &fact.ln_q, fact.size)?;
    let json = dir.join("factor.json");
    let text = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::InvalidArgument(format!("factor.json: {e}")))?;
    std::fs::write(&json, text).map_err(|source| Error::Io { path: json, source })?;
    Ok(report)
}

/// Reads what [`factor_to_dir`] wrote: `DIR/p.exr`, `DIR/q.exr` (square, the same
/// size N ≥ 2, every value positive and finite; the red channel is used) and α from
/// `DIR/factor.json`. Each failure names the file and the problem.
pub fn read_dir(dir: &Path) -> Result<Factorization> {
    if !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "factored BRDF directory {}: not found (write one with `burnish brdf factor --output DIR`)",
            dir.display()
        )));
    }
    let json = dir.join("factor.json");
    let text = std::fs::read_to_string(&json).map_err(|source| Error::Io {
        path: json.clone(),
        source,
    })?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::InvalidArgument(format!("{}: {e}", json.display())))?;
    let alpha = value
        .get("alpha")
        .and_then(|a| a.as_f64())
        .ok_or_else(|| Error::InvalidArgument(format!("{}: no number 'alpha'", json.display())))?;
    if !(alpha > 0.0 && alpha.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "{}: alpha = {alpha} must be positive and finite",
            json.display()
        )));
    }
    let (p, n) = read_map(&dir.join("p.exr"))?;
    let qpath = dir.join("q.exr");
    let (q, nq) = read_map(&qpath)?;
    if nq != n {
        return Err(Error::InvalidArgument(format!(
            "{}: {nq}x{nq}, but p.exr is {n}x{n} (the maps must have the same size)",
            qpath.display()
        )));
    }
    Ok(Factorization {
        size: n,
        ln_alpha: alpha.ln(),
        ln_p: p,
        ln_q: q,
        iterations: 0,
        residual: 0.0,
    })
}

/// One map written by [`write_map`]: its ln values (red channel) and size.
fn read_map(path: &Path) -> Result<(Vec<f64>, usize)> {
    if !path.is_file() {
        return Err(Error::InvalidArgument(format!(
            "{}: not found (a factored BRDF directory holds p.exr, q.exr and factor.json)",
            path.display()
        )));
    }
    let img = image::open(path)
        .map_err(|source| Error::Image {
            path: path.to_path_buf(),
            source,
        })?
        .into_rgba32f();
    let (w, h) = img.dimensions();
    if w != h {
        return Err(Error::InvalidArgument(format!(
            "{}: {w}x{h} is not square (a map is N x N)",
            path.display()
        )));
    }
    let (lo, hi) = SIZE_RANGE;
    let n = w as usize;
    if !(lo..=hi).contains(&n) {
        return Err(Error::InvalidArgument(format!(
            "{}: size {n} is outside {lo}..={hi}",
            path.display()
        )));
    }
    let mut out = Vec::with_capacity(n * n);
    for (k, px) in img.pixels().enumerate() {
        let v = px.0[0] as f64;
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "{}: pixel ({}, {}) = {v}: map values must be positive and finite",
                path.display(),
                k % n,
                k / n
            )));
        }
        out.push(v.ln());
    }
    Ok((out, n))
}

/// Writes exp(ln values) as a grey 32-bit float RGBA EXR, pixel (i, j) = vertex (i, j).
fn write_map(path: &Path, ln_values: &[f64], n: usize) -> Result<()> {
    let data: Vec<f32> = ln_values
        .iter()
        .flat_map(|v| {
            let p = v.exp() as f32;
            [p, p, p, 1.0]
        })
        .collect();
    let img = image::Rgba32FImage::from_raw(n as u32, n as u32, data)
        .ok_or_else(|| Error::InvalidArgument(format!("map buffer does not match {n}x{n}")))?;
    img.save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|source| Error::Image {
            path: path.to_path_buf(),
            source,
        })
}
