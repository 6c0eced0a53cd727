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

mod advance;
mod params;
mod step;
#[cfg(test)]
mod tests;

pub use params::{ExclusionBoundary, ExclusionParams, SiteEnd};

use crate::ParticleError;
use rand::Rng;
use rand_distr::Poisson;
use serde::{Deserialize, Serialize};
use step::{bernoulli_threshold, Picker};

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
}
