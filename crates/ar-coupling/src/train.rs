//! The train-model hybrid driver (SPEC §5): event-driven particle trains
//! (`ar_particles::trains::Trains`) on `layout.particle_cells`, the explicit train continuum
//! (`ar_spde::train::TrainContinuum`) on the cells left and right of them, coupled through
//! handshake trains and mass *and* momentum flux coupling. It mirrors the diffusion hybrid
//! of `docs/algorithms.md`, with momentum carried alongside mass:
//!
//! - **Handshake**: during a particle step the continuum train next to an interface is a
//!   platform for the particle block: `Fill::sample(n_c)` passengers (`layout.handshake`)
//!   carrying the continuum velocity `v_c = p_c / n_c` (`0` if `n_c <= 0`); they only jump
//!   toward the particle block, at rate `1/(2 tau)` each.
//! - **`particles-first`** (equal steps): handshake from the continuum at the start of the
//!   step; one particle step; the continuum blocks step with `TrainEdge::Transfer` of the
//!   measured net mass and momentum at the interface (particles that left the block minus
//!   handshake passengers that joined it), platforms at their outer ends.
//! - **`reflux`** (`substeps = K`, continuum step `K dt`): (1) provisional continuum step
//!   with the particle train next to the interface as a ghost platform (its `N`, `v` at the
//!   start of the step), its own interface transfer `T_c` (mass, momentum) into a
//!   [`FluxRegister`] each; (2) `K` particle substeps, the handshake filled from
//!   `n_old + (s/K)(n_prov - n_old)` with the velocity of the interpolated momentum
//!   `p_old + (s/K)(p_prov - p_old)`; (3) the adjacent continuum train gets
//!   `P - T_c` of mass and of momentum, so the continuum's interface transfer is replaced.
//!
//! Pure particle (`continuum = none`) and pure continuum (`particle = none`, including the
//! half-stochastic `noisy_faces`) runs go through the same driver. Statistics are taken at
//! the ends of continuum steps.

use crate::{CouplingError, FluxRegister, MassBalance, Simulation, Streams};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, Coupling, ParticleKind, Platform, TrainSystem};
use ar_core::Fill;
use ar_particles::trains::{EndReservoir, TrainCrossings, Trains};
use ar_spde::train::{TrainContinuum, TrainEdge, TrainTransfer};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::ops::Range;

/// A (mass, momentum) pair: a net transfer into a continuum block through its interface,
/// or the `(n, p)` state of a train.
type Transfer = (f64, f64);

/// The momentum books of a train run: total momentum = `sum N_i v_i` of the particle trains
/// plus `sum p_i` of the continuum trains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MomentumBalance {
    /// Total momentum at construction.
    pub initial: f64,
    /// Total momentum now (summed when the books are read).
    pub current: f64,
    /// Momentum that entered through the two outer faces.
    pub boundary_in: f64,
    /// Momentum that left through the two outer faces.
    pub boundary_out: f64,
}

impl MomentumBalance {
    /// `current - initial - (in - out)`: zero to round-off.
    pub fn discrepancy(&self) -> f64 {
        self.current - self.initial - (self.boundary_in - self.boundary_out)
    }

    /// Record a signed momentum `q` into the domain through an outer face.
    pub fn add(&mut self, q: f64) {
        if q >= 0.0 {
            self.boundary_in += q
        } else {
            self.boundary_out -= q
        }
    }
}

/// A train-model run of any layout: particle block, continuum blocks, books.
///
/// Serializes its whole state: serialize it with the run's [`Streams`] mid-way, restore
/// both, and the continued run is bit-identical to one never interrupted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainRun {
    particles: Option<Trains>,
    block: Range<usize>,
    left: Option<TrainContinuum>,
    right: Option<TrainContinuum>,
    left_platform: Platform,
    right_platform: Platform,
    dt: f64,
    handshake: Fill,
    coupling: Coupling,
    substeps: usize,
    balance: MassBalance,
    momentum: MomentumBalance,
    registers: [[FluxRegister; 2]; 2],
    empty_samples: Cell<u64>,
}

impl TrainRun {
    /// Build replica `replica` of master seed `seed`. Particle trains start with
    /// `Poisson(nbar_i)` passengers (the stationary law of the passenger numbers) at the
    /// mean velocity `vbar_i = pbar_i / nbar_i`, drawn from the replica's
    /// [`Component::Initial`] stream; continuum trains start at `nbar_i`, `pbar_i`. The means
    /// are the straight lines between the platforms.
    ///
    /// # Errors
    /// The system's validation error, or a method's own (as
    /// [`CouplingError::Unsupported`]).
    pub fn new(sys: &TrainSystem, seed: u64, replica: u64) -> Result<TrainRun, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.trains;
        let unsupported = |e: String| CouplingError::Unsupported(e);
        if !matches!(l.particle, ParticleKind::Trains | ParticleKind::None) {
            return Err(unsupported(
                "the train model takes method.particle = \"trains\" or \"none\"".into(),
            ));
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
        let particles = if l.particle == ParticleKind::Trains {
            let counts = block
                .clone()
                .map(|i| Fill::Poisson.sample(nbar[i], &mut rng))
                .collect();
            let v = block.clone().map(vbar).collect();
            Some(Trains::new(counts, v, sys.tau).map_err(|e| unsupported(e.to_string()))?)
        } else {
            None
        };
        let make_c = |r: Range<usize>| -> Result<Option<TrainContinuum>, CouplingError> {
            if r.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let noisy = (r.start..=r.end).map(|f| l.face_is_noisy(f)).collect();
            TrainContinuum::new(
                nbar[r.clone()].to_vec(),
                pbar[r].to_vec(),
                sys.tau,
                sys.continuum_dt(),
                noisy,
            )
            .map(Some)
            .map_err(|e| unsupported(e.to_string()))
        };
        let [lb, rb] = l.continuum_blocks(m);
        let (left, right) = (make_c(lb)?, make_c(rb)?);
        let mut run = TrainRun {
            particles,
            block,
            left,
            right,
            left_platform: sys.left,
            right_platform: sys.right,
            dt: sys.dt,
            handshake: l.handshake,
            coupling: l.coupling,
            substeps: l.substeps,
            balance: MassBalance::default(),
            momentum: MomentumBalance::default(),
            registers: Default::default(),
            empty_samples: Cell::new(0),
        };
        run.balance.initial = run.total_mass();
        run.balance.current = run.balance.initial;
        run.momentum.initial = run.total_momentum();
        run.momentum.current = run.momentum.initial;
        Ok(run)
    }

    /// Total passengers: particle trains plus continuum mass.
    pub fn total_mass(&self) -> f64 {
        self.particles.as_ref().map_or(0.0, |p| p.total() as f64)
            + self.left.as_ref().map_or(0.0, |c| c.mass())
            + self.right.as_ref().map_or(0.0, |c| c.mass())
    }

    /// Total momentum: `sum N_i v_i` of the particle trains plus `sum p_i`.
    pub fn total_momentum(&self) -> f64 {
        self.particles.as_ref().map_or(0.0, |p| p.momentum())
            + self.left.as_ref().map_or(0.0, |c| c.momentum())
            + self.right.as_ref().map_or(0.0, |c| c.momentum())
    }

    /// The momentum books since construction.
    pub fn momentum_balance(&self) -> MomentumBalance {
        MomentumBalance {
            current: self.total_momentum(),
            ..self.momentum
        }
    }

    /// Samples refused by [`observe`](Simulation::observe) because a train was empty.
    pub fn empty_samples(&self) -> u64 {
        self.empty_samples.get()
    }

    /// Particle events run so far (0 without particles).
    pub fn events(&self) -> u64 {
        self.particles.as_ref().map_or(0, |p| p.events())
    }

    /// Continuum directional fluxes whose source train had `n <= 0` (no momentum carried).
    pub fn empty_source_events(&self) -> u64 {
        self.left.as_ref().map_or(0, |c| c.empty_source_events())
            + self.right.as_ref().map_or(0, |c| c.empty_source_events())
    }

    /// The particle block, if any.
    pub fn particles(&self) -> Option<&Trains> {
        self.particles.as_ref()
    }

    /// The continuum blocks (left, right).
    pub fn continuum(&self) -> (Option<&TrainContinuum>, Option<&TrainContinuum>) {
        (self.left.as_ref(), self.right.as_ref())
    }

    fn outer(p: Platform) -> TrainEdge {
        TrainEdge::Platform {
            passengers: p.passengers,
            velocity: p.velocity,
        }
    }

    /// `(n, p)` of the continuum train next to the left and right interfaces (`None` where
    /// the particle block touches an outer platform).
    fn interface_states(&self) -> (Option<Transfer>, Option<Transfer>) {
        let l = self.left.as_ref().map(|c| {
            let i = c.cells() - 1;
            (c.passengers()[i], c.momenta()[i])
        });
        let r = self
            .right
            .as_ref()
            .map(|c| (c.passengers()[0], c.momenta()[0]));
        (l, r)
    }

    /// The reservoir beyond one end of the particle block: the outer platform, or a
    /// handshake filled from continuum state `(n, p)`.
    fn reservoir<R: Rng + ?Sized>(
        &self,
        hs: Option<(f64, f64)>,
        outer: Platform,
        rng: &mut R,
    ) -> EndReservoir {
        match hs {
            None => EndReservoir {
                passengers: outer.passengers as u64,
                velocity: outer.velocity,
            },
            Some((n, p)) => EndReservoir {
                passengers: self.handshake.sample(n, rng),
                velocity: if n > 0.0 { p / n } else { 0.0 },
            },
        }
    }

    /// One particle step with the given handshake states; books the outer faces and returns
    /// the net (mass, momentum) into the left and right continuum blocks.
    fn particle_step<R: Rng + ?Sized>(
        &mut self,
        hl: Option<(f64, f64)>,
        hr: Option<(f64, f64)>,
        rng: &mut R,
    ) -> (Transfer, Transfer) {
        let el = self.reservoir(hl, self.left_platform, rng);
        let er = self.reservoir(hr, self.right_platform, rng);
        let p = self.particles.as_mut().expect("hybrid has particles");
        let c: TrainCrossings = p.step(el, er, self.dt, rng);
        let k = &c.counts;
        let to_left = if self.left.is_some() {
            self.balance.interface_to_continuum += k.left_out as f64;
            self.balance.interface_to_particles += k.left_in as f64;
            (-(k.left_net_in() as f64), -c.left_net_momentum())
        } else {
            self.balance.left_in += k.left_in as f64;
            self.balance.left_out += k.left_out as f64;
            self.momentum.add(c.left_net_momentum());
            (0.0, 0.0)
        };
        let to_right = if self.right.is_some() {
            self.balance.interface_to_continuum += k.right_out as f64;
            self.balance.interface_to_particles += k.right_in as f64;
            (-(k.right_net_in() as f64), -c.right_net_momentum())
        } else {
            self.balance.right_in += k.right_in as f64;
            self.balance.right_out += k.right_out as f64;
            self.momentum.add(c.right_net_momentum());
            (0.0, 0.0)
        };
        (to_left, to_right)
    }

    fn book_left(&mut self, t: &TrainTransfer) {
        self.balance.add_left(t.left_mass);
        self.momentum.add(t.left_momentum);
    }

    fn book_right(&mut self, t: &TrainTransfer) {
        self.balance.add_right(t.right_mass);
        self.momentum.add(t.right_momentum);
    }

    fn step_particles_first<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (hl, hr) = self.interface_states();
        let (to_left, to_right) = self.particle_step(hl, hr, rp);
        let (pl, pr) = (
            Self::outer(self.left_platform),
            Self::outer(self.right_platform),
        );
        if let Some(c) = self.left.as_mut() {
            let t = c.step(
                pl,
                TrainEdge::Transfer {
                    mass: to_left.0,
                    momentum: to_left.1,
                },
                rc,
            );
            self.book_left(&t);
        }
        if let Some(c) = self.right.as_mut() {
            let t = c.step(
                TrainEdge::Transfer {
                    mass: to_right.0,
                    momentum: to_right.1,
                },
                pr,
                rc,
            );
            self.book_right(&t);
        }
    }

    fn step_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let p = self.particles.as_ref().expect("hybrid has particles");
        let ghost = |i: usize| TrainEdge::Platform {
            passengers: p.counts()[i] as f64,
            velocity: p.velocities()[i],
        };
        let (ghost_l, ghost_r) = (ghost(0), ghost(p.trains() - 1));
        let (old_l, old_r) = self.interface_states();
        let (pl, pr) = (
            Self::outer(self.left_platform),
            Self::outer(self.right_platform),
        );
        for r in self.registers.iter_mut().flatten() {
            r.reset();
        }
        // 1. Provisional continuum steps, the particle trains next to the interfaces as
        //    ghost platforms; registers hold the continuum's own transfers into its blocks.
        if let Some(c) = self.left.as_mut() {
            let t = c.step(pl, ghost_l, rc);
            self.book_left(&t);
            self.registers[0][0].add_continuum(t.right_mass);
            self.registers[0][1].add_continuum(t.right_momentum);
        }
        if let Some(c) = self.right.as_mut() {
            let t = c.step(ghost_r, pr, rc);
            self.book_right(&t);
            self.registers[1][0].add_continuum(t.left_mass);
            self.registers[1][1].add_continuum(t.left_momentum);
        }
        let (prov_l, prov_r) = self.interface_states();
        // 2. Particle substeps, handshakes interpolated linearly in time.
        let k = self.substeps as f64;
        let lerp = |a: Option<(f64, f64)>, b: Option<(f64, f64)>, t: f64| {
            a.zip(b)
                .map(|(a, b)| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)))
        };
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let (to_left, to_right) =
                self.particle_step(lerp(old_l, prov_l, t), lerp(old_r, prov_r, t), rp);
            self.registers[0][0].add_particles(to_left.0);
            self.registers[0][1].add_particles(to_left.1);
            self.registers[1][0].add_particles(to_right.0);
            self.registers[1][1].add_particles(to_right.1);
        }
        // 3. Reflux: replace the continuum's interface transfers by the particles'.
        if let Some(c) = self.left.as_mut() {
            let i = c.cells() - 1;
            c.add(
                i,
                self.registers[0][0].correction(),
                self.registers[0][1].correction(),
            );
        }
        if let Some(c) = self.right.as_mut() {
            c.add(
                0,
                self.registers[1][0].correction(),
                self.registers[1][1].correction(),
            );
        }
    }

    /// Passengers of every train (global order) into `out[..M]`, velocities into
    /// `out[M..2M]`. Returns `false` if a train is empty (`N_i = 0`, or `n_i <= 0`).
    fn write(&self, out: &mut [f64]) -> bool {
        let m = out.len() / 2;
        let (n, v) = out.split_at_mut(m);
        let mut ok = true;
        let mut k = 0;
        let mut put = |x: f64, u: f64, nonempty: bool| {
            n[k] = x;
            v[k] = u;
            ok &= nonempty;
            k += 1;
        };
        if let Some(c) = &self.left {
            (0..c.cells())
                .for_each(|i| put(c.passengers()[i], c.velocity(i), c.passengers()[i] > 0.0));
        }
        if let Some(p) = &self.particles {
            for (&c, &u) in p.counts().iter().zip(p.velocities()) {
                put(c as f64, u, c > 0);
            }
        }
        if let Some(c) = &self.right {
            (0..c.cells())
                .for_each(|i| put(c.passengers()[i], c.velocity(i), c.passengers()[i] > 0.0));
        }
        ok
    }

    fn trains(&self) -> usize {
        self.block.len()
            + self.left.as_ref().map_or(0, |c| c.cells())
            + self.right.as_ref().map_or(0, |c| c.cells())
    }
}

impl Simulation for TrainRun {
    /// `2 M`: passengers per train, then velocities.
    fn observables(&self) -> usize {
        2 * self.trains()
    }

    fn step(&mut self, rngs: &mut Streams) {
        let (rp, rc) = (&mut rngs.particles, &mut rngs.continuum);
        if self.particles.is_none() {
            let (pl, pr) = (
                Self::outer(self.left_platform),
                Self::outer(self.right_platform),
            );
            let c = self.left.as_mut().expect("a pure continuum is one block");
            let t = c.step(pl, pr, rc);
            self.book_left(&t);
            self.book_right(&t);
        } else {
            match self.coupling {
                Coupling::ParticlesFirst => self.step_particles_first(rp, rc),
                Coupling::Reflux => self.step_reflux(rp, rc),
            }
        }
        // The books' `current` totals are summed when read (`balance`, `momentum_balance`),
        // not here: the sums over every train were ~4 % of a fig6 step.
    }

    /// # Panics
    /// If `out.len() != 2 M`.
    fn observe(&self, out: &mut [f64]) -> bool {
        assert_eq!(out.len(), self.observables(), "observables");
        let ok = self.write(out);
        if !ok {
            self.empty_samples.set(self.empty_samples.get() + 1);
        }
        ok
    }

    fn balance(&self) -> MassBalance {
        MassBalance {
            current: self.total_mass(),
            ..self.balance
        }
    }

    fn negative_events(&self) -> u64 {
        self.left.as_ref().map_or(0, |c| c.negative_events())
            + self.right.as_ref().map_or(0, |c| c.negative_events())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::system::{Layout, Scheme};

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
        assert_eq!(run.empty_samples(), 0);
    }
}
