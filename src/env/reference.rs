//! The host side of the converged reference: the f64 sum of its batches and its own
//! error estimate.
//!
//! The GPU runs the reference as batches of MIS sample pairs, each an f32 sum of
//! `batch` samples per pixel (`shaders/pass/env_reference.comp`), then the direct
//! lights once; [`ReferenceSum`] adds them on the host in f64, so the total of
//! ≥ 65,536 samples loses nothing to f32 accumulation. It is plain arithmetic over
//! read-back pixels, so it lives here with the environment code that needs a
//! reference, not in the renderer that records the batches.

use crate::{Error, Result};

/// The running f64 sum of a reference's batches (see the [module docs](self)).
pub struct ReferenceSum {
    total: u32,
    batch: u32,
    batches: u32,
    /// Σ over batches of sum / total: the mean estimate so far.
    sum: Vec<[f64; 3]>,
    /// Σ over batches of the square of each batch's own estimate (sum / batch).
    squares: Vec<[f64; 3]>,
    /// Alpha of the last part added (0 on background).
    alpha: Vec<f32>,
}

/// A finished reference: linear RGBA pixels and, for more than one batch, the
/// standard error of each pixel's rgb.
pub struct ReferenceImage {
    /// The estimate, environment and direct light together.
    pub pixels: Vec<[f32; 4]>,
    /// Per pixel and rgb channel, the standard error of the environment estimate;
    /// `None` for a single batch.
    pub stderr: Option<Vec<[f32; 3]>>,
}

impl ReferenceSum {
    /// An empty sum of `pixels` pixels for `total` samples in batches of `batch`.
    pub fn new(pixels: usize, total: u32, batch: u32) -> Result<ReferenceSum> {
        if batch == 0 || total == 0 || !total.is_multiple_of(batch) {
            return Err(Error::InvalidArgument(format!(
                "reference: {total} samples must be a positive multiple of the batch size {batch}"
            )));
        }
        Ok(ReferenceSum {
            total,
            batch,
            batches: 0,
            sum: vec![[0.0; 3]; pixels],
            squares: vec![[0.0; 3]; pixels],
            alpha: vec![0.0; pixels],
        })
    }

    /// Adds one batch: per pixel, the f32 sum of its `batch` samples' estimates.
    pub fn add_batch(&mut self, pixels: &[[f32; 4]]) -> Result<()> {
        self.check_len(pixels)?;
        let (total, batch) = (f64::from(self.total), f64::from(self.batch));
        for (((acc, sq), a), p) in self
            .sum
            .iter_mut()
            .zip(self.squares.iter_mut())
            .zip(self.alpha.iter_mut())
            .zip(pixels)
        {
            for c in 0..3 {
                acc[c] += p[c] as f64 / total;
                sq[c] += (p[c] as f64 / batch).powi(2);
            }
            *a = p[3];
        }
        self.batches += 1;
        Ok(())
    }

    /// The finished reference: the batches' mean, plus `direct` (the direct lights'
    /// frame, noise-free, so outside the error estimate) if given. Fails unless every
    /// batch was added.
    pub fn finish(mut self, direct: Option<&[[f32; 4]]>) -> Result<ReferenceImage> {
        if self.batches != self.total / self.batch {
            return Err(Error::InvalidArgument(format!(
                "reference: {} of {} batches added",
                self.batches,
                self.total / self.batch
            )));
        }
        // Standard error of the mean of k independent replicates x_i (the batches):
        // sqrt((Σx² − k·mean²) / (k(k − 1))), before the direct light is added.
        let k = f64::from(self.batches);
        let stderr = (k > 1.0).then(|| {
            self.sum
                .iter()
                .zip(&self.squares)
                .map(|(m, sq)| {
                    [0, 1, 2].map(|c| {
                        ((sq[c] - k * m[c] * m[c]).max(0.0) / (k * (k - 1.0))).sqrt() as f32
                    })
                })
                .collect()
        });
        if let Some(direct) = direct {
            self.check_len(direct)?;
            for ((acc, a), p) in self.sum.iter_mut().zip(self.alpha.iter_mut()).zip(direct) {
                for c in 0..3 {
                    acc[c] += p[c] as f64;
                }
                *a = p[3];
            }
        }
        let pixels = self
            .sum
            .iter()
            .zip(&self.alpha)
            .map(|(s, &a)| [s[0] as f32, s[1] as f32, s[2] as f32, a])
            .collect();
        Ok(ReferenceImage { pixels, stderr })
    }

    fn check_len(&self, pixels: &[[f32; 4]]) -> Result<()> {
        if pixels.len() != self.sum.len() {
            return Err(Error::InvalidArgument(format!(
                "reference: a part of {} pixels added to a sum of {}",
                pixels.len(),
                self.sum.len()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error_of_known_batches() {
        // Two batches of 2 samples: per-batch estimates 1 and 3 (sums 2 and 6), so the
        // mean is 2 and the standard error sqrt(((1 + 9) − 2·4) / 2) = 1.
        let mut s = ReferenceSum::new(1, 4, 2).unwrap();
        s.add_batch(&[[2.0, 0.0, 4.0, 1.0]]).unwrap();
        s.add_batch(&[[6.0, 0.0, 4.0, 1.0]]).unwrap();
        let r = s.finish(Some(&[[0.5, 0.25, 0.0, 1.0]])).unwrap();
        assert_eq!(r.pixels, vec![[2.5, 0.25, 2.0, 1.0]]);
        assert_eq!(r.stderr, Some(vec![[1.0, 0.0, 0.0]]));
    }

    #[test]
    fn missing_batch_and_bad_sizes_are_errors() {
        assert!(ReferenceSum::new(1, 3000, 4096).is_err());
        let mut s = ReferenceSum::new(2, 4, 2).unwrap();
        assert!(s.add_batch(&[[0.0; 4]]).is_err());
        s.add_batch(&[[0.0; 4]; 2]).unwrap();
        assert!(s.finish(None).is_err());
    }
}
