//! The white face noise of the fluctuating diffusion equation (docs/algorithms.md).
//!
//! On face `f` between densities `a` (left) and `b` (right) of the *old* state the noise
//! carries `J^noise_f = sqrt(2 D dt / dx * max(0, (a + b)/2)) xi_f` particles left to right,
//! `xi_f ~ N(0, 1)`. With `amp = sqrt(D dt / dx)` this is `amp * sqrt(max(0, a + b)) * xi_f`,
//! one multiplication fewer in the hot loop.

use ar_core::normal::standard_normal;
use rand::Rng;

/// Which faces of a block carry noise: a monomorphised switch, so that a deterministic or
/// fully stochastic block pays no per-face branch.
pub(crate) trait FaceMask {
    /// Whether local face `f` is noisy (end faces are checked against their edge kind by the
    /// caller).
    fn noisy(&self, f: usize) -> bool;
    /// Every face is noisy (the steps then draw the interior faces' normals in bulk).
    const ALL: bool = false;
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
    const ALL: bool = true;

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
    let xi = standard_normal(rng);
    amp * (a + b).max(0.0).sqrt() * xi
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::normal::fill_standard_normal;
    use ar_core::seed::{stream, Component};
    use rand::RngCore;
    use rand_distr::StandardNormal;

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

    /// Bit-for-bit rand_distr's sampler, one at a time and in bulk, with the streams
    /// aligned afterwards (2e6 draws pass ~24000 wedge/base-layer paths and ~600 tails).
    #[test]
    fn normals_equal_rand_distr_draw_by_draw() {
        let mut a = stream(77, 0, Component::Other(6));
        let mut b = stream(77, 0, Component::Other(6));
        let mut buf = vec![0.0; 1000];
        for round in 0..2000 {
            let len = [0, 1, 7, 256, 999][round % 5];
            fill_standard_normal(&mut a, &mut buf[..len]);
            for &x in &buf[..len] {
                let y: f64 = b.sample(StandardNormal);
                assert_eq!(x.to_bits(), y.to_bits());
            }
            let x = standard_normal(&mut a);
            let y: f64 = b.sample(StandardNormal);
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
