//! Thomas algorithm for the Crank–Nicolson matrix `I - (lambda/2) Lap`.
//!
//! The matrix is symmetric tridiagonal with constant off-diagonals `-h` (`h = lambda/2`) and
//! diagonal `1 + h k_i + a`, where `k_i` is the number of Fick faces of cell `i` (2 inside, 1
//! at a [`Edge::Transfer`](ar_core::Edge::Transfer) end) and `a = k2 dt / 2` the implicit half
//! of the degradation term (0 without reactions). It is strictly diagonally dominant, so
//! elimination without pivoting is stable. Forward elimination gives pivots `p_0 = d_0`,
//! `p_i = d_i - h^2 / p_{i-1}`; with `m_i = 1 / p_i` the two sweeps are
//!
//! ```text
//! y_0 = r_0 m_0,   y_i = r_i m_i + (h m_i) y_{i-1}
//! x_{n-1} = y_{n-1},   x_i = y_i + (h m_i) x_{i+1}
//! ```
//!
//! so a factor stores `(m_i, h m_i)` and a solve has no division.

/// One pivot of the factorisation: `m_i = 1 / p_i` and `h m_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pivot {
    /// Inverse pivot `m_i`.
    pub(crate) inv: f64,
    /// `h m_i`: the coupling to the previous (forward) or next (backward) unknown.
    pub(crate) h_inv: f64,
}

/// The factorised Crank–Nicolson matrix of one combination of end-face kinds.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Factor {
    pivots: Vec<Pivot>,
}

impl Factor {
    /// Factorise `(1 + a) I - h Lap` on `n >= 1` cells; `left_fick` / `right_fick` say
    /// whether the end faces carry a Fick flux (a Density edge) or none (a Transfer edge,
    /// Neumann row).
    pub(crate) fn crank_nicolson(
        n: usize,
        h: f64,
        a: f64,
        left_fick: bool,
        right_fick: bool,
    ) -> Self {
        debug_assert!(n >= 1);
        let mut pivots = Vec::with_capacity(n);
        let mut prev_inv = 0.0;
        for i in 0..n {
            let faces = u8::from(i > 0 || left_fick) + u8::from(i + 1 < n || right_fick);
            let mut d = 1.0 + h * f64::from(faces);
            if a != 0.0 {
                d += a;
            }
            let p = d - h * h * prev_inv;
            let inv = 1.0 / p;
            pivots.push(Pivot {
                inv,
                h_inv: h * inv,
            });
            prev_inv = inv;
        }
        Self { pivots }
    }

    /// The pivots, one per cell.
    pub(crate) fn pivots(&self) -> &[Pivot] {
        &self.pivots
    }

    /// Solve `A x = r` in place (the two sweeps unfused; the step fuses the forward one with
    /// building the right-hand side; the implicit reflux's amendment uses this).
    pub(crate) fn solve(&self, r: &mut [f64]) {
        let p = &self.pivots;
        let mut y = 0.0;
        for (ri, pi) in r.iter_mut().zip(p) {
            y = *ri * pi.inv + pi.h_inv * y;
            *ri = y;
        }
        let n = r.len();
        for i in (0..n - 1).rev() {
            r[i] += p[i].h_inv * r[i + 1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A x` for the matrix the factor was built from.
    fn apply(n: usize, h: f64, a: f64, lf: bool, rf: bool, x: &[f64]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let faces = u8::from(i > 0 || lf) + u8::from(i + 1 < n || rf);
                let mut y = (1.0 + h * f64::from(faces) + a) * x[i];
                if i > 0 {
                    y -= h * x[i - 1];
                }
                if i + 1 < n {
                    y -= h * x[i + 1];
                }
                y
            })
            .collect()
    }

    #[test]
    fn solves_to_round_off_for_every_edge_kind() {
        for n in [1, 2, 3, 17] {
            for (lf, rf) in [(true, true), (true, false), (false, true), (false, false)] {
                for (h, a) in [(0.01, 0.0), (0.5, 0.0), (40.0, 0.0), (0.5, 0.3)] {
                    let f = Factor::crank_nicolson(n, h, a, lf, rf);
                    let x: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
                    let mut r = apply(n, h, a, lf, rf, &x);
                    f.solve(&mut r);
                    let scale = 1.0 + 2.0 * h;
                    for (a, b) in r.iter().zip(&x) {
                        assert!(
                            (a - b).abs() <= 16.0 * n as f64 * f64::EPSILON * scale,
                            "n={n} h={h} {a} vs {b}"
                        );
                    }
                }
            }
        }
    }
}
