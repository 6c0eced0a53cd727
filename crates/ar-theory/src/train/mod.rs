//! Second-moment theory of the train model (docs/models.md):
//!
//! - (a) [`linear_noise`]: the continuous-time linear-noise theory of the event-driven
//!   particle system;
//! - (b) [`discrete_continuum`]: the exact discrete-time theory of the explicit continuum
//!   (stochastic, deterministic, half-stochastic) with any set of noisy faces;
//! - (c) [`discrete_hybrid`] (module `hybrid`): the discrete-time linear-noise theory of one
//!   continuum step exactly as the driver runs it (handshake fills, particle steps as linear
//!   jump processes over `dt` by [`expm()`] and [`van_loan`], continuum update, reflux), for
//!   every layout;
//! - [`half_noise`]: the article's linear stand-in for the deterministic hybrid, (b) with
//!   noise on the particle block's faces only;
//! - [`theory`]: the one a system is held against ((a) pure particles, (b) pure continua,
//!   (c) every hybrid).
//!
//! The state is `X = (n_0..n_{M-1}, p_0..p_{M-1})` (0-based trains). Both drifts are exactly
//! linear: a train's passengers leave at rate `2 r n_i` and momentum at `2 r p_i` (each
//! carries its train's velocity), so with `r = 1/(2 tau)` and the Dirichlet second
//! difference `Lap` (platforms as the outside values `N_0, N_0 v_0` and
//! `N_{M+1}, N_{M+1} v_{M+1}`)
//!
//! ```text
//! dn/dt = r Lap n + r b_n,     dp/dt = r Lap p + r b_p,
//! ```
//!
//! whose stationary means are the straight lines between the platforms. Noise comes from
//! the jump channels: every face and direction, source `a` to destination `b` (a train or a
//! platform), fires at rate `r nbar_a` with change `e` = (`dn_a = -1`, `dn_b = +1`,
//! `dp_a = -vbar_a`, `dp_b = +vbar_a`) on the trains it touches; so `B = sum r nbar_a e e^T`.
//! The explicit continuum's one-step noise has the same channels with variance
//! `r dt nbar_a` on its noisy faces (momentum noise `vbar_a` times the mass noise, fully
//! correlated with it: the noise linearised at the mean). Velocities follow from the delta
//! method `dv_i = (dp_i - vbar_i dn_i) / nbar_i`.
//!
//! `A` is symmetric here (block-diagonal `r Lap`, or `I + r dt Lap`), so both Lyapunov
//! equations are solved exactly in its eigenbasis `A = Q diag(mu) Q^T`:
//! continuous `C = Q [ (Q^T B Q)_{kl} / -(mu_k + mu_l) ] Q^T`, discrete
//! `C = Q [ (Q^T S Q)_{kl} / (1 - mu_k mu_l) ] Q^T`; each solve reports its residual.

mod expm;
mod hybrid;
#[cfg(test)]
mod tests;

pub use expm::{expm, van_loan};
pub use hybrid::{discrete_hybrid, discrete_hybrid_with, step_map, HybridOptions};

use crate::affine::LinearStep;
use crate::TheoryError;
use ar_core::system::{ParticleKind, TrainSystem};
use faer::{Mat, Side};

/// Which theory a [`TrainMoments`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainTheoryKind {
    /// (a) Continuous-time linear-noise theory of the event-driven particle system.
    LinearNoise,
    /// (b) Discrete-time theory of the explicit continuum with the given noisy faces.
    DiscreteContinuum,
    /// (c) Discrete-time linear-noise theory of the driver's own step ([`discrete_hybrid`]).
    DiscreteHybrid,
}

/// Stationary means and covariances of passengers and velocities.
#[derive(Debug, Clone)]
pub struct TrainMoments {
    /// The theory used.
    pub kind: TrainTheoryKind,
    /// `<n_i>`.
    pub mean_n: Vec<f64>,
    /// `<v_i> = pbar_i / nbar_i` (leading order).
    pub mean_v: Vec<f64>,
    /// `<v_i>` to second order in the fluctuations (delta method on `v = p/n` with this
    /// theory's covariance): `pbar/nbar - <dn dp>/nbar^2 + pbar <dn^2>/nbar^3`; differs from
    /// [`mean_v`](Self::mean_v) by `O(1/nbar)` relative to the velocity fluctuations.
    pub mean_v2: Vec<f64>,
    /// `<dn_i dn_j>`, `M x M`.
    pub cov_n: Mat<f64>,
    /// `<dv_i dv_j>`, `M x M`, by the delta method.
    pub cov_v: Mat<f64>,
    /// Covariance of the full state `(n, p)`, `2M x 2M`.
    pub cov_state: Mat<f64>,
    /// Relative Frobenius residual of the Lyapunov solve (`||res|| / ||B||`).
    pub residual: f64,
    /// (c) only: the one-step map `X' = A X + b + eta`, `Sigma = Cov(eta)` at the mean, of
    /// the state `(n, p)` (two-time correlations `<dX(t + k dt_c) dX(t)^T> = A^k C`).
    pub step: Option<LinearStep>,
}

/// Stationary mean passengers and momenta: straight lines between the platforms,
/// `nbar_i = N_0 + (i+1)/(M+1) (N_{M+1} - N_0)`, likewise `pbar` between `N v` values.
pub fn mean_state(sys: &TrainSystem) -> (Vec<f64>, Vec<f64>) {
    let m = sys.trains;
    let (l, r) = (sys.left, sys.right);
    let line = |a: f64, b: f64| -> Vec<f64> {
        (0..m)
            .map(|i| a + (i + 1) as f64 / (m + 1) as f64 * (b - a))
            .collect()
    };
    (
        line(l.passengers, r.passengers),
        line(l.passengers * l.velocity, r.passengers * r.velocity),
    )
}

/// The faces of the half-noise stand-in of a particle/deterministic hybrid: the faces of
/// the particle block, end faces included (global faces `start..=end`; for the article's
/// `0..I` the faces `0..=I`, i.e. `noisy_faces = I + 1`).
pub fn half_noise_faces(sys: &TrainSystem) -> Vec<bool> {
    let r = &sys.layout.particle_cells;
    (0..=sys.trains)
        .map(|f| f >= r.start && f <= r.end)
        .collect()
}

/// The noisy faces of a system's continuum (`Layout::face_is_noisy`).
pub fn layout_faces(sys: &TrainSystem) -> Vec<bool> {
    (0..=sys.trains)
        .map(|f| sys.layout.face_is_noisy(f))
        .collect()
}

/// `B` = sum over the channels on the faces with `faces[f]` set of `w nbar_a e e^T` (see the module
/// page), with `w = r` (continuous) or `r dt` (one explicit step).
fn channel_noise(
    sys: &TrainSystem,
    nbar: &[f64],
    vbar: &[f64],
    faces: &[bool],
    w: f64,
) -> Mat<f64> {
    let m = sys.trains;
    let mut b = Mat::<f64>::zeros(2 * m, 2 * m);
    let plat = |f: usize| if f == 0 { sys.left } else { sys.right };
    for (f, _) in faces.iter().enumerate().filter(|(_, &on)| on) {
        // Cells on either side of face f (None: a platform).
        let left = f.checked_sub(1);
        let right = (f < m).then_some(f);
        for (src, dst) in [(left, right), (right, left)] {
            let (na, va) = match src {
                Some(i) => (nbar[i], vbar[i]),
                None => (plat(f).passengers, plat(f).velocity),
            };
            let rate = w * na.max(0.0);
            // Sparse change vector: (index, value).
            let mut e: Vec<(usize, f64)> = Vec::with_capacity(4);
            if let Some(a) = src {
                e.push((a, -1.0));
                e.push((m + a, -va));
            }
            if let Some(d) = dst {
                e.push((d, 1.0));
                e.push((m + d, va));
            }
            for &(i, x) in &e {
                for &(j, y) in &e {
                    b[(i, j)] += rate * x * y;
                }
            }
        }
    }
    b
}

/// Eigenbasis of the symmetric tridiagonal `Lap` (`-2` on the diagonal, `1` off it),
/// with its eigenvalues.
fn laplacian_eigen(m: usize) -> Result<(Mat<f64>, Vec<f64>), TheoryError> {
    let lap = Mat::from_fn(m, m, |i, j| {
        if i == j {
            -2.0
        } else if i.abs_diff(j) == 1 {
            1.0
        } else {
            0.0
        }
    });
    let evd = lap
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| TheoryError::NoConvergence {
            what: "the train Laplacian",
        })?;
    let s = evd.S().column_vector();
    let mu = (0..m).map(|k| s[k]).collect();
    Ok((evd.U().to_owned(), mu))
}

fn frobenius(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// Solve the Lyapunov equation of `A = f(Lap) (+) f(Lap)` (the same map on the `n` and `p`
/// blocks) in the eigenbasis. `denom(mu_k, mu_l)` gives the divisor of the eigenbasis
/// entries; `residual` is then checked with the drift `a`.
fn solve_blockdiag(
    q: &Mat<f64>,
    eig_a: &[f64],
    b: &Mat<f64>,
    denom: impl Fn(f64, f64) -> f64,
    residual: impl Fn(&Mat<f64>) -> Mat<f64>,
) -> (Mat<f64>, f64) {
    let m = q.nrows();
    // Block-diagonal eigenvector matrix of the 2M state.
    let qq = Mat::from_fn(2 * m, 2 * m, |i, j| {
        if (i < m) == (j < m) {
            q[(i % m, j % m)]
        } else {
            0.0
        }
    });
    let mu = |k: usize| eig_a[k % m];
    let bt = qq.transpose() * b * &qq;
    let ct = Mat::from_fn(2 * m, 2 * m, |k, l| bt[(k, l)] / denom(mu(k), mu(l)));
    let c = &qq * &ct * qq.transpose();
    // Symmetrise away round-off.
    let c = Mat::from_fn(2 * m, 2 * m, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let res = frobenius(&residual(&c)) / frobenius(b).max(f64::MIN_POSITIVE);
    (c, res)
}

/// Means, delta-method velocities and the `n` / `v` blocks of a state covariance.
pub(crate) fn moments(
    kind: TrainTheoryKind,
    nbar: Vec<f64>,
    pbar: &[f64],
    c: Mat<f64>,
    residual: f64,
) -> Result<TrainMoments, TheoryError> {
    let m = nbar.len();
    if let Some((train, &value)) = nbar
        .iter()
        .enumerate()
        .find(|(_, &n)| n.is_nan() || n <= 0.0)
    {
        return Err(TheoryError::EmptyTrain { train, value });
    }
    let vbar: Vec<f64> = (0..m).map(|i| pbar[i] / nbar[i]).collect();
    // dv = J dX with J = [ -diag(vbar/nbar), diag(1/nbar) ].
    let jac = |i: usize, k: usize| -> f64 {
        if k == i {
            -vbar[i] / nbar[i]
        } else if k == m + i {
            1.0 / nbar[i]
        } else {
            0.0
        }
    };
    let cov_v = Mat::from_fn(m, m, |i, j| {
        let mut s = 0.0;
        for k in [i, m + i] {
            for l in [j, m + j] {
                s += jac(i, k) * c[(k, l)] * jac(j, l);
            }
        }
        s
    });
    let cov_n = Mat::from_fn(m, m, |i, j| c[(i, j)]);
    let mean_v2 = (0..m)
        .map(|i| {
            let n = nbar[i];
            pbar[i] / n - c[(i, m + i)] / (n * n) + pbar[i] * c[(i, i)] / (n * n * n)
        })
        .collect();
    Ok(TrainMoments {
        kind,
        mean_n: nbar,
        mean_v: vbar,
        mean_v2,
        cov_n,
        cov_v,
        cov_state: c,
        residual,
        step: None,
    })
}

/// (a) Linear-noise theory of the event-driven particle system (continuous time):
/// `A C + C A^T + B = 0` with `A = r Lap (+) r Lap` and `B` from every jump channel
/// (module page). The theory neglects the `O(1/nbar)` corrections of the nonlinear
/// momentum noise; it is exact for the passenger numbers.
///
/// # Errors
/// The system's validation error; [`TheoryError::EmptyTrain`] if a mean train is empty.
pub fn linear_noise(sys: &TrainSystem) -> Result<TrainMoments, TheoryError> {
    sys.validate()?;
    let m = sys.trains;
    let r = sys.rate();
    let (nbar, pbar) = mean_state(sys);
    let vbar: Vec<f64> = (0..m)
        .map(|i| {
            if nbar[i] > 0.0 {
                pbar[i] / nbar[i]
            } else {
                0.0
            }
        })
        .collect();
    let b = channel_noise(sys, &nbar, &vbar, &vec![true; m + 1], r);
    let (q, lam) = laplacian_eigen(m)?;
    let eig_a: Vec<f64> = lam.iter().map(|l| r * l).collect();
    let a = drift(m, |i, j| r * lap(i, j));
    let (c, res) = solve_blockdiag(
        &q,
        &eig_a,
        &b,
        |x, y| -(x + y),
        |c| &a * c + c * a.transpose() + &b,
    );
    moments(TrainTheoryKind::LinearNoise, nbar, &pbar, c, res)
}

/// (b) Discrete-time theory of the explicit train continuum with noise on the global faces
/// `faces[f]` (`M + 1` flags): one step is `X' = A X + b + eta` with
/// `A = (I + r dt Lap) (+) (I + r dt Lap)`, `dt = sys.continuum_dt()`, and
/// `C = A C A^T + S` with `S` the channel noise of variance `r dt nbar_a` on noisy faces.
/// Exact for the passenger numbers; velocities and momentum noise linearised at the mean.
/// All faces off gives the deterministic continuum (`C = 0`).
///
/// # Errors
/// The system's validation error; [`TheoryError::EmptyTrain`] if a mean train is empty.
///
/// # Panics
/// If `faces.len() != M + 1`.
#[track_caller]
pub fn discrete_continuum(sys: &TrainSystem, faces: &[bool]) -> Result<TrainMoments, TheoryError> {
    sys.validate()?;
    let m = sys.trains;
    assert_eq!(faces.len(), m + 1, "one flag per face");
    let rdt = sys.rate() * sys.continuum_dt();
    let (nbar, pbar) = mean_state(sys);
    let vbar: Vec<f64> = (0..m)
        .map(|i| {
            if nbar[i] > 0.0 {
                pbar[i] / nbar[i]
            } else {
                0.0
            }
        })
        .collect();
    let s = channel_noise(sys, &nbar, &vbar, faces, rdt);
    let (q, lam) = laplacian_eigen(m)?;
    let eig_a: Vec<f64> = lam.iter().map(|l| 1.0 + rdt * l).collect();
    let a = drift(m, |i, j| if i == j { 1.0 } else { 0.0 } + rdt * lap(i, j));
    let (c, res) = solve_blockdiag(
        &q,
        &eig_a,
        &s,
        |x, y| 1.0 - x * y,
        |c| &a * c * a.transpose() + &s - c,
    );
    moments(TrainTheoryKind::DiscreteContinuum, nbar, &pbar, c, res)
}

/// The article's linear stand-in for a particle/deterministic hybrid: (b) with noise on
/// the particle block's faces only ([`half_noise_faces`]),
/// `C = A C A^T + S_half`, `A = (I + r dt_c Lap) (+) (I + r dt_c Lap)`.
///
/// # Errors
/// As [`discrete_continuum`].
pub fn half_noise(sys: &TrainSystem) -> Result<TrainMoments, TheoryError> {
    discrete_continuum(sys, &half_noise_faces(sys))
}

/// The theory a system is held against:
/// - pure particles: (a) [`linear_noise`] (sampling the stationary process every `dt`
///   leaves its equal-time moments unchanged; (c) agrees at any `dt`);
/// - pure continuum: (b) [`discrete_continuum`] with the layout's noisy faces
///   (stochastic, deterministic or half-stochastic);
/// - every hybrid (stochastic or deterministic continuum, `particles-first` or `reflux`):
///   (c) [`discrete_hybrid`], the driver's own discrete-time step.
///
/// # Errors
/// As [`linear_noise`], [`discrete_continuum`] and [`discrete_hybrid`].
pub fn theory(sys: &TrainSystem) -> Result<TrainMoments, TheoryError> {
    sys.validate()?;
    let l = &sys.layout;
    if l.particle == ParticleKind::None {
        discrete_continuum(sys, &layout_faces(sys))
    } else if l.is_hybrid() {
        discrete_hybrid(sys)
    } else {
        linear_noise(sys)
    }
}

/// docs/models.md closed form for uniform density `nbar` and a linear velocity profile with
/// per-train step `g`: `<dv_i dv_j> = g^2 min(i,j) (M+1-max(i,j)) / ((M+1) nbar)`, 1-based
/// `i, j` (entry `(i-1, j-1)` of the returned `M x M` matrix).
pub fn uniform_velocity_covariance(m: usize, nbar: f64, g: f64) -> Mat<f64> {
    Mat::from_fn(m, m, |i, j| {
        let (a, b) = ((i.min(j) + 1) as f64, (i.max(j) + 1) as f64);
        g * g * a * ((m + 1) as f64 - b) / ((m + 1) as f64 * nbar)
    })
}

fn lap(i: usize, j: usize) -> f64 {
    if i == j {
        -2.0
    } else if i.abs_diff(j) == 1 {
        1.0
    } else {
        0.0
    }
}

/// The `2M x 2M` block-diagonal matrix with `f` on both blocks.
fn drift(m: usize, f: impl Fn(usize, usize) -> f64) -> Mat<f64> {
    Mat::from_fn(2 * m, 2 * m, |i, j| {
        if (i < m) == (j < m) {
            f(i % m, j % m)
        } else {
            0.0
        }
    })
}
