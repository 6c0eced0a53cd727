//! The Crank–Nicolson step (`theta = 1/2`), docs/algorithms.md "Continuum diffusion".
//!
//! `(I - h Lap) rho' = (I + h Lap) rho + boundary + noise`, `h = lambda / 2`. In flux form
//! every face carries the old half Fick transfer `G_f = h dx (rho_a - rho_b)` plus its noise
//! `J^noise_f` (old state); a Density edge's ghost `g` enters at both time levels, so its face
//! carries `h dx (2 g - rho_0) + J^noise_0` on the left (mirrored on the right), the new-level
//! `-h dx rho_0'` staying in the matrix; a Transfer edge's face carries `T` and has no Fick
//! coupling (Neumann row). The right-hand side is `r_i = rho_i + (G_i - G_{i+1}) / dx` and one
//! tridiagonal solve gives `rho'`.
//!
//! One fused forward pass draws the noise, builds `r_i` and runs the forward elimination into
//! the scratch; the backward pass writes `rho'` in place.
//!
//! Since the column sums of the matrix are 1 except for `1 + h` at a Density end, the mass
//! that entered through a Density face is `lambda dx (g - (rho_0 + rho_0')/2) + J^noise_0`,
//! the average of the old and new Fick transfers plus the noise; returning exactly this makes
//! `mass' - mass = left + right` to round-off.

use crate::noise::{face_noise, FaceMask};
use crate::params::Coeffs;
use crate::tridiagonal::Factor;
use ar_core::Edge;
use rand::Rng;

/// The Crank–Nicolson solver of one block: the factors of the four end-face-kind
/// combinations, built once, and the scratch of the forward sweep, so a step allocates
/// nothing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CrankNicolson {
    /// Indexed by [`combination`].
    factors: [Factor; 4],
    scratch: Vec<f64>,
}

/// Index of the factor for the end-face kinds of `left` and `right`.
fn combination(left: Edge, right: Edge) -> usize {
    usize::from(matches!(left, Edge::Transfer(_))) | usize::from(matches!(right, Edge::Transfer(_))) << 1
}

impl CrankNicolson {
    /// The solver for `n >= 1` cells and `lambda = D dt / dx^2`.
    pub(crate) fn new(n: usize, lambda: f64) -> Self {
        let h = 0.5 * lambda;
        let factors = [0, 1, 2, 3].map(|c| Factor::crank_nicolson(n, h, c & 1 == 0, c & 2 == 0));
        Self { factors, scratch: vec![0.0; n] }
    }

    /// Advance `rho` (length `n`) one step. Returns the transfers into the block through the
    /// left and right end faces and the number of cells negative afterwards.
    #[inline(always)]
    pub(crate) fn step<M: FaceMask, R: Rng + ?Sized>(
        &mut self,
        rho: &mut [f64],
        k: &Coeffs,
        mask: &M,
        left: Edge,
        right: Edge,
        rng: &mut R,
    ) -> (f64, f64, u64) {
        let factor = &self.factors[combination(left, right)];
        step(rho, &mut self.scratch, factor, k, mask, (left, right), rng)
    }
}

#[inline(always)]
fn step<M: FaceMask, R: Rng + ?Sized>(
    rho: &mut [f64],
    scratch: &mut [f64],
    factor: &Factor,
    k: &Coeffs,
    mask: &M,
    (left, right): (Edge, Edge),
    rng: &mut R,
) -> (f64, f64, u64) {
    let n = rho.len();
    let pivots = &factor.pivots()[..n];
    let y = &mut scratch[..n];
    let (hd, inv_dx, amp) = (k.half_lambda_dx, k.inv_dx, k.amp);
    let first_old = rho[0];
    let last_old = rho[n - 1];

    let mut noise_left = 0.0;
    let g_left0 = match left {
        Edge::Density(g) => {
            if mask.noisy(0) {
                noise_left = face_noise(amp, g, first_old, rng);
            }
            hd * (2.0 * g - first_old) + noise_left
        }
        Edge::Transfer(t) => t,
    };

    // Forward: face i + 1, right-hand side of cell i, elimination of cell i.
    let mut g_left = g_left0;
    let mut y_prev = 0.0;
    let mut a = first_old;
    for i in 1..n {
        let b = rho[i];
        let mut gf = hd * (a - b);
        if mask.noisy(i) {
            gf += face_noise(amp, a, b, rng);
        }
        let r = a + (g_left - gf) * inv_dx;
        let p = pivots[i - 1];
        y_prev = r * p.inv + p.h_inv * y_prev;
        y[i - 1] = y_prev;
        g_left = gf;
        a = b;
    }
    let mut noise_right = 0.0;
    let g_right = match right {
        Edge::Density(g) => {
            if mask.noisy(n) {
                noise_right = face_noise(amp, a, g, rng);
            }
            hd * (a - 2.0 * g) + noise_right
        }
        Edge::Transfer(t) => -t,
    };
    let r = a + (g_left - g_right) * inv_dx;
    let p = pivots[n - 1];
    let mut x = r * p.inv + p.h_inv * y_prev;

    // Backward substitution, in place.
    rho[n - 1] = x;
    let mut negative = u64::from(x < 0.0);
    for i in (0..n - 1).rev() {
        x = y[i] + pivots[i].h_inv * x;
        rho[i] = x;
        negative += u64::from(x < 0.0);
    }

    let ld = 2.0 * hd;
    let left_in = match left {
        Edge::Density(g) => ld * (g - 0.5 * (first_old + rho[0])) + noise_left,
        Edge::Transfer(t) => t,
    };
    let right_in = match right {
        Edge::Density(g) => ld * (g - 0.5 * (last_old + rho[n - 1])) - noise_right,
        Edge::Transfer(t) => t,
    };
    (left_in, right_in, negative)
}
