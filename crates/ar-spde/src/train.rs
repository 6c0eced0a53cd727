//! The train model's continuum: passengers `n_i` and momentum `p_i = n_i v_i` per train,
//! advanced by the article's explicit directional-flux scheme (its equation (2); docs/models.md).
//!
//! Across each face `f` between a left source `a` and a right source `b` (cells of the
//! block, or what lies beyond an end face) one step of `dt` moves
//!
//! ```text
//! J_right = r dt n_a + sqrt(r dt max(n_a, 0)) xi_1,
//! J_left  = r dt n_b + sqrt(r dt max(n_b, 0)) xi_2,      r = 1/(2 tau),  xi ~ N(0,1) iid,
//! F_f = J_right - J_left,    G_f = v_a J_right - v_b J_left        (G = v F),
//! n_i += F_i - F_{i+1},      p_i += G_i - G_{i+1},
//! ```
//!
//! with the noise terms only on noisy faces (`stochastic`; none for `deterministic`; some
//! for the half-stochastic stand-in). `v = p/n`; a source with `n <= 0` carries no momentum
//! (`v := 0`) and is counted. Explicit only: `dt <= tau`, so that a train never sends more
//! than its passengers (`2 r dt <= 1`).

use crate::SpdeError;
use ar_core::normal::fill_standard_normal;
use ar_core::{ContinuumMethod, Edge, MassMomentum, TrainState};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// What lies beyond one end face of a train continuum block during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainEdge {
    /// A platform (or a ghost platform: the particle train next to the interface): it
    /// sends `r dt passengers` (plus noise on a noisy face) carrying `velocity`, and
    /// receives what the end train sends.
    Platform {
        /// Passengers on it.
        passengers: f64,
        /// Velocity of its passengers.
        velocity: f64,
    },
    /// The net mass and momentum that entered the block through this face during the
    /// step, prescribed by the coupler (the particle transfer of flux coupling).
    Transfer {
        /// Net passengers into the block.
        mass: f64,
        /// Net momentum into the block.
        momentum: f64,
    },
}

/// Mass and momentum that entered a block through its end faces during one step
/// (negative: left it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrainTransfer {
    /// Mass in through the left end face (`F_0`).
    pub left_mass: f64,
    /// Momentum in through the left end face (`G_0`).
    pub left_momentum: f64,
    /// Mass in through the right end face (`-F_n`).
    pub right_mass: f64,
    /// Momentum in through the right end face (`-G_n`).
    pub right_momentum: f64,
}

/// A block of continuum trains.
///
/// Serializes its whole state (the normals buffer is scratch, refilled every step).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainContinuum {
    rdt: f64,
    dt: f64,
    n: Vec<f64>,
    p: Vec<f64>,
    noisy: Vec<bool>,
    #[serde(skip)]
    normals: Vec<f64>,
    negative_events: u64,
    empty_sources: u64,
}

impl TrainContinuum {
    /// A block with initial passengers `n`, momenta `p`, jump time `tau`, step `dt` and one
    /// noise flag per local face (`n.len() + 1`; global face numbers via
    /// `Layout::face_is_noisy`).
    ///
    /// # Errors
    /// [`SpdeError`] if the block is empty, lengths differ, a value is not finite, `tau` or
    /// `dt` is not positive, or `dt > tau` (the explicit bound, `lambda = dt/(2 tau) <= 1/2`).
    pub fn new(
        n: Vec<f64>,
        p: Vec<f64>,
        tau: f64,
        dt: f64,
        noisy: Vec<bool>,
    ) -> Result<Self, SpdeError> {
        let cells = n.len();
        if cells == 0 {
            return Err(SpdeError::NoCells);
        }
        for (key, value) in [("tau", tau), ("dt", dt)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SpdeError::NotPositive { key, value });
            }
        }
        if dt > tau {
            return Err(SpdeError::ExplicitUnstable {
                dt,
                dt_max: tau,
                lambda: dt / (2.0 * tau),
            });
        }
        if p.len() != cells {
            return Err(SpdeError::InitialLength {
                cells,
                got: p.len(),
            });
        }
        if noisy.len() != cells + 1 {
            return Err(SpdeError::NoiseMaskLength {
                cells,
                got: noisy.len(),
            });
        }
        if let Some((cell, &value)) = n.iter().chain(&p).enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SpdeError::NonFiniteInitial {
                cell: cell % cells,
                value,
            });
        }
        Ok(Self {
            rdt: 0.5 / tau * dt,
            dt,
            n,
            p,
            noisy,
            normals: vec![0.0; 2 * (cells + 1)],
            negative_events: 0,
            empty_sources: 0,
        })
    }

    /// Number of trains in the block.
    pub fn cells(&self) -> usize {
        self.n.len()
    }

    /// The step `dt`.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Passengers per train `n_i`.
    pub fn passengers(&self) -> &[f64] {
        &self.n
    }

    /// Momentum per train `p_i`.
    pub fn momenta(&self) -> &[f64] {
        &self.p
    }

    /// Velocity `v_i = p_i / n_i` (`0` for `n_i <= 0`).
    pub fn velocity(&self, i: usize) -> f64 {
        if self.n[i] > 0.0 {
            self.p[i] / self.n[i]
        } else {
            0.0
        }
    }

    /// Total mass `sum n_i`.
    pub fn mass(&self) -> f64 {
        self.n.iter().sum()
    }

    /// Total momentum `sum p_i`.
    pub fn momentum(&self) -> f64 {
        self.p.iter().sum()
    }

    /// Trains found with `n_i < 0` after a step, summed over steps.
    pub fn negative_events(&self) -> u64 {
        self.negative_events
    }

    /// Directional fluxes whose source had `n <= 0` (carried velocity set to 0).
    pub fn empty_source_events(&self) -> u64 {
        self.empty_sources
    }

    /// Advance one step with `left` and `right` beyond the end faces. Returns what entered
    /// the block through them.
    ///
    /// One pass over the faces: the right source of face `f` (train `f`, its velocity and
    /// noise amplitude computed once) is the left source of face `f + 1`, and train `f - 1` is updated as
    /// soon as both of its faces are known.
    pub fn advance<R: Rng + ?Sized>(
        &mut self,
        left: TrainEdge,
        right: TrainEdge,
        rng: &mut R,
    ) -> TrainTransfer {
        let m = self.cells();
        let rdt = self.rdt;
        // The step's normals in one fill (same order as one at a time: face by face, the
        // rightward flux first), so that the generator stays in registers while drawing.
        let is_transfer = |e: TrainEdge| matches!(e, TrainEdge::Transfer { .. });
        let noisy_faces = self.noisy.iter().filter(|&&x| x).count()
            - (self.noisy[0] && is_transfer(left)) as usize
            - (self.noisy[m] && is_transfer(right)) as usize;
        self.normals.resize(2 * (m + 1), 0.0); // allocates only after deserializing
        fill_standard_normal(rng, &mut self.normals[..2 * noisy_faces]);
        let mut xi = self.normals.iter();
        let (n, p, noisy) = (&mut self.n[..m], &mut self.p[..m], &self.noisy[..m + 1]);
        // A source: (n, v, noise amplitude sqrt(r dt max(n, 0))), each computed once.
        let source = |n: f64, v: f64| (n, v, (rdt * n.max(0.0)).sqrt());
        let platform = |e: TrainEdge| match e {
            TrainEdge::Platform {
                passengers,
                velocity,
            } => source(passengers, velocity),
            TrainEdge::Transfer { .. } => (0.0, 0.0, 0.0),
        };
        // Directional flux `r dt n + noise` from a source.
        let mut directional = |(n, _, amp): (f64, f64, f64), noisy: bool| {
            let mut j = rdt * n;
            if noisy {
                j += amp * xi.next().expect("one normal per noisy directional flux");
            }
            j
        };
        // The left source of the current face, and the flux through the last one.
        let mut a = platform(left);
        let mut prev = (0.0, 0.0);
        let mut out = TrainTransfer::default();
        let (mut empties, mut negatives) = (0u64, 0u64);
        for f in 0..=m {
            let b = if f < m {
                let nb = n[f];
                source(nb, if nb > 0.0 { p[f] / nb } else { 0.0 })
            } else {
                platform(right)
            };
            let edge = if f == 0 {
                Some(left)
            } else if f == m {
                Some(right)
            } else {
                None
            };
            let flux = match edge {
                Some(TrainEdge::Transfer { mass, momentum }) => {
                    if f == 0 {
                        (mass, momentum)
                    } else {
                        (-mass, -momentum)
                    }
                }
                _ => {
                    // A train with n <= 0 sends no momentum (v = 0); platforms are not counted.
                    empties += (f > 0 && a.0 <= 0.0) as u64 + (f < m && b.0 <= 0.0) as u64;
                    let jr = directional(a, noisy[f]);
                    let jl = directional(b, noisy[f]);
                    (jr - jl, a.1 * jr - b.1 * jl)
                }
            };
            if f == 0 {
                out.left_mass = flux.0;
                out.left_momentum = flux.1;
            } else {
                let i = f - 1;
                n[i] += prev.0 - flux.0;
                p[i] += prev.1 - flux.1;
                negatives += (n[i] < 0.0) as u64;
            }
            prev = flux;
            a = b;
        }
        out.right_mass = -prev.0;
        out.right_momentum = -prev.1;
        self.empty_sources += empties;
        self.negative_events += negatives;
        out
    }
}

impl ContinuumMethod for TrainContinuum {
    type Q = MassMomentum;

    fn cells(&self) -> usize {
        self.n.len()
    }

    /// Trains are unit-spaced.
    fn dx(&self) -> f64 {
        1.0
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn state(&self, i: usize) -> TrainState {
        TrainState::from_momentum(self.n[i], self.p[i])
    }

    /// Add passengers and momentum to train `i` (a reflux correction).
    ///
    /// # Panics
    /// If `i` is out of range.
    #[track_caller]
    fn add(&mut self, i: usize, q: MassMomentum) {
        self.n[i] += q.mass;
        self.p[i] += q.momentum;
    }

    fn content(&self) -> MassMomentum {
        MassMomentum::new(self.mass(), self.momentum())
    }

    /// Passengers into `out[i]`, velocities into `out[stride + i]`; `false` if a train has
    /// `n_i <= 0`.
    fn observe(&self, out: &mut [f64], stride: usize) -> bool {
        let mut ok = true;
        for (i, &n) in self.n.iter().enumerate() {
            out[i] = n;
            out[stride + i] = self.velocity(i);
            ok &= n > 0.0;
        }
        ok
    }

    /// [`TrainContinuum::advance`] with the edge states as platforms.
    fn step<R: Rng + ?Sized>(
        &mut self,
        left: Edge<MassMomentum>,
        right: Edge<MassMomentum>,
        rng: &mut R,
    ) -> (MassMomentum, MassMomentum) {
        let edge = |e: Edge<MassMomentum>| match e {
            Edge::Density(s) => TrainEdge::Platform {
                passengers: s.passengers,
                velocity: s.velocity,
            },
            Edge::Transfer(q) => TrainEdge::Transfer {
                mass: q.mass,
                momentum: q.momentum,
            },
        };
        let t = self.advance(edge(left), edge(right), rng);
        (
            MassMomentum::new(t.left_mass, t.left_momentum),
            MassMomentum::new(t.right_mass, t.right_momentum),
        )
    }

    fn negative_events(&self) -> u64 {
        self.negative_events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::seed::{stream, Component};
    use proptest::prelude::*;

    const fn plat(n: f64, v: f64) -> TrainEdge {
        TrainEdge::Platform {
            passengers: n,
            velocity: v,
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(TrainContinuum::new(vec![], vec![], 1.0, 0.1, vec![false]).is_err());
        assert!(TrainContinuum::new(vec![1.0], vec![0.0], 1.0, 1.5, vec![false; 2]).is_err());
        assert!(TrainContinuum::new(vec![1.0], vec![0.0], 1.0, 0.5, vec![false; 3]).is_err());
        assert!(TrainContinuum::new(vec![1.0], vec![], 1.0, 0.5, vec![false; 2]).is_err());
        assert!(TrainContinuum::new(vec![f64::NAN], vec![0.0], 1.0, 0.5, vec![false; 2]).is_err());
    }

    #[test]
    fn deterministic_relaxes_to_linear_profiles() {
        let m = 9;
        let mut c =
            TrainContinuum::new(vec![50.0; m], vec![0.0; m], 1.0, 0.5, vec![false; m + 1]).unwrap();
        let mut rng = stream(1, 0, Component::Other(0));
        for _ in 0..4000 {
            c.advance(plat(100.0, -1.0), plat(200.0, 2.0), &mut rng);
        }
        for i in 0..m {
            let t = (i + 1) as f64 / (m + 1) as f64;
            let n = 100.0 + t * 100.0;
            let p = -100.0 + t * 500.0;
            assert!((c.passengers()[i] - n).abs() < 1e-9, "n_{i}");
            assert!((c.momenta()[i] - p).abs() < 1e-9, "p_{i}");
        }
        assert_eq!(c.negative_events(), 0);
    }

    proptest! {
        #[test]
        fn books_balance_with_transfers(seed in 0u64..500, tm in -5.0f64..5.0, tp in -5.0f64..5.0) {
            let m = 5;
            let n0: Vec<f64> = (0..m).map(|i| 20.0 + i as f64).collect();
            let p0: Vec<f64> = n0.iter().map(|n| 0.5 * n).collect();
            let mut c = TrainContinuum::new(n0, p0, 1.0, 0.3, vec![true; m + 1]).unwrap();
            let mut rng = stream(seed, 0, Component::Other(2));
            let (m0, q0) = (c.mass(), c.momentum());
            let (mut dm, mut dq) = (0.0, 0.0);
            for _ in 0..50 {
                let t = c.advance(TrainEdge::Transfer { mass: tm, momentum: tp }, plat(30.0, 1.0), &mut rng);
                prop_assert!((t.left_mass - tm).abs() < 1e-12 && (t.left_momentum - tp).abs() < 1e-12);
                dm += t.left_mass + t.right_mass;
                dq += t.left_momentum + t.right_momentum;
            }
            prop_assert!((c.mass() - m0 - dm).abs() < 1e-9);
            prop_assert!((c.momentum() - q0 - dq).abs() < 1e-9);
        }
    }
}
