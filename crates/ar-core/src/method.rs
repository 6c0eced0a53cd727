//! The narrow interfaces through which a coupler drives one method over one block of cells.
//!
//! A block is a contiguous run of cells `0..cells` (local numbering) with a face at each
//! end. The coupler tells a method, for each step, what lies beyond each end ([`Edge`] for a
//! continuum block, a reservoir state for a particle block) and reads back what crossed
//! those end faces. Neither the particle crate nor the continuum crate knows the other.
//!
//! The traits are generic over the conserved quantity [`Conserved`]: `f64` (mass) for
//! diffusion, [`MassMomentum`] for the train model. One coupler (`ar_coupling::Hybrid`)
//! serves every model whose methods implement them.

use rand::Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Sub};

/// A conserved quantity carried across faces: what a flux register books and what the
/// mass (and momentum) books add up.
///
/// `Self` is an *amount* (a number of particles, a momentum); [`Conserved::State`] is what
/// a cell holds per unit length, the value a reservoir, handshake or ghost cell is given
/// by (a density for diffusion; passengers, momentum and velocity for a train).
pub trait Conserved:
    Copy
    + Default
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + AddAssign
    + Serialize
    + DeserializeOwned
    + Send
    + Sync
    + 'static
{
    /// The state of one cell as a neighbour sees it.
    type State: Copy + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static;
    /// Observables per cell written by the methods' `observe` (1: density; 2: passengers
    /// and velocity).
    const OBSERVABLES: usize;
    /// The mass component.
    fn mass(self) -> f64;
    /// Split a signed transfer into what entered and what left, component by component
    /// (both parts non-negative).
    fn split(self) -> (Self, Self);
    /// The state `a + t (b - a)` between two states (the handshake of a substep, docs/algorithms.md).
    fn lerp(a: Self::State, b: Self::State, t: f64) -> Self::State;
    /// The state `a` with the amount `q` added at `per_amount` of state per unit amount
    /// (a density `a + per_amount q` for diffusion; passengers and momentum for a train):
    /// what a cell becomes when `q` reaches it through a response of that size.
    fn shift(a: Self::State, q: Self, per_amount: f64) -> Self::State;
}

impl Conserved for f64 {
    type State = f64;
    const OBSERVABLES: usize = 1;
    fn mass(self) -> f64 {
        self
    }
    fn split(self) -> (f64, f64) {
        if self >= 0.0 {
            (self, 0.0)
        } else {
            (0.0, -self)
        }
    }
    fn lerp(a: f64, b: f64, t: f64) -> f64 {
        a + t * (b - a)
    }
    fn shift(a: f64, q: f64, per_amount: f64) -> f64 {
        a + per_amount * q
    }
}

/// Mass and momentum: the conserved pair of the train model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MassMomentum {
    /// Passengers.
    pub mass: f64,
    /// Momentum `sum v` of those passengers.
    pub momentum: f64,
}

impl MassMomentum {
    /// The pair `(mass, momentum)`.
    pub fn new(mass: f64, momentum: f64) -> Self {
        Self { mass, momentum }
    }
}

impl Add for MassMomentum {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.mass + o.mass, self.momentum + o.momentum)
    }
}

impl Sub for MassMomentum {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.mass - o.mass, self.momentum - o.momentum)
    }
}

impl AddAssign for MassMomentum {
    fn add_assign(&mut self, o: Self) {
        self.mass += o.mass;
        self.momentum += o.momentum;
    }
}

/// A train as its neighbours see it: passengers, momentum and the velocity its passengers
/// carry. The velocity is kept beside the momentum so that a platform's velocity reaches
/// the methods exactly as configured (not as `(n v) / n`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrainState {
    /// Passengers `n`.
    pub passengers: f64,
    /// Momentum `p`.
    pub momentum: f64,
    /// Velocity `v` carried by a passenger leaving it.
    pub velocity: f64,
}

impl TrainState {
    /// A platform (or a particle train): `n` passengers at velocity `v`.
    pub fn platform(n: f64, v: f64) -> Self {
        Self {
            passengers: n,
            momentum: n * v,
            velocity: v,
        }
    }

    /// A continuum train of `n` passengers and momentum `p`: `v = p/n`, `0` for `n <= 0`.
    pub fn from_momentum(n: f64, p: f64) -> Self {
        Self {
            passengers: n,
            momentum: p,
            velocity: if n > 0.0 { p / n } else { 0.0 },
        }
    }
}

impl Conserved for MassMomentum {
    type State = TrainState;
    const OBSERVABLES: usize = 2;
    fn mass(self) -> f64 {
        self.mass
    }
    fn split(self) -> (Self, Self) {
        let (mi, mo) = self.mass.split();
        let (pi, po) = self.momentum.split();
        (Self::new(mi, pi), Self::new(mo, po))
    }
    /// Passengers and momentum interpolated, the velocity of the interpolated pair.
    fn lerp(a: TrainState, b: TrainState, t: f64) -> TrainState {
        TrainState::from_momentum(
            f64::lerp(a.passengers, b.passengers, t),
            f64::lerp(a.momentum, b.momentum, t),
        )
    }
    /// Passengers and momentum shifted, the velocity of the shifted pair.
    fn shift(a: TrainState, q: MassMomentum, per_amount: f64) -> TrainState {
        TrainState::from_momentum(
            a.passengers + per_amount * q.mass,
            a.momentum + per_amount * q.momentum,
        )
    }
}

/// What lies beyond one end face of a continuum block during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge<Q: Conserved = f64> {
    /// A reservoir or ghost cell in this state, one `dx` away: the face flux is the
    /// method's own flux across the face (plus noise on a noisy face).
    Density(Q::State),
    /// The net amount that crossed the end face *into* the block during the step,
    /// prescribed by the coupler (the particle transfer of flux coupling, docs/algorithms.md).
    Transfer(Q),
}

impl<Q: Conserved> Edge<Q> {
    /// A wall: nothing crosses the end face (no Fick flux, no noise). It is the prescribed
    /// transfer `0`, which a continuum method already treats as a no-flux (Neumann) end.
    pub fn wall() -> Self {
        Edge::Transfer(Q::default())
    }
}

/// Which end of a block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The end at the block's first cell.
    Left,
    /// The end at the block's last cell.
    Right,
}

/// What crossed a particle block's two end faces during one step: walker counts for
/// diffusion (`Q = f64`), counts and carried momenta for trains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Crossings<Q = f64> {
    /// Entered through the left end face (from the left reservoir or handshake).
    pub left_in: Q,
    /// Left through the left end face.
    pub left_out: Q,
    /// Entered through the right end face.
    pub right_in: Q,
    /// Left through the right end face.
    pub right_out: Q,
}

impl<Q: Conserved> Crossings<Q> {
    /// Net amount that entered through the left face.
    pub fn left_net_in(&self) -> Q {
        self.left_in - self.left_out
    }
    /// Net amount that entered through the right face.
    pub fn right_net_in(&self) -> Q {
        self.right_in - self.right_out
    }
}

impl<Q: Copy + AddAssign> Crossings<Q> {
    /// Component-wise sum (accumulating over substeps).
    pub fn add(&mut self, other: &Crossings<Q>) {
        self.left_in += other.left_in;
        self.left_out += other.left_out;
        self.right_in += other.right_in;
        self.right_out += other.right_out;
    }
}

impl Crossings<u64> {
    /// The counts as amounts of mass (exact below `2^53`).
    pub fn as_f64(&self) -> Crossings<f64> {
        Crossings {
            left_in: self.left_in as f64,
            left_out: self.left_out as f64,
            right_in: self.right_in as f64,
            right_out: self.right_out as f64,
        }
    }
}

/// A particle method over a block of `cells()` cells of width `dx()`.
///
/// Each end of the block has a reservoir cell (an outer reservoir or a handshake cell of
/// the continuum) that the method refills every step, by the fill rule it was built with,
/// from the state the coupler passes in. Particles that leave the block are removed;
/// reservoir particles that end inside join it.
pub trait ParticleMethod {
    /// The conserved quantity.
    type Q: Conserved;
    /// Number of cells in the block.
    fn cells(&self) -> usize;
    /// Cell width.
    fn dx(&self) -> f64;
    /// The method's time step.
    fn dt(&self) -> f64;
    /// Particles per cell, current after the last step.
    fn counts(&self) -> &[u64];
    /// Total number of particles in the block.
    fn total(&self) -> u64 {
        self.counts().iter().sum()
    }
    /// Everything the block holds of the conserved quantity.
    fn content(&self) -> Self::Q;
    /// The state of the end cell on `side` (the ghost a refluxing continuum steps against).
    fn end_state(&self, side: Side) -> <Self::Q as Conserved>::State;
    /// Write the observables of cell `i` (local) into `out[c * stride + i]`, component `c`
    /// in `0..Q::OBSERVABLES`. Returns `false` if a sample is not valid (an empty train has
    /// no velocity).
    fn observe(&self, out: &mut [f64], stride: usize) -> bool;
    /// Advance one step with the reservoirs in states `left` and `right` beyond the ends
    /// (the state beyond a wall end is not read).
    fn step<R: Rng + ?Sized>(
        &mut self,
        left: <Self::Q as Conserved>::State,
        right: <Self::Q as Conserved>::State,
        rng: &mut R,
    ) -> Crossings<Self::Q>;
    /// What the reactions of the last step created and destroyed in the block,
    /// `(created, destroyed)` (both zero for a method without reactions). With them,
    /// `content' = content + in - out + created - destroyed`.
    fn reacted(&self) -> (Self::Q, Self::Q) {
        (Self::Q::default(), Self::Q::default())
    }
}

/// A continuum method over a block of `cells()` cells.
pub trait ContinuumMethod {
    /// The conserved quantity.
    type Q: Conserved;
    /// Number of cells in the block.
    fn cells(&self) -> usize;
    /// Cell width.
    fn dx(&self) -> f64;
    /// The method's time step.
    fn dt(&self) -> f64;
    /// The state of cell `i` (the handshake a particle block is filled from).
    fn state(&self, i: usize) -> <Self::Q as Conserved>::State;
    /// Add the amount `q` to cell `i`: the reflux correction of a flux register.
    fn add(&mut self, i: usize, q: Self::Q);
    /// Amend the step just taken, whose end face on `side` had [`Edge::Transfer`]`(T)`: the
    /// block becomes what that step gives with `Edge::Transfer(T + q)` (the same noise). This
    /// is linear in `q`: the end cell and, for an implicit scheme, its neighbours receive `q`
    /// through the step's own operator. Returns the resulting change of the amount that
    /// entered through the *other* end face (an implicit step's new-level flux there), for
    /// the books.
    ///
    /// The default is right for an explicit scheme: `q` enters the end cell only.
    fn amend_transfer(&mut self, side: Side, q: Self::Q) -> Self::Q {
        let i = match side {
            Side::Left => 0,
            Side::Right => self.cells() - 1,
        };
        self.add(i, q);
        Self::Q::default()
    }
    /// How much the state of the end cell on `side` changes per unit amount of
    /// [`ContinuumMethod::amend_transfer`] (for diffusion a density per unit mass: `1/dx`
    /// for an explicit scheme, `w_end / dx` with `w = (I - (lambda/2) Lap)^{-1} e_end` for
    /// Crank–Nicolson). The default is right for an explicit scheme: `1 / dx`.
    fn transfer_response(&self, side: Side) -> f64 {
        let _ = side;
        1.0 / self.dx()
    }
    /// Everything the block holds of the conserved quantity.
    fn content(&self) -> Self::Q;
    /// Write the observables of cell `i` (local) into `out[c * stride + i]`, as
    /// [`ParticleMethod::observe`].
    fn observe(&self, out: &mut [f64], stride: usize) -> bool;
    /// Advance one step. Returns what entered the block through its left and right end
    /// faces during the step (negative: left it).
    fn step<R: Rng + ?Sized>(
        &mut self,
        left: Edge<Self::Q>,
        right: Edge<Self::Q>,
        rng: &mut R,
    ) -> (Self::Q, Self::Q);
    /// How many times a cell was found negative after a step (docs/algorithms.md).
    fn negative_events(&self) -> u64;
    /// What the reaction term of the last step created and destroyed in the block,
    /// `(created, destroyed)`, both non-negative (zero without reactions). With them,
    /// `content' = content + left + right + created - destroyed` to round-off.
    fn reacted(&self) -> (Self::Q, Self::Q) {
        (Self::Q::default(), Self::Q::default())
    }
}
