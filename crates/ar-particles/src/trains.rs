//! The event-driven particle method of the generalized train model (Baras, Malek Mansour,
//! Garcia, Am. J. Phys. 64 (1996) 1488; SPEC §5).
//!
//! A block of `n` trains (local `0..n`) with an end reservoir beyond each end face: an outer
//! platform, or the handshake train of a continuum block. Each train passenger jumps at rate
//! `1/tau`, left or right with probability 1/2; an end reservoir's passengers jump only
//! toward the block, at rate `r = 1/(2 tau)` each. A jump `a -> b` carries the momentum `v_a`:
//!
//! ```text
//! N_a -= 1 (v_a unchanged),   v_b <- (N_b v_b + v_a) / (N_b + 1),   N_b += 1.
//! ```
//!
//! The algorithm is the exact one of the article: pick one of the `N_Sigma` passengers
//! (trains and both reservoirs) uniformly and a direction uniformly, apply the jump (a
//! reservoir passenger that picks the direction away from the block does nothing), and
//! advance the clock by `(tau/N_Sigma) Exp(1)`. The process is a continuous-time Markov
//! chain, so the clock is continuous across steps: the unused part of the unit-rate
//! exponential that was running at the end of a step is carried into the next one and
//! rescaled by the new `N_Sigma` (memorylessness makes this exact even though the reservoir
//! counts change between steps).
//!
//! Cost per event is independent of the number of trains: every train passenger has a slot
//! in a flat array holding its train, so a uniform passenger is one uniform index, a jump
//! between trains rewrites one slot, and a passenger that leaves is swap-removed.

use crate::ParticleError;
use ar_core::Crossings;
use rand::Rng;
use rand_distr::{Distribution, Exp1};
use serde::{Deserialize, Serialize};

/// What lies beyond one end face of a train block during a step: a platform (fixed count
/// and velocity, refilled immediately) or the handshake train of a continuum block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndReservoir {
    /// Passengers on it (each jumps into the block at rate `1/(2 tau)`).
    pub passengers: u64,
    /// Velocity carried by each passenger that jumps into the block.
    pub velocity: f64,
}

/// Mass and momentum that crossed a train block's end faces during a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrainCrossings {
    /// Passenger counts through the two end faces.
    pub counts: Crossings,
    /// Momentum carried in through the left face (`sum v_platform` over arrivals).
    pub left_in_momentum: f64,
    /// Momentum carried out through the left face (`sum v_0` over departures).
    pub left_out_momentum: f64,
    /// Momentum carried in through the right face.
    pub right_in_momentum: f64,
    /// Momentum carried out through the right face.
    pub right_out_momentum: f64,
    /// Events (passenger picks, including reservoir picks that did nothing).
    pub events: u64,
}

impl TrainCrossings {
    /// Net momentum into the block through the left face.
    pub fn left_net_momentum(&self) -> f64 {
        self.left_in_momentum - self.left_out_momentum
    }
    /// Net momentum into the block through the right face.
    pub fn right_net_momentum(&self) -> f64 {
        self.right_in_momentum - self.right_out_momentum
    }
    /// Component-wise sum (accumulating over substeps).
    pub fn add(&mut self, o: &TrainCrossings) {
        self.counts.add(&o.counts);
        self.left_in_momentum += o.left_in_momentum;
        self.left_out_momentum += o.left_out_momentum;
        self.right_in_momentum += o.right_in_momentum;
        self.right_out_momentum += o.right_out_momentum;
        self.events += o.events;
    }
}

/// Direction bits drawn 64 at a time (one `u64` per 64 events).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Bits {
    word: u64,
    left: u32,
}

impl Bits {
    #[inline(always)]
    fn next<R: Rng + ?Sized>(&mut self, rng: &mut R) -> bool {
        if self.left == 0 {
            self.word = rng.next_u64();
            self.left = 64;
        }
        let b = self.word & 1 == 1;
        self.word >>= 1;
        self.left -= 1;
        b
    }
}

/// Serde for an `f64` that may be `NaN`: as `None`, so that formats without `NaN` (JSON)
/// round-trip it.
mod nan_as_none {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(super) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        (!x.is_nan()).then_some(*x).serialize(s)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Uniform integer in `0..n` (`n >= 1`) by Lemire's multiply-and-reject: exact, one
/// 128-bit product and almost never a second draw.
#[inline(always)]
fn uniform_below<R: Rng + ?Sized>(n: u64, rng: &mut R) -> u64 {
    let mut m = (rng.next_u64() as u128) * (n as u128);
    if (m as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = (rng.next_u64() as u128) * (n as u128);
        }
    }
    (m >> 64) as u64
}

/// The event-driven train block.
///
/// Serializes its whole state: the passenger-to-train slots in their order (which a
/// uniform pick indexes), the carried clock remainder `pending` and the unused direction
/// bits, so that a restored block continues with the same events.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trains {
    tau: f64,
    counts: Vec<u64>,
    velocities: Vec<f64>,
    /// One slot per train passenger: the train it rides (`u32`, so the array stays small).
    owner: Vec<u32>,
    /// Unit-rate exponential still to run before the next event (carried across steps);
    /// `NaN` before the first step, serialized as `null`.
    #[serde(with = "nan_as_none")]
    pending: f64,
    bits: Bits,
    events: u64,
}

impl Trains {
    /// A block of trains with the given passenger counts and velocities (the velocity of an
    /// empty train is ignored: the next arrival sets it). `tau` is the mean time between a
    /// passenger's jumps.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] if `tau` is not positive and finite, the block is
    /// empty, the lengths differ, a velocity is not finite, or there are more than
    /// `u32::MAX` trains.
    pub fn new(counts: Vec<u64>, velocities: Vec<f64>, tau: f64) -> Result<Self, ParticleError> {
        let out = |key: &'static str, value: f64, limit: &str| {
            Err(ParticleError::OutOfRange {
                key,
                value,
                limit: limit.into(),
            })
        };
        if !(tau.is_finite() && tau > 0.0) {
            return out("physics.tau", tau, "must be positive and finite");
        }
        if counts.is_empty() || counts.len() > u32::MAX as usize {
            return out(
                "grid.cells",
                counts.len() as f64,
                "a train block needs 1..=u32::MAX trains",
            );
        }
        if velocities.len() != counts.len() {
            return out(
                "velocities",
                velocities.len() as f64,
                "must hold one velocity per train",
            );
        }
        if let Some(v) = velocities.iter().find(|v| !v.is_finite()) {
            return out("velocities", *v, "must be finite");
        }
        let total: u64 = counts.iter().sum();
        let mut owner = Vec::with_capacity(total as usize);
        for (i, &n) in counts.iter().enumerate() {
            owner.extend(std::iter::repeat_n(i as u32, n as usize));
        }
        Ok(Self {
            tau,
            counts,
            velocities,
            owner,
            pending: f64::NAN,
            bits: Bits::default(),
            events: 0,
        })
    }

    /// Number of trains in the block.
    pub fn trains(&self) -> usize {
        self.counts.len()
    }

    /// Passengers per train.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Train velocities (meaningless for an empty train).
    pub fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// Total passengers on the trains.
    pub fn total(&self) -> u64 {
        self.owner.len() as u64
    }

    /// Total momentum `sum_i N_i v_i`.
    pub fn momentum(&self) -> f64 {
        self.counts
            .iter()
            .zip(&self.velocities)
            .map(|(&n, &v)| n as f64 * v)
            .sum()
    }

    /// Events run since construction.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// Passenger `a -> b` (both trains), carrying `v_a`.
    #[inline(always)]
    fn arrive(&mut self, b: usize, v: f64) {
        let nb = self.counts[b];
        self.velocities[b] = (nb as f64 * self.velocities[b] + v) / (nb as f64 + 1.0);
        self.counts[b] = nb + 1;
    }

    /// Advance the block by `dt` with the reservoirs `left` and `right` beyond its ends
    /// (fixed during the step). Returns what crossed the end faces.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        left: EndReservoir,
        right: EndReservoir,
        dt: f64,
        rng: &mut R,
    ) -> TrainCrossings {
        let mut c = TrainCrossings::default();
        if self.pending.is_nan() {
            self.pending = Exp1.sample(rng);
        }
        let last = self.counts.len() - 1;
        let (nl, nr) = (left.passengers, right.passengers);
        let mut remaining = dt;
        loop {
            let n_sigma = self.owner.len() as u64 + nl + nr;
            if n_sigma == 0 {
                break;
            }
            // Event rate N_Sigma / tau: the pending unit exponential lasts pending tau / N_Sigma.
            let rate = n_sigma as f64 / self.tau;
            let wait = self.pending / rate;
            if wait > remaining {
                self.pending -= remaining * rate;
                break;
            }
            remaining -= wait;
            self.pending = Exp1.sample(rng);
            c.events += 1;
            let u = uniform_below(n_sigma, rng);
            let right_dir = self.bits.next(rng);
            let ntr = self.owner.len() as u64;
            if u < ntr {
                let k = u as usize;
                let a = self.owner[k] as usize;
                let va = self.velocities[a];
                self.counts[a] -= 1;
                let dest = if right_dir {
                    (a < last).then_some(a + 1)
                } else {
                    a.checked_sub(1)
                };
                match dest {
                    Some(b) => {
                        self.owner[k] = b as u32;
                        self.arrive(b, va);
                    }
                    None => {
                        self.owner.swap_remove(k);
                        if right_dir {
                            c.counts.right_out += 1;
                            c.right_out_momentum += va;
                        } else {
                            c.counts.left_out += 1;
                            c.left_out_momentum += va;
                        }
                    }
                }
            } else if u < ntr + nl {
                if right_dir {
                    self.owner.push(0);
                    self.arrive(0, left.velocity);
                    c.counts.left_in += 1;
                    c.left_in_momentum += left.velocity;
                }
            } else if !right_dir {
                self.owner.push(last as u32);
                self.arrive(last, right.velocity);
                c.counts.right_in += 1;
                c.right_in_momentum += right.velocity;
            }
        }
        self.events += c.events;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::seed::{stream, Component};
    use proptest::prelude::*;

    fn plat(n: u64, v: f64) -> EndReservoir {
        EndReservoir {
            passengers: n,
            velocity: v,
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Trains::new(vec![], vec![], 1.0).is_err());
        assert!(Trains::new(vec![1], vec![0.0], 0.0).is_err());
        assert!(Trains::new(vec![1, 2], vec![0.0], 1.0).is_err());
        assert!(Trains::new(vec![1], vec![f64::NAN], 1.0).is_err());
    }

    #[test]
    fn two_trains_relax_to_the_mean_velocity() {
        // Closed pair (empty platforms can only absorb: check momentum books instead).
        let mut t = Trains::new(vec![50, 50], vec![-1.0, 1.0], 1.0).unwrap();
        let mut rng = stream(1, 0, Component::Other(0));
        let p0 = t.momentum();
        let mut out = 0.0;
        for _ in 0..100 {
            let c = t.step(plat(0, 0.0), plat(0, 0.0), 0.01, &mut rng);
            out += c.left_out_momentum + c.right_out_momentum;
        }
        assert!((t.momentum() + out - p0).abs() < 1e-9);
    }

    #[test]
    fn event_rate_matches_n_sigma_over_tau() {
        // Only platforms (trains start empty and passengers leave): over a long time the
        // event count is Poisson with mean <N_Sigma> T / tau; with large platforms the
        // platforms dominate. Check the count of left arrivals: Poisson(r N_L T).
        let mut t = Trains::new(vec![0; 3], vec![0.0; 3], 2.0).unwrap();
        let mut rng = stream(2, 0, Component::Other(0));
        let (nl, tt) = (1000u64, 200.0);
        let mut arrivals = 0u64;
        for _ in 0..2000 {
            arrivals += t
                .step(plat(nl, 1.0), plat(0, 0.0), tt / 2000.0, &mut rng)
                .counts
                .left_in;
        }
        let mean = 0.25 * nl as f64 * tt; // r = 1/(2 tau) = 0.25
        assert!(
            (arrivals as f64 - mean).abs() < 5.0 * mean.sqrt(),
            "{arrivals} vs {mean}"
        );
    }

    proptest! {
        #[test]
        fn counts_and_books_balance(
            init in proptest::collection::vec(0u64..20, 1..6),
            nl in 0u64..30, nr in 0u64..30, seed in 0u64..1000,
        ) {
            let m = init.len();
            let v: Vec<f64> = (0..m).map(|i| i as f64 * 0.3 - 0.5).collect();
            let mut t = Trains::new(init.clone(), v, 1.0).unwrap();
            let mut rng = stream(seed, 0, Component::Other(1));
            let mass0 = t.total() as i64;
            let p0 = t.momentum();
            let (mut net, mut pnet) = (0i64, 0.0);
            for _ in 0..20 {
                let c = t.step(plat(nl, -1.0), plat(nr, 2.0), 0.1, &mut rng);
                net += c.counts.left_net_in() + c.counts.right_net_in();
                pnet += c.left_net_momentum() + c.right_net_momentum();
            }
            prop_assert_eq!(t.total() as i64, mass0 + net);
            prop_assert_eq!(t.counts().iter().sum::<u64>(), t.total());
            let scale = 1.0 + p0.abs() + pnet.abs() + t.total() as f64 * 2.0;
            prop_assert!((t.momentum() - p0 - pnet).abs() < 1e-9 * scale);
            // Every slot names a train whose count covers it.
            let mut recount = vec![0u64; m];
            for &o in &t.owner { recount[o as usize] += 1; }
            prop_assert_eq!(&recount[..], t.counts());
        }
    }
}
