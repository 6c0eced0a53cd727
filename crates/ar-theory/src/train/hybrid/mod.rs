//! (c) Discrete-time linear-noise theory of every train layout, built step for step from what
//! the driver `ar_coupling::train::TrainRun` does (the hybrid's own step, not the particle
//! system it approximates).
//!
//! State `X = (n_0..n_{M-1}, p_0..p_{M-1})` of all trains (particle trains: `N_i`, `N_i v_i`),
//! sampled at the ends of continuum steps. One continuum step is recorded with
//! [`StepBuilder`] on `X` plus 8 auxiliary slots per interface side `s` (left, right):
//! handshake count `H_s`, handshake momentum `Q_s = H_s v_c`, the particles' net mass and
//! momentum into the continuum block `P^m_s`, `P^p_s` (the measured crossings), and for
//! `reflux` the continuum train's start-of-step `(n, p)` and the continuum's own interface
//! transfer `T^m_s`, `T^p_s` (the flux register).
//!
//! **Handshake fill** (before each particle step, from the continuum train's `(n_c, p_c)`, or
//! for reflux substep `j` from `(1 - j/K) (n, p)_old + (j/K) (n, p)_prov`):
//!
//! ```text
//! H = n_c + eps,   Q = H v_c ~ p_c + vbar_c eps,   E[eps | X] = 0,
//! Var eps = nbar_c (poisson),   E[f (1 - f)] (rounded, see HybridOptions).
//! ```
//!
//! `E[Q] = E[p_c]` and every covariance of `Q` with `X` and `H` are exact; only
//! `Var(Q) ~ nbar_c vbar_c^2 + Var(p_c)` linearises `E[p_c^2 / n_c]` (the linear-noise
//! approximation of the momentum noise).
//!
//! **Particle step** (length `dt`, `H`, `Q` fixed): the block `(n, p)` and the counters `P`
//! form a linear jump process, `dY = (A Y + b) dt + dM`:
//!
//! ```text
//! dn_i/dt = r (n_{i-1} + n_{i+1} - 2 n_i),   dp_i/dt = r (p_{i-1} + p_{i+1} - 2 p_i),
//! ```
//!
//! with `(n, p)` beyond a block end the platform's `(N, N v)` (constants in `b`) or the
//! handshake's `(H, Q)`, and `dP^m/dt = r n_edge - r H`, `dP^p/dt = r p_edge - r Q`. The
//! martingale `M` has intensity `B = sum_channels rate e e^T` over every face and direction
//! (train `a` -> `b`: rate `r nbar_a`, `e = (dn_a, dp_a, dn_b, dp_b) = (-1, -vbar_a, 1,
//! vbar_a)`; a train leaving into a continuum block adds `(dP^m, dP^p) = (1, vbar_a)`; a
//! handshake passenger: rate `r Hbar`, `e = (dn, dp, dP^m, dP^p) = (1, v_c, -1, -v_c)`;
//! a platform passenger: rate `r N`, `e = (1, v)`), all at the mean. Then
//!
//! ```text
//! Y(dt) = e^{A dt} Y(0) + int_0^dt e^{A s} b ds + w,   Cov w = int_0^dt e^{A s} B e^{A^T s} ds,
//! ```
//!
//! by [`expm`](super::expm()) of the augmented generator `[[A, b], [0, 0]]` and
//! [`van_loan`](super::van_loan). `B` is constant over the step because the stationary means
//! (the straight lines) make the block's drift vanish.
//!
//! **Continuum step** (`dt_c = K dt`, `rdt = r dt_c`), exactly the article's eq. (2) as
//! `ar_spde::train::TrainContinuum::step` does it, from the old state: across face `f` with
//! sources `a` (left) and `b` (right),
//!
//! ```text
//! F_f = rdt n_a - rdt n_b + xi_a - xi_b,   G_f = rdt p_a - rdt p_b + vbar_a xi_a - vbar_b xi_b,
//! Var xi_a = rdt max(nbar_a, 0) on noisy faces (else 0),   n_i += F_i - F_{i+1},  p_i += G_i - G_{i+1},
//! ```
//!
//! a `Transfer` end face carrying the particles' `(P^m, P^p)` (no noise), a platform end the
//! constants `(N, N v)`, a reflux ghost end the particle train's `(N, p)`.
//!
//! **Order** (`particles-first`): fill `H, Q` from the continuum at the step start; one
//! particle step; the continuum blocks step with the transfers `P`. (`reflux`): store the
//! continuum's interface trains; provisional continuum step with the particle trains next to
//! the interfaces as ghost platforms, the interface transfer into `T`; `K` particle substeps,
//! each with a fresh fill from the interpolated interface train, the counters `P` summed;
//! reflux `(n, p)_c += P - T`. (`implicit-reflux`): store the continuum's interface
//! trains; the continuum step with the interfaces closed (a `Transfer` of nothing); `K`
//! particle substeps, the fill of substep `j` from `(1 - j/K) (n, p)_old + (j/K) (n, p)_new
//! + (P^m, P^p)` so far (the explicit continuum's response to its interface transfer is the
//! end train alone); then `(n, p)_c += P`.
//!
//! The composed map `X' = A X + b + eta` gives the mean `(I - A) Xbar = b` and
//! `C = A C A^T + Sigma(Xbar)` ([`crate::lyapunov::discrete`]). Exact for the passenger
//! numbers (Poisson handshake, away from the `max(n, 0)` clamps); the momentum noise and the
//! velocity `v = p/n` are linearised at the mean, `O(1/nbar)`, as in (a).

mod continuum;
mod coupling;
mod particle;

use super::{moments, TrainMoments, TrainTheoryKind};
use crate::affine::LinearStep;
use crate::diffusion::RoundedHandshake;
use crate::TheoryError;
use ar_core::system::TrainSystem;
use coupling::record;

/// Choices of the discrete-time train theory where the model is not exactly linear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HybridOptions {
    /// `Var eps = E[f (1 - f)]`, `f = frac(n_c)`, of a `rounded` handshake fill. The default
    /// [`RoundedHandshake::Uniform`] takes `f` uniform: `1/6`. For a Gaussian `n_c` of
    /// standard deviation `sigma` the exact value is
    /// `1/6 - sum_k cos(2 pi k nbar_c) e^{-2 pi^2 k^2 sigma^2} / (pi^2 k^2)`, within
    /// `0.11 e^{-19.7 sigma^2}` of `1/6` (below `3e-10` for `sigma >= 1`).
    pub rounded_handshake: RoundedHandshake,
}

/// Auxiliary slots per interface side.
const AUX: usize = 8;
/// Handshake count `H`.
const H: usize = 0;
/// Handshake momentum `Q = H v_c`.
const Q: usize = 1;
/// Particles' net mass into the continuum block.
const PM: usize = 2;
/// Particles' net momentum into the continuum block.
const PP: usize = 3;
/// Continuum train's start-of-step `n` (reflux).
const OLD_N: usize = 4;
/// Continuum train's start-of-step `p` (reflux).
const OLD_P: usize = 5;
/// Continuum's own interface mass transfer (reflux register).
const TC_M: usize = 6;
/// Continuum's own interface momentum transfer (reflux register).
const TC_P: usize = 7;

/// Slot numbering: `n_i = i`, `p_i = M + i`, side `s` auxiliary `k` at `2M + 8 s + k`.
#[derive(Debug, Clone, Copy)]
struct Slots {
    m: usize,
}

impl Slots {
    fn n(self, i: usize) -> usize {
        i
    }
    fn p(self, i: usize) -> usize {
        self.m + i
    }
    fn aux(self, side: usize, k: usize) -> usize {
        2 * self.m + AUX * side + k
    }
}

/// What lies beyond one end of a continuum block during its step.
#[derive(Debug, Clone, Copy)]
enum CEdge {
    /// Outer platform: constants.
    Platform { n: f64, v: f64 },
    /// Reflux ghost platform: the particle train in slots `(n, p)`.
    Ghost { n: usize, p: usize },
    /// Particles-first: the net `(mass, momentum)` into the block in slots `(m, p)`.
    Transfer { m: usize, p: usize },
}

/// One end of the particle block during a particle step.
#[derive(Debug, Clone, Copy)]
enum PEdge {
    /// Outer platform `(N, v)`.
    Platform { n: f64, v: f64 },
    /// Handshake of side `s` (slots `H`, `Q`, `PM`, `PP`).
    Handshake(usize),
}

fn vel(n: f64, p: f64) -> f64 {
    if n > 0.0 {
        p / n
    } else {
        0.0
    }
}

/// The one-continuum-step map of any train layout, `X' = A X + b + eta` with
/// `Sigma = Cov(eta)` at the stationary mean `(I - A) Xbar = b` (module page): what
/// [`discrete_hybrid`] solves, also the source of two-time correlations `A^k C`.
///
/// # Errors
/// The system's validation error; [`TheoryError::Singular`] if `I - A` is singular.
pub fn step_map(sys: &TrainSystem, opts: &HybridOptions) -> Result<LinearStep, TheoryError> {
    sys.validate()?;
    let m = sys.trains;
    LinearStep::build(2 * m, 2 * AUX, |b| {
        record(sys, opts, b);
        Ok(())
    })
}

/// (c) The discrete-time theory of `sys` as its driver runs it ([`step_map`], then
/// `C = A C A^T + Sigma(Xbar)` by [`crate::lyapunov::discrete`]), with default
/// [`HybridOptions`]. Any layout: hybrids (stochastic or deterministic continuum,
/// `particles-first` or `reflux` with `K` substeps, the particle block anywhere), pure
/// particles (then equal to (a) at any `dt`: the particle process sampled every `dt`), pure
/// continua (then equal to (b)).
///
/// # Errors
/// As [`step_map`]; solver errors as [`crate::lyapunov::discrete`];
/// [`TheoryError::EmptyTrain`] if a mean train is empty.
pub fn discrete_hybrid(sys: &TrainSystem) -> Result<TrainMoments, TheoryError> {
    discrete_hybrid_with(sys, &HybridOptions::default())
}

/// [`discrete_hybrid`] with explicit [`HybridOptions`].
///
/// # Errors
/// As [`discrete_hybrid`].
pub fn discrete_hybrid_with(
    sys: &TrainSystem,
    opts: &HybridOptions,
) -> Result<TrainMoments, TheoryError> {
    let step = step_map(sys, opts)?;
    let ly = step.covariance()?;
    let m = sys.trains;
    let nbar = step.mean[..m].to_vec();
    let pbar = step.mean[m..].to_vec();
    let mut t = moments(
        TrainTheoryKind::DiscreteHybrid,
        nbar,
        &pbar,
        ly.c,
        ly.residual,
    )?;
    t.step = Some(step);
    Ok(t)
}
