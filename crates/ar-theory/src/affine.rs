//! The affine-noise step model `X' = A X + b + eta`, `E[eta | X] = 0`,
//! `Cov(eta | X) = Sigma(X)` affine in the state, and the builder that assembles it from
//! the elementary random variables of one step.
//!
//! A step is recorded as a sequence of operations on a vector of *slots* (the `n` state
//! variables plus auxiliary slots: a transfer register, a provisional value, ...):
//!
//! - [`StepBuilder::update`]: a simultaneous affine update `x_t <- sum_k c_k x_k + c_0` of
//!   some slots (a deterministic part of the step: a hop mean, a Fick flux);
//! - [`StepBuilder::add_noise`]: `x <- x + G xi` for elementary random variables `xi` with
//!   zero conditional mean given everything before (a multinomial hop, a Poisson injection,
//!   a Gaussian face noise) and covariance `Cov(xi)` given as a function of the running mean;
//! - [`StepBuilder::tridiagonal_solve`]: `x_block <- T^{-1} x_block` (Crank–Nicolson).
//!
//! The builder carries, for every slot, its coefficients on the start state (`A`), its mean
//! (`A Xbar + b`) and the covariance of its noise part (`sum G Cov(xi) G^T`, propagated
//! through later operations). Since every `xi` is a martingale increment, the noise parts of
//! different variables are uncorrelated with each other and with the start state, so
//! `Cov(X') = A Cov(X) A^T + E[Sigma(X)]`, and `E[Sigma(X)] = Sigma(Xbar)` because `Sigma`
//! is affine: the stationary `C = A C A^T + Sigma(Xbar)` is exact. This is how the
//! cross-correlations between a particle update and the continuum update it feeds are kept
//! exactly (docs/models.md).
//!
//! [`LinearStep::build`] runs a recording twice: once from a zero mean to read `A` and `b`,
//! once from the stationary mean `(I - A) Xbar = b` to evaluate every `Cov(xi)` at the mean
//! state *at the moment that variable is drawn*.

use crate::lyapunov::{self, Lyapunov};
use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// An affine expression `sum_k c_k x_{slot_k} + constant` of the current slots.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Lin {
    /// `(slot, coefficient)` pairs.
    pub terms: Vec<(usize, f64)>,
    /// The constant part.
    pub constant: f64,
}

impl Lin {
    /// `x_slot`.
    pub fn slot(slot: usize) -> Self {
        Self {
            terms: vec![(slot, 1.0)],
            constant: 0.0,
        }
    }

    /// The constant `c`.
    pub fn constant(c: f64) -> Self {
        Self {
            terms: Vec::new(),
            constant: c,
        }
    }

    /// `self + c x_slot`.
    pub fn with(mut self, slot: usize, c: f64) -> Self {
        self.terms.push((slot, c));
        self
    }

    /// `self + f * other`.
    pub fn plus(mut self, f: f64, other: &Lin) -> Self {
        self.terms
            .extend(other.terms.iter().map(|&(s, c)| (s, f * c)));
        self.constant += f * other.constant;
        self
    }
}

/// Records one step as operations on slots; see the module page.
#[derive(Debug, Clone)]
pub struct StepBuilder {
    n: usize,
    d: usize,
    /// `d x n`, row-major: coefficients on the start state.
    a: Vec<f64>,
    mean: Vec<f64>,
    /// `d x d`, row-major: covariance of the noise parts (only if `noise`).
    q: Vec<f64>,
    noise: bool,
}

impl StepBuilder {
    /// A builder over `start_mean.len()` state slots plus `aux` auxiliary slots (zero at the
    /// start of the step). With `noise = false` only `A` and the mean are tracked.
    pub fn new(start_mean: &[f64], aux: usize, noise: bool) -> Self {
        let n = start_mean.len();
        let d = n + aux;
        let mut a = vec![0.0; d * n];
        for i in 0..n {
            a[i * n + i] = 1.0;
        }
        let mut mean = start_mean.to_vec();
        mean.resize(d, 0.0);
        let q = if noise { vec![0.0; d * d] } else { Vec::new() };
        Self {
            n,
            d,
            a,
            mean,
            q,
            noise,
        }
    }

    /// The running mean of a slot.
    pub fn mean(&self, slot: usize) -> f64 {
        self.mean[slot]
    }

    /// The running mean of an expression.
    pub fn mean_of(&self, e: &Lin) -> f64 {
        e.terms.iter().map(|&(s, c)| c * self.mean[s]).sum::<f64>() + e.constant
    }

    /// Simultaneous affine update `x_t <- rows[t]` (all right-hand sides read the slots
    /// before the update), i.e. `x <- L x + c` with `L` the identity outside the listed rows.
    ///
    /// # Panics
    /// On a slot index out of range.
    #[track_caller]
    pub fn update(&mut self, rows: &[(usize, Lin)]) {
        let (n, d) = (self.n, self.d);
        let mut new_a = vec![0.0; rows.len() * n];
        let mut new_m = vec![0.0; rows.len()];
        for (r, (_, e)) in rows.iter().enumerate() {
            let dst = &mut new_a[r * n..(r + 1) * n];
            for &(s, c) in &e.terms {
                if c != 0.0 {
                    for (x, y) in dst.iter_mut().zip(&self.a[s * n..(s + 1) * n]) {
                        *x += c * y;
                    }
                }
            }
            new_m[r] = self.mean_of(e);
        }
        for (r, &(t, _)) in rows.iter().enumerate() {
            self.a[t * n..(t + 1) * n].copy_from_slice(&new_a[r * n..(r + 1) * n]);
            self.mean[t] = new_m[r];
        }
        if !self.noise {
            return;
        }
        // Q <- L Q: rows.
        let mut tmp = vec![0.0; rows.len() * d];
        for (r, (_, e)) in rows.iter().enumerate() {
            let dst = &mut tmp[r * d..(r + 1) * d];
            for &(s, c) in &e.terms {
                if c != 0.0 {
                    for (x, y) in dst.iter_mut().zip(&self.q[s * d..(s + 1) * d]) {
                        *x += c * y;
                    }
                }
            }
        }
        for (r, &(t, _)) in rows.iter().enumerate() {
            self.q[t * d..(t + 1) * d].copy_from_slice(&tmp[r * d..(r + 1) * d]);
        }
        // Q <- Q L^T: columns.
        let mut col = vec![0.0; rows.len()];
        for i in 0..d {
            let row = &self.q[i * d..(i + 1) * d];
            for (r, (_, e)) in rows.iter().enumerate() {
                col[r] = e.terms.iter().map(|&(s, c)| c * row[s]).sum();
            }
            for (r, &(t, _)) in rows.iter().enumerate() {
                self.q[i * d + t] = col[r];
            }
        }
    }

    /// `x <- x + sum_u g_u xi_u` for elementary random variables `xi` with zero conditional
    /// mean and covariance `cov` (`k x k` row-major, `k = g.len()`): `Q += G Cov G^T`.
    ///
    /// # Panics
    /// If `cov.len() != g.len()^2` or a slot is out of range.
    #[track_caller]
    pub fn add_noise(&mut self, g: &[&[(usize, f64)]], cov: &[f64]) {
        let k = g.len();
        assert_eq!(cov.len(), k * k, "add_noise: covariance must be {k} x {k}");
        if !self.noise {
            return;
        }
        let d = self.d;
        for u in 0..k {
            for v in 0..k {
                let c = cov[u * k + v];
                if c == 0.0 {
                    continue;
                }
                for &(s1, g1) in g[u] {
                    for &(s2, g2) in g[v] {
                        self.q[s1 * d + s2] += g1 * c * g2;
                    }
                }
            }
        }
    }

    /// One variable of variance `var`: `x <- x + g xi`.
    pub fn add_noise1(&mut self, g: &[(usize, f64)], var: f64) {
        self.add_noise(&[g], &[var]);
    }

    /// `x_block <- T^{-1} x_block` for the tridiagonal `T` on slots `first..first+m`
    /// (`sub[i]`, `diag[i]`, `sup[i]` the coefficients of `x_{i-1}`, `x_i`, `x_{i+1}` in row
    /// `i`), by the Thomas algorithm without pivoting (meant for diagonally dominant `T`).
    ///
    /// # Panics
    /// If the three slices differ in length or the block is out of range.
    #[track_caller]
    pub fn tridiagonal_solve(&mut self, first: usize, sub: &[f64], diag: &[f64], sup: &[f64]) {
        let m = diag.len();
        assert!(
            sub.len() == m && sup.len() == m && first + m <= self.d,
            "tridiagonal_solve: bad block"
        );
        if m == 0 {
            return;
        }
        let mut cp = vec![0.0; m];
        let mut den = vec![0.0; m];
        den[0] = diag[0];
        cp[0] = sup[0] / den[0];
        for i in 1..m {
            den[i] = diag[i] - sub[i] * cp[i - 1];
            cp[i] = sup[i] / den[i];
        }
        // Row-wise recurrences on a, mean and the rows of q.
        let thomas_rows = |v: &mut [f64], width: usize| {
            for i in 0..m {
                let (lo, hi) = v.split_at_mut((first + i) * width);
                let row = &mut hi[..width];
                if i > 0 {
                    let prev = &lo[(first + i - 1) * width..];
                    for (x, p) in row.iter_mut().zip(prev) {
                        *x -= sub[i] * p;
                    }
                }
                for x in row.iter_mut() {
                    *x /= den[i];
                }
            }
            for i in (0..m - 1).rev() {
                let (lo, hi) = v.split_at_mut((first + i + 1) * width);
                let next = &hi[..width];
                let row = &mut lo[(first + i) * width..(first + i + 1) * width];
                for (x, p) in row.iter_mut().zip(next) {
                    *x -= cp[i] * p;
                }
            }
        };
        thomas_rows(&mut self.a, self.n);
        thomas_rows(&mut self.mean, 1);
        if !self.noise {
            return;
        }
        let d = self.d;
        thomas_rows(&mut self.q, d);
        for r in 0..d {
            let v = &mut self.q[r * d + first..r * d + first + m];
            for i in 0..m {
                if i > 0 {
                    v[i] -= sub[i] * v[i - 1];
                }
                v[i] /= den[i];
            }
            for i in (0..m - 1).rev() {
                v[i] -= cp[i] * v[i + 1];
            }
        }
    }

    /// The state part: `(A, mean, Sigma)` of the first `n` slots.
    fn finish(self) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
        let n = self.n;
        let a = Mat::from_fn(n, n, |i, j| self.a[i * n + j]);
        let sigma = if self.noise {
            Mat::from_fn(n, n, |i, j| self.q[i * self.d + j])
        } else {
            Mat::zeros(n, n)
        };
        (a, self.mean[..n].to_vec(), sigma)
    }
}

/// One step `X' = A X + b + eta` with `Cov(eta)` evaluated at the stationary mean:
/// `mean` solves `(I - A) Xbar = b` and `sigma = Sigma(Xbar) = E[Cov(eta | X)]`.
#[derive(Debug, Clone)]
pub struct LinearStep {
    /// The one-step map `A` (`n x n`).
    pub a: Mat<f64>,
    /// The constant `b`.
    pub b: Vec<f64>,
    /// The stationary mean `Xbar`, `(I - A) Xbar = b`.
    pub mean: Vec<f64>,
    /// The noise covariance at the mean, `Sigma(Xbar)`.
    pub sigma: Mat<f64>,
    /// A closed system's conserved direction `w` (`w^T A = w^T`, `Sigma w = 0`): the total
    /// `w^T X` never changes, the stationary law is conditional on it, and
    /// [`LinearStep::covariance`] solves on the complement of `w` (`C w = 0`).
    pub conserved: Option<Vec<f64>>,
}

impl LinearStep {
    /// Record a step over `n` state slots and `aux` auxiliary slots with `record` (called
    /// twice, see the module page) and solve for the stationary mean.
    ///
    /// # Errors
    /// [`TheoryError::Singular`] if `I - A` is singular (no unique stationary mean);
    /// whatever `record` returns.
    pub fn build(
        n: usize,
        aux: usize,
        mut record: impl FnMut(&mut StepBuilder) -> Result<(), TheoryError>,
    ) -> Result<Self, TheoryError> {
        let mut first = StepBuilder::new(&vec![0.0; n], aux, false);
        record(&mut first)?;
        let (a, b, _) = first.finish();
        let ima = Mat::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) - a[(i, j)]);
        let rhs = Mat::from_fn(n, 1, |i, _| b[i]);
        let x = ima.partial_piv_lu().solve(&rhs);
        let mean: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        if mean.iter().any(|v| !v.is_finite()) {
            return Err(TheoryError::Singular {
                what: "I - A (stationary mean)",
            });
        }
        let mut second = StepBuilder::new(&mean, aux, true);
        record(&mut second)?;
        let (_, _, sigma) = second.finish();
        Ok(Self {
            a,
            b,
            mean,
            sigma,
            conserved: None,
        })
    }

    /// [`LinearStep::build`] for a closed system whose step conserves `w^T X` exactly: the
    /// stationary mean is the fixed point with `w^T Xbar = total`, from the bordered system
    /// `[[I - A, w], [w^T, 0]] [Xbar; mu] = [b; total]` (regular when `1` is a simple
    /// eigenvalue of `A`; `mu = w^T b / w^T w = 0` for a closed step).
    ///
    /// # Errors
    /// [`TheoryError::NotConserved`] if `w^T A != w^T` or `w^T b != 0` beyond round-off;
    /// [`TheoryError::Singular`] if the bordered system is singular (a second conserved
    /// mode); whatever `record` returns.
    pub fn build_conserving(
        n: usize,
        aux: usize,
        w: Vec<f64>,
        total: f64,
        mut record: impl FnMut(&mut StepBuilder) -> Result<(), TheoryError>,
    ) -> Result<Self, TheoryError> {
        assert_eq!(
            w.len(),
            n,
            "conserved direction of length {} for {n} slots",
            w.len()
        );
        let mut first = StepBuilder::new(&vec![0.0; n], aux, false);
        record(&mut first)?;
        let (a, b, _) = first.finish();
        let wn: f64 = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let defect = (0..n)
            .map(|j| ((0..n).map(|i| w[i] * a[(i, j)]).sum::<f64>() - w[j]).abs())
            .fold(0.0f64, f64::max);
        let drift = w.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>().abs();
        let scale = b
            .iter()
            .map(|x| x.abs())
            .sum::<f64>()
            .max(total.abs())
            .max(1.0);
        if defect > 1e-12 * wn || drift > 1e-12 * wn * scale {
            return Err(TheoryError::NotConserved { defect, drift });
        }
        let big = Mat::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
            (true, true) => f64::from(u8::from(i == j)) - a[(i, j)],
            (true, false) => w[i],
            (false, true) => w[j],
            (false, false) => 0.0,
        });
        let rhs = Mat::from_fn(n + 1, 1, |i, _| if i < n { b[i] } else { total });
        let x = big.partial_piv_lu().solve(&rhs);
        let mean: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        if mean.iter().any(|v| !v.is_finite()) {
            return Err(TheoryError::Singular {
                what: "the bordered fixed-point system of a closed system",
            });
        }
        let mut second = StepBuilder::new(&mean, aux, true);
        record(&mut second)?;
        let (_, _, sigma) = second.finish();
        Ok(Self {
            a,
            b,
            mean,
            sigma,
            conserved: Some(w),
        })
    }

    /// The stationary covariance `C = A C A^T + Sigma(Xbar)`: by [`lyapunov::discrete`], or
    /// for a closed system by [`lyapunov::discrete_conserving`] (conditional on the total).
    ///
    /// # Errors
    /// As the solver.
    pub fn covariance(&self) -> Result<Lyapunov, TheoryError> {
        self.covariance_with(1)
    }

    /// [`covariance`](Self::covariance) with the solver's dense products and solves on up
    /// to `threads` threads ([`lyapunov::discrete_with`]); bit-identical for any `threads`.
    ///
    /// # Errors
    /// As the solver.
    pub fn covariance_with(&self, threads: usize) -> Result<Lyapunov, TheoryError> {
        match &self.conserved {
            None => lyapunov::discrete_with(self.a.as_ref(), self.sigma.as_ref(), threads),
            Some(w) => {
                lyapunov::discrete_conserving_with(self.a.as_ref(), self.sigma.as_ref(), w, threads)
            }
        }
    }
}
