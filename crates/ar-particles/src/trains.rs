//! The event-driven particle method of the generalized train model (Baras, Malek Mansour,
//! Garcia, Am. J. Phys. 64 (1996) 1488; docs/models.md).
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
//! The algorithm is exact (the article's, without its idle picks): every train passenger
//! counts two units of rate (one per direction), every reservoir passenger one (its jump
//! toward the block), `W = 2 N_trains + N_L + N_R` units each of rate `1/(2 tau)`. An event
//! picks one of the `W` units uniformly and applies its jump, and the clock advances by
//! `(2 tau / W) Exp(1)`. The article picks one of the `N_Sigma` passengers and a direction
//! and lets a reservoir passenger that picks the direction away from the block do nothing;
//! dropping those idle picks leaves the same jump process (each jump has the same rate) and
//! removes a coin flip from every reservoir event. The process is a continuous-time Markov
//! chain, so the clock is continuous across steps: the unused part of the unit-rate
//! exponential that was running at the end of a step is carried into the next one and
//! rescaled by the new `W` (memorylessness makes this exact even though the reservoir
//! counts change between steps).
//!
//! Cost per event is independent of the number of trains: every train passenger has a slot
//! in a flat array holding its train, so a uniform unit is one uniform index (slot `u / 2`,
//! direction `u % 2`), a jump between trains rewrites one slot, and a passenger that leaves
//! is swap-removed.
//!
//! The event loop is built for the common event, a train passenger moving to a neighbouring
//! train: two random words (the exponential and the uniform index), one division (the
//! velocity average), no call. `2 tau / W` is kept and only recomputed when `W` changes (a
//! passenger entering or leaving the trains); the rarer boundary events have no branch on
//! their side or direction. A fully branch-free event was tried and dropped: it took more
//! instructions (~150 against ~90 per event) and chains every event on the previous one
//! through the passenger count, which the predicted branches here do not.

use crate::ParticleError;
use ar_core::exp::standard_exponential;
use ar_core::{Crossings, Fill, MassMomentum, ParticleMethod, Side, TrainState};
use rand::Rng;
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
    pub counts: Crossings<u64>,
    /// Momentum carried in through the left face (`sum v_platform` over arrivals).
    pub left_in_momentum: f64,
    /// Momentum carried out through the left face (`sum v_0` over departures).
    pub left_out_momentum: f64,
    /// Momentum carried in through the right face.
    pub right_in_momentum: f64,
    /// Momentum carried out through the right face.
    pub right_out_momentum: f64,
    /// Events (jumps).
    pub events: u64,
}

/// How a train block fills what lies beyond one of its ends from the state the coupler
/// passes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EndFill {
    /// An outer platform: exactly its (whole) number of passengers, no draw.
    Platform,
    /// A handshake train: `fill.sample(n)` passengers from the continuum train's `n`.
    Handshake(Fill),
}

impl EndFill {
    fn reservoir<R: Rng + ?Sized>(self, s: TrainState, rng: &mut R) -> EndReservoir {
        EndReservoir {
            passengers: match self {
                EndFill::Platform => s.passengers as u64,
                EndFill::Handshake(fill) => fill.sample(s.passengers, rng),
            },
            velocity: s.velocity,
        }
    }
}

impl TrainCrossings {
    /// Counts and carried momenta as amounts of (mass, momentum).
    pub fn amounts(&self) -> Crossings<MassMomentum> {
        let k = &self.counts;
        let q = |n: u64, p: f64| MassMomentum::new(n as f64, p);
        Crossings {
            left_in: q(k.left_in, self.left_in_momentum),
            left_out: q(k.left_out, self.left_out_momentum),
            right_in: q(k.right_in, self.right_in_momentum),
            right_out: q(k.right_out, self.right_out_momentum),
        }
    }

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
/// uniform pick indexes) and the carried clock remainder `pending`, so that a restored
/// block continues with the same events.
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
    events: u64,
    /// The step of [`ParticleMethod::step`] (`NaN` until [`Trains::with_step`]).
    #[serde(with = "nan_as_none")]
    dt: f64,
    /// How the two ends are filled in [`ParticleMethod::step`].
    ends: [EndFill; 2],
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
            return out("tau", tau, "must be positive and finite");
        }
        if counts.is_empty() || counts.len() > u32::MAX as usize {
            return out(
                "cells",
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
            events: 0,
            dt: f64::NAN,
            ends: [EndFill::Platform; 2],
        })
    }

    /// Set the step and the end fills that [`ParticleMethod::step`] uses.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] if `dt` is not positive and finite.
    pub fn with_step(mut self, dt: f64, ends: [EndFill; 2]) -> Result<Self, ParticleError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ParticleError::OutOfRange {
                key: "dt",
                value: dt,
                limit: "must be positive and finite".into(),
            });
        }
        self.dt = dt;
        self.ends = ends;
        Ok(self)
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

    /// Advance the block by `dt` with the reservoirs `left` and `right` beyond its ends
    /// (fixed during the step). Returns what crossed the end faces.
    pub fn advance<R: Rng + ?Sized>(
        &mut self,
        left: EndReservoir,
        right: EndReservoir,
        dt: f64,
        rng: &mut R,
    ) -> TrainCrossings {
        if self.pending.is_nan() {
            self.pending = standard_exponential(rng);
        }
        let n = self.counts.len();
        let last = n - 1;
        let (nl, nr) = (left.passengers, right.passengers);
        let tau = self.tau;
        // Local slices: their pointers stay in registers (stores through them cannot move
        // the fields of `self`).
        let counts = &mut self.counts[..n];
        let vel = &mut self.velocities[..n];
        let owner = &mut self.owner;
        let mut events = 0u64;
        let mut pending = self.pending;
        let mut remaining = dt;
        // Departures and arrivals [left, right], indexed by side rather than branched on:
        // the side of a boundary event is a coin flip.
        let (mut outs, mut out_p, mut ins) = ([0u64; 2], [0.0f64; 2], [0u64; 2]);
        let ends = [(0, left.velocity), (last, right.velocity)];
        let mut units = 2 * owner.len() as u64 + nl + nr;
        // The pending unit exponential lasts pending 2 tau / W.
        let mut scale = 2.0 * tau / units as i64 as f64;
        'step: while units > 0 {
            // Moves between trains until the next boundary event: the slots are a plain
            // slice here (pointer and length stay in registers).
            let slots = &mut owner[..];
            let ntr2 = 2 * slots.len() as u64;
            let u = loop {
                let wait = pending * scale;
                if wait > remaining {
                    pending -= remaining / scale;
                    break 'step;
                }
                remaining -= wait;
                pending = standard_exponential(rng);
                events += 1;
                let u = uniform_below(units, rng);
                if u < ntr2 {
                    let k = (u >> 1) as usize;
                    let a = slots[k] as usize;
                    let b = (a + 2 * (u & 1) as usize).wrapping_sub(1);
                    if b < n {
                        let va = vel[a];
                        counts[a] -= 1;
                        slots[k] = b as u32;
                        arrive(counts, vel, b, va);
                        continue;
                    }
                }
                break u;
            };
            // A passenger leaves through an end face, or one joins from a reservoir.
            if u < ntr2 {
                let (k, right_dir) = ((u >> 1) as usize, (u & 1) as usize);
                let a = owner.swap_remove(k) as usize;
                let va = vel[a];
                counts[a] -= 1;
                outs[right_dir] += 1;
                out_p[right_dir] += va;
            } else {
                let side = (u >= ntr2 + nl) as usize;
                let (b, v) = ends[side];
                owner.push(b as u32);
                arrive(counts, vel, b, v);
                ins[side] += 1;
            }
            units = 2 * owner.len() as u64 + nl + nr;
            scale = 2.0 * tau / units as i64 as f64;
        }
        let ([left_out, right_out], [left_in, right_in]) = (outs, ins);
        let [left_out_p, right_out_p] = out_p;
        self.pending = pending;
        self.events += events;
        TrainCrossings {
            counts: Crossings {
                left_in,
                left_out,
                right_in,
                right_out,
            },
            left_in_momentum: left_in as f64 * left.velocity,
            left_out_momentum: left_out_p,
            right_in_momentum: right_in as f64 * right.velocity,
            right_out_momentum: right_out_p,
            events,
        }
    }
}

impl ParticleMethod for Trains {
    type Q = MassMomentum;

    fn cells(&self) -> usize {
        self.counts.len()
    }

    /// Trains are unit-spaced.
    fn dx(&self) -> f64 {
        1.0
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn total(&self) -> u64 {
        self.owner.len() as u64
    }

    fn content(&self) -> MassMomentum {
        MassMomentum::new(self.total() as f64, self.momentum())
    }

    fn end_state(&self, side: Side) -> TrainState {
        let i = match side {
            Side::Left => 0,
            Side::Right => self.counts.len() - 1,
        };
        TrainState::platform(self.counts[i] as f64, self.velocities[i])
    }

    /// Passengers into `out[i]`, velocities into `out[stride + i]`; `false` if a train is
    /// empty.
    fn observe(&self, out: &mut [f64], stride: usize) -> bool {
        let mut ok = true;
        for (i, (&c, &u)) in self.counts.iter().zip(&self.velocities).enumerate() {
            out[i] = c as f64;
            out[stride + i] = u;
            ok &= c > 0;
        }
        ok
    }

    /// Fill the ends by their [`EndFill`] (left, then right) and advance by `dt`.
    fn step<R: Rng + ?Sized>(
        &mut self,
        left: TrainState,
        right: TrainState,
        rng: &mut R,
    ) -> Crossings<MassMomentum> {
        let el = self.ends[0].reservoir(left, rng);
        let er = self.ends[1].reservoir(right, rng);
        self.advance(el, er, self.dt, rng).amounts()
    }
}

/// Passenger into train `b` carrying `v`: `v_b <- (N_b v_b + v) / (N_b + 1)`, `N_b += 1`.
#[inline(always)]
fn arrive(counts: &mut [u64], vel: &mut [f64], b: usize, v: f64) {
    let nb = counts[b];
    let nbf = nb as i64 as f64;
    vel[b] = (nbf * vel[b] + v) / (nbf + 1.0);
    counts[b] = nb + 1;
}

#[cfg(test)]
mod tests;
