//! The `split` strategy's once-per-map analysis: the few bright regions of a map become
//! **lights**, the rest a smooth **residual**, exactly: light + residual = original,
//! texel by texel (docs/split.md).
//!
//! # The rule
//!
//! With Y the texel luminance ([`super::luminance`]), Ω its solid angle and
//! Ȳ = Σ Y Ω / 4π the map's mean luminance:
//!
//! 1. **Candidates**: texels with Y > [`THRESHOLD_FACTOR`] · Ȳ.
//! 2. **Clusters**: 8-connected components of the candidates (u wraps, v does not).
//! 3. **Lights**: the clusters of solid angle ≤ [`MAX_LIGHT_SOLID_ANGLE`] (a small
//!    source, not a bright sky), the [`MAX_LIGHTS`] of most power.
//! 4. The map **has bright regions** when those lights carry at least
//!    [`MIN_LIGHT_POWER`] of the map's power ([`EnvSplit::build`] returns `None`
//!    otherwise: a few marginal bright texels do not pay for the split).
//!
//! # The split
//!
//! A light's texels are replaced in the residual by a fill: the solid-angle-weighted
//! mean of the texels bordering its cluster (8-neighbours that are not candidates),
//! clamped per channel to the original texel so the light texel, original − fill, is
//! ≥ 0. The light map is that difference at the light texels and 0 elsewhere, in f32;
//! the sum residual + light reproduces the original to f32 rounding (one ulp).
//! Because both parts are read with the same bilinear filter, and filtering is linear,
//! their lookups also add up to the original's.
//!
//! # The lights' sampling tables
//!
//! Tables, not fitted caps: [`super::EnvSampling::build_bilinear`] of the light map,
//! whose rows and columns without a light texel (or a neighbour of one) have
//! probability 0. A table is exact for any cluster shape (a one-texel sun is a square,
//! not a cap) and samples exactly what the bilinear lookup of the light map returns, so
//! the light estimator is unbiased; a cap would need a fitting tolerance and misses a
//! cluster's corners. The table has the map's size (W·H + W + H floats) but is searched
//! in O(log) steps like the map's own.

use super::{luminance, texel_solid_angle, EnvMap};
use crate::Result;
use glam::DVec3;

/// Candidates are texels brighter than this multiple of the map's mean luminance.
pub const THRESHOLD_FACTOR: f64 = 16.0;
/// Largest solid angle (sr) of one light: 1% of the sphere.
pub const MAX_LIGHT_SOLID_ANGLE: f64 = 0.04 * std::f64::consts::PI;
/// At most this many lights (the clusters of most power).
pub const MAX_LIGHTS: usize = 8;
/// The lights must carry at least this fraction of the map's power.
pub const MIN_LIGHT_POWER: f64 = 0.2;
/// At least this fraction of a pixel's samples are BRDF samples (see [`sample_counts`]).
pub const MIN_BRDF_FRACTION: f64 = 0.125;
/// The same floor with the per-pixel light sampler ([`sample_counts_per_pixel`]).
pub const MIN_BRDF_FRACTION_PER_PIXEL: f64 = 0.25;

/// One light: a cluster of bright texels.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Number of texels.
    pub texels: usize,
    /// Solid angle (sr).
    pub solid_angle: f64,
    /// Fraction of the original map's power (luminance × solid angle) the light map
    /// carries in this cluster.
    pub power_fraction: f64,
    /// The fill its texels have in the residual (before the per-channel clamp).
    pub fill: [f32; 3],
}

/// A map split into lights and a residual (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvSplit {
    /// The lights, most powerful first.
    pub lights: Vec<Light>,
    /// The original with the light texels replaced by their fill.
    pub residual: EnvMap,
    /// original − residual at the light texels, 0 elsewhere.
    pub light_map: EnvMap,
    /// Fraction of the original's power in the light map.
    pub light_fraction: f64,
    /// The candidate threshold used (luminance).
    pub threshold: f64,
}

/// Why a map was not split, or how it was: for `--explain`.
pub fn describe(map: &EnvMap, split: Option<&EnvSplit>) -> String {
    match split {
        Some(s) => format!(
            "{} light(s) carrying {:.1}% of the map's power in {:.3}% of the sphere (texels above {} × the mean luminance, 8-connected, ≤ {MAX_LIGHTS} clusters of ≤ 1% of the sphere each)",
            s.lights.len(),
            100.0 * s.light_fraction,
            100.0 * s.lights.iter().map(|l| l.solid_angle).sum::<f64>() / (4.0 * std::f64::consts::PI),
            THRESHOLD_FACTOR
        ),
        None => {
            // + 0.0: an empty f64 sum is −0.0.
            let (frac, count) = analyze(map).map_or((0.0, 0), |a| (a.power + 0.0, a.lights.len()));
            format!(
                "the map has no bright region: the ≤ {MAX_LIGHTS} small clusters of texels above {THRESHOLD_FACTOR} × the mean luminance ({count} found) carry {:.1}% of its power, below the {:.0}% that makes the split pay",
                100.0 * frac,
                100.0 * MIN_LIGHT_POWER
            )
        }
    }
}

/// How a pixel's N samples divide (docs/split.md): N_l = round(N · F) light samples for
/// the lights' power fraction F, but at least ⌈N · [`MIN_BRDF_FRACTION`]⌉ (and ≥ 1) BRDF
/// samples, which serve both the residual (FIS) and the lights (the BRDF technique of
/// their MIS). Returns (BRDF samples, light samples).
pub fn sample_counts(samples: u32, light_fraction: f64) -> (u32, u32) {
    split_counts(samples, light_fraction, MIN_BRDF_FRACTION)
}

/// [`sample_counts`] with the floor [`MIN_BRDF_FRACTION_PER_PIXEL`], for the per-pixel
/// light sampler ([`LightCells`]): its light estimate is so much less noisy that the
/// residual's FIS, which only BRDF samples serve, needs a larger share (measured,
/// docs/split.md).
pub fn sample_counts_per_pixel(samples: u32, light_fraction: f64) -> (u32, u32) {
    split_counts(samples, light_fraction, MIN_BRDF_FRACTION_PER_PIXEL)
}

/// How a `split` pass divides a pixel's samples and which light technique it runs: the
/// one place the pass ([`crate::pass::environment`]), the frame plan and its cost model
/// read them from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitShape {
    /// Fraction of the map's power in the lights ([`EnvSplit::light_fraction`]).
    pub light_fraction: f64,
    /// Whether the per-pixel product sampler runs ([`LightCells::is_compact`], and the
    /// strategy allows it), else the lights' table.
    pub per_pixel: bool,
    /// The per-pixel sampler's blocks ([`LightCells::cells`]; 0 for the lights' table).
    pub cells: u32,
}

impl SplitShape {
    /// (BRDF samples, light samples) of `samples`: [`sample_counts_per_pixel`] or
    /// [`sample_counts`].
    pub fn sample_counts(self, samples: u32) -> (u32, u32) {
        if self.per_pixel {
            sample_counts_per_pixel(samples, self.light_fraction)
        } else {
            sample_counts(samples, self.light_fraction)
        }
    }

    /// The pass's `split_lights` push constant: 2 the per-pixel product sampler, 1 the
    /// lights' table (0, no lights, is a pass without a shape).
    pub fn split_lights(self) -> u32 {
        if self.per_pixel {
            2
        } else {
            1
        }
    }

    /// The pass's (`light_samples`, `split_lights`, `split_cells`) push constants for
    /// `samples` per pixel, from its shape; all 0 without one (no lights, or not
    /// `split`): what the pass pushes and what the cost model counts it with.
    pub fn push_constants(shape: Option<SplitShape>, samples: u32) -> (u32, u32, u32) {
        shape.map_or((0, 0, 0), |s| {
            (s.sample_counts(samples).1, s.split_lights(), s.cells)
        })
    }
}

fn split_counts(samples: u32, light_fraction: f64, min_brdf_fraction: f64) -> (u32, u32) {
    let n = f64::from(samples);
    let min_brdf = ((n * min_brdf_fraction).ceil() as u32).max(1).min(samples);
    let lights = ((n * light_fraction.clamp(0.0, 1.0)).round() as u32).min(samples - min_brdf);
    (samples - lights, lights)
}

struct Analysis {
    /// Per texel: the index of its light, or `u32::MAX`.
    label: Vec<u32>,
    /// Per texel: above the threshold.
    candidate: Vec<bool>,
    lights: Vec<(Vec<u32>, f64, f64)>,
    power: f64,
    threshold: f64,
}

fn analyze(map: &EnvMap) -> Option<Analysis> {
    let (w, h) = (map.width() as usize, map.height() as usize);
    let omega: Vec<f64> = (0..h)
        .map(|y| texel_solid_angle(y as u32, w as u32, h as u32))
        .collect();
    let lum: Vec<f64> = map.texels().iter().map(|&t| luminance(t)).collect();
    let total: f64 = (0..w * h).map(|i| lum[i] * omega[i / w]).sum();
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let threshold = THRESHOLD_FACTOR * total / (4.0 * std::f64::consts::PI);
    let candidate: Vec<bool> = lum.iter().map(|&y| y > threshold).collect();
    // 8-connected components by an explicit stack (no recursion on large clusters).
    let mut component = vec![u32::MAX; w * h];
    let mut clusters: Vec<(Vec<u32>, f64, f64)> = Vec::new();
    for start in 0..w * h {
        if !candidate[start] || component[start] != u32::MAX {
            continue;
        }
        let id = clusters.len() as u32;
        let (mut texels, mut power, mut solid) = (Vec::new(), 0.0, 0.0);
        let mut stack = vec![start];
        component[start] = id;
        while let Some(i) = stack.pop() {
            texels.push(i as u32);
            power += lum[i] * omega[i / w];
            solid += omega[i / w];
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let ny = y + dy;
                    if (dx, dy) == (0, 0) || ny < 0 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + (x + dx).rem_euclid(w as i64) as usize;
                    if candidate[j] && component[j] == u32::MAX {
                        component[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        clusters.push((texels, power / total, solid));
    }
    let mut order: Vec<usize> = (0..clusters.len())
        .filter(|&c| clusters[c].2 <= MAX_LIGHT_SOLID_ANGLE)
        .collect();
    order.sort_by(|&a, &b| clusters[b].1.total_cmp(&clusters[a].1));
    order.truncate(MAX_LIGHTS);
    let mut label = vec![u32::MAX; w * h];
    let mut lights = Vec::new();
    for (k, &c) in order.iter().enumerate() {
        for &i in &clusters[c].0 {
            label[i as usize] = k as u32;
        }
        lights.push(std::mem::take(&mut clusters[c]));
    }
    let power = lights.iter().map(|l| l.1).sum();
    Some(Analysis {
        label,
        candidate,
        lights,
        power,
        threshold,
    })
}

impl EnvSplit {
    /// Splits `map` by the rule of the module docs; `None` when it has no bright region.
    pub fn build(map: &EnvMap) -> Result<Option<EnvSplit>> {
        let Some(a) = analyze(map) else {
            return Ok(None);
        };
        if a.lights.is_empty() || a.power < MIN_LIGHT_POWER {
            return Ok(None);
        }
        let (w, h) = (map.width() as usize, map.height() as usize);
        // Each light's fill: the solid-angle-weighted mean of its border texels.
        let mut sums = vec![([0.0f64; 3], 0.0f64); a.lights.len()];
        for (i, t) in map.texels().iter().enumerate() {
            if a.candidate[i] {
                continue;
            }
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let o = texel_solid_angle(y as u32, w as u32, h as u32);
            // A border texel of several lights counts once for each.
            let mut seen = [u32::MAX; 8];
            let mut n = 0;
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let ny = y + dy;
                    if (dx, dy) == (0, 0) || ny < 0 || ny >= h as i64 {
                        continue;
                    }
                    let l = a.label[ny as usize * w + (x + dx).rem_euclid(w as i64) as usize];
                    if l != u32::MAX && !seen[..n].contains(&l) {
                        seen[n] = l;
                        n += 1;
                        let s = &mut sums[l as usize];
                        for (acc, &v) in s.0.iter_mut().zip(t) {
                            *acc += o * f64::from(v);
                        }
                        s.1 += o;
                    }
                }
            }
        }
        let fills: Vec<[f32; 3]> = sums
            .iter()
            .map(|(s, o)| {
                if *o > 0.0 {
                    std::array::from_fn(|c| (s[c] / o) as f32)
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let mut residual = map.texels().to_vec();
        let mut light = vec![[0.0f32; 3]; w * h];
        for i in 0..w * h {
            let l = a.label[i];
            if l == u32::MAX {
                continue;
            }
            let t = map.texels()[i];
            let fill = fills[l as usize];
            let r: [f32; 3] = std::array::from_fn(|c| fill[c].min(t[c]));
            residual[i] = r;
            light[i] = std::array::from_fn(|c| t[c] - r[c]);
        }
        let (light_map, _) = EnvMap::from_texels(map.width(), map.height(), light)?;
        let (residual, _) = EnvMap::from_texels(map.width(), map.height(), residual)?;
        let total: f64 = map
            .mean_radiance()
            .dot(glam::DVec3::new(0.2126, 0.7152, 0.0722));
        let mut lights: Vec<Light> = a
            .lights
            .iter()
            .zip(&fills)
            .map(|((texels, _, solid), &fill)| {
                let power: f64 = texels
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        luminance(light_map.texels()[i])
                            * texel_solid_angle((i / w) as u32, w as u32, h as u32)
                    })
                    .sum();
                Light {
                    texels: texels.len(),
                    solid_angle: *solid,
                    power_fraction: power / (4.0 * std::f64::consts::PI * total),
                    fill,
                }
            })
            .collect();
        lights.sort_by(|a, b| b.power_fraction.total_cmp(&a.power_fraction));
        let light_fraction = lights.iter().map(|l| l.power_fraction).sum();
        Ok(Some(EnvSplit {
            lights,
            residual,
            light_map,
            light_fraction,
            threshold: a.threshold,
        }))
    }
}

/// Most blocks of the per-pixel light sampler ([`LightCells`]; `SPLIT_MAX_CELLS` in
/// `shaders/include/split_lights.glsl`).
pub const MAX_CELLS: usize = 32;

/// Largest block side of the per-pixel light sampler ([`LightCells::is_compact`]).
pub const MAX_BLOCK: u32 = 4;

/// The defensive share ε of the per-pixel light sampler ([`LightCells::probabilities`];
/// `SPLIT_DEFENSIVE` in `shaders/include/split_lights.glsl`).
pub const DEFENSIVE: f64 = 0.1;

/// The light map's bilinear lookup as a sum of patches, grouped into at most
/// [`MAX_CELLS`] blocks, for the per-pixel product sampler of `env_split.comp`
/// (docs/split.md, "Per-pixel light sampling").
///
/// **Patches.** Between four texel centres the light map's bilinear lookup is one
/// bilinear patch in (u, v) with the corners' luminances a, b, c, d; patch (i, j) spans
/// u ∈ [(i + ½)/W, (i + 3⁄2)/W] (wrapping), v ∈ [(j + ½)/H, (j + 3⁄2)/H]. Its mass is
/// M = (a + b + c + d)/4 (in units of 1/(W H)), S = Σ M over all patches. A patch is
/// sampled exactly in proportion to its bilinear luminance (the v marginal and the u
/// conditional are linear densities, inverted in closed form), so a light sample's
/// L / pdf has none of the within-texel variation a piecewise-constant table leaves
/// (a light of a few texels is mostly the bilinear skirt of its edges).
///
/// **Blocks.** `block` × `block` patches (the smallest power of two with at most
/// [`MAX_CELLS`] blocks of positive mass P_B = Σ M / S). Per pixel, with f̂_B the mean
/// over channels of f cos at the block's centre and Q = Σ P_B f̂_B, block B is drawn with
/// p_B = P_B ((1 − ε) f̂_B / Q + ε) (ε = [`DEFENSIVE`]; p_B = P_B where Q = 0): a defensive
/// mixture (Hesterberg 1995), so p_B > 0 wherever P_B > 0 whatever f̂ is at the centre.
/// Then a patch with M / (S P_B), then a point in it. The density in (u, v) is
/// p_B L̄(u, v) W H / (P_B S) for L̄ the bilinear luminance, and per steradian that over
/// 2π² sin θ. The blocks are drawn by one stratified variable (i + ξ)/n_l with a
/// per-pixel jitter ξ (Cranley–Patterson rotation), walked once through the cumulative
/// p_B; its remainder, as a share of the patch, is the v-marginal variable.
#[derive(Clone, Debug, PartialEq)]
pub struct LightCells {
    width: u32,
    height: u32,
    /// Luminance of every light-map texel.
    lum: Vec<f64>,
    /// Patches per block side (a power of two).
    pub block: u32,
    /// S: the sum of the patches' masses.
    pub total: f64,
    /// (block column, block row, P_B), row-major.
    pub cells: Vec<(u32, u32, f64)>,
    /// Whether no light texel lies in the first or last row (the lookup is clamped
    /// there, not one bilinear patch).
    interior: bool,
}

impl LightCells {
    /// The patches and blocks of `light_map`.
    pub fn build(light_map: &EnvMap) -> LightCells {
        let (w, h) = (light_map.width(), light_map.height());
        let lum: Vec<f64> = light_map.texels().iter().map(|&t| luminance(t)).collect();
        let interior =
            (0..w).all(|x| lum[x as usize] == 0.0 && lum[((h - 1) * w + x) as usize] == 0.0);
        let mut me = LightCells {
            width: w,
            height: h,
            lum,
            block: 1,
            total: 0.0,
            cells: Vec::new(),
            interior,
        };
        let masses: Vec<f64> = (0..h.saturating_sub(1))
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| me.mass(i, j))
            .collect();
        me.total = masses.iter().sum();
        loop {
            let b = me.block;
            let (bw, bh) = (w.div_ceil(b), h.saturating_sub(1).div_ceil(b));
            let mut p = vec![0.0f64; (bw * bh) as usize];
            for (k, &m) in masses.iter().enumerate() {
                let (i, j) = (k as u32 % w, k as u32 / w);
                p[((j / b) * bw + i / b) as usize] += m;
            }
            me.cells = p
                .iter()
                .enumerate()
                .filter(|(_, &q)| q > 0.0)
                .map(|(k, &q)| (k as u32 % bw, k as u32 / bw, q / me.total))
                .collect();
            if me.cells.len() <= MAX_CELLS || b >= w.max(h) {
                return me;
            }
            me.block *= 2;
        }
    }

    fn texel(&self, x: u32, y: u32) -> f64 {
        self.lum[(y * self.width + x % self.width) as usize]
    }

    fn corners(&self, i: u32, j: u32) -> [f64; 4] {
        [
            self.texel(i, j),
            self.texel(i + 1, j),
            self.texel(i, j + 1),
            self.texel(i + 1, j + 1),
        ]
    }

    fn mass(&self, i: u32, j: u32) -> f64 {
        self.corners(i, j).iter().sum::<f64>() / 4.0
    }

    /// Whether the per-pixel sampler runs with these blocks: at most [`MAX_BLOCK`]²
    /// patches each (its per-sample walk through a block stays short) and no light in
    /// the first or last row; otherwise the pass samples the lights' table.
    pub fn is_compact(&self) -> bool {
        self.interior && self.block <= MAX_BLOCK && self.total > 0.0
    }

    /// The number of blocks where the lights fit the per-pixel sampler
    /// ([`Self::is_compact`]), else `None`.
    pub fn compact_cells(&self) -> Option<u32> {
        self.is_compact().then_some(self.cells.len() as u32)
    }

    /// The values appended to the light table's buffer (`split_lights.glsl`), f32:
    /// count, block, W H / S, then per block its column, row, P_B and the offset (from
    /// the start of these values) of its block² patch masses M / S, row-major (0 outside
    /// the map). Integers are exact in f32.
    pub fn floats(&self) -> Vec<f32> {
        let (w, h, b) = (self.width, self.height, self.block);
        let n = self.cells.len();
        let mut out = vec![
            n as f32,
            b as f32,
            (f64::from(w) * f64::from(h) / self.total) as f32,
        ];
        let mut masses = Vec::new();
        for &(bx, by, p) in &self.cells {
            out.extend([
                bx as f32,
                by as f32,
                p as f32,
                (3 + 4 * n + masses.len()) as f32,
            ]);
            for j in by * b..(by + 1) * b {
                for i in bx * b..(bx + 1) * b {
                    let m = if i < w && j + 1 < h {
                        self.mass(i, j)
                    } else {
                        0.0
                    };
                    masses.push((m / self.total) as f32);
                }
            }
        }
        out.extend(masses);
        out
    }

    /// The centre direction of block (bx, by): the centre of its patches' rectangle.
    pub fn centre(&self, bx: u32, by: u32) -> DVec3 {
        let (w, h, b) = (self.width, self.height, self.block);
        let nu = b.min(w - bx * b);
        let nv = b.min(h - 1 - by * b);
        super::uv_to_direction(glam::DVec2::new(
            (f64::from(bx * b) + 0.5 + f64::from(nu) / 2.0) / f64::from(w),
            (f64::from(by * b) + 0.5 + f64::from(nv) / 2.0) / f64::from(h),
        ))
    }

    /// The pixel's block probabilities p_B for the weights f̂_B (one per block, ≥ 0).
    pub fn probabilities(&self, weights: &[f64]) -> Vec<f64> {
        let q: f64 = self.cells.iter().zip(weights).map(|(c, &f)| c.2 * f).sum();
        self.cells
            .iter()
            .zip(weights)
            .map(|(c, &f)| {
                if q > 0.0 {
                    c.2 * ((1.0 - DEFENSIVE) * f / q + DEFENSIVE)
                } else {
                    c.2
                }
            })
            .collect()
    }

    /// Draws a direction from `u` ∈ [0, 1)² for the weights f̂_B: returns it and its
    /// density (sr⁻¹). `u.x` picks the block, then the patch (row-major), its remainder
    /// the patch's v; `u.y` its u.
    pub fn sample(&self, weights: &[f64], u: glam::DVec2) -> (DVec3, f64) {
        let (w, h, b) = (self.width, self.height, self.block);
        let p = self.probabilities(weights);
        let mut k = 0;
        let mut acc = 0.0;
        while k + 1 < p.len() && acc + p[k] <= u.x {
            acc += p[k];
            k += 1;
        }
        let (bx, by, pb) = self.cells[k];
        let mut r = ((u.x - acc) / p[k]).clamp(0.0, 1.0) * pb;
        let (mut pi, mut pj, mut pm) = (bx * b, by * b, 0.0);
        'walk: for j in by * b..((by + 1) * b).min(h - 1) {
            for i in bx * b..((bx + 1) * b).min(w) {
                let m = self.mass(i, j) / self.total;
                if m > 0.0 {
                    (pi, pj, pm) = (i, j, m);
                    if r < m {
                        break 'walk;
                    }
                    r -= m;
                }
            }
        }
        let t = if pm > 0.0 {
            (r / pm).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let [a, bb, c, d] = self.corners(pi, pj);
        let sv = sample_linear(t, a + bb, c + d);
        let su = sample_linear(u.y, a * (1.0 - sv) + c * sv, bb * (1.0 - sv) + d * sv);
        let uv = glam::DVec2::new(
            (f64::from(pi) + 0.5 + su) / f64::from(w),
            (f64::from(pj) + 0.5 + sv) / f64::from(h),
        );
        let dir = super::uv_to_direction(uv);
        let bil = bilinear([a, bb, c, d], su, sv);
        (dir, self.density(p[k] / pb, bil, uv.y))
    }

    fn density(&self, factor: f64, bilinear: f64, v: f64) -> f64 {
        let uv = factor * bilinear * f64::from(self.width) * f64::from(self.height) / self.total;
        uv / (2.0 * std::f64::consts::PI.powi(2) * (std::f64::consts::PI * v).sin())
    }

    /// The density of [`LightCells::sample`] at `d` for the weights f̂_B.
    pub fn pdf(&self, weights: &[f64], d: DVec3) -> f64 {
        let (w, h, b) = (self.width, self.height, self.block);
        let uv = super::direction_to_uv(d);
        let (x, y) = (uv.x * f64::from(w) - 0.5, uv.y * f64::from(h) - 0.5);
        let (fi, fj) = (x.floor(), y.floor());
        if fj < 0.0 || fj >= f64::from(h - 1) {
            return 0.0;
        }
        let i = (fi as i64).rem_euclid(i64::from(w)) as u32;
        let j = fj as u32;
        let p = self.probabilities(weights);
        self.cells
            .iter()
            .position(|c| (c.0, c.1) == (i / b, j / b))
            .map_or(0.0, |k| {
                let bil = bilinear(self.corners(i, j), x - fi, y - fj);
                self.density(p[k] / self.cells[k].2, bil, uv.y)
            })
    }

    /// The mass of the sub-rectangle [su0, su1] × [sv0, sv1] of patch (i, j) under the
    /// sampler's density for the weights (for tests: a bilinear function's mean over a
    /// rectangle is its value at the centre).
    pub fn patch_mass(&self, weights: &[f64], i: u32, j: u32, su: [f64; 2], sv: [f64; 2]) -> f64 {
        let b = self.block;
        let p = self.probabilities(weights);
        self.cells
            .iter()
            .position(|c| (c.0, c.1) == (i / b, j / b))
            .map_or(0.0, |k| {
                let bil = bilinear(
                    self.corners(i, j),
                    (su[0] + su[1]) / 2.0,
                    (sv[0] + sv[1]) / 2.0,
                );
                p[k] / self.cells[k].2 * bil * (su[1] - su[0]) * (sv[1] - sv[0]) / self.total
            })
    }

    /// The patches of positive mass, (column, row).
    pub fn patches(&self) -> Vec<(u32, u32)> {
        (0..self.height.saturating_sub(1))
            .flat_map(|j| (0..self.width).map(move |i| (i, j)))
            .filter(|&(i, j)| self.mass(i, j) > 0.0)
            .collect()
    }
}

/// The bilinear interpolation of corners [a (0,0), b (1,0), c (0,1), d (1,1)].
fn bilinear([a, b, c, d]: [f64; 4], su: f64, sv: f64) -> f64 {
    a * (1.0 - su) * (1.0 - sv) + b * su * (1.0 - sv) + c * (1.0 - su) * sv + d * su * sv
}

/// The inverse CDF at t of the density ∝ p0 (1 − s) + p1 s on [0, 1]:
/// s = t (p0 + p1) / (p0 + √(p0² (1 − t) + p1² t)), stable for p0 ≈ p1 and p0 = 0.
pub fn sample_linear(t: f64, p0: f64, p1: f64) -> f64 {
    if p0 + p1 <= 0.0 {
        return t;
    }
    (t * (p0 + p1) / (p0 + (p0 * p0 * (1.0 - t) + p1 * p1 * t).max(0.0).sqrt())).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_follow_the_rule() {
        assert_eq!(sample_counts(40, 0.95), (5, 35));
        assert_eq!(sample_counts(40, 0.5), (20, 20));
        assert_eq!(sample_counts(40, 0.0), (40, 0));
        assert_eq!(sample_counts(1, 0.99), (1, 0));
        assert_eq!(sample_counts(2, 0.99), (1, 1));
        assert_eq!(sample_counts_per_pixel(40, 0.9), (10, 30));
        assert_eq!(sample_counts_per_pixel(4, 0.9), (1, 3));
        assert_eq!(sample_counts_per_pixel(40, 0.3), (28, 12));
        assert_eq!(sample_counts_per_pixel(1, 0.9), (1, 0));
    }

    #[test]
    fn constant_map_has_no_bright_region() {
        let map = EnvMap::constant([1.0; 3], 32, 16).unwrap();
        assert!(EnvSplit::build(&map).unwrap().is_none());
        assert!(describe(&map, None).contains("no bright region"));
    }

    #[test]
    fn sun_is_one_light_and_the_split_is_exact() {
        let map = EnvMap::synthetic_sun().unwrap();
        let s = EnvSplit::build(&map).unwrap().unwrap();
        assert_eq!(s.lights.len(), 1);
        assert_eq!(s.lights[0].texels, 1);
        assert!(s.light_fraction > 0.9, "{}", s.light_fraction);
        for (i, t) in map.texels().iter().enumerate() {
            let (r, l) = (s.residual.texels()[i], s.light_map.texels()[i]);
            for (c, &v) in t.iter().enumerate() {
                assert!((r[c] + l[c] - v).abs() <= 1e-6 * v, "{i} {c}");
            }
        }
    }
}
