//! The Crank–Nicolson step (`theta = 1/2`), docs/algorithms.md "Continuum diffusion".
//!
//! `(I - h Lap) rho' = (I + h Lap) rho + boundary + noise`, `h = lambda / 2`. In flux form
//! every face carries the old half Fick transfer `G_f = h dx (rho_a - rho_b)` plus its noise
//! `J^noise_f` (old state); a Density edge's ghost `g` enters at both time levels, so its face
//! carries `h dx (2 g - rho_0) + J^noise_0` on the left (mirrored on the right), the new-level
//! `-h dx rho_0'` staying in the matrix; a Transfer edge's face carries `T` and has no Fick
//! coupling (Neumann row). The right-hand side is `r_i = rho_i + (G_i - G_{i+1}) / dx` and one
//! tridiagonal solve gives the new state `x`.
//!
//! Three passes: a fused forward pass draws the noise, builds `r_i` (stored in place of
//! `rho_i`, which it no longer needs) and runs the forward elimination into the scratch; the
//! backward substitution leaves `x` in the scratch; a last pass writes the state in
//! conservative form, `rho_i' = r_i + (F'_i - F'_{i+1}) / dx` with the new-level half Fick
//! transfers `F'_f = h dx (x_a - x_b)` (`-h dx x_0` at a Density end, 0 at a Transfer end).
//! `rho'` equals `x` up to the solve's round-off, but its mass changes by exactly the
//! telescoped end-face transfers: a plain Thomas solve would drift by a systematic
//! `O(eps)` of the mass per step (its rounded pivots solve a matrix whose column sums are not
//! exactly those of `A`), which over millions of steps shows in the mass balance.
//!
//! The mass that entered through a Density face is then `lambda dx (g - (rho_0 + x_0)/2) +
//! J^noise_0`, the average of the old and new Fick transfers plus the noise, and
//! `mass' - mass = left + right` holds to unbiased round-off.
//!
//! **Reactions**: the degradation `-k2 rho` is taken at `theta = 1/2` like the
//! diffusion, half at each time level, so its new-level half `a = k2 dt / 2` sits in the
//! matrix, `((1 + a) I - h Lap) rho' = ((1 - a) I + h Lap) rho + k1 dt + noise`; the
//! creation `k1 dt` and the chemical Langevin noise `sqrt(dt (k1 + k2 max(0, rho)) / dx) xi`
//! (old state) go into the right-hand side. The write-back then subtracts `a x_i` as well.
//! With this choice the reaction part alone has the exact Poisson variance `rho / dx` at
//! any `dt`, as the diffusion part has (`(rho / dx) I` stays the stationary covariance of a
//! uniform state).
//!
//! **Ring** (periodic block): the seam face between the last and the first cell is an
//! ordinary face. Its old-level half transfer plus noise enters as a prescribed transfer
//! at both ends; the matrix is the Neumann matrix `T` plus `h w w^T`, `w = e_0 - e_{n-1}`,
//! solved by Sherman–Morrison with `z = T^{-1} w` kept from construction:
//! `x = y - h (w.y) / (1 + h w.z) z`, `y = T^{-1} r`; the write-back carries the
//! new-level seam transfer `h dx (x_{n-1} - x_0)` into cell 0 and out of the last cell.

use crate::noise::{face_noise, FaceMask};
use crate::params::Coeffs;
use crate::tridiagonal::Factor;
use ar_core::normal::fill_standard_normal;
use ar_core::Edge;
use rand::Rng;

/// Faces per chunk of bulk-drawn normals in the forward pass.
const CHUNK: usize = 128;

/// The Crank–Nicolson solver of one block: the factors of the four end-face-kind
/// combinations, built once, and the scratch of the two sweeps, so a step allocates
/// nothing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CrankNicolson {
    /// Indexed by [`combination`].
    factors: [Factor; 4],
    scratch: Vec<f64>,
    /// `h = lambda / 2`.
    h: f64,
    /// The combination the last step used (0 before the first step).
    last: usize,
    /// `(A^{-1})_{00}` and `(A^{-1})_{n-1,n-1}` of each combination's matrix `A`: the end
    /// cells' responses to a unit source in themselves.
    corner: [[f64; 2]; 4],
    /// A ring's `z = T^{-1} (e_0 - e_{n-1})` with the Neumann factor.
    ring: Option<Vec<f64>>,
    /// The implicit degradation half `a = k2 dt / 2`.
    decay: f64,
}

/// Index of the factor for the end-face kinds of `left` and `right`.
fn combination(left: Edge, right: Edge) -> usize {
    usize::from(matches!(left, Edge::Transfer(_)))
        | usize::from(matches!(right, Edge::Transfer(_))) << 1
}

impl CrankNicolson {
    /// The solver for `n >= 1` cells, `lambda = D dt / dx^2`, the implicit degradation
    /// half `a = k2 dt / 2`, and whether the block is a ring.
    pub(crate) fn new(n: usize, lambda: f64, a: f64, ring: bool) -> Self {
        let h = 0.5 * lambda;
        let factors = [0, 1, 2, 3].map(|c| Factor::crank_nicolson(n, h, a, c & 1 == 0, c & 2 == 0));
        let mut e = vec![0.0; n];
        let corner = [0, 1, 2, 3].map(|c| {
            [0, n - 1].map(|end| {
                e.fill(0.0);
                e[end] = 1.0;
                factors[c].solve(&mut e);
                e[end]
            })
        });
        let ring = ring.then(|| {
            let mut z = vec![0.0; n];
            z[0] += 1.0;
            z[n - 1] -= 1.0;
            factors[3].solve(&mut z);
            z
        });
        Self {
            factors,
            scratch: vec![0.0; n],
            h,
            last: 0,
            corner,
            ring,
            decay: a,
        }
    }

    /// The end cell's density change per unit mass of [`CrankNicolson::amend_transfer`] on
    /// `side` (`right`: the block's last cell), for the matrix of the last step.
    pub(crate) fn transfer_response(&self, right: bool, inv_dx: f64) -> f64 {
        self.corner[self.last][usize::from(right)] * inv_dx
    }

    /// Amend the last step by the extra mass `q` through its end face on `side` (`right`),
    /// which must have been a Transfer edge: `rho += A^{-1} e_end q / dx`, written back in
    /// conservative form (the source in the end cell plus the divergence of the new-level
    /// half Fick transfers of the change, `h dx (x_a - x_b)`, and `-h dx x_end` at a Density
    /// end), so that the mass changes by exactly `q` plus the returned far-end transfer.
    ///
    /// # Panics
    /// If the last step's end face on `side` was not a Transfer edge, or the block is a ring
    /// or decays (the amendment would need the Sherman–Morrison correction and the
    /// decay's books; `implicit-reflux` is refused for both by the system's validation).
    pub(crate) fn amend_transfer(&mut self, rho: &mut [f64], right: bool, q: f64, dx: f64) -> f64 {
        assert!(
            self.ring.is_none() && self.decay == 0.0,
            "amend_transfer: not built for a ring or a decaying block"
        );
        let c = self.last;
        let transfer_l = c & 1 == 1;
        let transfer_r = c & 2 == 2;
        assert!(
            if right { transfer_r } else { transfer_l },
            "amend_transfer: the last step's {} end was not a Transfer edge",
            if right { "right" } else { "left" }
        );
        let n = rho.len();
        let x = &mut self.scratch[..n];
        x.fill(0.0);
        let end = if right { n - 1 } else { 0 };
        x[end] = q / dx;
        self.factors[c].solve(x);
        let hd = self.h * dx;
        let inv_dx = 1.0 / dx;
        let f_first = if transfer_l { 0.0 } else { -hd * x[0] };
        let f_last = if transfer_r { 0.0 } else { hd * x[n - 1] };
        let mut f_left = f_first;
        for i in 0..n {
            let f = if i + 1 < n {
                hd * (x[i] - x[i + 1])
            } else {
                f_last
            };
            let src = if i == end { q * inv_dx } else { 0.0 };
            rho[i] += src + (f_left - f) * inv_dx;
            f_left = f;
        }
        // The other end face's change (mass into the block).
        if right {
            f_first
        } else {
            -f_last
        }
    }

    /// Advance `rho` (length `n`) one step. Returns the transfers into the block through the
    /// left and right end faces and the number of cells negative afterwards. With `REACT`,
    /// `react[i]` is the reaction part of the right-hand side of cell `i` (`k1 dt - a rho_i`
    /// plus its noise) and is overwritten by the cell's whole reaction change (that minus
    /// `a rho_i'`). A ring takes the seam transfer as a Transfer at both ends.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step<M: FaceMask, R: Rng + ?Sized, const REACT: bool>(
        &mut self,
        rho: &mut [f64],
        k: &Coeffs,
        mask: &M,
        left: Edge,
        right: Edge,
        react: &mut [f64],
        rng: &mut R,
    ) -> (f64, f64, u64) {
        self.last = combination(left, right);
        let factor = &self.factors[self.last];
        let ring = self.ring.as_deref();
        step::<M, R, REACT>(
            rho,
            &mut self.scratch,
            factor,
            k,
            mask,
            (left, right),
            (react, ring),
            rng,
        )
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step<M: FaceMask, R: Rng + ?Sized, const REACT: bool>(
    rho: &mut [f64],
    scratch: &mut [f64],
    factor: &Factor,
    k: &Coeffs,
    mask: &M,
    (left, right): (Edge, Edge),
    (react, ring): (&mut [f64], Option<&[f64]>),
    rng: &mut R,
) -> (f64, f64, u64) {
    let n = rho.len();
    let pivots = &factor.pivots()[..n];
    let y = &mut scratch[..n];
    let (hd, inv_dx, amp) = (k.half_lambda_dx, k.inv_dx, k.amp);
    let first_old = rho[0];

    let g_left0 = match left {
        Edge::Density(g) => {
            let noise = if mask.noisy(0) {
                face_noise(amp, g, first_old, rng)
            } else {
                0.0
            };
            hd * (2.0 * g - first_old) + noise
        }
        Edge::Transfer(t) => t,
    };

    // Forward: face i + 1, right-hand side of cell i, elimination of cell i.
    // When every face is noisy the interior faces' normals are drawn per chunk first (face
    // order, so the same draws and bits): the sampler then runs in its own tight loop
    // instead of inside the elimination's dependent chain.
    let mut g_left = g_left0;
    let mut y_prev = 0.0;
    let mut a = first_old;
    let mut xi = [0.0f64; CHUNK];
    let mut s = 1;
    while s < n {
        let len = CHUNK.min(n - s);
        if M::ALL {
            fill_standard_normal(rng, &mut xi[..len]);
        }
        for (t, &z) in xi[..len].iter().enumerate() {
            let i = s + t;
            let b = rho[i];
            let mut gf = hd * (a - b);
            if M::ALL {
                gf += amp * (a + b).max(0.0).sqrt() * z;
            } else if mask.noisy(i) {
                gf += face_noise(amp, a, b, rng);
            }
            let mut r = a + (g_left - gf) * inv_dx;
            if REACT {
                r += react[i - 1];
            }
            rho[i - 1] = r;
            let p = pivots[i - 1];
            y_prev = r * p.inv + p.h_inv * y_prev;
            y[i - 1] = y_prev;
            g_left = gf;
            a = b;
        }
        s += len;
    }
    let g_right = match right {
        Edge::Density(g) => {
            let noise = if mask.noisy(n) {
                face_noise(amp, a, g, rng)
            } else {
                0.0
            };
            hd * (a - 2.0 * g) + noise
        }
        Edge::Transfer(t) => -t,
    };
    let mut r = a + (g_left - g_right) * inv_dx;
    if REACT {
        r += react[n - 1];
    }
    rho[n - 1] = r;
    let p = pivots[n - 1];
    let mut x = r * p.inv + p.h_inv * y_prev;

    // Backward substitution into the scratch.
    y[n - 1] = x;
    for i in (0..n - 1).rev() {
        x = y[i] + pivots[i].h_inv * x;
        y[i] = x;
    }

    // A ring: Sherman–Morrison for the seam coupling h w w^T, w = e_0 - e_{n-1}.
    let mut f_seam = 0.0;
    if let Some(z) = ring {
        let h = hd * inv_dx;
        let c = h * (y[0] - y[n - 1]) / (1.0 + h * (z[0] - z[n - 1]));
        for (yi, zi) in y.iter_mut().zip(z) {
            *yi -= c * zi;
        }
        f_seam = hd * (y[n - 1] - y[0]);
    }

    // Conservative write-back: rho' = r + divergence of the new-level half Fick transfers
    // (minus the new-level degradation half).
    let f_first = match left {
        Edge::Density(_) => -hd * y[0],
        Edge::Transfer(_) => f_seam,
    };
    let f_last = match right {
        Edge::Density(_) => hd * y[n - 1],
        Edge::Transfer(_) => f_seam,
    };
    let ak = k.half_k2_dt;
    let mut f_left = f_first;
    let mut negative = 0u64;
    for i in 1..n {
        let f = hd * (y[i - 1] - y[i]);
        let mut new = rho[i - 1] + (f_left - f) * inv_dx;
        if REACT {
            new -= ak * y[i - 1];
            react[i - 1] -= ak * y[i - 1];
        }
        rho[i - 1] = new;
        negative += u64::from(new < 0.0);
        f_left = f;
    }
    let mut new = rho[n - 1] + (f_left - f_last) * inv_dx;
    if REACT {
        new -= ak * y[n - 1];
        react[n - 1] -= ak * y[n - 1];
    }
    rho[n - 1] = new;
    negative += u64::from(new < 0.0);

    let left_in = match left {
        Edge::Density(_) => g_left0 + f_first,
        Edge::Transfer(t) => t,
    };
    let right_in = match right {
        Edge::Density(_) => -(g_right + f_last),
        Edge::Transfer(t) => t,
    };
    (left_in, right_in, negative)
}
