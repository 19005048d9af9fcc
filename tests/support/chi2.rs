//! Pearson χ² goodness-of-fit harness for the BRDF samplers, shared by the CPU and GPU
//! tests.
//!
//! - **Cases**: every BRDF over a parameter grid (α ∈ {0.01, 0.05, 0.2, 0.6} with
//!   αx ≠ αy, exponents {5, 50, 500, 5000} with nu ≠ nv) and 5 outgoing directions
//!   (θo = 0°, 30°, 60°, 75°, 85°).
//! - **Cells**: a tensor grid in (cos θi, φi) over the upper hemisphere (dω = d cos θ dφ,
//!   so the horizon is a cell edge), with edges adapted to the lobe: a blend of the
//!   quantiles of an independent pilot sample (70 %) and a uniform grid (30 %). Sharp
//!   lobes (α = 0.01, n = 5000) thus get many cells across them, which is what makes the
//!   test sensitive; the pilot is independent of the tested samples, so the χ²
//!   distribution of the statistic is unaffected.
//! - **Expected counts**: N ∫_cell pdf dω by adaptive Gauss–Legendre quadrature
//!   (4 × 4 points, cells split in four until the split changes the integral by less
//!   than [`QUAD_TOL`]), plus one bin for failed samples with expected N (1 − Σ) and
//!   one for successful samples at or below the horizon (z ≤ 0 or NaN), whose expected
//!   count is 0: any sample there makes the case fail (`impossible`). Cells are pooled
//!   in grid order until each expected count is ≥ 5.
//! - **Decision**: p-value of χ² with (bins − 1) degrees of freedom (statrs), rejected
//!   below the Šidák-corrected level 1 − (1 − 0.01)^(1/cases).
#![allow(dead_code)]

use burnish::brdf::{BrdfKind, Material};
use glam::{DVec2, DVec3};

// Shared with the environment sampler's unit tests (`src/env/sampling.rs`), which
// cannot use this file (it needs the `burnish` crate from outside).
#[path = "pooled_chi2.rs"]
mod pooled;
pub use pooled::pooled_chi2;

/// Samples per case.
pub const SAMPLES: usize = 1_000_000;
/// Overall significance level (before the Šidák correction).
pub const ALPHA: f64 = 0.01;
/// Cells along cos θ and along φ.
pub const BINS_THETA: usize = 40;
pub const BINS_PHI: usize = 48;
/// Absolute tolerance of a cell integral (probability units); × N = 5e-4 counts.
pub const QUAD_TOL: f64 = 5e-10;
const MAX_DEPTH: u32 = 7;

/// One test case.
#[derive(Clone, Debug)]
pub struct Case {
    pub material: Material,
    pub wo: DVec3,
    pub label: String,
}

pub fn dir(theta_deg: f64, phi_deg: f64) -> DVec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// The outgoing directions of every case: θo = 0°, 30°, 60°, 75°, 85° (azimuths vary
/// so that anisotropy matters).
pub fn outgoing() -> Vec<DVec3> {
    vec![
        dir(0.0, 0.0),
        dir(30.0, 20.0),
        dir(60.0, 120.0),
        dir(75.0, 200.0),
        dir(85.0, 300.0),
    ]
}

/// The parameter grid: (label, material) per BRDF.
pub fn materials() -> Vec<(String, Material)> {
    let mut out = Vec::new();
    for kind in BrdfKind::ALL {
        let base = Material::new(kind);
        match kind {
            BrdfKind::Lambert => out.push(("kd=0.2".to_string(), base)),
            BrdfKind::Phong | BrdfKind::BlinnPhong | BrdfKind::Banks => {
                for n in [5.0, 50.0, 500.0, 5000.0] {
                    let mut m = base;
                    m.params.n = n;
                    out.push((format!("n={n}"), m));
                }
            }
            BrdfKind::Ward | BrdfKind::WardGmd | BrdfKind::GgxAniso => {
                for (ax, ay) in [(0.01, 0.05), (0.05, 0.2), (0.2, 0.6), (0.6, 0.01)] {
                    let mut m = base;
                    m.params.alpha_x = ax;
                    m.params.alpha_y = ay;
                    out.push((format!("ax={ax},ay={ay}"), m));
                }
            }
            BrdfKind::AshikhminShirley => {
                for (nu, nv) in [(5.0, 50.0), (50.0, 500.0), (500.0, 5000.0), (5000.0, 5.0)] {
                    let mut m = base;
                    m.params.nu = nu;
                    m.params.nv = nv;
                    out.push((format!("nu={nu},nv={nv}"), m));
                }
            }
            // Not in BrdfKind::ALL; its sampler has its own cases (tests/factorized.rs).
            BrdfKind::Factorized => {}
        }
    }
    for (_, m) in &mut out {
        m.params = m.params.rounded_to_f32();
    }
    out
}

/// Every case, the parameter grid × the outgoing directions (f32-rounded, as the GPU
/// sees them).
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for (label, m) in materials() {
        for wo in outgoing() {
            let wo = DVec3::new(wo.x as f32 as f64, wo.y as f32 as f64, wo.z as f32 as f64);
            out.push(Case {
                material: m,
                wo,
                label: format!(
                    "{} {label} θo={:.0}°",
                    m.kind.name(),
                    wo.z.acos().to_degrees()
                ),
            });
        }
    }
    out
}

/// SplitMix64 uniform numbers in [U_MIN, U_MAX].
pub struct Uniform(pub u64);

impl Uniform {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64)
            .clamp(burnish::sampling::U_MIN, burnish::sampling::U_MAX)
    }
    pub fn next2(&mut self) -> DVec2 {
        DVec2::new(self.next(), self.next())
    }
}

/// `count` CPU samples (directions; `None` = failed) of `sampler` for wo.
pub fn cpu_samples(m: &Material, wo: DVec3, count: usize, seed: u64) -> Vec<Option<DVec3>> {
    let mut rng = Uniform(seed);
    (0..count)
        .map(|_| m.sample(wo, rng.next2()).map(|s| s.wi))
        .collect()
}

fn phi_of(w: DVec3) -> f64 {
    w.y.atan2(w.x) // (−π, π]
}

/// Cell edges from pilot values (sorted) blended with a uniform grid on [lo, hi].
fn edges(mut pilot: Vec<f64>, bins: usize, lo: f64, hi: f64) -> Vec<f64> {
    pilot.sort_by(f64::total_cmp);
    let mut e = Vec::with_capacity(bins + 1);
    for k in 0..=bins {
        let t = k as f64 / bins as f64;
        let uni = lo + (hi - lo) * t;
        let q = if pilot.is_empty() {
            uni
        } else {
            let i = ((pilot.len() - 1) as f64 * t).round() as usize;
            pilot[i].clamp(lo, hi)
        };
        e.push(0.7 * q + 0.3 * uni);
    }
    e[0] = lo;
    e[bins] = hi;
    e
}

/// The binning grid of a case.
pub struct Grid {
    pub z: Vec<f64>,
    pub phi: Vec<f64>,
}

impl Grid {
    pub fn from_pilot(pilot: &[Option<DVec3>]) -> Grid {
        let ok: Vec<DVec3> = pilot.iter().flatten().copied().collect();
        Grid {
            z: edges(ok.iter().map(|w| w.z).collect(), BINS_THETA, 0.0, 1.0),
            phi: edges(
                ok.iter().map(|w| phi_of(*w)).collect(),
                BINS_PHI,
                -std::f64::consts::PI,
                std::f64::consts::PI,
            ),
        }
    }

    fn locate(edges: &[f64], x: f64) -> usize {
        let i = edges.partition_point(|&e| e <= x);
        i.clamp(1, edges.len() - 1) - 1
    }

    /// The cell index of a direction.
    pub fn cell(&self, w: DVec3) -> usize {
        let i = Self::locate(&self.z, w.z);
        let j = Self::locate(&self.phi, phi_of(w));
        i * (self.phi.len() - 1) + j
    }

    pub fn cells(&self) -> usize {
        (self.z.len() - 1) * (self.phi.len() - 1)
    }
}

const GL_X: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
const GL_W: [f64; 4] = [
    0.347_854_845_137_453_9,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_9,
];

fn gl4(f: &impl Fn(f64, f64) -> f64, z0: f64, z1: f64, p0: f64, p1: f64) -> f64 {
    let (zm, zr) = (0.5 * (z0 + z1), 0.5 * (z1 - z0));
    let (pm, pr) = (0.5 * (p0 + p1), 0.5 * (p1 - p0));
    let mut s = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            s += GL_W[i] * GL_W[j] * f(zm + zr * GL_X[i], pm + pr * GL_X[j]);
        }
    }
    s * zr * pr
}

#[allow(clippy::too_many_arguments)]
fn adaptive(
    f: &impl Fn(f64, f64) -> f64,
    z0: f64,
    z1: f64,
    p0: f64,
    p1: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let (zm, pm) = (0.5 * (z0 + z1), 0.5 * (p0 + p1));
    let parts = [
        (z0, zm, p0, pm),
        (zm, z1, p0, pm),
        (z0, zm, pm, p1),
        (zm, z1, pm, p1),
    ];
    let vals: Vec<f64> = parts
        .iter()
        .map(|&(a, b, c, d)| gl4(f, a, b, c, d))
        .collect();
    let sum: f64 = vals.iter().sum();
    if depth >= MAX_DEPTH || (sum - whole).abs() <= tol {
        return sum;
    }
    parts
        .iter()
        .zip(&vals)
        .map(|(&(a, b, c, d), &v)| adaptive(f, a, b, c, d, v, tol * 0.5, depth + 1))
        .sum()
}

/// ∫ pdf over each cell of the grid.
pub fn cell_integrals(m: &Material, wo: DVec3, grid: &Grid) -> Vec<f64> {
    integrate_cells(&|wi| m.pdf(wo, wi), grid)
}

/// ∫ g(ω) dω over each cell of the grid (adaptive Gauss–Legendre to [`QUAD_TOL`]).
pub fn integrate_cells(g: &impl Fn(DVec3) -> f64, grid: &Grid) -> Vec<f64> {
    let f = |z: f64, p: f64| {
        let s = (1.0 - z * z).max(0.0).sqrt();
        g(DVec3::new(s * p.cos(), s * p.sin(), z))
    };
    let mut out = Vec::with_capacity(grid.cells());
    for i in 0..grid.z.len() - 1 {
        for j in 0..grid.phi.len() - 1 {
            let (z0, z1, p0, p1) = (grid.z[i], grid.z[i + 1], grid.phi[j], grid.phi[j + 1]);
            if z1 <= z0 || p1 <= p0 {
                out.push(0.0);
                continue;
            }
            let whole = gl4(&f, z0, z1, p0, p1);
            out.push(adaptive(&f, z0, z1, p0, p1, whole, QUAD_TOL, 0));
        }
    }
    out
}

/// The outcome of one case.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub label: String,
    pub chi2: f64,
    pub dof: usize,
    pub p_value: f64,
    /// ∫ pdf over the hemisphere (quadrature).
    pub integral: f64,
    /// Fraction of failed samples.
    pub failed: f64,
    /// Observed counts in cells where the expected count is 0.
    pub impossible: usize,
    /// Successful samples at or below the horizon (z ≤ 0 or NaN; part of `impossible`).
    pub below_horizon: usize,
}

/// Runs the χ² test of `samples` against the pdf of `m` for wo, with a grid from `pilot`.
pub fn chi2(
    m: &Material,
    wo: DVec3,
    label: &str,
    pilot: &[Option<DVec3>],
    samples: &[Option<DVec3>],
) -> Outcome {
    chi2_pdf(&|wi| m.pdf(wo, wi), label, pilot, samples)
}

/// [`chi2`] against an arbitrary density over wi (solid angle, upper hemisphere), so a
/// deliberately wrong pdf can be tested.
pub fn chi2_pdf(
    pdf: &impl Fn(DVec3) -> f64,
    label: &str,
    pilot: &[Option<DVec3>],
    samples: &[Option<DVec3>],
) -> Outcome {
    let grid = Grid::from_pilot(pilot);
    let integrals = integrate_cells(pdf, &grid);
    let n = samples.len() as f64;
    let (fail_cell, below_cell) = (grid.cells(), grid.cells() + 1);
    let mut observed = vec![0usize; grid.cells() + 2];
    for s in samples {
        match s {
            // NaN or z ≤ 0: a "successful" sample below the horizon, which no density
            // over the upper hemisphere can produce.
            Some(w) if w.z.is_nan() || w.z <= 0.0 => observed[below_cell] += 1,
            Some(w) => observed[grid.cell(*w)] += 1,
            None => observed[fail_cell] += 1,
        }
    }
    let (failed, below_horizon) = (observed[fail_cell], observed[below_cell]);
    let total: f64 = integrals.iter().sum();
    let mut expected: Vec<f64> = integrals.iter().map(|v| v * n).collect();
    expected.push((1.0 - total).max(0.0) * n);
    expected.push(0.0);
    let (stat, dof, p_value, impossible) = pooled_chi2(&expected, &observed);
    Outcome {
        label: label.to_string(),
        chi2: stat,
        dof,
        p_value,
        integral: total,
        failed: failed as f64 / n,
        impossible,
        below_horizon,
    }
}

/// What the quadrature resolves of ∫ pdf over the hemisphere: the cell integrals are
/// adaptive to [`QUAD_TOL`] each (~1e-6 over all cells, more where the 7-level
/// subdivision limit stops them); measured |∫ pdf − 1| for the lossless Lambert and
/// Banks cases is at most 5.5e-6 (Banks n = 5, θo = 75°).
pub const INTEGRAL_TOL: f64 = 1e-5;

/// Every check a χ² case must pass, as messages for the ones it fails: p ≥ `level`
/// (no sample where the pdf is 0, none below the horizon); ∫ pdf ≤ 1 and
/// ∫ pdf + failed fraction = 1 to [`INTEGRAL_TOL`] plus 5 σ of the failed fraction;
/// for a lossless lobe (Lambert, Banks) ∫ pdf = 1 to [`INTEGRAL_TOL`] and no failures.
pub fn verdict(o: &Outcome, lossless: bool, level: f64, samples: usize) -> Vec<String> {
    let mut out = Vec::new();
    if o.p_value < level {
        out.push(format!(
            "{}: p = {:.2e} < {level:.2e} (χ² {:.1}, dof {}, {} impossible, {} below the horizon)",
            o.label, o.p_value, o.chi2, o.dof, o.impossible, o.below_horizon
        ));
    }
    let sigma = (o.failed * (1.0 - o.failed) / samples as f64).sqrt();
    if o.integral > 1.0 + INTEGRAL_TOL
        || (o.integral + o.failed - 1.0).abs() > INTEGRAL_TOL + 5.0 * sigma
    {
        out.push(format!(
            "{}: ∫pdf = {:.7} with {:.7} failed (σ {sigma:.1e})",
            o.label, o.integral, o.failed
        ));
    }
    if lossless && ((o.integral - 1.0).abs() > INTEGRAL_TOL || o.failed > 0.0) {
        out.push(format!(
            "{}: must not lose mass: ∫pdf = {:.7}, failed {}",
            o.label, o.integral, o.failed
        ));
    }
    out
}

/// Lobes that never lose mass below the horizon (∫ pdf = 1, no failures).
pub fn lossless(kind: BrdfKind) -> bool {
    matches!(kind, BrdfKind::Lambert | BrdfKind::Banks)
}

/// The Šidák-corrected per-case level for `cases` cases.
pub fn sidak(cases: usize) -> f64 {
    1.0 - (1.0 - ALPHA).powf(1.0 / cases as f64)
}

/// Runs `f` over `items` on all available cores (std::thread::scope), keeping order.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
        .min(items.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= items.len() {
                    break;
                }
                let r = f(&items[i]);
                *results[i].lock().unwrap() = Some(r);
            });
        }
    });
    results
        .into_iter()
        .map(|m| m.into_inner().unwrap().unwrap())
        .collect()
}
