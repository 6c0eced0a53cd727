//! The explicit (forward Euler) step, docs/algorithms.md "Continuum diffusion".
//!
//! Face transfer (mass, left to right) from the old state:
//! `J_f = lambda dx (rho_a - rho_b) + J^noise_f`; at a Transfer edge the end-face transfer is
//! the prescribed `T` (`J_0 = T` on the left, `J_n = -T` on the right). Update
//! `rho_i += (J_i - J_{i+1}) / dx`; the block gains `(J_0, -J_n)` through its end faces.
//!
//! One fused pass: face `i + 1` is computed from the old `rho_i` (held in a register) and
//! the not yet updated `rho_{i+1}`, then cell `i` is updated in place. When every face is
//! noisy the interior faces go in chunks instead: the chunk's normals in one tight loop
//! (face order, so the same draws), its face transfers from the old state, then its cells;
//! the same arithmetic, so the same bits, but the sampler and the square roots no longer
//! sit in one long dependent loop body.

use crate::noise::{face_noise, FaceMask};
use crate::params::Coeffs;
use ar_core::normal::fill_standard_normal;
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
    let mut negative = 0u64;
    let mut first = 1;
    if M::ALL {
        let (j, neg) = interior_all_noisy(rho, ld, inv_dx, amp, j_left, rng);
        j_left = j;
        negative = neg;
        first = n;
    }
    let mut a = rho[first - 1];
    for i in first..n {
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

/// Faces in one chunk of [`interior_all_noisy`].
const CHUNK: usize = 128;

/// Every interior face `1..n` noisy: transfers and the updates of cells `0..n-1`, given the
/// end-face transfer `j0`. Returns the transfer of face `n - 1` and the negative count.
#[inline(always)]
fn interior_all_noisy<R: Rng + ?Sized>(
    rho: &mut [f64],
    ld: f64,
    inv_dx: f64,
    amp: f64,
    j0: f64,
    rng: &mut R,
) -> (f64, u64) {
    let n = rho.len();
    let mut xi = [0.0f64; CHUNK];
    // jb[0] is the transfer of the face left of the chunk's first cell.
    let mut jb = [0.0f64; CHUNK + 1];
    jb[0] = j0;
    let mut negative = 0u64;
    // Faces s..e (e <= n - 1 + 1), then cells s-1..e-1, old values until updated.
    let mut s = 1;
    while s < n {
        let len = CHUNK.min(n - s);
        let xi = &mut xi[..len];
        fill_standard_normal(rng, xi);
        let (lefts, rights) = (&rho[s - 1..s - 1 + len], &rho[s..s + len]);
        let out = &mut jb[1..=len];
        for (((j, &a), &b), &z) in out.iter_mut().zip(lefts).zip(rights).zip(xi.iter()) {
            let mut f = ld * (a - b);
            f += amp * (a + b).max(0.0).sqrt() * z;
            *j = f;
        }
        let cells = &mut rho[s - 1..s - 1 + len];
        for (c, f) in cells.iter_mut().zip(jb[..=len].windows(2)) {
            let new = *c + (f[0] - f[1]) * inv_dx;
            *c = new;
            negative += u64::from(new < 0.0);
        }
        jb[0] = jb[len];
        s += len;
    }
    (jb[0], negative)
}
