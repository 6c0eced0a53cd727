//! The explicit (forward Euler) step, docs/algorithms.md "Continuum diffusion".
//!
//! Face transfer (mass, left to right) from the old state:
//! `J_f = lambda dx (rho_a - rho_b) + J^noise_f`; at a Transfer edge the end-face transfer is
//! the prescribed `T` (`J_0 = T` on the left, `J_n = -T` on the right). Update
//! `rho_i += (J_i - J_{i+1}) / dx`; the block gains `(J_0, -J_n)` through its end faces.
//!
//! One fused pass: face `i + 1` is computed from the old `rho_i` (held in a register) and
//! the not yet updated `rho_{i+1}`, then cell `i` is updated in place.

use crate::noise::{face_noise, FaceMask};
use crate::params::Coeffs;
use ar_core::Edge;
use rand::Rng;

/// Advance `rho` (length `n >= 1`) one explicit step. Returns the transfers into the block
/// through the left and right end faces and the number of cells negative afterwards.
#[inline(always)]
pub(crate) fn step<M: FaceMask, R: Rng + ?Sized>(
    rho: &mut [f64],
    k: &Coeffs,
    mask: &M,
    left: Edge,
    right: Edge,
    rng: &mut R,
) -> (f64, f64, u64) {
    let n = rho.len();
    let (ld, inv_dx, amp) = (k.lambda_dx, k.inv_dx, k.amp);
    let j0 = match left {
        Edge::Density(g) => {
            let b = rho[0];
            let noise = if mask.noisy(0) {
                face_noise(amp, g, b, rng)
            } else {
                0.0
            };
            ld * (g - b) + noise
        }
        Edge::Transfer(t) => t,
    };
    let mut j_left = j0;
    let mut a = rho[0];
    let mut negative = 0u64;
    for i in 1..n {
        let b = rho[i];
        let mut j = ld * (a - b);
        if mask.noisy(i) {
            j += face_noise(amp, a, b, rng);
        }
        let new = a + (j_left - j) * inv_dx;
        rho[i - 1] = new;
        negative += u64::from(new < 0.0);
        j_left = j;
        a = b;
    }
    let jn = match right {
        Edge::Density(g) => {
            let noise = if mask.noisy(n) {
                face_noise(amp, a, g, rng)
            } else {
                0.0
            };
            ld * (a - g) + noise
        }
        Edge::Transfer(t) => -t,
    };
    let new = a + (j_left - jn) * inv_dx;
    rho[n - 1] = new;
    negative += u64::from(new < 0.0);
    (j0, -jn, negative)
}
