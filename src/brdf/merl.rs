//! Tabulated isotropic BRDFs in the MERL binary layout (Matusik, Pfister, Brand &
//! McMillan 2003, "A data-driven reflectance model"; layout and lookup of the
//! database's reference reader `BRDFRead.cpp`).
//!
//! # File layout (little-endian)
//! Three `i32` dimensions 90, 90, 180 (θh, θd, φd), then 3 × 90·90·180 `f64`: the red,
//! green and blue tables, each indexed by φd + 180 (θd + 90 θh). Stored values are
//! scaled: f = red · 1/1500, green · 1.15/1500, blue · 1.66/1500. Negative entries mark
//! unmeasured bins and read as 0.
//!
//! # Coordinates and bins (Rusinkiewicz 1998, "A new change of variables for efficient
//! BRDF representation")
//! ωh = (ωi + ωo)/|ωi + ωo| has angles (θh, φh); the difference vector is ωi rotated by
//! −φh about z, then by −θh about y, with angles (θd, φd); φd is folded into [0, π) by
//! reciprocity. Bins: θh index ⌊√(θh/(π/2) · 90 · 90)⌋ (finer near the highlight),
//! θd index ⌊θd/(π/2) · 90⌋, φd index ⌊φd/π · 180⌋, each clamped to the table. Lookup
//! is nearest-bin, as in the reference reader.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use glam::DVec3;

use crate::{Error, Result};

/// Bins along θh, θd, φd.
pub const DIMS: [usize; 3] = [90, 90, 180];
/// Values per channel.
pub const LEN: usize = 90 * 90 * 180;
/// Per-channel scale of the stored values.
pub const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// A MERL table: f per channel per bin.
#[derive(Clone, Debug, PartialEq)]
pub struct Merl {
    /// Stored (scaled) values: red, green, blue tables one after another.
    pub data: Vec<f64>,
    /// A text naming the table (its path and content hash), for cache keys.
    pub name: String,
}

fn rotate(v: DVec3, axis: DVec3, angle: f64) -> DVec3 {
    // Rodrigues' formula.
    let (s, c) = angle.sin_cos();
    v * c + axis.cross(v) * s + axis * axis.dot(v) * (1.0 - c)
}

/// (θh, θd, φd) of a direction pair, φd in [0, π) (reciprocity fold).
pub fn half_diff(wi: DVec3, wo: DVec3) -> (f64, f64, f64) {
    let h = (wi + wo).normalize();
    let theta_h = h.z.clamp(-1.0, 1.0).acos();
    let phi_h = h.y.atan2(h.x);
    let t = rotate(wi, DVec3::Z, -phi_h);
    let d = rotate(t, DVec3::Y, -theta_h);
    let theta_d = d.z.clamp(-1.0, 1.0).acos();
    let mut phi_d = d.y.atan2(d.x);
    if phi_d < 0.0 {
        phi_d += PI;
    }
    (theta_h, theta_d, phi_d)
}

/// The table index of a direction pair.
pub fn index(wi: DVec3, wo: DVec3) -> usize {
    let (th, td, pd) = half_diff(wi, wo);
    let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
    let ih = if th <= 0.0 {
        0
    } else {
        clamp((th / FRAC_PI_2 * 90.0 * 90.0).sqrt(), 90)
    };
    let id = clamp(td / FRAC_PI_2 * 90.0, 90);
    let ip = clamp(pd / PI * 180.0, 180);
    ip + 180 * (id + 90 * ih)
}

/// The bin-centre direction pair of table index (ih, id, ip), with φh = 0.
pub fn bin_centre(ih: usize, id: usize, ip: usize) -> (DVec3, DVec3) {
    let th = ((ih as f64 + 0.5).powi(2) / (90.0 * 90.0)) * FRAC_PI_2;
    let td = (id as f64 + 0.5) / 90.0 * FRAC_PI_2;
    let pd = (ip as f64 + 0.5) / 180.0 * PI;
    let d = DVec3::new(td.sin() * pd.cos(), td.sin() * pd.sin(), td.cos());
    let wi = rotate(d, DVec3::Y, th);
    let h = DVec3::new(th.sin(), 0.0, th.cos());
    let wo = 2.0 * wi.dot(h) * h - wi;
    (wi, wo)
}

impl Merl {
    /// Reads a MERL binary file, checking its dimensions and length.
    pub fn read(path: &Path) -> Result<Merl> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let bad = |why: String| {
            Error::InvalidArgument(format!("MERL BRDF file {}: {why}", path.display()))
        };
        if bytes.len() < 12 {
            return Err(bad(format!(
                "{} bytes, too short for the header",
                bytes.len()
            )));
        }
        let dim = |k: usize| {
            i32::from_le_bytes([
                bytes[4 * k],
                bytes[4 * k + 1],
                bytes[4 * k + 2],
                bytes[4 * k + 3],
            ])
        };
        let dims = [dim(0), dim(1), dim(2)];
        if dims.iter().zip(DIMS).any(|(&a, b)| a as i64 != b as i64) {
            return Err(bad(format!(
                "dimensions {dims:?}, expected {DIMS:?} (θh, θd, φd)"
            )));
        }
        let want = 12 + 3 * LEN * 8;
        if bytes.len() != want {
            return Err(bad(format!("{} bytes, expected {want}", bytes.len())));
        }
        let data: Vec<f64> = bytes[12..]
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect();
        if let Some(k) = data.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("value {k} is not finite")));
        }
        let mut h = crate::hash::Fnv64::default();
        h.write(&bytes);
        Ok(Merl {
            data,
            name: format!("merl {} {:016x}", path.display(), h.finish()),
        })
    }

    /// Tabulates `f` (per channel, 1/sr) at the bin centres.
    pub fn tabulate(f: impl Fn(DVec3, DVec3) -> DVec3, name: &str) -> Merl {
        let mut data = vec![0.0; 3 * LEN];
        for ih in 0..90 {
            for id in 0..90 {
                for ip in 0..180 {
                    let (wi, wo) = bin_centre(ih, id, ip);
                    let v = if wi.z > 0.0 && wo.z > 0.0 {
                        f(wi, wo)
                    } else {
                        DVec3::ZERO
                    };
                    let k = ip + 180 * (id + 90 * ih);
                    for c in 0..3 {
                        data[c * LEN + k] = v[c] / SCALE[c];
                    }
                }
            }
        }
        Merl {
            data,
            name: name.to_string(),
        }
    }

    /// Writes the table in the MERL layout.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut bytes = Vec::with_capacity(12 + 8 * self.data.len());
        for d in DIMS {
            bytes.extend((d as i32).to_le_bytes());
        }
        for v in &self.data {
            bytes.extend(v.to_le_bytes());
        }
        std::fs::write(path, bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// f(ωi, ωo) per channel in 1/sr (nearest bin), 0 at or below the horizon.
    pub fn eval(&self, wi: DVec3, wo: DVec3) -> DVec3 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return DVec3::ZERO;
        }
        let k = index(wi, wo);
        DVec3::new(
            (self.data[k] * SCALE[0]).max(0.0),
            (self.data[LEN + k] * SCALE[1]).max(0.0),
            (self.data[2 * LEN + k] * SCALE[2]).max(0.0),
        )
    }
}
