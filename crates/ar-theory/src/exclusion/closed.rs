//! Lyapunov equations whose noise is affine in the second moments.
//!
//! Exclusion noise has mobility `u (1 - u)`, whose mean `E[u_a (1 - u_b)]` involves the
//! covariance: the stationary covariance solves `C = L(S0 - sum_k w_k C[i_k, j_k] G_k)`,
//! `L` a (discrete or continuous) Lyapunov solve, linear in its right-hand side. With
//! `y_k = C[i_k, j_k]` this is `C = L(S0) - sum_k w_k y_k L(G_k)`; reading entry
//! `(i_h, j_h)` gives the small linear system `(I + M) y = y0`,
//! `M_hk = w_k L(G_k)[i_h, j_h]`, `y0_h = L(S0)[i_h, j_h]`, solved exactly; then one more
//! solve `C = L(S0 - sum_k w_k y_k G_k)`, whose residual is reported, together with the
//! consistency `max_k |C[i_k, j_k] - y_k|`.

use crate::lyapunov::Lyapunov;
use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// One moment-dependent noise term: `- weight * C[at] * g` is added to the noise.
pub(crate) struct Term {
    pub(crate) weight: f64,
    pub(crate) at: (usize, usize),
    pub(crate) g: Mat<f64>,
}

/// The solution and how well it satisfies the closed equation.
pub(crate) struct Closed {
    pub(crate) c: Mat<f64>,
    /// The larger of the final Lyapunov residual and the relative consistency error.
    pub(crate) residual: f64,
    pub(crate) solver: crate::Solver,
}

/// Solve `C = lyap(S0 - sum_k w_k C[at_k] G_k)` (see the module page).
pub(crate) fn solve(
    lyap: &dyn Fn(MatRef<'_, f64>) -> Result<Lyapunov, TheoryError>,
    s0: &Mat<f64>,
    terms: &[Term],
) -> Result<Closed, TheoryError> {
    let k = terms.len();
    let base = lyap(s0.as_ref())?;
    let y0: Vec<f64> = terms.iter().map(|t| base.c[t.at]).collect();
    let mut m = Mat::<f64>::identity(k, k);
    for (col, t) in terms.iter().enumerate() {
        let resp = lyap(t.g.as_ref())?;
        for (row, h) in terms.iter().enumerate() {
            m[(row, col)] += t.weight * resp.c[h.at];
        }
    }
    let rhs = Mat::from_fn(k, 1, |i, _| y0[i]);
    let y = m.partial_piv_lu().solve(&rhs);
    if (0..k).any(|i| !y[(i, 0)].is_finite()) {
        return Err(TheoryError::Singular {
            what: "the moment closure (I + M)",
        });
    }
    let mut s = s0.clone();
    for (i, t) in terms.iter().enumerate() {
        let f = t.weight * y[(i, 0)];
        for c in 0..s.ncols() {
            for r in 0..s.nrows() {
                s[(r, c)] -= f * t.g[(r, c)];
            }
        }
    }
    let sol = lyap(s.as_ref())?;
    let scale = (0..sol.c.nrows())
        .map(|i| sol.c[(i, i)].abs())
        .fold(f64::MIN_POSITIVE, f64::max);
    let consistency = terms
        .iter()
        .enumerate()
        .map(|(i, t)| (sol.c[t.at] - y[(i, 0)]).abs() / scale)
        .fold(0.0, f64::max);
    Ok(Closed {
        residual: sol.residual.max(consistency),
        solver: crate::Solver::Lyapunov(sol.solver),
        c: sol.c,
    })
}
