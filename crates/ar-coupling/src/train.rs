//! Train-model systems built from a [`TrainSystem`] (docs/models.md): event-driven particle trains
//! (`ar_particles::trains::Trains`) on `layout.particle_cells` and the explicit train
//! continuum (`ar_spde::train::TrainContinuum`) beside them, in the generic [`Hybrid`] with
//! mass *and* momentum as the conserved quantity (`ar_core::MassMomentum`):
//!
//! - **Handshake**: during a particle step the continuum train next to an interface is a
//!   platform for the particle block: `Fill::sample(n_c)` passengers (`layout.handshake`)
//!   carrying the continuum velocity `v_c = p_c / n_c` (`0` if `n_c <= 0`); they only jump
//!   toward the particle block, at rate `1/(2 tau)` each. Outer platforms send exactly their
//!   passengers.
//! - **`particles-first`** and **`reflux`** are the coupler's own (see [`Hybrid`]); with
//!   refluxing the handshake is filled from `n_old + (s/K)(n_prov - n_old)` with the
//!   velocity of the interpolated momentum `p_old + (s/K)(p_prov - p_old)`, and the reflux
//!   corrects mass and momentum of the adjacent continuum train.
//!
//! Pure particle (`continuum = none`) and pure continuum (`particle = none`, including the
//! half-stochastic `noisy_faces`) runs are the same type. Statistics are taken at the ends
//! of continuum steps.

use crate::{CouplingError, Hybrid, MomentumBalance};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, ParticleKind, TrainSystem};
use ar_core::{Fill, TrainState};
use ar_particles::trains::{EndFill, Trains};
use ar_spde::train::TrainContinuum;
use std::ops::Range;

/// A train-model run of any layout.
///
/// Serializes its whole state: serialize it with the run's [`Streams`](crate::Streams)
/// mid-way, restore both, and the continued run is bit-identical to one never interrupted.
pub type TrainRun = Hybrid<Trains, TrainContinuum>;

impl Hybrid<Trains, TrainContinuum> {
    /// Build replica `replica` of master seed `seed`. Particle trains start with
    /// `Poisson(nbar_i)` passengers (the stationary law of the passenger numbers) at the
    /// mean velocity `vbar_i = pbar_i / nbar_i`, drawn from the replica's
    /// [`Component::Initial`] stream; continuum trains start at `nbar_i`, `pbar_i`. The means
    /// are the straight lines between the platforms.
    ///
    /// # Errors
    /// The system's validation error, or a method's own.
    pub fn new(sys: &TrainSystem, seed: u64, replica: u64) -> Result<TrainRun, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.trains;
        if !matches!(l.particle, ParticleKind::Trains | ParticleKind::None) {
            return Err(CouplingError::WrongModel {
                particle: l.particle,
                model: "train",
            });
        }
        let (nl, nr) = (sys.left.passengers, sys.right.passengers);
        let (pl, pr) = (nl * sys.left.velocity, nr * sys.right.velocity);
        let line = |a: f64, b: f64, i: usize| a + (i + 1) as f64 / (m + 1) as f64 * (b - a);
        let nbar: Vec<f64> = (0..m).map(|i| line(nl, nr, i)).collect();
        let pbar: Vec<f64> = (0..m).map(|i| line(pl, pr, i)).collect();
        let vbar = |i: usize| {
            if nbar[i] > 0.0 {
                pbar[i] / nbar[i]
            } else {
                0.0
            }
        };
        let mut rng = stream(seed, replica, Component::Initial);
        let block = l.particle_cells.clone();
        let make_c = |r: Range<usize>| -> Result<Option<TrainContinuum>, CouplingError> {
            if r.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let noisy = (r.start..=r.end).map(|f| l.face_is_noisy(f)).collect();
            let c = TrainContinuum::new(
                nbar[r.clone()].to_vec(),
                pbar[r].to_vec(),
                sys.tau,
                sys.continuum_dt(),
                noisy,
            )?;
            Ok(Some(c))
        };
        let [lb, rb] = l.continuum_blocks(m);
        let (left, right) = (make_c(lb)?, make_c(rb)?);
        let platform =
            |p: ar_core::system::Platform| TrainState::platform(p.passengers, p.velocity);
        let mut b = Hybrid::builder(platform(sys.left), platform(sys.right));
        if l.particle == ParticleKind::Trains {
            let counts = block
                .clone()
                .map(|i| Fill::Poisson.sample(nbar[i], &mut rng))
                .collect();
            let v = block.clone().map(vbar).collect();
            let end = |touches_platform: bool| {
                if touches_platform {
                    EndFill::Platform
                } else {
                    EndFill::Handshake(l.handshake)
                }
            };
            let ends = [end(left.is_none()), end(right.is_none())];
            let p = Trains::new(counts, v, sys.tau)?.with_step(sys.dt, ends)?;
            b = b.particles(block, p);
        }
        if let Some(c) = left {
            b = b.continuum_left(c);
        }
        if let Some(c) = right {
            b = b.continuum_right(c);
        }
        b.coupling(l.coupling, l.substeps)?.build()
    }

    /// The momentum books since construction.
    pub fn momentum_balance(&self) -> MomentumBalance {
        self.books().momentum(self.content())
    }

    /// Particle events run so far (0 without particles).
    pub fn events(&self) -> u64 {
        self.particles().map_or(0, |p| p.events())
    }

    /// Continuum directional fluxes whose source train had `n <= 0` (no momentum carried).
    pub fn empty_source_events(&self) -> u64 {
        let (l, r) = self.continuum();
        [l, r]
            .into_iter()
            .flatten()
            .map(|c| c.empty_source_events())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Simulation, Streams};
    use ar_core::system::Platform;
    use ar_core::system::{Coupling, Layout, Scheme};

    fn sys(
        particle: ParticleKind,
        continuum: ContinuumKind,
        cells: Range<usize>,
        coupling: Coupling,
        k: usize,
    ) -> TrainSystem {
        TrainSystem {
            trains: 10,
            tau: 1.0,
            left: Platform {
                passengers: 100.0,
                velocity: -1.0,
            },
            right: Platform {
                passengers: 300.0,
                velocity: 1.0,
            },
            dt: 0.05,
            layout: Layout {
                particle,
                continuum,
                scheme: Scheme::Explicit,
                particle_cells: cells,
                noisy_faces: None,
                handshake: Fill::Poisson,
                reservoir: Fill::Poisson,
                coupling,
                substeps: k,
            },
        }
    }

    fn check_books(s: &TrainSystem) {
        let mut run = TrainRun::new(s, 3, 0).unwrap();
        let mut rngs = Streams::new(3, 0);
        let mut out = vec![0.0; run.observables()];
        for _ in 0..400 {
            run.step(&mut rngs);
            assert!(run.observe(&mut out));
        }
        let b = run.balance();
        let q = run.momentum_balance();
        assert!(b.discrepancy().abs() < 1e-9 * b.current, "mass {b:?}");
        assert!(
            q.discrepancy().abs() < 1e-9 * (1.0 + q.boundary_in + q.boundary_out),
            "momentum {q:?}"
        );
        assert!(b.left_in + b.left_out > 0.0 && b.right_in + b.right_out > 0.0);
    }

    #[test]
    fn books_balance_in_every_layout() {
        use ContinuumKind::{Deterministic, Stochastic};
        use ParticleKind::Trains;
        check_books(&sys(
            Trains,
            ContinuumKind::None,
            0..10,
            Coupling::ParticlesFirst,
            1,
        ));
        check_books(&sys(
            ParticleKind::None,
            Stochastic,
            0..0,
            Coupling::ParticlesFirst,
            1,
        ));
        check_books(&sys(Trains, Stochastic, 0..5, Coupling::ParticlesFirst, 1));
        check_books(&sys(
            Trains,
            Deterministic,
            3..7,
            Coupling::ParticlesFirst,
            1,
        ));
        check_books(&sys(Trains, Stochastic, 3..7, Coupling::Reflux, 4));
        check_books(&sys(Trains, Deterministic, 0..5, Coupling::Reflux, 2));
        check_books(&sys(Trains, Stochastic, 3..7, Coupling::ImplicitReflux, 4));
        check_books(&sys(
            Trains,
            Deterministic,
            0..5,
            Coupling::ImplicitReflux,
            3,
        ));
    }

    #[test]
    fn observe_lays_out_passengers_then_velocities() {
        let s = sys(
            ParticleKind::Trains,
            ContinuumKind::Deterministic,
            2..6,
            Coupling::ParticlesFirst,
            1,
        );
        let run = TrainRun::new(&s, 1, 0).unwrap();
        assert_eq!(run.observables(), 20);
        let mut out = vec![0.0; 20];
        assert!(run.observe(&mut out));
        // Continuum trains start on the mean line: n_0 = 100 + 200/11, v at the left end.
        assert!((out[0] - (100.0 + 200.0 / 11.0)).abs() < 1e-12);
        let p0 = -100.0 + 400.0 / 11.0;
        assert!((out[10] - p0 / out[0]).abs() < 1e-12);
    }
}
