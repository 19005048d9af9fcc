//! Importance sampling an environment map proportionally to luminance × solid angle,
//! for multiple importance sampling against the BRDF.
//!
//! # Distribution
//!
//! Texel (x, y) is chosen with probability P(x, y) ∝ Y(x, y) · Ω(y) (luminance times the
//! texel's solid angle, [`super::texel_solid_angle`]; [`EnvSampling::build_bilinear`],
//! which the GPU uses, takes for Y the mean of the bilinear lookup over the texel), and
//! the direction is uniform in *solid angle* within the texel (φ uniform, cos θ uniform
//! over the row's band). The
//! density is therefore constant per texel: pdf(ω) = P(x, y) / Ω(y) ∝ Y(x, y), which is
//! what makes it a good proposal for L(ω).
//!
//! # Tables
//!
//! A 2-D CDF built in f64 from the level-0 map: a marginal CDF over rows (H + 1
//! values, 0 … 1) and a conditional CDF per row (W + 1 values each, 0 … 1), rounded to
//! f32 for the GPU and stored in one buffer ([`EnvSampling::upload`]):
//! a [`GpuEnvTableHeader`] followed by `marginal[0..=H]`, then row r's conditional CDF at
//! float offset `(H + 1) + r·(W + 1)`. Both [`EnvSampling::sample`] and
//! [`EnvSampling::pdf`] — and their GLSL twins `env_sample` / `env_pdf` in
//! `shaders/include/env_sampling.glsl` — read the *f32-rounded* tables, so the CPU
//! mirror picks the same texel as the GPU for the same `u` and the pdf is exactly the
//! density of the sampler that is actually run (differences of adjacent table entries),
//! even for texels whose probability f32 cannot resolve. The pdf integrates to 1 because
//! the differences telescope.
//!
//! The factorisation keeps f32 resolution where it matters: a row's conditional CDF has
//! only W entries, so an average texel's probability is ~1/W of its row, far above f32's
//! 6e-8 spacing near 1.
//!
//! # All-black maps
//!
//! If the map has no luminance anywhere (total weight 0), the tables are built with
//! weight Ω(y) per texel instead, which samples the sphere uniformly
//! (pdf = 1/(4π), up to f32 rounding of the tables): a valid proposal that MIS then
//! ignores (the map contributes nothing). [`EnvSampling::is_uniform_fallback`] and the
//! header's `uniform_fallback` flag tell callers, e.g. to skip light sampling.
//!
//! # Sample generation (identical on CPU and GPU)
//!
//! `u` is clamped to [0, 1 − 2⁻²⁴] (the largest f32 below 1); the row is the `r` with
//! `marginal[r] ≤ u.y < marginal[r + 1]` (binary search, so zero-probability rows are
//! never chosen), the column likewise in that row's CDF with u.x; the remainders
//! rescaled to [0, 1) place the direction inside the texel. cos θ is interpolated as
//! 1 − cos θ (upper hemisphere) or 1 + cos θ (lower), written with half-angle sines and
//! cosines, so rows next to the poles keep full f32 precision.
//!
//! # Alias tables (O(1) sampling, `mis`)
//!
//! Walker's alias method (Walker 1977; Vose 1991) over the same factorisation: one
//! table of H entries for the rows, one of W entries per row for its columns, built
//! from the f32 tables' differences p_i. The probability each table draws an index
//! with is summed back from its f32 thresholds and stored as that index's value, so
//! the pdf of a sample is exactly the density of what is drawn; it is within
//! [`ALIAS_TOLERANCE`] (relative) of the CDFs' (the sweep treats weights that close to
//! 1 as full, so that the GPU's f32 build gives the same table as this one).
//!
//! Cell i = ⌊u·n⌋ of an n-entry table keeps i when a variate f is below its threshold
//! q_i, else gives its alias a_i; f, rescaled, places the direction inside the texel.
//! f is a hash of u's bits ([`alias_hash`]), not the fraction u·n − i: for Hammersley
//! points that fraction is one per-pixel constant for all of a pixel's samples
//! (measured: `mis`'s error stopped falling with N). Built by the sweep of
//! Hübschle-Schneider & Sanders (2019, "Parallel weighted random sampling", §4.1):
//! light entries in index order are filled from the current heavy one, a heavy one
//! whose remaining weight drops to 1 or below becomes a light entry filled from the
//! next heavy one; no work lists, so `shaders/pass/env_build_table.comp` runs
//! the same loop per row in f32. Each entry is [`ALIAS_ENTRY_FLOATS`] floats: q, the
//! alias index's bits, then the value of the entry's own index and of its alias —
//! P(row)/Ω(row) in the marginal table, P(column | row) in a row's — so the pdf of a
//! sample is the product of the two values read, no solid angle computed per sample,
//! and `env_pdf` reads the same floats ([`EnvSampling::alias_floats`], after the CDFs
//! in the buffer [`EnvSampling::upload`] makes).
//!
//! # Guide tables (the bisection's bracket, same samples)
//!
//! Chen & Asau (1974)'s index table for each CDF `c[0..=n]`: with m the power of two
//! ≥ n ([`guide_cells`]), `g[j] = max{i ≤ n − 1 : c[i] ≤ j/m}` for j = 0..=m
//! ([`guide_table`]; exact: j/m is dyadic, compared with the f32 entries). For u in
//! cell k = ⌊u·m⌋ (exact in f32, m a power of two), k/m ≤ u < (k + 1)/m, so
//! `c[g[k]] ≤ u`, and `c[g[k + 1] + 1] > (k + 1)/m > u` (or `g[k + 1] + 1 = n`, `c[n] = 1 > u`):
//! the answer of the full search, the unique i with `c[i] ≤ u < c[i + 1]`, lies in
//! `[g[k], g[k + 1] + 1)`, and bisecting that bracket keeps the invariant `c[lo] ≤ u <
//! c[hi]` that gives it. So the samples are bit-identical to the full bisection's,
//! with a bracket of one or two entries for most u. Zero-width intervals (black
//! texels, rows of zero marginal width) change nothing: both searches return the max
//! i with `c[i] ≤ u`. Stored as u32 bits in floats ([`EnvSampling::guide_floats`]): the
//! marginal's m_H + 1 entries, then m_W + 1 per row, at the float offset the header's
//! `guide_base` gives ([`EnvSampling::upload`] puts them after the alias tables).

use std::f64::consts::PI;

use glam::{DVec2, DVec3};

use super::{cos_difference, direction_to_uv, luminance, EnvMap};
use crate::gpu::GpuEnvTableHeader;
use crate::vk::{raw, Buffer, Context};
use crate::Result;

/// The largest f32 below 1; sample coordinates are clamped to it.
pub const ONE_MINUS_EPSILON: f32 = 0.999_999_94;

/// Floats per alias-table entry (see the module docs): threshold, alias index (bits),
/// own value, alias's value.
pub const ALIAS_ENTRY_FLOATS: usize = 4;

/// Floats of the CDF tables, the alias tables and the guide tables of a `w`×`h` map
/// (what [`EnvSampling::upload`] stores after the header).
pub fn table_floats(w: u32, h: u32) -> u64 {
    let gf = guide_floats(w, h);
    let (w, h) = (u64::from(w), u64::from(h));
    h + 1 + h * (w + 1) + ALIAS_ENTRY_FLOATS as u64 * (h + h * w) + gf
}

/// Cells m of the guide table of an `n`-entry CDF: the power of two ≥ n, so that u·m
/// and ⌊u·m⌋ are exact in f32 (`env_guide_cells` in GLSL).
pub fn guide_cells(n: u32) -> u32 {
    n.next_power_of_two()
}

/// Floats of the guide tables of a `w`×`h` map: m_H + 1 for the marginal, m_W + 1 per
/// row ([`guide_cells`]).
pub fn guide_floats(w: u32, h: u32) -> u64 {
    let (mw, mh) = (u64::from(guide_cells(w)), u64::from(guide_cells(h)));
    mh + 1 + u64::from(h) * (mw + 1)
}

/// The guide table of the CDF `cdf` (n + 1 entries, `cdf[0] = 0`, non-decreasing):
/// `g[j] = max{i ≤ n − 1 : cdf[i] ≤ j/m}` for j = 0..=m, m = [`guide_cells`]`(n)`
/// (module docs). A sweep, as `guide_table` in `env_build_table.comp` does it.
pub fn guide_table(cdf: &[f32]) -> Vec<u32> {
    let n = cdf.len() - 1;
    let m = guide_cells(n as u32) as usize;
    let mut g = Vec::with_capacity(m + 1);
    let mut i = 0usize;
    for j in 0..=m {
        // j/m is dyadic: exact in f64, and the comparison with an f32 entry exact.
        let x = j as f64 / m as f64;
        while i + 1 < n && f64::from(cdf[i + 1]) <= x {
            i += 1;
        }
        g.push(i as u32);
    }
    g
}

/// One sample of [`EnvSampling::sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// Unit direction (world space, the [`super`] convention) *towards* the environment.
    pub direction: DVec3,
    /// Density of `direction` with respect to solid angle (sr⁻¹).
    pub pdf: f64,
}

/// The importance-sampling tables of one environment map (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvSampling {
    width: u32,
    height: u32,
    uniform_fallback: bool,
    /// marginal (H + 1) then H conditional CDFs (W + 1 each), f32 as on the GPU.
    table: Vec<f32>,
    /// The alias tables ([`EnvSampling::alias_floats`]).
    alias: Vec<f32>,
    /// The guide tables ([`EnvSampling::guide_floats`]).
    guide: Vec<f32>,
}

impl EnvSampling {
    /// Builds the tables from the map's level 0 in f64 (luminance × solid angle).
    pub fn build(map: &EnvMap) -> EnvSampling {
        let (w, h) = (map.width(), map.height());
        let rows = (0..h)
            .map(|y| (0..w).map(|x| luminance(map.texel(x, y))).collect())
            .collect();
        Self::from_luminance(w, h, rows)
    }

    /// Builds the tables from what the GPU's bilinear level-0 lookup returns: texel
    /// (x, y) weighs the mean over its area of the bilinearly reconstructed luminance
    /// times its solid angle (the footprint, as pbrt-v4's `ImageInfiniteLight` builds
    /// its distribution from the filtered image). That mean is the separable kernel
    /// (1/8, 3/4, 1/8) in x and in y over the texel and its neighbours (u wraps, v
    /// clamps to the edge, as the equirect sampler does), so every texel a lookup can
    /// draw light from is sampled in proportion to it: a one-texel sun keeps (3/4)² of
    /// its probability and gives the rest to the eight texels its light is spread over.
    /// [`super::GpuEnvironment`] uploads this table.
    pub fn build_bilinear(map: &EnvMap) -> EnvSampling {
        let (w, h) = (map.width(), map.height());
        const K: [f64; 3] = [0.125, 0.75, 0.125];
        let lum = |x: i64, y: i64| {
            let xi = x.rem_euclid(i64::from(w)) as u32;
            let yi = y.clamp(0, i64::from(h) - 1) as u32;
            luminance(map.texel(xi, yi))
        };
        let rows = (0..i64::from(h))
            .map(|y| {
                (0..i64::from(w))
                    .map(|x| {
                        let mut m = 0.0;
                        for (dy, ky) in (-1..=1).zip(K) {
                            for (dx, kx) in (-1..=1).zip(K) {
                                m += ky * kx * lum(x + dx, y + dy);
                            }
                        }
                        m
                    })
                    .collect()
            })
            .collect();
        Self::from_luminance(w, h, rows)
    }

    /// The tables of per-texel luminances `lum` (rows of `w`), weighted by solid angle.
    fn from_luminance(w: u32, h: u32, lum: Vec<Vec<f64>>) -> EnvSampling {
        let omega: Vec<f64> = (0..h).map(|y| super::texel_solid_angle(y, w, h)).collect();
        let mut rows: Vec<Vec<f64>> = lum
            .into_iter()
            .zip(&omega)
            .map(|(row, &o)| row.into_iter().map(|l| l * o).collect())
            .collect();
        let mut total: f64 = rows.iter().flatten().sum();
        let uniform_fallback = !(total > 0.0 && total.is_finite());
        if uniform_fallback {
            rows = (0..h)
                .map(|y| vec![omega[y as usize]; w as usize])
                .collect();
            total = rows.iter().flatten().sum();
        }
        let mut table = Vec::with_capacity((h + 1 + h * (w + 1)) as usize);
        let row_sums: Vec<f64> = rows.iter().map(|r| r.iter().sum()).collect();
        push_cdf(&mut table, &row_sums, total);
        for (row, &sum) in rows.iter().zip(&row_sums) {
            if sum > 0.0 {
                push_cdf(&mut table, row, sum);
            } else {
                // Never chosen (zero marginal width); uniform keeps the table well formed.
                push_cdf(&mut table, &vec![1.0; w as usize], f64::from(w));
            }
        }
        let mut s = EnvSampling {
            width: w,
            height: h,
            uniform_fallback,
            table,
            alias: Vec::new(),
            guide: Vec::new(),
        };
        s.alias = s.build_alias();
        s.guide = s.build_guide();
        s
    }

    /// Map width the tables were built for.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Map height the tables were built for.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether the map had no luminance and the tables sample the sphere uniformly.
    pub fn is_uniform_fallback(&self) -> bool {
        self.uniform_fallback
    }

    /// The f32 table (marginal CDF, then the conditional CDFs), as uploaded.
    pub fn table(&self) -> &[f32] {
        &self.table
    }

    fn marginal(&self) -> &[f32] {
        &self.table[..=self.height as usize]
    }

    fn conditional(&self, row: u32) -> &[f32] {
        let w = self.width as usize + 1;
        let start = self.height as usize + 1 + row as usize * w;
        &self.table[start..start + w]
    }

    /// The alias tables (module docs), built from [`EnvSampling::table`]: H marginal
    /// entries, then W entries per row, [`ALIAS_ENTRY_FLOATS`] each.
    pub fn alias_floats(&self) -> &[f32] {
        &self.alias
    }

    /// The guide tables (module docs), built from [`EnvSampling::table`]: the
    /// marginal's m_H + 1 entries, then m_W + 1 per row ([`guide_cells`]), each a u32
    /// index stored as the bits of an f32 (as the alias indices are).
    pub fn guide_floats(&self) -> &[f32] {
        &self.guide
    }

    fn build_guide(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(guide_floats(self.width, self.height) as usize);
        let mut push = |cdf: &[f32]| out.extend(guide_table(cdf).into_iter().map(f32::from_bits));
        push(self.marginal());
        for y in 0..self.height {
            push(self.conditional(y));
        }
        out
    }

    /// The guide table of the marginal (`row` = None) or of a row's conditional CDF.
    fn guide(&self, row: Option<u32>) -> &[f32] {
        let mh = guide_cells(self.height) as usize + 1;
        match row {
            None => &self.guide[..mh],
            Some(r) => {
                let mw = guide_cells(self.width) as usize + 1;
                &self.guide[mh + r as usize * mw..][..mw]
            }
        }
    }

    /// The texel (column, row) that [`EnvSampling::sample`] draws for `u`: by the guide
    /// tables (`guided`: `ENV_SAMPLER_GUIDED`, `mis_guided`) or by the full bisection
    /// (what `env_sample` does by default); the same texel either way (module docs).
    pub fn sample_texel(&self, u: DVec2, guided: bool) -> (u32, u32) {
        let clamp = |x: f64| x.clamp(0.0, f64::from(ONE_MINUS_EPSILON));
        let (ux, uy) = (clamp(u.x), clamp(u.y));
        let row = if guided {
            search_guided(self.marginal(), self.guide(None), uy)
        } else {
            search(self.marginal(), uy)
        };
        let c = self.conditional(row as u32);
        let col = if guided {
            search_guided(c, self.guide(Some(row as u32)), ux)
        } else {
            search(c, ux)
        };
        (col as u32, row as u32)
    }

    /// Probability with which the alias tables draw texel (x, y) (their entries'
    /// values: within [`ALIAS_TOLERANCE`] of [`EnvSampling::texel_probability`]).
    pub fn alias_texel_probability(&self, x: u32, y: u32) -> f64 {
        self.pdf_alias_texel(x, y) * super::texel_solid_angle(y, self.width, self.height)
    }

    /// Density (sr⁻¹) with which [`EnvSampling::sample_alias`] produces direction `d`
    /// (`env_pdf` with `ENV_SAMPLER_ALIAS`).
    pub fn pdf_alias(&self, d: DVec3) -> f64 {
        let uv = direction_to_uv(d);
        let x = ((uv.x * f64::from(self.width)) as u32).min(self.width - 1);
        let y = ((uv.y * f64::from(self.height)) as u32).min(self.height - 1);
        self.pdf_alias_texel(x, y)
    }

    fn pdf_alias_texel(&self, x: u32, y: u32) -> f64 {
        let (w, h) = (self.width as usize, self.height as usize);
        let (x, y) = (x as usize, y as usize);
        let row = self.alias[ALIAS_ENTRY_FLOATS * y + 2];
        let col = self.alias[ALIAS_ENTRY_FLOATS * (h + y * w + x) + 2];
        f64::from(row) * f64::from(col)
    }

    fn build_alias(&self) -> Vec<f32> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut out = Vec::with_capacity(ALIAS_ENTRY_FLOATS * (h + h * w));
        let m = self.marginal();
        let rows: Vec<f32> = (0..h).map(|y| m[y + 1] - m[y]).collect();
        let omega: Vec<f64> = (0..self.height)
            .map(|y| super::texel_solid_angle(y, self.width, self.height))
            .collect();
        push_alias(&mut out, &rows, &omega);
        for y in 0..self.height {
            let c = self.conditional(y);
            // f32 differences, as the GPU computes them.
            let cols: Vec<f32> = (0..w).map(|x| c[x + 1] - c[x]).collect();
            push_alias(&mut out, &cols, &vec![1.0; w]);
        }
        out
    }

    /// Draws a direction from `u` like [`EnvSampling::sample`], picking the texel by the
    /// alias tables (`ENV_SAMPLER_ALIAS`): the same distribution, another map from u to
    /// texels. In f64 (the GPU's f32 may round a fraction at a threshold differently).
    pub fn sample_alias(&self, u: DVec2) -> EnvSample {
        let clamp = |x: f64| x.clamp(0.0, f64::from(ONE_MINUS_EPSILON));
        let alias = &self.alias;
        let h = self.height as usize;
        let pick = |base: usize, n: usize, u: f64| {
            let x = u * n as f64;
            let i = (x as usize).min(n - 1);
            let f = f64::from(alias_hash((u as f32).to_bits()) >> 8) / 16_777_216.0;
            let e = &alias[base + ALIAS_ENTRY_FLOATS * i..][..ALIAS_ENTRY_FLOATS];
            let q = f64::from(e[0]);
            if f < q {
                (i, f / q, f64::from(e[2]))
            } else {
                (
                    e[1].to_bits() as usize,
                    (f - q) / (1.0 - q),
                    f64::from(e[3]),
                )
            }
        };
        let w = self.width as usize;
        let (row, dv, pr) = pick(0, h, clamp(u.y));
        let (col, du, pc) = pick(ALIAS_ENTRY_FLOATS * (h + row * w), w, clamp(u.x));
        let (direction, _) = self.place(row, col, du, dv);
        EnvSample {
            direction,
            pdf: pr * pc,
        }
    }

    /// Probability of choosing texel (x, y), from the f32 tables.
    pub fn texel_probability(&self, x: u32, y: u32) -> f64 {
        let m = self.marginal();
        let c = self.conditional(y);
        let p_row = f64::from(m[y as usize + 1]) - f64::from(m[y as usize]);
        let p_col = f64::from(c[x as usize + 1]) - f64::from(c[x as usize]);
        p_row * p_col
    }

    /// Draws a direction from `u` ∈ [0, 1)² (see the module docs). For results identical
    /// to the GPU's `env_sample`, pass f32-representable values (e.g. `f64::from(u32_f)`).
    pub fn sample(&self, u: DVec2) -> EnvSample {
        let clamp = |x: f64| x.clamp(0.0, f64::from(ONE_MINUS_EPSILON));
        let (ux, uy) = (clamp(u.x), clamp(u.y));
        let m = self.marginal();
        let row = search_guided(m, self.guide(None), uy);
        let (m0, m1) = (f64::from(m[row]), f64::from(m[row + 1]));
        let dv = (uy - m0) / (m1 - m0);
        let c = self.conditional(row as u32);
        let col = search_guided(c, self.guide(Some(row as u32)), ux);
        let (c0, c1) = (f64::from(c[col]), f64::from(c[col + 1]));
        let du = (ux - c0) / (c1 - c0);
        let (direction, omega) = self.place(row, col, du, dv);
        EnvSample {
            direction,
            pdf: (m1 - m0) * (c1 - c0) / omega,
        }
    }

    /// The direction at (du, dv) ∈ [0, 1)² inside texel (col, row), uniform in solid
    /// angle, and the texel's solid angle Ω.
    fn place(&self, row: usize, col: usize, du: f64, dv: f64) -> (DVec3, f64) {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let phi = 2.0 * PI * (col as f64 + du) / w;
        let t0 = PI * row as f64 / h;
        let t1 = PI * (row as f64 + 1.0) / h;
        let (cos_t, sin_t) = if 2 * row < self.height as usize {
            // s = 1 − cos θ = 2 sin²(θ/2), uniform between the band's ends.
            let (s0, s1) = (
                2.0 * (0.5 * t0).sin().powi(2),
                2.0 * (0.5 * t1).sin().powi(2),
            );
            let s = s0 + dv * (s1 - s0);
            (1.0 - s, (s * (2.0 - s)).max(0.0).sqrt())
        } else {
            // t = 1 + cos θ = 2 cos²(θ/2).
            let (a0, a1) = (
                2.0 * (0.5 * t0).cos().powi(2),
                2.0 * (0.5 * t1).cos().powi(2),
            );
            let t = a0 + dv * (a1 - a0);
            (t - 1.0, (t * (2.0 - t)).max(0.0).sqrt())
        };
        let (sp, cp) = phi.sin_cos();
        let omega = 2.0 * PI / w * cos_difference(t0, t1);
        (DVec3::new(sin_t * sp, cos_t, -sin_t * cp), omega)
    }

    /// Density (sr⁻¹) with which [`EnvSampling::sample`] produces direction `d`: the
    /// probability of the texel containing `d` over its solid angle.
    pub fn pdf(&self, d: DVec3) -> f64 {
        let uv = direction_to_uv(d);
        let x = ((uv.x * f64::from(self.width)) as u32).min(self.width - 1);
        let y = ((uv.y * f64::from(self.height)) as u32).min(self.height - 1);
        self.texel_probability(x, y) / super::texel_solid_angle(y, self.width, self.height)
    }

    /// The header of a buffer holding these tables with the guide tables at float
    /// offset `guide_base` (after the header).
    pub fn header(&self, guide_base: usize) -> Result<GpuEnvTableHeader> {
        let guide_base = u32::try_from(guide_base).map_err(|_| {
            crate::Error::InvalidArgument(format!(
                "environment sampling table of {guide_base} floats before its guide tables"
            ))
        })?;
        Ok(GpuEnvTableHeader {
            width: self.width,
            height: self.height,
            uniform_fallback: u32::from(self.uniform_fallback),
            guide_base,
        })
    }

    /// Uploads header + CDFs + alias tables + guide tables as a storage buffer for
    /// `shaders/include/env_sampling.glsl`.
    pub fn upload(&self, ctx: &Context) -> Result<Buffer> {
        let header = self.header(self.table.len() + self.alias.len())?;
        let mut bytes = bytemuck::bytes_of(&header).to_vec();
        bytes.extend_from_slice(bytemuck::cast_slice(&self.table));
        bytes.extend_from_slice(bytemuck::cast_slice(&self.alias));
        bytes.extend_from_slice(bytemuck::cast_slice(&self.guide));
        Buffer::from_slice(
            ctx,
            &bytes,
            raw::BufferUsageFlags::STORAGE_BUFFER,
            "env sampling table",
        )
    }
}

/// Appends the normalized CDF of `weights` (len + 1 entries, 0 first, exactly 1 last)
/// rounded to f32. Rounding is monotone, so the f32 CDF stays non-decreasing.
fn push_cdf(table: &mut Vec<f32>, weights: &[f64], total: f64) {
    let mut acc = 0.0;
    table.push(0.0);
    for &w in &weights[..weights.len() - 1] {
        acc += w;
        table.push((acc / total).min(1.0) as f32);
    }
    table.push(1.0);
}

/// The PCG hash of `env_alias_hash` (O'Neill 2014, RXS-M-XS): the alias sampler's
/// within-cell variate is `alias_hash(bits of u) >> 8` over 2²⁴, not the fraction of
/// u·n, which is the same for every Hammersley point of a pixel.
pub fn alias_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// How far from 1 a weight n·p may be and still count as "full" in the sweep: entries
/// within it are never split by a rounding-level difference (the GPU builds from CDFs
/// summed in f32, equal to these to ~1e-7), so both builds give the same table.
pub const ALIAS_TOLERANCE: f64 = 1.0 / 4096.0;

/// Appends the alias table of the probabilities `p` (summing to 1 up to rounding;
/// module docs). Each entry's values are the probability with which the table draws
/// its index (summed from the f32 thresholds, so exactly what is sampled, within
/// [`ALIAS_TOLERANCE`] of `p`), divided by `divisor` of that index.
fn push_alias(out: &mut Vec<f32>, p: &[f32], divisor: &[f64]) {
    let n = p.len();
    let s: Vec<f64> = p.iter().map(|&x| f64::from(x) * n as f64).collect();
    let (q, alias) = sweep(&s);
    let q: Vec<f32> = q.into_iter().map(|x| x as f32).collect();
    let mut drawn = vec![0.0f64; n];
    for (i, (&qi, &a)) in q.iter().zip(&alias).enumerate() {
        drawn[i] += f64::from(qi);
        drawn[a] += 1.0 - f64::from(qi);
    }
    let value: Vec<f32> = (0..n)
        .map(|i| (drawn[i] / n as f64 / divisor[i]) as f32)
        .collect();
    for i in 0..n {
        out.extend([
            q[i],
            f32::from_bits(alias[i] as u32),
            value[i],
            value[alias[i]],
        ]);
    }
}

/// Thresholds and aliases of the weights `s` (mean 1) by the sweep (module docs; the
/// twin of `alias_table` in `env_build_table.comp`). Weights at least
/// 1 − [`ALIAS_TOLERANCE`] are heavy; a heavy entry gives to light ones while its
/// remaining weight exceeds 1 + [`ALIAS_TOLERANCE`], then is filled from the next heavy
/// one (q = its remaining weight, at most 1). The last keeps q = 1, alias = itself.
fn sweep(s: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let n = s.len();
    let mut q = vec![1.0; n];
    let mut alias: Vec<usize> = (0..n).collect();
    let light = |k: usize| s[k] < 1.0 - ALIAS_TOLERANCE;
    let next = |from: usize, want: bool| (from..n).find(|&k| light(k) == want).unwrap_or(n);
    let mut i = next(0, true);
    let mut j = next(0, false);
    let mut wj = if j < n { s[j] } else { 0.0 };
    while j < n {
        if wj > 1.0 + ALIAS_TOLERANCE && i < n {
            q[i] = s[i];
            alias[i] = j;
            wj -= 1.0 - s[i];
            i = next(i + 1, true);
        } else {
            let j2 = next(j + 1, false);
            if j2 >= n {
                break;
            }
            q[j] = wj.min(1.0);
            alias[j] = j2;
            wj = s[j2] - (1.0 - wj);
            j = j2;
        }
    }
    (q, alias)
}

/// The `i` with `cdf[i] ≤ u < cdf[i + 1]`, for `cdf[0] = 0 ≤ u < 1 = cdf[last]`
/// (the same binary search as `env_search` in GLSL).
fn search(cdf: &[f32], u: f64) -> usize {
    bisect(cdf, 0, cdf.len() - 1, u)
}

/// [`search`]'s answer, bisecting only the bracket the guide table `guide` of `cdf`
/// gives for u's cell (module docs; `env_search_guided` in GLSL).
fn search_guided(cdf: &[f32], guide: &[f32], u: f64) -> usize {
    let m = guide.len() - 1;
    // Exact (m a power of two); the min only guards u outside [0, 1).
    let k = ((u * m as f64) as usize).min(m - 1);
    let lo = guide[k].to_bits() as usize;
    let hi = guide[k + 1].to_bits() as usize + 1;
    bisect(cdf, lo, hi, u)
}

/// The `i` with `cdf[i] ≤ u < cdf[i + 1]` in `[lo, hi)`, given `cdf[lo] ≤ u < cdf[hi]`.
fn bisect(cdf: &[f32], lo: usize, hi: usize, u: f64) -> usize {
    let (mut lo, mut hi) = (lo, hi);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if f64::from(cdf[mid]) <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

// The pooled χ² of the BRDF sampler tests, shared by path (the file depends on statrs
// only).
#[cfg(test)]
#[path = "../../tests/support/pooled_chi2.rs"]
mod pooled_chi2;

#[cfg(test)]
mod tests {
    use super::pooled_chi2 as pooled;
    use super::*;
    use crate::env::texel_solid_angle;

    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 40) as f64 / (1u64 << 24) as f64
        }
    }

    fn gradient_map() -> EnvMap {
        let (w, h) = (32u32, 16u32);
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let v = 0.1 + (x as f32 * 0.37).sin().abs() * (1.0 + y as f32);
                [v, 0.5 * v, 2.0 * v]
            })
            .collect();
        EnvMap::from_texels(w, h, texels).unwrap().0
    }

    fn integral_of_pdf(s: &EnvSampling) -> f64 {
        let (w, h) = (s.width(), s.height());
        let mut sum = 0.0;
        for y in 0..h {
            for x in 0..w {
                let d = EnvMap::constant([0.0; 3], w, h)
                    .unwrap()
                    .texel_center_direction(x, y);
                sum += s.pdf(d) * texel_solid_angle(y, w, h);
            }
        }
        sum
    }

    #[test]
    fn pdf_integrates_to_one() {
        let s = EnvSampling::build(&gradient_map());
        assert!(!s.is_uniform_fallback());
        let total = integral_of_pdf(&s);
        assert!((total - 1.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn pdf_is_proportional_to_luminance() {
        let map = gradient_map();
        let s = EnvSampling::build(&map);
        let norm: f64 = (0..map.height())
            .map(|y| {
                (0..map.width())
                    .map(|x| luminance(map.texel(x, y)))
                    .sum::<f64>()
                    * texel_solid_angle(y, map.width(), map.height())
            })
            .sum();
        for (x, y) in [(0, 0), (5, 3), (31, 15), (17, 8)] {
            let want = luminance(map.texel(x, y)) / norm;
            let got = s.pdf(map.texel_center_direction(x, y));
            assert!(
                (got - want).abs() < 1e-5 * want,
                "({x},{y}): {got} vs {want}"
            );
        }
    }

    /// The gradient map with black texels (a checker of them in rows 2–5 and the whole
    /// row 9), so that samples landing on zero-probability texels are seen.
    fn gradient_map_with_holes() -> EnvMap {
        let map = gradient_map();
        let (w, h) = (map.width(), map.height());
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let hole = y == 9 || ((2..6).contains(&y) && (x + y) % 3 == 0);
                if hole {
                    [0.0; 3]
                } else {
                    map.texel(x, y)
                }
            })
            .collect();
        EnvMap::from_texels(w, h, texels).unwrap().0
    }

    /// Texel counts of `n` samples of `s` against the texel probabilities of `want`,
    /// by the pooled χ² the BRDF samplers use (`tests/support/pooled_chi2.rs`): cells
    /// pooled in order to expected ≥ 5, a sample in a zero-probability texel fails.
    fn texel_chi2(
        s: &EnvSampling,
        want: &EnvSampling,
        map: &EnvMap,
        n: usize,
    ) -> (f64, usize, f64, usize) {
        let (w, h) = (map.width(), map.height());
        let mut counts = vec![0usize; (w * h) as usize];
        let mut next = rng(7);
        for _ in 0..n {
            let (x, y) = map.texel_of(s.sample(DVec2::new(next(), next())).direction);
            counts[(y * w + x) as usize] += 1;
        }
        let expected: Vec<f64> = (0..w * h)
            .map(|i| want.texel_probability(i % w, i / w) * n as f64)
            .collect();
        pooled::pooled_chi2(&expected, &counts)
    }

    /// Per-test level of the environment χ² tests.
    const LEVEL: f64 = 1e-4;

    #[test]
    fn samples_follow_luminance_histogram() {
        for (name, map) in [
            ("gradient", gradient_map()),
            ("with holes", gradient_map_with_holes()),
        ] {
            let s = EnvSampling::build(&map);
            let (chi2, dof, p, impossible) = texel_chi2(&s, &s, &map, 400_000);
            println!("{name}: χ² {chi2:.1} over {dof} dof, p = {p:.3}");
            assert!(
                p >= LEVEL && impossible == 0,
                "{name}: χ² {chi2:.1} over {dof} dof, p = {p:.2e}, {impossible} in zero-probability texels"
            );
        }
    }

    /// The same χ² rejects a subtly wrong sampler: the tables of a map whose row 7 is
    /// 10% brighter, tested against the true map's probabilities.
    #[test]
    fn texel_chi2_detects_a_wrong_sampler() {
        let map = gradient_map();
        let (w, h) = (map.width(), map.height());
        let brighter = (0..w * h)
            .map(|i| {
                let t = map.texel(i % w, i / w);
                let k = if i / w == 7 { 1.1 } else { 1.0 };
                [t[0] * k, t[1] * k, t[2] * k]
            })
            .collect();
        let wrong = EnvSampling::build(&EnvMap::from_texels(w, h, brighter).unwrap().0);
        let (chi2, dof, p, _) = texel_chi2(&wrong, &EnvSampling::build(&map), &map, 400_000);
        println!("row 7 × 1.1: χ² {chi2:.1} over {dof} dof, p = {p:.2e}");
        assert!(
            p < LEVEL,
            "not detected: χ² {chi2:.1} over {dof} dof, p = {p:.2e}"
        );
    }

    /// The returned pdf is `pdf(direction)` to rounding, except for directions within
    /// rounding of a texel edge, which `pdf` may place in the neighbour (at most one
    /// sample in 10⁴).
    #[test]
    fn sample_pdf_is_pdf_of_its_direction() {
        let map = gradient_map_with_holes();
        let s = EnvSampling::build(&map);
        let (w, h) = (f64::from(map.width()), f64::from(map.height()));
        let mut next = rng(13);
        let n = 100_000;
        let mut on_edge = 0;
        for _ in 0..n {
            let smp = s.sample(DVec2::new(next(), next()));
            assert!((smp.direction.length() - 1.0).abs() < 1e-9);
            assert!(smp.pdf > 0.0, "sample with pdf {}", smp.pdf);
            let p = s.pdf(smp.direction);
            if (p - smp.pdf).abs() <= 1e-9 * smp.pdf {
                continue;
            }
            // Distance to the nearest texel edge, in texels.
            let uv = direction_to_uv(smp.direction);
            let edge = |x: f64| (x - x.round()).abs();
            let d = edge(uv.x * w).min(edge(uv.y * h));
            assert!(
                d < 1e-6,
                "pdf {p} vs returned {} at {uv} ({d} texels from an edge)",
                smp.pdf
            );
            on_edge += 1;
        }
        println!("{on_edge} of {n} samples on texel edges");
        assert!(
            on_edge * 10_000 <= n,
            "{on_edge} of {n} samples on texel edges"
        );
    }

    #[test]
    fn samples_are_uniform_in_solid_angle_within_a_texel() {
        // One bright texel in a black map: every sample lands in it, and cos θ is uniform
        // over its band.
        let (w, h) = (8u32, 4u32);
        let mut texels = vec![[0.0f32; 3]; (w * h) as usize];
        texels[(w + 3) as usize] = [1.0; 3];
        let map = EnvMap::from_texels(w, h, texels).unwrap().0;
        let s = EnvSampling::build(&map);
        let mut next = rng(3);
        let (c0, c1) = ((PI / 4.0).cos(), (PI / 2.0).cos());
        let mut mean_cos = 0.0;
        let n = 20_000;
        for _ in 0..n {
            let smp = s.sample(DVec2::new(next(), next()));
            assert_eq!(map.texel_of(smp.direction), (3, 1));
            mean_cos += smp.direction.y / n as f64;
            let want = 1.0 / texel_solid_angle(1, w, h);
            assert!((smp.pdf - want).abs() < 1e-6 * want);
        }
        assert!((mean_cos - 0.5 * (c0 + c1)).abs() < 0.01, "{mean_cos}");
    }

    #[test]
    fn sun_map_samples_land_in_the_sun() {
        let dir = DVec3::new(-0.4, 0.5, 0.3);
        let map = EnvMap::sun(256, 128, dir, 0.01, [6.8e4; 3], [0.01, 0.01, 0.02]).unwrap();
        let s = EnvSampling::build(&map);
        let mut next = rng(11);
        let n = 10_000;
        let in_sun = (0..n)
            .filter(|_| {
                let smp = s.sample(DVec2::new(next(), next()));
                let (x, y) = map.texel_of(smp.direction);
                map.texel(x, y)[0] > 1.0
            })
            .count();
        assert!(in_sun as f64 > 0.99 * n as f64, "{in_sun} of {n}");
        assert!((integral_of_pdf(&s) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn black_map_falls_back_to_uniform_sphere() {
        let map = EnvMap::constant([0.0; 3], 16, 8).unwrap();
        let s = EnvSampling::build(&map);
        assert!(s.is_uniform_fallback());
        let mut next = rng(5);
        let mut mean = DVec3::ZERO;
        let n = 20_000;
        for _ in 0..n {
            let smp = s.sample(DVec2::new(next(), next()));
            assert!((smp.pdf - 1.0 / (4.0 * PI)).abs() < 1e-5 / (4.0 * PI));
            mean += smp.direction / n as f64;
        }
        assert!(mean.length() < 0.03, "{mean}");
        // Extreme u stay finite and unit.
        for u in [DVec2::ZERO, DVec2::ONE, DVec2::new(1.0, 0.0)] {
            let smp = s.sample(u);
            assert!((smp.direction.length() - 1.0).abs() < 1e-9 && smp.pdf.is_finite());
        }
    }

    /// The i with cdf[i] ≤ u < cdf[i + 1], by a linear scan: independent of the
    /// bisection and of the guide tables.
    fn linear_search(cdf: &[f32], u: f64) -> usize {
        (0..cdf.len() - 1)
            .rev()
            .find(|&i| f64::from(cdf[i]) <= u)
            .unwrap_or(0)
    }

    /// Maps for the guide tables: smooth, holes (black texels and a black row), a
    /// peaky one (one texel 10^6 times the rest, so one guide cell spans many CDF
    /// entries), a sun, a black map (uniform fallback), odd and power-of-two sizes.
    fn guide_maps() -> Vec<EnvMap> {
        let mut maps = vec![gradient_map()];
        let (w, h) = (37u32, 19u32);
        let holes = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if y == 9 || y == 0 || ((2..6).contains(&y) && (x + y) % 3 == 0) || x == 36 {
                    [0.0; 3]
                } else {
                    let v = 0.1 + (x as f32 * 0.37).sin().abs() * (1.0 + y as f32);
                    [v; 3]
                }
            })
            .collect();
        maps.push(EnvMap::from_texels(w, h, holes).unwrap().0);
        let (w, h) = (64u32, 32u32);
        let peaky = (0..w * h)
            .map(|i| if i == 17 * w + 40 { [1e6; 3] } else { [1.0; 3] })
            .collect();
        maps.push(EnvMap::from_texels(w, h, peaky).unwrap().0);
        let dir = DVec3::new(-0.4, 0.5, 0.3);
        maps.push(EnvMap::sun(128, 64, dir, 0.02, [6.8e4; 3], [0.01, 0.01, 0.02]).unwrap());
        maps.push(EnvMap::constant([0.0; 3], 16, 8).unwrap());
        maps.push(EnvMap::constant([1.0; 3], 1, 1).unwrap());
        maps
    }

    /// The guide tables hold their definition, g[j] = max{i ≤ n − 1 : c[i] ≤ j/m},
    /// checked by a scan over i for every j (not the sweep that built them).
    #[test]
    fn guide_tables_hold_their_definition() {
        for map in guide_maps() {
            for s in [EnvSampling::build(&map), EnvSampling::build_bilinear(&map)] {
                let (w, h) = (s.width(), s.height());
                assert_eq!(s.guide_floats().len() as u64, guide_floats(w, h));
                let check = |cdf: &[f32], g: &[f32], what: &str| {
                    let n = cdf.len() - 1;
                    let m = g.len() - 1;
                    assert!(
                        m >= n && m.is_power_of_two() && m < 2 * n.max(1),
                        "{what}: m {m} n {n}"
                    );
                    for (j, e) in g.iter().enumerate() {
                        let x = j as f64 / m as f64;
                        let want = (0..n)
                            .filter(|&i| f64::from(cdf[i]) <= x)
                            .max()
                            .unwrap_or(0);
                        assert_eq!(e.to_bits() as usize, want, "{what}: entry {j} of {m}");
                    }
                };
                check(s.marginal(), s.guide(None), &format!("{w}x{h} marginal"));
                for y in 0..h {
                    check(
                        s.conditional(y),
                        s.guide(Some(y)),
                        &format!("{w}x{h} row {y}"),
                    );
                }
            }
        }
    }

    /// The guided search finds the texel the full bisection finds, and both the one a
    /// linear scan finds, for random u, every guide cell's boundaries k/m and the f32
    /// on either side of them, every CDF entry and its neighbours, and 0 and 1.
    #[test]
    fn guided_search_finds_the_full_searchs_texel() {
        let mut next = rng(23);
        for map in guide_maps() {
            for s in [EnvSampling::build(&map), EnvSampling::build_bilinear(&map)] {
                let (w, h) = (s.width(), s.height());
                let mut us: Vec<f64> = (0..4000).map(|_| next()).collect();
                let mut edges = |cdf: &[f32], m: u32| {
                    let cells = (0..=m).map(|k| (k as f32) / m as f32);
                    for x in cdf.iter().copied().chain(cells) {
                        for v in [x.next_down(), x, x.next_up()] {
                            us.push(f64::from(v));
                        }
                    }
                };
                edges(s.marginal(), guide_cells(h));
                for y in [0, h / 2, h - 1] {
                    edges(s.conditional(y), guide_cells(w));
                }
                let clamp = |x: f64| x.clamp(0.0, f64::from(ONE_MINUS_EPSILON));
                for (a, &uy) in us.iter().enumerate() {
                    // Pair each u with a random one and with another edge.
                    for ux in [next(), us[(a * 7 + 3) % us.len()]] {
                        let u = DVec2::new(ux, uy);
                        let full = s.sample_texel(u, false);
                        let guided = s.sample_texel(u, true);
                        let row = linear_search(s.marginal(), clamp(uy));
                        let col = linear_search(s.conditional(row as u32), clamp(ux));
                        assert_eq!(full, (col as u32, row as u32), "{w}x{h} u {u}: full search");
                        assert_eq!(guided, full, "{w}x{h} u {u}: guided vs full");
                    }
                }
            }
        }
    }

    /// The point of the tables: on a smooth map the bracket is a few entries, so a
    /// row's search takes about one step where the full bisection takes ⌈log2 n⌉ = 5.
    #[test]
    fn guide_brackets_are_narrow_on_a_smooth_map() {
        let s = EnvSampling::build_bilinear(&gradient_map());
        let mut next = rng(29);
        let n = 10_000;
        let mut steps = 0u32;
        for _ in 0..n {
            let u = next();
            let c = s.conditional(7);
            let g = s.guide(Some(7));
            let m = g.len() - 1;
            let k = (u * m as f64) as usize;
            let (lo, hi) = (g[k].to_bits() as usize, g[k + 1].to_bits() as usize + 1);
            assert!(
                f64::from(c[lo]) <= u && u < f64::from(c[hi]),
                "u {u}: [{lo}, {hi})"
            );
            // Steps of the bisection of a bracket of this width.
            steps += (hi - lo).next_power_of_two().trailing_zeros();
        }
        let mean = f64::from(steps) / f64::from(n);
        eprintln!("mean bisection steps in the bracket {mean:.3}");
        assert!(mean < 1.5, "mean bisection steps in the bracket {mean}");
    }
}
