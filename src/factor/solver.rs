//! Preconditioned conjugate gradients (Hestenes & Stiefel 1952; Saad 2003, "Iterative
//! Methods for Sparse Linear Systems", Alg. 9.1) for a symmetric positive semi-definite
//! operator given only as a matrix-free product, and a banded Cholesky factorization
//! (Golub & Van Loan 2013, "Matrix Computations", 4th ed., Alg. 4.3.5) to precondition
//! it with. A singular but consistent system (b in the range of A) converges from any
//! x₀ to a solution, which is what the gauge freedom of the factorization needs.

/// Why the iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Iterations run.
    pub iterations: usize,
    /// ‖b − A x‖ / ‖b‖ at exit (the recurrence's residual).
    pub relative_residual: f64,
}

/// Solves A x = b for x (start value: `x` as given), with `apply(v, out)` writing A v
/// into `out`, `diag` the diagonal of A (entries ≤ 0 are treated as 1; the Jacobi
/// preconditioner), stopping when ‖r‖ ≤ `tol` ‖b‖ or after `max_iter` iterations.
pub fn pcg(
    apply: impl FnMut(&[f64], &mut [f64]),
    diag: &[f64],
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Outcome {
    let inv: Vec<f64> = diag
        .iter()
        .map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 })
        .collect();
    let jacobi = |r: &[f64], z: &mut [f64]| {
        z.iter_mut()
            .zip(r.iter().zip(&inv))
            .for_each(|(z, (r, m))| *z = r * m);
    };
    pcg_with(apply, jacobi, b, x, tol, max_iter)
}

/// [`pcg`] with any symmetric positive definite preconditioner: `precondition(r, z)`
/// writes z = M⁻¹ r. The stopping test is on the unpreconditioned residual ‖b − A x‖
/// (by the recurrence), relative to ‖b‖, whatever M is.
pub fn pcg_with(
    apply: impl FnMut(&[f64], &mut [f64]),
    precondition: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Outcome {
    pcg_monitored(apply, precondition, b, x, tol, max_iter, |_, _, _| {})
}

/// [`pcg_with`], calling `monitor(iteration, x, relative residual)` after every
/// iteration (how the stopping rule was chosen: docs/factorization.md).
pub fn pcg_monitored(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iter: usize,
    mut monitor: impl FnMut(usize, &[f64], f64),
) -> Outcome {
    let n = b.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Outcome {
            iterations: 0,
            relative_residual: 0.0,
        };
    }
    let mut ap = vec![0.0; n];
    apply(x, &mut ap);
    let mut r: Vec<f64> = b.iter().zip(&ap).map(|(b, a)| b - a).collect();
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut it = 0;
    let mut res = dot(&r, &r).sqrt() / b_norm;
    while it < max_iter && res > tol {
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            break; // p in the null space: nothing left to reduce
        }
        let a = rz / pap;
        for k in 0..n {
            x[k] += a * p[k];
            r[k] -= a * ap[k];
        }
        precondition(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for k in 0..n {
            p[k] = z[k] + beta * p[k];
        }
        it += 1;
        res = dot(&r, &r).sqrt() / b_norm;
        monitor(it, x, res);
    }
    Outcome {
        iterations: it,
        relative_residual: res,
    }
}

/// A symmetric matrix with half-bandwidth `bw` (A_ij = 0 for |i − j| > bw), stored as
/// its lower band, row i holding columns i − bw ..= i; [`Band::cholesky`] factors it as
/// A = L Lᵀ and keeps L rounded to f32 for [`Band::solve`] (an exact solve with a
/// slightly different SPD matrix, which is all a preconditioner needs, at half the
/// memory traffic: the solve streams the whole band twice).
#[derive(Clone, Debug)]
pub struct Band {
    n: usize,
    bw: usize,
    a: Vec<f64>,
    l: Vec<f32>,
}

impl Band {
    /// The zero n × n matrix of half-bandwidth `bw`.
    pub fn new(n: usize, bw: usize) -> Band {
        Band {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
            l: Vec::new(),
        }
    }

    fn at(&self, i: usize, j: usize) -> usize {
        i * (self.bw + 1) + j + self.bw - i
    }

    /// Whether (i, j) lies inside the band.
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i.abs_diff(j) <= self.bw
    }

    /// A += w t tᵀ for the sparse vector t = Σ (index, value) (repeated indices sum) when
    /// every pair of its indices lies inside the band; otherwise only its diagonal,
    /// A_kk += w t_k², which keeps A positive semi-definite (what a preconditioner needs)
    /// at the price of the dropped couplings. Returns whether the whole product fitted.
    pub fn add_outer(&mut self, t: &[(usize, f64)], w: f64) -> bool {
        // Every pair of indices is inside the band iff the extreme two are.
        let (lo, hi) = t
            .iter()
            .fold((usize::MAX, 0), |(lo, hi), &(k, _)| (lo.min(k), hi.max(k)));
        let fits = t.is_empty() || self.in_band(lo, hi);
        if fits {
            for (x, &(ka, va)) in t.iter().enumerate() {
                self.add(ka, ka, w * va * va);
                for &(kb, vb) in &t[..x] {
                    // (a, b) and (b, a) share one stored entry, or both land on A_kk.
                    let v = w * va * vb;
                    if ka == kb {
                        self.add(ka, ka, 2.0 * v);
                    } else {
                        self.add(ka, kb, v);
                    }
                }
            }
        } else {
            for &(k, v) in t {
                self.add(k, k, w * v * v);
            }
        }
        fits
    }

    /// A_ij += v and, for i ≠ j, A_ji += v (one stored entry). Entries outside the band
    /// are dropped: callers keep their couplings inside it (see [`Band::add_outer`]).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = (i.max(j), i.min(j));
        if i - j <= self.bw {
            let k = self.at(i, j);
            self.a[k] += v;
        }
    }

    /// A += B, B of the same order and half-bandwidth (before either is factored).
    pub fn add_matrix(&mut self, b: &Band) {
        debug_assert!(self.n == b.n && self.bw == b.bw);
        self.a.iter_mut().zip(&b.a).for_each(|(x, y)| *x += y);
    }

    /// The matrix's order n.
    pub fn size(&self) -> usize {
        self.n
    }

    /// A_ii.
    pub fn diagonal(&self, i: usize) -> f64 {
        self.a[self.at(i, i)]
    }

    /// Factors A = L Lᵀ in place (Golub & Van Loan Alg. 4.3.5, row by row; n·bw²/2
    /// multiply-adds). A pivot that is not positive (a singular or indefinite A, for
    /// which a preconditioner must still be SPD) is replaced by 10⁻¹² × the largest
    /// diagonal entry; the count of such pivots is returned.
    pub fn cholesky(&mut self) -> usize {
        let scale = (0..self.n).map(|i| self.diagonal(i)).fold(0.0, f64::max);
        let tiny = 1e-12 * if scale > 0.0 { scale } else { 1.0 };
        let fixed = band_cholesky(self.n, self.bw, &mut self.a, tiny);
        self.l = self.a.iter().map(|&v| v as f32).collect();
        self.a = Vec::new();
        fixed
    }

    /// x = (L Lᵀ)⁻¹ b with the f32 L of [`Band::cholesky`] (x = 0 before it).
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        if self.l.is_empty() {
            x.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        band_solve(self.n, self.bw, &self.l, b, x);
    }
}

// The two kernels below are compiled for AVX2 as well and picked at run time (the
// default x86-64 target has only SSE2: two f64 lanes instead of four); the arithmetic,
// and so every result, is the same in each version (no FMA contraction).

/// [`Band::cholesky`] on the band storage `a` (row i holds columns i − bw ..= i).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn band_cholesky(n: usize, bw: usize, a: &mut [f64], tiny: f64) -> usize {
    let at = |i: usize, j: usize| i * (bw + 1) + j + bw - i;
    let mut fixed = 0;
    for i in 0..n {
        let i0 = i.saturating_sub(bw);
        for j in i0..=i {
            // Row i's columns i0..j and row j's columns i0..j (j − bw ≤ i0).
            let ri = at(i, i0);
            let rj = at(j, i0);
            let len = j - i0;
            let s = a[at(i, j)] - dot4(&a[ri..ri + len], &a[rj..rj + len]);
            let k = at(i, j);
            if j == i {
                let s = if s > tiny && s.is_finite() {
                    s
                } else {
                    fixed += 1;
                    tiny
                };
                a[k] = s.sqrt();
            } else {
                a[k] = s / a[at(j, j)];
            }
        }
    }
    fixed
}

/// [`Band::solve`] with the factor `l` in band storage.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn band_solve(n: usize, bw: usize, l: &[f32], b: &[f64], x: &mut [f64]) {
    let at = |i: usize, j: usize| i * (bw + 1) + j + bw - i;
    // L y = b (forward; y in x).
    for i in 0..n {
        let i0 = i.saturating_sub(bw);
        let r = at(i, i0);
        let s = b[i] - dot4(&l[r..r + (i - i0)], &x[i0..i]);
        x[i] = s / l[at(i, i)] as f64;
    }
    // Lᵀ x = y (backward, column i of Lᵀ is row i of L).
    for i in (0..n).rev() {
        x[i] /= l[at(i, i)] as f64;
        let xi = x[i];
        let i0 = i.saturating_sub(bw);
        let r = at(i, i0);
        for (xk, &lv) in x[i0..i].iter_mut().zip(&l[r..r + (i - i0)]) {
            *xk -= lv as f64 * xi;
        }
    }
}

/// Σ a_k b_k with eight partial sums, so that it vectorizes and the additions' latency
/// overlaps (the Cholesky's and the solve's inner loop, most of the factorization's
/// setup time).
#[inline(always)]
fn dot4<A: Copy + Into<f64>>(a: &[A], b: &[f64]) -> f64 {
    let mut s = [0.0; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(&x, y)| x.into() * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            s[k] += x[k].into() * y[k];
        }
    }
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = tridiag(−1, 2 + s_k, −1) (SPD): PCG's x must satisfy A x = b to 1e-10,
    /// checked by an independent Thomas-algorithm solve.
    #[test]
    fn pcg_solves_a_tridiagonal_system() {
        let n = 200;
        let s: Vec<f64> = (0..n).map(|k| 0.01 * (k % 7) as f64).collect();
        let b: Vec<f64> = (0..n).map(|k| ((k * 37) % 11) as f64 - 5.0).collect();
        let apply = |v: &[f64], out: &mut [f64]| {
            for k in 0..n {
                let l = if k > 0 { v[k - 1] } else { 0.0 };
                let r = if k + 1 < n { v[k + 1] } else { 0.0 };
                out[k] = (2.0 + s[k]) * v[k] - l - r;
            }
        };
        let diag: Vec<f64> = s.iter().map(|s| 2.0 + s).collect();
        let mut x = vec![0.0; n];
        let o = pcg(apply, &diag, &b, &mut x, 1e-13, 10_000);
        assert!(o.relative_residual <= 1e-13, "{o:?}");
        // Thomas algorithm.
        let (mut c, mut d) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let (a, bb) = (if k > 0 { -1.0 } else { 0.0 }, 2.0 + s[k]);
            let m = bb - a * if k > 0 { c[k - 1] } else { 0.0 };
            c[k] = -1.0 / m;
            d[k] = (b[k] - a * if k > 0 { d[k - 1] } else { 0.0 }) / m;
        }
        let mut y = vec![0.0; n];
        for k in (0..n).rev() {
            y[k] = d[k] - c[k] * if k + 1 < n { y[k + 1] } else { 0.0 };
        }
        let err = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(err <= 1e-10 * scale, "max error {err} (scale {scale})");
    }

    /// A singular consistent system (the 1-D Neumann Laplacian, null space = constants):
    /// PCG still reaches a solution.
    #[test]
    fn pcg_handles_a_consistent_singular_system() {
        let n = 50;
        let apply = |v: &[f64], out: &mut [f64]| {
            for k in 0..n {
                let mut a = 0.0;
                if k > 0 {
                    a += v[k] - v[k - 1];
                }
                if k + 1 < n {
                    a += v[k] - v[k + 1];
                }
                out[k] = a;
            }
        };
        // b sums to zero, so it lies in the range.
        let b: Vec<f64> = (0..n).map(|k| (k as f64 - 24.5) * 0.1).collect();
        let diag: Vec<f64> = (0..n)
            .map(|k| if k == 0 || k == n - 1 { 1.0 } else { 2.0 })
            .collect();
        let mut x = vec![0.0; n];
        let o = pcg(apply, &diag, &b, &mut x, 1e-12, 10_000);
        let mut ax = vec![0.0; n];
        apply(&x, &mut ax);
        let err = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{o:?}, max |Ax − b| = {err}");
    }
    /// A banded SPD matrix (half-bandwidth 5, n = 60, diagonally dominant): the band
    /// Cholesky's solve must satisfy A x = b to f32 round-off, A applied from an
    /// independent dense copy; and, as PCG's preconditioner on A + a rank-one coupling
    /// outside the band, it reaches 10⁻¹² (f64) in far fewer iterations than Jacobi.
    #[test]
    #[allow(clippy::needless_range_loop)] // fills dense[i][j] and dense[j][i] together
    fn band_cholesky_solves_and_preconditions() {
        let (n, bw) = (60, 5);
        let mut dense = vec![vec![0.0; n]; n];
        let mut band = Band::new(n, bw);
        for i in 0..n {
            for j in i.saturating_sub(bw)..=i {
                let v = if i == j {
                    // Dominance ≥ 2 bw + 1 keeps it SPD; the range makes it ill-scaled.
                    (2 * bw + 1) as f64 * (1.0 + 100.0 * (i % 3) as f64)
                } else {
                    -(((i * 7 + j * 3) % 5) as f64) * 0.2 - 0.1
                };
                dense[i][j] = v;
                dense[j][i] = v;
                band.add(i, j, v);
            }
        }
        assert_eq!(band.cholesky(), 0);
        let b: Vec<f64> = (0..n).map(|k| ((k * 13) % 9) as f64 - 4.0).collect();
        let mut x = vec![0.0; n];
        band.solve(&b, &mut x);
        let mul = |m: &[Vec<f64>], v: &[f64]| -> Vec<f64> {
            m.iter()
                .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
                .collect()
        };
        let ax = mul(&dense, &x);
        let err = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // L is kept in f32: the solve is exact to f32 round-off (relative 10⁻⁶ of
        // the largest |A_ij x_j|, ≈ 2211 · 0.4 here).
        assert!(err < 1e-4, "max |Ax − b| = {err}");

        // A + u uᵀ, u spread over the whole vector (outside any band).
        let u: Vec<f64> = (0..n).map(|k| 3.0 * ((k as f64) * 0.37).sin()).collect();
        let full = |v: &[f64], out: &mut [f64]| {
            let uv: f64 = u.iter().zip(v).map(|(a, b)| a * b).sum();
            for (k, o) in out.iter_mut().enumerate() {
                *o = dense[k].iter().zip(v).map(|(a, b)| a * b).sum::<f64>() + u[k] * uv;
            }
        };
        let diag: Vec<f64> = (0..n).map(|k| dense[k][k] + u[k] * u[k]).collect();
        let mut xj = vec![0.0; n];
        let jac = pcg(full, &diag, &b, &mut xj, 1e-12, 10_000);
        let mut xb = vec![0.0; n];
        let blk = pcg_with(full, |r, z| band.solve(r, z), &b, &mut xb, 1e-12, 10_000);
        let mut res = vec![0.0; n];
        full(&xb, &mut res);
        let err = res
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let b_max = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            err < 1e-10 * b_max,
            "band-preconditioned: max |Ax − b| = {err}"
        );
        // A + u uᵀ = M + rank one: preconditioned CG needs 2 iterations in exact
        // arithmetic; M is A to f32 round-off, so allow a few more.
        assert!(
            blk.iterations <= 8 && blk.iterations < jac.iterations,
            "band {blk:?}, Jacobi {jac:?}"
        );
    }
}
