//! The face transfer of one step: the noise's face mobility, the drift's central and
//! Godunov face values, and the transfer across one face (equations on the
//! [`exclusion`](super) module page).

use super::ExclusionPde;
use ar_core::normal::standard_normal;
use rand::Rng;

/// The noise's face mobility `sigma = [c_a (1 - c_b) + c_b (1 - c_a)] / 2` with clamped `c`.
#[inline(always)]
pub fn face_mobility(a: f64, b: f64) -> f64 {
    let (ca, cb) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
    0.5 * (ca + cb) - ca * cb
}

/// The drift's central face value
/// `m = (c_a + c_b)/2 - (c_a^2 + c_a c_b + c_b^2)/3 + w sigma` with clamped `c` and
/// `sigma` = [`face_mobility`]; the mean correction `w` is `(Var a + Var b)/(3 sigma)` at
/// local equilibrium: `2/(3S)` on a noisy interior face, `1/(3S)` on a noisy face next to a
/// reservoir cell (which does not fluctuate), `0` on a face without noise (module page).
#[inline(always)]
pub fn drift_mobility(a: f64, b: f64, w: f64) -> f64 {
    let (ca, cb) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
    let sigma = 0.5 * (ca + cb) - ca * cb;
    0.5 * (ca + cb) - (ca * ca + ca * cb + cb * cb) / 3.0 + w * sigma
}

/// Godunov's flux of `g(u) = u (1 - u)` times the sign of the drift `v`, per unit `|v|`:
/// between cells `a` and `b` (clamped) it is `min g` over `[a, b]` if `a <= b` and `max g`
/// over `[b, a]` otherwise, for `v > 0` (`g` concave, so the Riemann fan picks the
/// sonic point `1/2` when it lies inside a rarefaction); for `v < 0` the same with `-g`.
#[inline(always)]
pub fn godunov_mobility(a: f64, b: f64, v_positive: bool) -> f64 {
    let g = |u: f64| u * (1.0 - u);
    let (a, b) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let ends = (g(a), g(b));
    let inside = lo <= 0.5 && 0.5 <= hi;
    // v > 0: min of g over [a, b] (a <= b), max over [b, a] (a > b). v < 0 mirrors it:
    // the flux of v g is v (max g) for a <= b and v (min g) for a > b.
    let take_min = (a <= b) == v_positive;
    if take_min {
        ends.0.min(ends.1)
    } else if inside {
        0.25
    } else {
        ends.0.max(ends.1)
    }
}

impl ExclusionPde {
    /// The transfer across a face between occupations `a` and `b`, with a fresh normal if
    /// the face is noisy; `sides` of them fluctuate (2, or 1 next to a reservoir cell).
    #[inline(always)]
    pub(super) fn face<R: Rng + ?Sized>(
        &self,
        a: f64,
        b: f64,
        sides: f64,
        noisy: bool,
        rng: &mut R,
    ) -> f64 {
        let k = &self.coeffs;
        let sigma = face_mobility(a, b);
        let drift = if k.godunov {
            godunov_mobility(a, b, k.drift > 0.0)
        } else {
            let w = if noisy { sides * k.inv_s / 3.0 } else { 0.0 };
            drift_mobility(a, b, w)
        };
        let mut f = k.drift * drift + k.fick * (a - b);
        if noisy {
            f += k.amp * sigma.sqrt() * standard_normal(rng);
        }
        f
    }
}
