//! The `factorized` material kind: a BRDF stored as two maps and a scale (McCool, Ang &
//! Ahmad 2001, "Homomorphic factorization of BRDFs for high-performance rendering",
//! SIGGRAPH 2001), evaluated exactly as `shaders/brdf/factorized.glsl` does, in f64:
//!
//! f(ωi, ωo) = α · p(ωi) · q(ωh) · p(ωo) = exp(ln α + (ln p(ωi) + ln p(ωo)) + ln q(ωh)),
//!
//! ωh = (ωi + ωo)/|ωi + ωo|, ln p and ln q interpolated bilinearly on the vertex-centred
//! N × N hemi-octahedral grids of [`crate::factor::param`] (the form and the fit:
//! [`crate::factor`]). The maps are held as the f32 values the GPU reads, so this is the
//! GPU's function up to f32 arithmetic. Three map lookups per evaluation.
//!
//! # Sampling
//! A tabulated-CDF sampler over q(ωh) (in the spirit of Lawrence, Rusinkiewicz &
//! Ramamoorthi 2004, "Efficient BRDF importance sampling using a factored
//! representation", SIGGRAPH 2004, §4, which samples the half-vector factor from a
//! tabulated CDF): the (N−1)² cells of the square c ∈ [−1, 1]² get weights
//! w = q̄ · s³, q̄ the mean of q at the cell's four vertices and s = |x| + |y| + z at the
//! cell centre's direction (so w ∝ the cell's share of ∫ q dω, see below). A cell is
//! chosen by a marginal CDF over rows and a conditional CDF within the row, c is uniform
//! within the cell, ωh = [`from_square`](crate::factor::param::from_square)(c), and
//! ωi = 2 (ωo·ωh) ωh − ωo.
//!
//! Densities: the map c → ω of the hemi-octahedral square has dω = ½ s³ dc (the
//! unnormalized point v = ω/s lies on the plane patch |x| + |y| + z = 1, whose
//! projection onto the sphere gives dω = d(area of o)/|v|³, and dc = 2 d(area of o)),
//! so pdf(ωh) = 2 p_c(c)/s³ with p_c the piecewise-constant density of c, and
//! pdf(ωi) = pdf(ωh) / (4 ωo·ωh) (the reflection's Jacobian; Walter et al. 2007, eq. 14).
//! Half-vectors with ωo·ωh ≤ 0 or a reflected ωi at or below the horizon are failed
//! samples, so the pdf integrates to less than 1 over ωi (the sampling conventions of
//! [`crate::brdf`]).
//!
//! # The prefiltered strategy's lobe
//! Split-sum lighting (`shaders/pass/env_prefiltered.comp`) needs an equivalent GGX
//! lobe and the directional albedo A(ωo) = ∫ f(ωi, ωo) cos θi dωi; a table carries both:
//!
//! - **the lobe** (αx, αy): the anisotropic GGX whose half-vector slopes have the same
//!   medians as q's. For GGX, D(ωh) cos θh dωh is the density of the slopes
//!   (−hx/hz, −hy/hz), each axis's marginal that of α·X with X of density
//!   ½(1 + x²)^−3/2, whose |X| has median 1/√3; so α = √3 · the median of |hx/hz|
//!   (|hy/hz|) under the weight q(ωh) cos θh dωh, summed over q's cells. Exact for a q
//!   that is a GGX D, up to the grid; a fit for any other q.
//! - **the albedo**, as r(ωo) = A(ωo)/(α p(ωo)) = ∫ p(ωi) q(ωh) cos θi dωi on an
//!   [`ALBEDO_SIZE`]² grid of ωo (the same parameterization; bilinear), so that p(ωo)'s
//!   detail comes from p itself. Each vertex's integral over ωh (dωi = 4 (ωh·ωo) dωh,
//!   dωh = ½ s³ dc) by the midpoint rule on max(64, N − 1)² cells of the square, so
//!   q's lobe is resolved at its own grid; the integrand vanishes continuously at the
//!   horizon (its cos θi and ωh·ωo factors). ωo at the square's edge (the horizon) is
//!   lifted to cos θo = 10⁻³.
//!
//! # Several factored BRDFs per frame
//! A [`Material`](super::Material) of kind [`BrdfKind::Factorized`](super::BrdfKind)
//! names its table by [`Params::factor`](super::Params): an id from [`register`] (a hash
//! of the table's words, so equal tables share an id in every process), or 0 for the
//! table [`install`]ed as the process default. The scene tables pack every distinct
//! table of a frame into one buffer ([`pack`]) and put each material's word offset in
//! its `GpuMaterial::factor`; the shader reads all of a table relative to it.

use std::sync::{Arc, RwLock};

use glam::{DVec2, DVec3};

use super::warp::finish;
use super::Sample;
use crate::factor::param;
use crate::{Error, Result};

/// 32-bit words of the table header: N, ln α, the lobe's αx and αy.
pub const HEADER_WORDS: usize = 4;

/// Vertices per side of the albedo grid (see "The prefiltered strategy's lobe").
pub const ALBEDO_SIZE: usize = 32;

/// Midpoints per side of the half-vector square in each albedo vertex's integral (at
/// least q's N − 1 cells).
const ALBEDO_QUADRATURE: usize = 64;

/// A factored BRDF as the GPU holds it (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct FactorTable {
    /// Map size N ≥ 2.
    pub size: usize,
    /// ln α.
    pub ln_alpha: f32,
    /// ln p at the N² vertices (index j·N + i).
    pub ln_p: Vec<f32>,
    /// ln q at the N² vertices.
    pub ln_q: Vec<f32>,
    /// Marginal CDF over the N − 1 cell rows (last entry 1).
    pub row_cdf: Vec<f32>,
    /// Per row, the conditional CDF over its N − 1 cells (last entry of each row 1).
    pub col_cdf: Vec<f32>,
    /// Density p_c of c in each cell ((N − 1)² values, ∫ p_c dc = 1 over the square).
    pub cell_pdf: Vec<f32>,
    /// The equivalent GGX lobe (αx, αy) of the prefiltered strategy (module docs).
    pub lobe: [f32; 2],
    /// r(ωo) = A(ωo)/(α p(ωo)) at the [`ALBEDO_SIZE`]² vertices (module docs).
    pub albedo: Vec<f32>,
}

impl FactorTable {
    /// A table from a map size and the ln values of its maps; the sampling tables are
    /// built here. Fails for a size < 2, mismatched lengths or non-finite values.
    pub fn new(size: usize, ln_alpha: f64, ln_p: &[f64], ln_q: &[f64]) -> Result<FactorTable> {
        let nn = size * size;
        if size < 2 || ln_p.len() != nn || ln_q.len() != nn {
            return Err(Error::InvalidArgument(format!(
                "factored BRDF: maps of {} and {} values do not form two {size}x{size} grids (N ≥ 2)",
                ln_p.len(),
                ln_q.len()
            )));
        }
        let f32s = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let (ln_p, ln_q) = (f32s(ln_p), f32s(ln_q));
        if !(ln_alpha.is_finite()
            && (ln_alpha as f32).is_finite()
            && ln_p.iter().chain(&ln_q).all(|v| v.is_finite()))
        {
            return Err(Error::InvalidArgument(
                "factored BRDF: ln α or a map value is not finite".into(),
            ));
        }
        let m = size - 1;
        let cell_area = (2.0 / m as f64).powi(2);
        // Cell weights ∝ ∫_cell q dω ≈ q̄ · ½ s³ · area (see the module docs).
        let mut w = vec![0.0f64; m * m];
        for j in 0..m {
            for i in 0..m {
                let b = j * size + i;
                let qbar = [b, b + 1, b + size, b + size + 1]
                    .iter()
                    .map(|&k| (ln_q[k] as f64).exp())
                    .sum::<f64>()
                    / 4.0;
                let d = param::from_square(param::cell_centre(i, j, m));
                let s = d.x.abs() + d.y.abs() + d.z;
                w[j * m + i] = qbar * s * s * s;
            }
        }
        let total: f64 = w.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(Error::InvalidArgument(
                "factored BRDF: q has no positive mass to sample".into(),
            ));
        }
        let mut row_cdf = Vec::with_capacity(m);
        let mut col_cdf = Vec::with_capacity(m * m);
        let mut acc = 0.0;
        for j in 0..m {
            let row = &w[j * m..(j + 1) * m];
            let row_sum: f64 = row.iter().sum();
            acc += row_sum;
            row_cdf.push((acc / total) as f32);
            let mut r = 0.0;
            for &x in row {
                r += x;
                col_cdf.push((r / row_sum) as f32);
            }
            // Exact ends, so that u < 1 always finds a cell.
            if let Some(last) = col_cdf.last_mut() {
                *last = 1.0;
            }
        }
        if let Some(last) = row_cdf.last_mut() {
            *last = 1.0;
        }
        // The density the CDFs realize (from their f32 values, as the GPU samples them).
        let cell_pdf = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let pr = row_cdf[j] as f64 - if j > 0 { row_cdf[j - 1] as f64 } else { 0.0 };
                let pc = col_cdf[k] as f64 - if i > 0 { col_cdf[k - 1] as f64 } else { 0.0 };
                (pr * pc / cell_area) as f32
            })
            .collect();
        let mut t = FactorTable {
            size,
            ln_alpha: ln_alpha as f32,
            ln_p,
            ln_q,
            row_cdf,
            col_cdf,
            cell_pdf,
            lobe: [0.0; 2],
            albedo: Vec::new(),
        };
        t.lobe = t.fit_lobe(&w);
        t.albedo = t.reduced_albedo_map();
        Ok(t)
    }

    /// (αx, αy) from the medians of |hx/hz| and |hy/hz| over q's cells, each cell's
    /// `weights` entry (∝ ∫_cell q dω) times cos θh at its centre (module docs).
    fn fit_lobe(&self, weights: &[f64]) -> [f32; 2] {
        let m = self.size - 1;
        let mut x = Vec::with_capacity(m * m);
        let mut y = Vec::with_capacity(m * m);
        for (k, &wt) in weights.iter().enumerate() {
            let (i, j) = (k % m, k / m);
            let h = param::from_square(param::cell_centre(i, j, m)).normalize();
            let z = h.z.max(1e-6);
            x.push(((h.x / z).abs(), wt * h.z));
            y.push(((h.y / z).abs(), wt * h.z));
        }
        let alpha = |v: Vec<(f64, f64)>| (3f64.sqrt() * weighted_median(v)).clamp(1e-3, 1.0) as f32;
        [alpha(x), alpha(y)]
    }

    /// r(ωo) at every vertex of the albedo grid (module docs).
    fn reduced_albedo_map(&self) -> Vec<f32> {
        use rayon::prelude::*;
        let k = ALBEDO_SIZE;
        (0..k * k)
            .into_par_iter()
            .map(|v| {
                let wo = param::vertex(v % k, v / k, k);
                let wo = DVec3::new(wo.x, wo.y, wo.z.max(1e-3)).normalize();
                self.reduced_albedo(wo) as f32
            })
            .collect()
    }

    /// ∫ p(ωi) q(ωh) cos θi dωi for ωo, by the midpoint rule over the half-vector's
    /// square (module docs).
    pub fn reduced_albedo(&self, wo: DVec3) -> f64 {
        let m = ALBEDO_QUADRATURE.max(self.size - 1);
        let step = 2.0 / m as f64;
        let mut sum = 0.0;
        for k in 0..m * m {
            let h = param::from_square(param::cell_centre(k % m, k / m, m));
            let hw = h.dot(wo);
            let wi = 2.0 * hw * h - wo;
            if hw > 0.0 && wi.z > 0.0 {
                let s = h.x.abs() + h.y.abs() + h.z;
                let ln = self.lookup(&self.ln_p, wi) + self.lookup(&self.ln_q, h);
                // dωi = 4 (ωh·ωo) dωh, dωh = ½ s³ dc.
                sum += ln.exp() * wi.z * 2.0 * hw * s * s * s;
            }
        }
        sum * step * step
    }

    /// The directional albedo A(ωo) = α p(ωo) r(ωo) the prefiltered strategy reads,
    /// r interpolated on its grid as the GPU does.
    pub fn albedo(&self, wo: DVec3) -> f64 {
        let r = lookup_grid(&self.albedo, ALBEDO_SIZE, wo);
        (self.ln_alpha as f64 + self.lookup(&self.ln_p, wo)).exp() * r
    }

    /// The 32-bit words the GPU reads (`shaders/brdf/factorized.glsl`): the header
    /// (N, ln α, αx, αy) as floats, then ln p, ln q (N² each), the row CDF (N − 1), the
    /// conditional CDFs ((N − 1)²), the cell densities ((N − 1)²) and r(ωo)
    /// ([`ALBEDO_SIZE`]²).
    pub fn words(&self) -> Vec<f32> {
        let mut v = vec![self.size as f32, self.ln_alpha, self.lobe[0], self.lobe[1]];
        for part in [
            &self.ln_p,
            &self.ln_q,
            &self.row_cdf,
            &self.col_cdf,
            &self.cell_pdf,
            &self.albedo,
        ] {
            v.extend_from_slice(part);
        }
        v
    }

    fn lookup(&self, values: &[f32], w: DVec3) -> f64 {
        lookup_grid(values, self.size, w)
    }

    /// f(ωi, ωo) for directions above the horizon (the caller applies the horizon rule).
    pub fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        let h = (wi + wo).normalize();
        // (ln p(ωi) + ln p(ωo)) first: commutative, so f is exactly reciprocal.
        let pp = self.lookup(&self.ln_p, wi) + self.lookup(&self.ln_p, wo);
        (self.ln_alpha as f64 + pp + self.lookup(&self.ln_q, h)).exp()
    }

    /// The density of the sampled half-vector, pdf(ωh) = 2 p_c(c)/s³ (see the module docs).
    pub fn half_pdf(&self, h: DVec3) -> f64 {
        // Also catches a NaN.
        if h.z.is_nan() || h.z <= 0.0 {
            return 0.0;
        }
        let k = param::cell_index(param::to_square(h), self.size - 1);
        let h = h.normalize();
        let s = h.x.abs() + h.y.abs() + h.z;
        2.0 * self.cell_pdf[k] as f64 / (s * s * s)
    }

    /// The solid-angle density of [`FactorTable::sample`] at ωi, both above the horizon.
    pub fn pdf(&self, wo: DVec3, wi: DVec3) -> f64 {
        let h = (wi + wo).normalize();
        let hw = h.dot(wo);
        if hw.is_nan() || hw <= 0.0 {
            return 0.0;
        }
        self.half_pdf(h) / (4.0 * hw)
    }

    /// The half-vector for u (see the module docs).
    pub fn sample_half(&self, u: DVec2) -> DVec3 {
        let m = self.size - 1;
        let j = pick(&self.row_cdf, u.x);
        let row = &self.col_cdf[j * m..(j + 1) * m];
        let i = pick(row, u.y);
        let fx = remap(row, i, u.y);
        let fy = remap(&self.row_cdf, j, u.x);
        let step = 2.0 / m as f64;
        param::from_square(DVec2::new(
            -1.0 + (i as f64 + fx) * step,
            -1.0 + (j as f64 + fy) * step,
        ))
    }

    /// Importance-samples ωi for ωo (above the horizon); `None` for a failed sample.
    pub fn sample(&self, wo: DVec3, u: DVec2) -> Option<Sample> {
        let h = self.sample_half(u);
        let hw = h.dot(wo);
        if hw.is_nan() || hw <= 0.0 {
            return None;
        }
        let wi = 2.0 * hw * h - wo;
        finish(wi, self.pdf(wo, wi), |wi| DVec3::splat(self.eval(wi, wo)))
    }
}

/// Bilinear interpolation of the size-`n` grid `values` (f32, as the GPU reads them) at
/// direction w, in f64.
fn lookup_grid(values: &[f32], n: usize, w: DVec3) -> f64 {
    let cell = param::cell(param::to_square(w), n);
    cell.taps(n)
        .iter()
        .map(|&(k, wt)| wt * values[k] as f64)
        .sum()
}

/// The value below which half the total weight lies (weights ≥ 0, total > 0), by
/// linear interpolation of the cumulative weight between sorted values.
fn weighted_median(mut v: Vec<(f64, f64)>) -> f64 {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * v.iter().map(|p| p.1).sum::<f64>();
    let mut acc = 0.0;
    for (k, &(x, w)) in v.iter().enumerate() {
        if acc + w >= half {
            let prev = if k > 0 { v[k - 1].0 } else { 0.0 };
            let t = if w > 0.0 { (half - acc) / w } else { 1.0 };
            return prev + t * (x - prev);
        }
        acc += w;
    }
    v.last().map_or(0.0, |p| p.0)
}

/// The first index k with u < cdf[k] (the last one when none: u < 1 always finds one).
fn pick(cdf: &[f32], u: f64) -> usize {
    cdf.partition_point(|&c| (c as f64) <= u).min(cdf.len() - 1)
}

/// u's position within entry k of the CDF, in [0, 1].
fn remap(cdf: &[f32], k: usize, u: f64) -> f64 {
    let lo = if k > 0 { cdf[k - 1] as f64 } else { 0.0 };
    let hi = cdf[k] as f64;
    if hi > lo {
        ((u - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

static CURRENT: RwLock<Option<Arc<FactorTable>>> = RwLock::new(None);

/// The registered tables, by id (see the module docs).
static REGISTRY: RwLock<Vec<(u64, Arc<FactorTable>)>> = RwLock::new(Vec::new());

/// Makes `table` the factored BRDF of the [`BrdfKind::Factorized`](super::BrdfKind)
/// materials whose [`Params::factor`](super::Params) is 0, replacing any earlier one.
pub fn install(table: Arc<FactorTable>) {
    // A poisoned lock only means a writer panicked; the slot itself is still valid.
    let mut slot = CURRENT.write().unwrap_or_else(|e| e.into_inner());
    *slot = Some(table);
}

/// The installed table, if any.
pub fn current() -> Option<Arc<FactorTable>> {
    CURRENT.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Registers `table` for this process and returns its id (nonzero): a 64-bit FNV-1a
/// hash of its words, so registering an equal table again returns the same id.
pub fn register(table: Arc<FactorTable>) -> u64 {
    // FNV-1a (Fowler, Noll & Vo); std's hasher is not specified to be stable.
    let mut id = 0xcbf2_9ce4_8422_2325u64;
    for w in table.words() {
        for b in w.to_le_bytes() {
            id = (id ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    let id = id.max(1);
    let mut reg = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if !reg.iter().any(|(k, _)| *k == id) {
        reg.push((id, table));
    }
    id
}

/// A factorized material shading `table` (registered here).
pub fn material(table: Arc<FactorTable>) -> super::Material {
    let mut m = super::Material::new(super::BrdfKind::Factorized);
    m.params.factor = register(table);
    m
}

/// The table of id `id` ([`register`]; 0: the installed one), if any.
pub fn table(id: u64) -> Option<Arc<FactorTable>> {
    if id == 0 {
        return current();
    }
    let reg = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    reg.iter().find(|(k, _)| *k == id).map(|(_, t)| t.clone())
}

/// The factor-buffer words of a frame and each material's word offset into them: every
/// distinct table of the factorized materials once, in order of first use (offset 0 for
/// the other kinds). Without a factorized material the words are a zeroed header, since
/// Vulkan cannot bind an empty buffer (no shader reads it). Fails for a material whose
/// table is not registered (or installed).
pub fn pack(materials: &[super::Material]) -> Result<(Vec<f32>, Vec<u32>)> {
    let mut words = Vec::new();
    let mut placed: Vec<(u64, u32)> = Vec::new();
    let mut offsets = Vec::with_capacity(materials.len());
    for m in materials {
        if m.kind != super::BrdfKind::Factorized {
            offsets.push(0);
            continue;
        }
        let id = m.params.factor;
        if let Some(&(_, off)) = placed.iter().find(|(k, _)| *k == id) {
            offsets.push(off);
            continue;
        }
        let t = table(id).ok_or_else(|| {
            Error::InvalidArgument(if id == 0 {
                "a material is 'factorized' but no factored BRDF is installed \
                 (brdf::factorized::install)"
                    .into()
            } else {
                format!("a factorized material names table {id:#018x}, which is not registered (brdf::factorized::register)")
            })
        })?;
        let off = u32::try_from(words.len())
            .ok()
            .filter(|&o| o < 1 << 24)
            .ok_or_else(|| {
                Error::InvalidArgument(
                    "the factored BRDFs of one frame exceed 2^24 words (64 MiB)".into(),
                )
            })?;
        words.extend(t.words());
        placed.push((id, off));
        offsets.push(off);
    }
    if words.is_empty() {
        words = vec![0.0; HEADER_WORDS];
    }
    Ok((words, offsets))
}

/// f(ωi, ωo) of table `id`, grey; 0 when it is not registered.
pub fn eval(id: u64, wi: DVec3, wo: DVec3) -> DVec3 {
    table(id).map_or(DVec3::ZERO, |t| DVec3::splat(t.eval(wi, wo)))
}

/// [`FactorTable::sample`] of table `id`; `None` when it is not registered.
pub fn sample(id: u64, wo: DVec3, u: DVec2) -> Option<Sample> {
    table(id).and_then(|t| t.sample(wo, u))
}

/// [`FactorTable::pdf`] of table `id`; 0 when it is not registered.
pub fn pdf(id: u64, wo: DVec3, wi: DVec3) -> f64 {
    table(id).map_or(0.0, |t| t.pdf(wo, wi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table whose maps are exactly bilinear in c: ln p = a·c, ln q = b·c + const.
    fn table(n: usize) -> FactorTable {
        let m = (n - 1) as f64;
        let grid = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
            (0..n * n)
                .map(|k| {
                    let (i, j) = ((k % n) as f64, (k / n) as f64);
                    f(-1.0 + 2.0 * i / m, -1.0 + 2.0 * j / m)
                })
                .collect()
        };
        FactorTable::new(
            n,
            0.5,
            &grid(&|x, y| 0.3 * x - 0.2 * y - 0.5),
            &grid(&|x, y| -2.0 * (x * x + y * y)),
        )
        .unwrap()
    }

    #[test]
    fn eval_matches_the_closed_form_at_vertices() {
        let t = table(9);
        // ωi = ωo = the pole: c = 0 for all three lookups, a vertex of the 9-grid.
        let z = DVec3::Z;
        let expect = (0.5f32 as f64 + 2.0 * (-0.5f32) as f64 + 0.0).exp();
        assert!((t.eval(z, z) - expect).abs() < 1e-12 * expect);
    }

    #[test]
    fn sampling_tables_are_normalized() {
        let t = table(9);
        let m = 8;
        let area = (2.0 / m as f64).powi(2);
        let total: f64 = t.cell_pdf.iter().map(|&p| p as f64 * area).sum();
        assert!((total - 1.0).abs() < 1e-5, "∫ p_c dc = {total}");
        assert_eq!(*t.row_cdf.last().unwrap(), 1.0);
    }

    /// A table whose q is an anisotropic GGX D at its vertices (p flat).
    fn ggx_table(n: usize, ax: f64, ay: f64) -> FactorTable {
        let ln_q: Vec<f64> = (0..n * n)
            .map(|k| {
                let h = param::vertex(k % n, k / n, n).normalize();
                let z = h.z.max(1e-4);
                let e = (h.x / ax).powi(2) + (h.y / ay).powi(2) + z * z;
                (1.0 / (std::f64::consts::PI * ax * ay * e * e)).ln()
            })
            .collect();
        FactorTable::new(n, 0.0, &vec![0.0; n * n], &ln_q).unwrap()
    }

    /// The lobe of a q that is a GGX D is that GGX's (αx, αy), to the grid's
    /// resolution: the closed-form median 1/√3 of a unit GGX slope's marginal, not the
    /// fit's own arithmetic, sets the scale.
    #[test]
    fn lobe_of_a_ggx_q_is_its_alphas() {
        for (ax, ay) in [(0.2, 0.4), (0.5, 0.15), (0.3, 0.3)] {
            let t = ggx_table(64, ax, ay);
            let [fx, fy] = t.lobe;
            println!("GGX ({ax}, {ay}): fitted ({fx:.4}, {fy:.4})");
            assert!((fx as f64 / ax - 1.0).abs() < 0.03, "{ax}: {fx}");
            assert!((fy as f64 / ay - 1.0).abs() < 0.03, "{ay}: {fy}");
        }
    }

    /// The albedo grid against a dense midpoint quadrature of ∫ f cos θi over the
    /// hemisphere's (θ, φ) (another variable and rule than the table's, over ωh), at
    /// vertices and between them, grazing included; and p = q = 1 gives r = π.
    #[test]
    fn albedo_matches_a_quadrature() {
        let t = ggx_table(32, 0.3, 0.15);
        let quad = |wo: DVec3| {
            let (nt, np) = (400, 800);
            let mut sum = 0.0;
            for a in 0..nt {
                let th = (a as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
                for b in 0..np {
                    let ph = (b as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                    let wi = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                    sum += t.eval(wi, wo) * wi.z * th.sin();
                }
            }
            sum * (std::f64::consts::FRAC_PI_2 / nt as f64) * (std::f64::consts::TAU / np as f64)
        };
        let mut worst = 0.0f64;
        for (th, ph) in [(0.0, 0.0), (0.6, 0.3), (1.1, 2.0), (1.4, 4.0), (1.5, 0.9)] {
            let wo = DVec3::new(
                f64::sin(th) * f64::cos(ph),
                f64::sin(th) * f64::sin(ph),
                f64::cos(th),
            );
            let (a, q) = (t.albedo(wo), quad(wo));
            println!("θo {th}: albedo {a:.5}, quadrature {q:.5}");
            worst = worst.max((a - q).abs() / q);
        }
        // Measured 1.4 % (θo = 1.4, the grid's interpolation near the horizon).
        assert!(worst < 0.02, "{worst}");
        // p = q = 1: r(ωo) = ∫ cos θi dωi = π everywhere.
        let flat = FactorTable::new(8, 0.0, &[0.0; 64], &[0.0; 64]).unwrap();
        // The midpoint rule's error (measured 4.5e-4 at most).
        let worst = flat
            .albedo
            .iter()
            .map(|&r| (r as f64 / std::f64::consts::PI - 1.0).abs())
            .fold(0.0, f64::max);
        println!("flat: worst relative error of r = π: {worst:.2e}");
        assert!(worst < 1e-3, "{worst}");
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert!(FactorTable::new(1, 0.0, &[0.0], &[0.0]).is_err());
        assert!(FactorTable::new(2, 0.0, &[0.0; 4], &[0.0; 3]).is_err());
        assert!(FactorTable::new(2, 0.0, &[0.0, f64::NAN, 0.0, 0.0], &[0.0; 4]).is_err());
    }
}
