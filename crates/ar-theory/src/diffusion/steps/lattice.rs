//! One lattice-walker step as a [`StepBuilder`] recording (hops, injections from reservoirs
//! or handshakes, walls, rings), then the walkers' reactions.

use super::{RoundedHandshake, StepReactions};
use crate::affine::{Lin, StepBuilder};
use ar_core::Fill;
use std::ops::Range;

/// One end of the particle block.
#[derive(Debug, Clone)]
pub(crate) enum ParticleEdge {
    /// An outer reservoir of fixed density `g` with its fill rule.
    Reservoir { g: f64, fill: Fill },
    /// A handshake cell of density `g` (an expression of the slots) next to a continuum
    /// block; the net transfer into that block is added to slot `register`.
    Handshake {
        g: Lin,
        fill: Fill,
        register: usize,
        rounded: RoundedHandshake,
    },
    /// A wall: the walkers that would hop out stay.
    Wall,
    /// The other end of a ring (both ends of the block).
    Ring,
}

impl ParticleEdge {
    /// The density beyond the end (zero where nothing is injected).
    fn density(&self) -> Lin {
        match self {
            ParticleEdge::Reservoir { g, .. } => Lin::constant(*g),
            ParticleEdge::Handshake { g, .. } => g.clone(),
            ParticleEdge::Wall | ParticleEdge::Ring => Lin::default(),
        }
    }

    fn register(&self) -> Option<usize> {
        match self {
            ParticleEdge::Handshake { register, .. } => Some(*register),
            _ => None,
        }
    }

    /// Whether walkers are injected through this end.
    fn injects(&self) -> bool {
        matches!(
            self,
            ParticleEdge::Reservoir { .. } | ParticleEdge::Handshake { .. }
        )
    }

    /// Variance of the injected count `E`, given the mean density `gm` on that side.
    fn injection_variance(&self, lambda: f64, dx: f64, gm: f64) -> f64 {
        let m = gm.max(0.0) * dx;
        let (fill, ff) = match self {
            ParticleEdge::Reservoir { fill, .. } => (*fill, Fill::Rounded.variance(m)),
            ParticleEdge::Handshake { fill, rounded, .. } => (
                *fill,
                match rounded {
                    RoundedHandshake::Uniform => 1.0 / 6.0,
                    RoundedHandshake::AtMean => Fill::Rounded.variance(m),
                },
            ),
            ParticleEdge::Wall | ParticleEdge::Ring => return 0.0,
        };
        match fill {
            // Poisson(g dx) thinned by lambda.
            Fill::Poisson => lambda * m,
            // Bin(floor(g dx + U), lambda).
            Fill::Rounded => lambda * lambda * ff + lambda * (1.0 - lambda) * m,
        }
    }
}

/// One lattice-walker step of the block `cells` with hop probability `lambda` each way,
/// then the reactions (deaths, then births) if any.
pub(crate) fn lattice_step(
    b: &mut StepBuilder,
    cells: Range<usize>,
    lambda: f64,
    dx: f64,
    (left, right): (&ParticleEdge, &ParticleEdge),
    reactions: Option<&StepReactions>,
) {
    let (s, e) = (cells.start, cells.end);
    let (gl, gr) = (left.density(), right.density());
    // Noise covariances at the mean before the step.
    let hop: Vec<f64> = (s..e).map(|i| b.mean(i).max(0.0) * dx).collect();
    let var_l = left.injection_variance(lambda, dx, b.mean_of(&gl));
    let var_r = right.injection_variance(lambda, dx, b.mean_of(&gr));
    // Means: N_i' = (1 - 2 lambda) N_i + lambda N_{i-1} + lambda N_{i+1}; at the ends the
    // reservoir or handshake, the cell itself (wall) or the other end (ring).
    let mut rows = Vec::with_capacity(e - s + 2);
    for i in s..e {
        let mut r = Lin::slot(i);
        r.terms[0].1 = 1.0 - 2.0 * lambda;
        r = if i > s {
            r.with(i - 1, lambda)
        } else {
            match left {
                ParticleEdge::Wall => r.with(i, lambda),
                ParticleEdge::Ring => r.with(e - 1, lambda),
                _ => r.plus(lambda, &gl),
            }
        };
        r = if i + 1 < e {
            r.with(i + 1, lambda)
        } else {
            match right {
                ParticleEdge::Wall => r.with(i, lambda),
                ParticleEdge::Ring => r.with(s, lambda),
                _ => r.plus(lambda, &gr),
            }
        };
        rows.push((i, r));
    }
    // Registers: left P += L_s - E_L, right P += R_{e-1} - E_R (mass).
    if let Some(p) = left.register() {
        rows.push((p, Lin::slot(p).with(s, lambda * dx).plus(-lambda * dx, &gl)));
    }
    if let Some(p) = right.register() {
        rows.push((
            p,
            Lin::slot(p)
                .with(e - 1, lambda * dx)
                .plus(-lambda * dx, &gr),
        ));
    }
    b.update(&rows);
    // Multinomial hop noise (R_i, L_i): Var = m lambda (1 - lambda), Cov = -m lambda^2. A
    // hop through a wall lands in its own cell (a zero vector), through a ring's end in the
    // other end cell.
    let inv = 1.0 / dx;
    for (k, i) in (s..e).enumerate() {
        let m = hop[k];
        if m == 0.0 {
            continue;
        }
        let mut gr_ = vec![(i, -inv)];
        if i + 1 < e {
            gr_.push((i + 1, inv));
        } else {
            match right {
                ParticleEdge::Wall => gr_.push((i, inv)),
                ParticleEdge::Ring => gr_.push((s, inv)),
                _ => {
                    if let Some(p) = right.register() {
                        gr_.push((p, 1.0));
                    }
                }
            }
        }
        let mut gl_ = vec![(i, -inv)];
        if i > s {
            gl_.push((i - 1, inv));
        } else {
            match left {
                ParticleEdge::Wall => gl_.push((i, inv)),
                ParticleEdge::Ring => gl_.push((e - 1, inv)),
                _ => {
                    if let Some(p) = left.register() {
                        gl_.push((p, 1.0));
                    }
                }
            }
        }
        let v = m * lambda * (1.0 - lambda);
        let c = -m * lambda * lambda;
        b.add_noise(&[&gr_, &gl_], &[v, c, c, v]);
    }
    // Injections, independent of everything else.
    if left.injects() {
        let mut g = vec![(s, inv)];
        if let Some(p) = left.register() {
            g.push((p, -1.0));
        }
        b.add_noise1(&g, var_l);
    }
    if right.injects() {
        let mut g = vec![(e - 1, inv)];
        if let Some(p) = right.register() {
            g.push((p, -1.0));
        }
        b.add_noise1(&g, var_r);
    }
    if let Some(r) = reactions {
        walker_reactions(b, cells, dx, r);
    }
}

/// Deaths `D_i ~ Bin(N_i, p)` then births `B_i ~ Poisson(beta)` in every cell of the block:
/// `N_i <- (1 - p) N_i + beta` plus the noise `-(D_i - p N_i) + (B_i - beta)` of variance
/// `p (1 - p) N_i + beta`, affine in the state (taken at the mean after the hops).
pub(crate) fn walker_reactions(
    b: &mut StepBuilder,
    cells: Range<usize>,
    dx: f64,
    r: &StepReactions,
) {
    let (p, beta) = (r.death, r.births);
    let inv = 1.0 / dx;
    let var: Vec<f64> = cells
        .clone()
        .map(|i| p * (1.0 - p) * b.mean(i).max(0.0) * dx + beta)
        .collect();
    let rows: Vec<(usize, Lin)> = cells
        .clone()
        .map(|i| {
            let mut l = Lin::slot(i).with(i, -p);
            l.constant = beta * inv;
            (i, l)
        })
        .collect();
    b.update(&rows);
    for (i, v) in cells.zip(var) {
        if v > 0.0 {
            b.add_noise1(&[(i, inv)], v);
        }
    }
}
