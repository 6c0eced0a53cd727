//! The white face noise of the fluctuating diffusion equation (SPEC §3).
//!
//! On face `f` between densities `a` (left) and `b` (right) of the *old* state the noise
//! carries `J^noise_f = sqrt(2 D dt / dx * max(0, (a + b)/2)) xi_f` particles left to right,
//! `xi_f ~ N(0, 1)`. With `amp = sqrt(D dt / dx)` this is `amp * sqrt(max(0, a + b)) * xi_f`,
//! one multiplication fewer in the hot loop.

use rand::Rng;
use rand_distr::StandardNormal;

/// Which faces of a block carry noise: a monomorphised switch, so that a deterministic or
/// fully stochastic block pays no per-face branch.
pub(crate) trait FaceMask {
    /// Whether local face `f` is noisy (end faces are checked against their edge kind by the
    /// caller).
    fn noisy(&self, f: usize) -> bool;
}

/// No face is noisy (Fick's law only; no random draws).
pub(crate) struct NoFaces;
/// Every face is noisy.
pub(crate) struct AllFaces;
/// An explicit per-face mask (half-stochastic blocks).
pub(crate) struct SomeFaces<'a>(pub &'a [bool]);

impl FaceMask for NoFaces {
    #[inline(always)]
    fn noisy(&self, _: usize) -> bool {
        false
    }
}

impl FaceMask for AllFaces {
    #[inline(always)]
    fn noisy(&self, _: usize) -> bool {
        true
    }
}

impl FaceMask for SomeFaces<'_> {
    #[inline(always)]
    fn noisy(&self, f: usize) -> bool {
        self.0[f]
    }
}

/// The mask kind of a block, chosen once at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MaskKind {
    /// Every flag false.
    None,
    /// Every flag true.
    All,
    /// Mixed flags.
    Some,
}

impl MaskKind {
    pub(crate) fn of(noisy: &[bool]) -> Self {
        if noisy.iter().all(|&b| !b) {
            MaskKind::None
        } else if noisy.iter().all(|&b| b) {
            MaskKind::All
        } else {
            MaskKind::Some
        }
    }
}

/// One face's noise transfer `amp * sqrt(max(0, a + b)) * xi` with `amp = sqrt(D dt / dx)`.
///
/// Always draws exactly one standard normal, also when the clamped mean density is zero, so
/// that the stream stays aligned with the faces whatever the state.
#[inline(always)]
pub(crate) fn face_noise<R: Rng + ?Sized>(amp: f64, a: f64, b: f64, rng: &mut R) -> f64 {
    let xi: f64 = rng.sample(StandardNormal);
    amp * (a + b).max(0.0).sqrt() * xi
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::seed::{stream, Component};

    #[test]
    fn mask_kinds() {
        assert_eq!(MaskKind::of(&[false, false]), MaskKind::None);
        assert_eq!(MaskKind::of(&[true, true]), MaskKind::All);
        assert_eq!(MaskKind::of(&[true, false]), MaskKind::Some);
    }

    #[test]
    fn noise_is_clamped_and_scaled() {
        let mut r1 = stream(3, 0, Component::Other(0));
        let mut r2 = stream(3, 0, Component::Other(0));
        // A negative mean density gives zero amplitude but still consumes one draw.
        assert_eq!(face_noise(2.0, -5.0, 1.0, &mut r1), 0.0);
        let _: f64 = r2.sample(StandardNormal);
        let xi: f64 = r2.sample(StandardNormal);
        let j = face_noise(2.0, 3.0, 1.0, &mut r1);
        assert_eq!(j, 2.0 * 2.0 * xi);
    }
}
