//! The exact stationary moments of the symmetric (`p = q`) fluctuating exclusion PDE
//! (`ar_spde::exclusion`), recorded step by step with [`StepBuilder`].
//!
//! For `p = q` the drift vanishes and one step of the occupations `u` is
//!
//! ```text
//! F_f = (D dt / dx) (u_a - u_b) + sqrt(2 (D dt / dx) sigma_f) xi_f,
//! sigma_f = (u_a + u_b)/2 - u_a u_b,           u_i += (F_i - F_{i+1}) / S,
//! ```
//!
//! with `D = p`, `dx = S`, the reservoir occupations `r_L`, `r_R` one cell beyond the ends,
//! every face noisy. The map is linear, and the noise variance of face `f` has mean
//! `2 (D dt/dx) [(ubar_a + ubar_b)/2 - ubar_a ubar_b - C_ab]` (`C_ab = 0` at a reservoir
//! face): affine in the second moments. So `C = A C A^T + Sigma0(ubar) - sum_f w C_ab G_f`
//! with `G_f` the covariance one unit of face-`f` noise adds, solved exactly by the moment
//! closure of module `closed`. Exact away from the clamp of the mobility (`u` outside
//! `[0, 1]`, which at `S = 32` and `u = 1/2` is a 5-sigma excursion of a cell).
//!
//! At equilibrium (`r_L = r_R = u`) the variance per cell is `S u (1 - u)` times the
//! explicit step's own factor, the diagonal of `(I + (lambda/2) Lap)^{-1}`
//! (`lambda = D dt / dx^2`, about `1 + lambda`), up to a relative `O(lambda / S)` from the
//! nearest-neighbour covariance in `sigma_f`.

use super::closed::{self, Term};
use crate::affine::{Lin, LinearStep, StepBuilder};
use crate::lyapunov;
use crate::{Stationary, TheoryError};
use faer::MatRef;

/// An open block of the symmetric exclusion PDE between two reservoirs, every face noisy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricPde {
    /// Number of cells.
    pub cells: usize,
    /// Sites per cell `S` (`dx = S`).
    pub sites_per_cell: usize,
    /// The hop rate `p = q` (so `D = p`).
    pub rate: f64,
    /// The step `dt`.
    pub dt: f64,
    /// Left reservoir occupation `r_L`.
    pub left: f64,
    /// Right reservoir occupation `r_R`.
    pub right: f64,
}

impl SymmetricPde {
    /// `lambda = D dt / dx^2`.
    pub fn lambda(&self) -> f64 {
        let dx = self.sites_per_cell as f64;
        self.rate * self.dt / (dx * dx)
    }

    fn validate(&self) -> Result<(), TheoryError> {
        let bad = |name, value: f64, limit| Err(TheoryError::Parameter { name, value, limit });
        if self.cells == 0 {
            return bad("cells", 0.0, "must be at least 1");
        }
        if self.sites_per_cell == 0 {
            return bad("sites_per_cell", 0.0, "must be at least 1");
        }
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return bad("rate", self.rate, "must be positive and finite");
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be positive and finite");
        }
        if self.lambda() > 0.5 {
            return bad(
                "dt",
                self.dt,
                "breaks the explicit bound D dt / dx^2 <= 1/2",
            );
        }
        for (name, r) in [("left", self.left), ("right", self.right)] {
            if !(0.0..=1.0).contains(&r) {
                return bad(name, r, "must lie in [0, 1]");
            }
        }
        Ok(())
    }

    /// One step recorded on the `cells` slots, face `f`'s noise variance given by
    /// `var(f, mean_a, mean_b)` from the means at the step start (`None` sides are the
    /// reservoirs).
    fn record(&self, b: &mut StepBuilder, var: &dyn Fn(usize, f64, f64) -> f64) {
        let n = self.cells;
        let inv_s = 1.0 / self.sites_per_cell as f64;
        let fick = self.rate * self.dt * inv_s;
        let side = |f: usize, left: bool| -> (Lin, f64) {
            // The occupation on one side of face f as an expression, and its mean.
            let cell = if left {
                f.checked_sub(1)
            } else {
                (f < n).then_some(f)
            };
            match cell {
                Some(i) => (Lin::slot(i), b.mean(i)),
                None => {
                    let r = if left { self.left } else { self.right };
                    (Lin::constant(r), r)
                }
            }
        };
        let mut faces = Vec::with_capacity(n + 1);
        let mut vars = Vec::with_capacity(n + 1);
        for f in 0..=n {
            let ((la, ma), (lb, mb)) = (side(f, true), side(f, false));
            faces.push(Lin::default().plus(fick, &la).plus(-fick, &lb));
            vars.push(var(f, ma, mb));
        }
        let rows: Vec<(usize, Lin)> = (0..n)
            .map(|i| {
                let r = Lin::slot(i)
                    .plus(inv_s, &faces[i])
                    .plus(-inv_s, &faces[i + 1]);
                (i, r)
            })
            .collect();
        b.update(&rows);
        for (f, &v) in vars.iter().enumerate() {
            if v == 0.0 {
                continue;
            }
            let mut g = Vec::with_capacity(2);
            if f >= 1 {
                g.push((f - 1, -inv_s));
            }
            if f < n {
                g.push((f, inv_s));
            }
            b.add_noise1(&g, v);
        }
    }
}

/// The exact stationary moments of the occupations `u_i` of a symmetric exclusion-PDE
/// block (module page): mean `ubar`, covariance of `u` (multiply by `S^2` for the counts
/// `n_i = S u_i`), the one-step map, and the residual of the closed solve.
///
/// # Errors
/// [`TheoryError::Parameter`] for an invalid block (including `lambda > 1/2`); the
/// Lyapunov solver's errors.
pub fn symmetric_pde(sys: &SymmetricPde) -> Result<Stationary, TheoryError> {
    sys.validate()?;
    let n = sys.cells;
    let w = 2.0 * sys.rate * sys.dt / sys.sites_per_cell as f64;
    let mobility = |_: usize, a: f64, b: f64| w * (0.5 * (a + b) - a * b);
    let step = LinearStep::build(n, 0, |b| {
        sys.record(b, &mobility);
        Ok(())
    })?;
    let mut terms = Vec::with_capacity(n.saturating_sub(1));
    for f in 1..n {
        let unit = |g: usize, _: f64, _: f64| f64::from(u8::from(g == f));
        let one = LinearStep::build(n, 0, |b| {
            sys.record(b, &unit);
            Ok(())
        })?;
        terms.push(Term {
            weight: w,
            at: (f - 1, f),
            g: one.sigma,
        });
    }
    let a = step.a.clone();
    let lyap = |s: MatRef<'_, f64>| lyapunov::discrete(a.as_ref(), s);
    let sol = closed::solve(&lyap, &step.sigma, &terms)?;
    Ok(Stationary::new(
        step.mean.clone(),
        &sol.c,
        sol.residual,
        sol.solver,
        Some(step),
    ))
}
