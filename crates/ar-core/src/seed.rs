//! Seeding: one portable generator, one independent stream per replica and component.
//!
//! `StdRng` and `SmallRng` may change between `rand` releases, so the workspace names a
//! concrete generator, [`Xoshiro256PlusPlus`], and derives each stream's 256-bit state from
//! `(master seed, replica, component)` through SplitMix64. The same seed gives the same bits
//! on any machine and for any thread count, because a replica's stream never depends on
//! which thread runs it.

use rand::SeedableRng;
pub use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// The workspace's random generator. Its state (four `u64`) serializes exactly (the
/// `serde` feature of `rand_xoshiro`), so a checkpointed stream resumes with the same bits.
pub type SimRng = Xoshiro256PlusPlus;

/// Which part of a run a stream feeds: separate parts never share a stream, so adding
/// draws to one part does not shift the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Component {
    /// Initial state.
    Initial,
    /// Particle moves, reservoir and handshake fills.
    Particles,
    /// Continuum noise.
    Continuum,
    /// Anything else a caller needs (tests, examples).
    Other(u32),
}

impl Component {
    fn code(self) -> u64 {
        match self {
            Component::Initial => 1,
            Component::Particles => 2,
            Component::Continuum => 3,
            Component::Other(k) => 0x1000 + k as u64,
        }
    }
}

/// SplitMix64 step (Steele, Lea, Flood 2014): a bijective mixer used only to spread seeds.
pub fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream for `(seed, replica, component)`.
pub fn stream(seed: u64, replica: u64, component: Component) -> SimRng {
    let mut x = seed;
    let a = splitmix64(&mut x);
    let mut y = a ^ replica.wrapping_mul(0xD2B7_4407_B1CE_6E93);
    let b = splitmix64(&mut y);
    let mut z = b ^ component.code().wrapping_mul(0xCA5A_8263_9512_1157);
    let mut bytes = [0u8; 32];
    for chunk in bytes.chunks_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut z).to_le_bytes());
    }
    SimRng::from_seed(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn streams_are_pinned_and_distinct() {
        let mut a = stream(1, 0, Component::Particles);
        let mut b = stream(1, 1, Component::Particles);
        let mut c = stream(1, 0, Component::Continuum);
        let (x, y, z) = (a.next_u64(), b.next_u64(), c.next_u64());
        assert_ne!(x, y);
        assert_ne!(x, z);
        // Value stability: these bits are part of the reproducibility contract.
        let mut again = stream(1, 0, Component::Particles);
        assert_eq!(again.next_u64(), x);
        assert_eq!(x, PINNED);
    }
    const PINNED: u64 = 6_690_520_796_752_571_232;
}
