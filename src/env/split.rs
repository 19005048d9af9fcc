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
    let n = f64::from(samples);
    let min_brdf = ((n * MIN_BRDF_FRACTION).ceil() as u32).max(1).min(samples);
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
