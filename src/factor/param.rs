//! The hemi-octahedral parameterization of the upper hemisphere, and bilinear lookups in
//! a vertex-centred grid over it.
//!
//! **Map** (Engelhardt & Dachsbacher 2008, "Octahedron environment maps", folded to the
//! hemisphere as in Cigolle et al. 2014, "A survey of efficient representations for
//! independent unit vectors", §3.5): ω = (x, y, z), z ≥ 0, goes to the diamond
//! o = (x, y)/(|x| + |y| + z), |o.x| + |o.y| ≤ 1, rotated by 45° onto the square
//! c = (o.x + o.y, o.x − o.y) ∈ [−1, 1]². The square's boundary is the horizon.
//!
//! **Why this map** rather than the paper's parabolic map: it uses every texel (the
//! parabolic disc leaves 21 % of the square empty), it is continuous with the horizon on
//! the square's edge (so clamping at the edge is exact), it costs no trigonometry or
//! division by 1 + z, and its solid angle per unit area varies by a factor ≈ 3 over the
//! hemisphere against 4 for the parabolic map.
//!
//! **Grid.** A map of size N has N × N values at the *vertices*
//! c = (−1 + 2i/(N−1), −1 + 2j/(N−1)), i, j ∈ 0..N, index j·N + i, so bilinear
//! interpolation covers the whole square without clamping and reproduces functions that
//! are bilinear in c exactly.

use glam::{DVec2, DVec3};

/// ω (z ≥ 0, unit or not) → c ∈ [−1, 1]². Directions below the horizon are folded up
/// (z is taken as |z|); callers apply the horizon rule first.
pub fn to_square(w: DVec3) -> DVec2 {
    let s = w.x.abs() + w.y.abs() + w.z.abs();
    if s <= 0.0 {
        return DVec2::ZERO;
    }
    let (ox, oy) = (w.x / s, w.y / s);
    DVec2::new(ox + oy, ox - oy).clamp(DVec2::splat(-1.0), DVec2::splat(1.0))
}

/// c ∈ [−1, 1]² → the unit direction ω with z ≥ 0 (inverse of [`to_square`]).
pub fn from_square(c: DVec2) -> DVec3 {
    let (ox, oy) = (0.5 * (c.x + c.y), 0.5 * (c.x - c.y));
    let z = (1.0 - ox.abs() - oy.abs()).max(0.0);
    DVec3::new(ox, oy, z).normalize()
}

/// The four vertices around c and their bilinear weights: (index of the lower-left
/// vertex, fractions (fx, fy)). The other three are +1, +N and +N+1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// j·N + i of the lower-left vertex, i, j ≤ N − 2.
    pub base: u32,
    /// Fraction along i in [0, 1].
    pub fx: f64,
    /// Fraction along j in [0, 1].
    pub fy: f64,
}

/// The cell of c in a grid of size `n` ≥ 2.
pub fn cell(c: DVec2, n: usize) -> Cell {
    let m = (n - 1) as f64;
    let g = (c + DVec2::ONE) * (0.5 * m);
    let i = (g.x.floor().max(0.0) as usize).min(n - 2);
    let j = (g.y.floor().max(0.0) as usize).min(n - 2);
    Cell {
        base: (j * n + i) as u32,
        fx: (g.x - i as f64).clamp(0.0, 1.0),
        fy: (g.y - j as f64).clamp(0.0, 1.0),
    }
}

impl Cell {
    /// The four (index, weight) pairs.
    pub fn taps(&self, n: usize) -> [(usize, f64); 4] {
        let b = self.base as usize;
        let (fx, fy) = (self.fx, self.fy);
        [
            (b, (1.0 - fx) * (1.0 - fy)),
            (b + 1, fx * (1.0 - fy)),
            (b + n, (1.0 - fx) * fy),
            (b + n + 1, fx * fy),
        ]
    }

    /// Σ weight · `values[index]`.
    pub fn lerp(&self, n: usize, values: &[f64]) -> f64 {
        self.taps(n).iter().map(|&(k, w)| w * values[k]).sum()
    }
}

/// Bilinear interpolation of `values` (a size-`n` grid) at direction ω.
pub fn lookup(values: &[f64], n: usize, w: DVec3) -> f64 {
    cell(to_square(w), n).lerp(n, values)
}

/// The centre, in square coordinates, of cell (i, j) of the square cut into
/// `cells` × `cells` equal cells (the cells of a size-`cells + 1` grid).
pub fn cell_centre(i: usize, j: usize, cells: usize) -> DVec2 {
    let m = cells as f64;
    DVec2::new(-1.0 + (2 * i + 1) as f64 / m, -1.0 + (2 * j + 1) as f64 / m)
}

/// The index j·m + i of the cell holding c when the square is cut into `m` × `m`
/// equal cells (the cells of a size-`m + 1` grid; c on an edge goes to the cell below).
pub fn cell_index(c: DVec2, m: usize) -> usize {
    let g = (c + DVec2::ONE) * (0.5 * m as f64);
    let i = (g.x.floor().max(0.0) as usize).min(m - 1);
    let j = (g.y.floor().max(0.0) as usize).min(m - 1);
    j * m + i
}

/// dω/dc of the map at unit ω: ½ s³, s = |x| + |y| + z (the tabulated densities over
/// the square, [`crate::brdf::factorized`]).
pub fn solid_angle_per_area(w: DVec3) -> f64 {
    let s = w.x.abs() + w.y.abs() + w.z;
    0.5 * s * s * s
}

/// The direction of vertex (i, j) of a size-`n` grid.
pub fn vertex(i: usize, j: usize, n: usize) -> DVec3 {
    let m = (n - 1) as f64;
    from_square(DVec2::new(
        -1.0 + 2.0 * i as f64 / m,
        -1.0 + 2.0 * j as f64 / m,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_horizon_on_the_edge() {
        for k in 0..2000 {
            let t = k as f64 * 0.618_033_988_75;
            let (ct, phi) = ((t.fract()).max(1e-9), k as f64 * 2.399_963);
            let st = (1.0 - ct * ct).sqrt();
            let w = DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            let back = from_square(to_square(w));
            assert!((back - w).length() < 1e-12, "{w} -> {back}");
        }
        // A horizontal direction lands on the square's boundary.
        let c = to_square(DVec3::new(0.6, -0.8, 0.0));
        assert!((c.x.abs().max(c.y.abs()) - 1.0).abs() < 1e-15, "{c}");
        assert_eq!(to_square(DVec3::Z), DVec2::ZERO);
    }

    #[test]
    fn bilinear_reproduces_bilinear_functions_up_to_the_edges() {
        let n = 7;
        let g = |c: DVec2| 0.3 + 1.5 * c.x - 0.7 * c.y + 0.25 * c.x * c.y;
        let m = (n - 1) as f64;
        let values: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                g(DVec2::new(
                    -1.0 + 2.0 * i as f64 / m,
                    -1.0 + 2.0 * j as f64 / m,
                ))
            })
            .collect();
        for c in [
            DVec2::new(-1.0, -1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.123, -0.987),
            DVec2::new(1.0, -0.4),
        ] {
            let got = cell(c, n).lerp(n, &values);
            assert!((got - g(c)).abs() < 1e-14, "{c}: {got} vs {}", g(c));
        }
    }
}
