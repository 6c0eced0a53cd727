//! The exclusion process on sites (docs/algorithms.md, "Exclusion particles"): a block of
//! `cells` cells of `S = sites_per_cell` lattice sites (spacing `a = 1`, so `dx = S`), each
//! site empty or occupied; continuous-time random-sequential ASEP, a particle hops to the
//! right neighbour at rate `p` and to the left neighbour at rate `q` when the target site
//! is empty.
//!
//! # The event algorithm
//!
//! Simulated exactly by *uniformization* with cheap rejection. Every choosable site carries
//! a right-hop clock of rate `p` and a left-hop clock of rate `q` whether or not a hop is
//! possible; the superposition is a Poisson process of constant rate `W = (p + q) n` over
//! the `n` choosable sites. One step of `dt` therefore draws `K ~ Poisson(W dt)` attempts
//! and runs them in order; an attempt picks a site uniformly and a direction (right with
//! probability `p/(p+q)`), and moves the particle if the site is occupied and the target
//! empty. Each possible hop then happens at exactly its rate, so the sequence of states is
//! that of the continuous-time chain. The attempt clock is a Poisson process of constant rate
//! whose counts in disjoint steps are independent, so nothing has to be carried from one
//! step to the next: the memorylessness that the event-driven train block uses to carry its
//! unused exponential makes the carried clock here a fresh Poisson count per step.
//!
//! # Ends
//!
//! An open block is embedded in an extended array
//! `[wall, reservoir, ghost?, block, ghost?, reservoir, wall]`. A *reservoir* site of
//! occupation `r` is an extra site whose content is an independent Bernoulli(`r`) draw each
//! time an attempt touches it (drawn at the step start and redrawn after every attempt that
//! touched it), and the outer *walls* are permanently occupied, so an attempt into a wall
//! never moves anything. With the bulk rates this gives exactly the reservoir rates: at the
//! left end inject at `p r_L` into the first site if empty, remove from it at `q (1 - r_L)`;
//! at the right end inject at `q r_R` into the last site if empty, remove at `p (1 - r_R)`.
//! (TASEP, `q = 0`: `alpha = p r_L`, `beta = p (1 - r_R)`.)
//!
//! A [`SiteEnd::Ghost`] end (the handshake of a hybrid) puts a ghost cell of `S` sites
//! between the block and that reservoir: at the start of each step its sites are filled
//! with independent Bernoulli(`u`) draws, `u` the occupation passed for that end (the
//! neighbouring continuum cell's `n / S`), and the reservoir beyond it has the same `u`; the
//! ghost evolves with the block during the step, the particles that cross the face between
//! ghost and block are counted, and the ghost's content is discarded at the end of the
//! step. If the block holds the Bernoulli(`u`) product measure, a ghost filled at `u` keeps
//! it invariant.
//!
//! A [`ExclusionBoundary::Periodic`] block is a ring of `cells S` sites; its seam (between
//! the last and the first site) is both end faces, and what crosses it is reported as
//! leaving through one end face and entering through the other.
//!
//! Occupations passed to [`Exclusion::step_counts`] are clamped into `[0, 1]` (`NaN` counts as
//! `0`): a continuum occupation that a fluctuation drove outside sends the nearest valid
//! Bernoulli law.

mod step;
#[cfg(test)]
mod tests;

use crate::ParticleError;
use ar_core::{Crossings, ParticleMethod, Side};
use rand::Rng;
use rand_distr::{Distribution, Poisson};
use serde::{Deserialize, Serialize};
use step::{bernoulli_threshold, Picker};

/// What lies beyond one end of an open exclusion block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SiteEnd {
    /// A memoryless Bernoulli reservoir site of the occupation passed for that end (an
    /// outer reservoir, or the handshake at its thinnest).
    #[default]
    Reservoir,
    /// A ghost cell of `S` sites filled with Bernoulli draws of the occupation passed for
    /// that end at the start of every step, simulated with the block, discarded at its end;
    /// beyond it a reservoir of the same occupation (the handshake of a hybrid).
    Ghost,
}

/// The boundary of an exclusion block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExclusionBoundary {
    /// An open chain with the given ends.
    Open {
        /// Beyond the first site.
        left: SiteEnd,
        /// Beyond the last site.
        right: SiteEnd,
    },
    /// A ring.
    Periodic,
}

impl Default for ExclusionBoundary {
    /// Open, reservoirs at both ends.
    fn default() -> Self {
        ExclusionBoundary::Open {
            left: SiteEnd::Reservoir,
            right: SiteEnd::Reservoir,
        }
    }
}

/// Parameters of an exclusion block: `cells` cells of `sites_per_cell` sites, hop rates `p`
/// (right) and `q` (left), step `dt`, boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExclusionParams {
    /// Number of cells.
    pub cells: usize,
    /// Sites per cell `S` (the cell width `dx = S` in site units).
    pub sites_per_cell: usize,
    /// Right hop rate `p`.
    pub right_rate: f64,
    /// Left hop rate `q`.
    pub left_rate: f64,
    /// Step `dt`.
    pub dt: f64,
    /// Ends or ring.
    pub boundary: ExclusionBoundary,
}

impl Default for ExclusionParams {
    /// 64 cells of 32 sites, TASEP (`p = 1`, `q = 0`), `dt = 1`, reservoirs at both ends.
    fn default() -> Self {
        Self {
            cells: 64,
            sites_per_cell: 32,
            right_rate: 1.0,
            left_rate: 0.0,
            dt: 1.0,
            boundary: ExclusionBoundary::default(),
        }
    }
}

/// Largest expected number of attempts per step (`(p + q) n dt`): far beyond any run, and
/// within the Poisson sampler's range.
const MAX_ATTEMPTS_PER_STEP: f64 = 1e15;

impl ExclusionParams {
    /// Sites of the block, `cells S`.
    pub fn sites(&self) -> usize {
        self.cells * self.sites_per_cell
    }

    /// `D = (p + q) / 2`, the diffusion coefficient of the symmetric part.
    pub fn diffusion(&self) -> f64 {
        0.5 * (self.right_rate + self.left_rate)
    }

    /// Sites that an attempt can pick: the block, ghosts and reservoir sites (open), or the
    /// ring.
    pub fn choosable_sites(&self) -> usize {
        match self.boundary {
            ExclusionBoundary::Periodic => self.sites(),
            ExclusionBoundary::Open { left, right } => {
                let ghost = |e| usize::from(e == SiteEnd::Ghost) * self.sites_per_cell;
                self.sites() + 2 + ghost(left) + ghost(right)
            }
        }
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] naming the parameter: no cells or no sites per cell, a rate
    /// that is negative or not finite, both rates zero, a `dt` that is not positive and
    /// finite, or more than `1e15` expected attempts per step.
    pub fn validate(&self) -> Result<(), ParticleError> {
        let out = |key: &'static str, value: f64, limit: &str| {
            Err(ParticleError::OutOfRange {
                key,
                value,
                limit: limit.into(),
            })
        };
        if self.cells == 0 {
            return out("cells", 0.0, "must be at least 1");
        }
        if self.sites_per_cell == 0 {
            return out("sites_per_cell", 0.0, "must be at least 1");
        }
        for (key, v) in [
            ("right_rate", self.right_rate),
            ("left_rate", self.left_rate),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return out(key, v, "must be non-negative and finite");
            }
        }
        if self.right_rate + self.left_rate <= 0.0 {
            return out(
                "right_rate",
                self.right_rate,
                "and left_rate are both zero: no particle could move",
            );
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return out("dt", self.dt, "must be positive and finite");
        }
        let n = self.choosable_sites() as f64;
        let mean = (self.right_rate + self.left_rate) * n * self.dt;
        if mean.is_nan() || mean > MAX_ATTEMPTS_PER_STEP {
            return out(
                "dt",
                self.dt,
                &format!("gives (p + q) sites dt = {mean:e} attempts per step, more than 1e15"),
            );
        }
        Ok(())
    }
}

/// Hops through one face, counted since the block was built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaceHops {
    /// Hops from left to right.
    pub right: u64,
    /// Hops from right to left.
    pub left: u64,
}

impl FaceHops {
    /// Net hops to the right.
    pub fn net(&self) -> i64 {
        self.right as i64 - self.left as i64
    }
}

/// The exclusion block (see the module page).
///
/// Serializes its parameters, the occupation of every site of its extended array, its hop
/// counters and its attempt count; restoring validates them and rebuilds the picker and the
/// Poisson sampler, which are pure functions of the parameters, so a restored block draws
/// the same bits as the original.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ExclusionState")]
pub struct Exclusion {
    params: ExclusionParams,
    /// Occupations (0 or 1) of the extended array: open
    /// `[wall, reservoir, ghost?, block, ghost?, reservoir, wall]`, ring `block`.
    occ: Vec<u8>,
    /// Particles per cell, current after the last step.
    counts: Vec<u64>,
    /// Hops through every bond of the extended array since construction, `[2 b]` to the
    /// left and `[2 b + 1]` to the right; open: bond `b` joins `occ[b]` and `occ[b + 1]`,
    /// ring: `occ[b]` and `occ[(b + 1) % n]`.
    hops: Vec<u64>,
    attempts: u64,
    #[serde(skip)]
    derived: Derived,
}

/// What [`Exclusion`] rebuilds from its parameters.
#[derive(Debug, Clone, Default)]
struct Derived {
    /// Index of the block's first site in `occ`.
    first: usize,
    /// Whether each end has a ghost cell.
    ghosts: [bool; 2],
    picker: Picker,
    /// `Poisson(W dt)`, `None` only in a default value.
    attempts: Option<Poisson<f64>>,
}

/// The serialized form of [`Exclusion`].
#[derive(Deserialize)]
struct ExclusionState {
    params: ExclusionParams,
    occ: Vec<u8>,
    counts: Vec<u64>,
    hops: Vec<u64>,
    attempts: u64,
}

impl TryFrom<ExclusionState> for Exclusion {
    type Error = ParticleError;

    fn try_from(s: ExclusionState) -> Result<Self, ParticleError> {
        let mut e = Exclusion::empty(s.params)?;
        let bad = |what: &str, got: usize, want: usize| ParticleError::OutOfRange {
            key: "checkpoint",
            value: got as f64,
            limit: format!("{what} length does not match the parameters ({want})"),
        };
        if s.occ.len() != e.occ.len() || s.occ.iter().any(|&x| x > 1) {
            return Err(bad("occupation", s.occ.len(), e.occ.len()));
        }
        if s.hops.len() != e.hops.len() {
            return Err(bad("hop counter", s.hops.len(), e.hops.len()));
        }
        e.occ = s.occ;
        e.hops = s.hops;
        e.attempts = s.attempts;
        e.recount();
        if e.counts != s.counts {
            return Err(bad("cell count", s.counts.len(), e.counts.len()));
        }
        Ok(e)
    }
}

impl Exclusion {
    /// A block whose sites in cell `i` are independent Bernoulli(`initial[i]`) draws (sites
    /// in order).
    ///
    /// # Errors
    /// Whatever [`ExclusionParams::validate`] rejects; [`ParticleError::InitialOccupation`]
    /// for an occupation outside `[0, 1]` or not finite.
    ///
    /// # Panics
    /// If `initial.len() != params.cells`.
    #[track_caller]
    pub fn new<R: Rng + ?Sized>(
        params: ExclusionParams,
        initial: &[f64],
        rng: &mut R,
    ) -> Result<Self, ParticleError> {
        params.validate()?;
        assert_eq!(
            initial.len(),
            params.cells,
            "{} initial occupations for {} cells",
            initial.len(),
            params.cells
        );
        if let Some(cell) = initial
            .iter()
            .position(|u| !(u.is_finite() && (0.0..=1.0).contains(u)))
        {
            return Err(ParticleError::InitialOccupation {
                cell,
                value: initial[cell],
            });
        }
        let s = params.sites_per_cell;
        let sites: Vec<bool> = (0..params.sites())
            .map(|k| {
                let thr = bernoulli_threshold(initial[k / s]);
                (rng.next_u64() >> 11) < thr
            })
            .collect();
        Self::from_sites(params, &sites)
    }

    /// A block with the given site occupations (`cells S` of them, left to right).
    ///
    /// # Errors
    /// As [`ExclusionParams::validate`].
    ///
    /// # Panics
    /// If `sites.len() != params.cells * params.sites_per_cell`.
    #[track_caller]
    pub fn from_sites(params: ExclusionParams, sites: &[bool]) -> Result<Self, ParticleError> {
        let mut e = Self::empty(params)?;
        assert_eq!(
            sites.len(),
            params.sites(),
            "{} site occupations for {} sites",
            sites.len(),
            params.sites()
        );
        let first = e.derived.first;
        for (o, &x) in e.occ[first..first + sites.len()].iter_mut().zip(sites) {
            *o = u8::from(x);
        }
        e.recount();
        Ok(e)
    }

    /// An empty block (validated parameters, derived fields built).
    fn empty(params: ExclusionParams) -> Result<Self, ParticleError> {
        params.validate()?;
        let n = params.choosable_sites();
        let s = params.sites_per_cell;
        let (len, first, ghosts, bonds) = match params.boundary {
            ExclusionBoundary::Periodic => (n, 0, [false; 2], n),
            ExclusionBoundary::Open { left, right } => {
                let g = [left == SiteEnd::Ghost, right == SiteEnd::Ghost];
                (n + 2, 2 + usize::from(g[0]) * s, g, n + 1)
            }
        };
        let mut occ = vec![0u8; len];
        if params.boundary != ExclusionBoundary::Periodic {
            // The walls: permanently occupied.
            occ[0] = 1;
            occ[len - 1] = 1;
        }
        let mean = (params.right_rate + params.left_rate) * n as f64 * params.dt;
        let poisson = Poisson::new(mean).map_err(|_| ParticleError::OutOfRange {
            key: "dt",
            value: params.dt,
            limit: format!("gives a Poisson mean of {mean} attempts that cannot be sampled"),
        })?;
        Ok(Self {
            occ,
            counts: vec![0; params.cells],
            hops: vec![0; 2 * bonds],
            attempts: 0,
            derived: Derived {
                first,
                ghosts,
                picker: Picker::new(params.right_rate, params.left_rate, n as u64),
                attempts: Some(poisson),
            },
            params,
        })
    }

    /// The parameters the block was built with.
    pub fn params(&self) -> &ExclusionParams {
        &self.params
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.params.cells
    }

    /// Cell width in site units, `dx = S`.
    pub fn dx(&self) -> f64 {
        self.params.sites_per_cell as f64
    }

    /// The step `dt`.
    pub fn dt(&self) -> f64 {
        self.params.dt
    }

    /// Particles per cell, current after the last step.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Total particles in the block.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Occupation `n_i / S` of cell `i` (its density `n_i / dx`, since `a = 1`).
    ///
    /// # Panics
    /// If `i >= cells`.
    #[track_caller]
    pub fn occupation(&self, i: usize) -> f64 {
        self.counts[i] as f64 / self.dx()
    }

    /// Every cell's occupation `n_i / S`, left to right.
    pub fn occupations(&self) -> impl Iterator<Item = f64> + '_ {
        let s = self.dx();
        self.counts.iter().map(move |&n| n as f64 / s)
    }

    /// Site occupations of the block (0 or 1), left to right.
    pub fn sites(&self) -> &[u8] {
        let first = self.derived.first;
        &self.occ[first..first + self.params.sites()]
    }

    /// Hop attempts run since construction.
    pub fn attempts(&self) -> u64 {
        self.attempts
    }

    /// Bond index of cell face `f` in `hops`.
    fn face_bond(&self, f: usize) -> usize {
        let n = self.params.sites();
        match self.params.boundary {
            ExclusionBoundary::Periodic => (f * self.params.sites_per_cell + n - 1) % n,
            ExclusionBoundary::Open { .. } => {
                self.derived.first - 1 + f * self.params.sites_per_cell
            }
        }
    }

    /// Hops through cell face `f = 0..=cells` (face `f` between cells `f - 1` and `f`; faces
    /// `0` and `cells` are the end faces, one and the same seam on a ring) since the block
    /// was built.
    ///
    /// # Panics
    /// If `f > cells`.
    #[track_caller]
    pub fn face_hops(&self, f: usize) -> FaceHops {
        assert!(
            f <= self.params.cells,
            "face {f} outside 0..={}",
            self.params.cells
        );
        let b = self.face_bond(f);
        FaceHops {
            right: self.hops[2 * b + 1],
            left: self.hops[2 * b],
        }
    }

    /// Net hops to the right summed over every bond of the block, its two end faces
    /// included (`sites + 1` bonds; a ring's `sites` bonds), since construction. Its rate
    /// divided by the number of bonds is the mean current per bond.
    pub fn net_hops(&self) -> i64 {
        let (lo, hi) = match self.params.boundary {
            ExclusionBoundary::Periodic => (0, self.params.sites()),
            ExclusionBoundary::Open { .. } => {
                let b0 = self.derived.first - 1;
                (b0, b0 + self.params.sites() + 1)
            }
        };
        self.hops[2 * lo..2 * hi]
            .chunks_exact(2)
            .map(|h| h[1] as i64 - h[0] as i64)
            .sum()
    }

    /// Recompute the cell counts from the block's sites.
    fn recount(&mut self) {
        let s = self.params.sites_per_cell;
        let first = self.derived.first;
        let sites = &self.occ[first..first + self.params.sites()];
        for (c, chunk) in self.counts.iter_mut().zip(sites.chunks_exact(s)) {
            *c = chunk.iter().map(|&x| u64::from(x)).sum();
        }
    }

    /// Advance the block by `dt` with the occupations `left` and `right` beyond its ends
    /// (of the reservoirs or, for a ghost end, of its ghost cell and the reservoir behind
    /// it; clamped into `[0, 1]`, `NaN` as `0`; ignored on a ring). Returns what crossed the
    /// end faces, as counts ([`ParticleMethod::step`] returns them as amounts of mass).
    ///
    /// Draw order (part of the value-stability contract): the attempt count
    /// `K ~ Poisson((p + q) n dt)`; open blocks then the left and right reservoir sites, the
    /// left ghost's sites, the right ghost's sites (left to right); then per attempt the
    /// site (and, unless `p = q` or a rate is zero, the direction), and after an attempt
    /// that touched a reservoir site, that site's new content.
    pub fn step_counts<R: Rng + ?Sized>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
    ) -> Crossings<u64> {
        let k = match &self.derived.attempts {
            Some(p) => p.sample(rng) as u64,
            None => unreachable!("an Exclusion is always built with its sampler"),
        };
        let (bl, br) = (self.face_bond(0), self.face_bond(self.params.cells));
        let before = [
            self.hops[2 * bl + 1],
            self.hops[2 * bl],
            self.hops[2 * br],
            self.hops[2 * br + 1],
        ];
        let picker = self.derived.picker;
        match self.params.boundary {
            ExclusionBoundary::Periodic => {
                step::ring(&mut self.occ, &mut self.hops, k, &picker, rng)
            }
            ExclusionBoundary::Open { .. } => {
                let thr = [bernoulli_threshold(left), bernoulli_threshold(right)];
                let last = self.occ.len() - 2;
                self.occ[1] = u8::from((rng.next_u64() >> 11) < thr[0]);
                self.occ[last] = u8::from((rng.next_u64() >> 11) < thr[1]);
                let s = self.params.sites_per_cell;
                let ranges = [2..2 + s, last - s..last];
                for side in 0..2 {
                    if self.derived.ghosts[side] {
                        for o in &mut self.occ[ranges[side].clone()] {
                            *o = u8::from((rng.next_u64() >> 11) < thr[side]);
                        }
                    }
                }
                step::open(&mut self.occ, &mut self.hops, k, &picker, thr, rng);
            }
        }
        self.attempts += k;
        self.recount();
        Crossings {
            left_in: self.hops[2 * bl + 1] - before[0],
            left_out: self.hops[2 * bl] - before[1],
            right_in: self.hops[2 * br] - before[2],
            right_out: self.hops[2 * br + 1] - before[3],
        }
    }
}

/// The exclusion block as a particle method of the mass: its state beyond an end is an
/// occupation, which with `a = 1` and `dx = S` is the density `n / dx`.
impl ParticleMethod for Exclusion {
    type Q = f64;

    fn cells(&self) -> usize {
        self.params.cells
    }

    fn dx(&self) -> f64 {
        Exclusion::dx(self)
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn content(&self) -> f64 {
        Exclusion::total(self) as f64
    }

    /// The end cell's occupation `n / S` (its density).
    fn end_state(&self, side: Side) -> f64 {
        crate::walkers::end_density(&self.counts, Exclusion::dx(self), side)
    }

    /// Cell occupations `n_i / S` (the densities).
    fn observe(&self, out: &mut [f64], _stride: usize) -> bool {
        crate::walkers::write_densities(&self.counts, Exclusion::dx(self), out);
        true
    }

    /// [`Exclusion::step_counts`], the crossings as amounts of mass.
    fn step<R: Rng + ?Sized>(&mut self, left: f64, right: f64, rng: &mut R) -> Crossings {
        self.step_counts(left, right, rng).as_f64()
    }
}
