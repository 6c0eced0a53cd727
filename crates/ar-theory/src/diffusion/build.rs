//! The step map of a whole diffusion system: pure continuum, pure lattice walkers, and the
//! lattice-walker hybrids (`particles-first`, `reflux` and `implicit-reflux`), per
//! docs/algorithms.md, with reservoir, wall or periodic ends and the linear reactions.

use super::implicit_reflux::response;
use super::steps::{
    lattice_step, Block, ContinuumEdge, ContinuumStep, ParticleEdge, RoundedHandshake,
    StepReactions,
};
use crate::affine::{Lin, StepBuilder};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, ParticleKind};
use ar_core::Boundary;

/// Auxiliary slots after the `M` cells: registers, continuum transfers, old handshake cells.
pub(crate) const AUX: usize = 6;
const P_LEFT: usize = 0;
const P_RIGHT: usize = 1;
const T_LEFT: usize = 2;
const T_RIGHT: usize = 3;
const OLD_LEFT: usize = 4;
const OLD_RIGHT: usize = 5;

/// The reactions of `sys` per particle step and per continuum step.
pub(crate) fn reactions(sys: &DiffusionSystem) -> Option<StepReactions> {
    let r = sys.reactions;
    r.is_active().then(|| StepReactions {
        death: r.death_probability(sys.dt),
        births: r.births(sys.grid.dx(), sys.dt),
        k1_dt: r.creation * sys.continuum_dt(),
        k2_dt: r.degradation * sys.continuum_dt(),
        noise: sys.layout.continuum == ContinuumKind::Stochastic,
    })
}

/// Record one continuum step (`substeps` particle steps) of `sys`. The caller has checked
/// that the particle kind is `none` or `lattice-walkers`.
pub(crate) fn record(sys: &DiffusionSystem, rounded: RoundedHandshake, b: &mut StepBuilder) {
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let l = &sys.layout;
    let slot = |k: usize| m + k;
    let noisy = |f: usize| l.face_is_noisy(f);
    let react = reactions(sys);
    let cont = ContinuumStep {
        scheme: l.scheme,
        lambda: sys.grid.lambda(sys.diffusion, sys.continuum_dt()),
        dx,
        noise: 2.0 * sys.diffusion * sys.continuum_dt() / dx,
        noisy: &noisy,
        reactions: react,
    };
    let density = [sys.left_density, sys.right_density];
    let ring = sys.is_periodic();
    // The outer ends as a continuum block and as a particle block see them (a ring's are
    // not read by the continuum).
    let c_outer = |side: usize| {
        if sys.has_reservoir(side) {
            ContinuumEdge::Density {
                g: Lin::constant(density[side]),
                register: None,
            }
        } else {
            ContinuumEdge::Transfer { t: Lin::default() }
        }
    };
    let p_outer = |side: usize| match sys.boundaries[side] {
        Boundary::Reservoir => ParticleEdge::Reservoir {
            g: density[side],
            fill: l.reservoir,
        },
        Boundary::Wall => ParticleEdge::Wall,
        Boundary::Periodic => ParticleEdge::Ring,
    };
    let lam_p = sys.lambda();
    if l.particle == ParticleKind::None {
        let block = Block {
            ring,
            ..Block::range(0..m)
        };
        cont.record(b, &block, &c_outer(0), &c_outer(1));
        return;
    }
    if l.continuum == ContinuumKind::None {
        lattice_step(
            b,
            0..m,
            lam_p,
            dx,
            (&p_outer(0), &p_outer(1)),
            react.as_ref(),
        );
        return;
    }
    let (ps, pe) = (l.particle_cells.start, l.particle_cells.end);
    // The continuum cells next to the particle block's left and right ends.
    let nl = if ps > 0 {
        Some(ps - 1)
    } else {
        ring.then_some(m - 1)
    };
    let nr = if pe < m { Some(pe) } else { ring.then_some(0) };
    // The continuum blocks, given the edges at the particle block's left end (`il`, the
    // right end of the continuum before it) and right end (`ir`). On a ring one block
    // wraps from the cell after the particle block to the cell before it.
    let continuum = |b: &mut StepBuilder, il: &ContinuumEdge, ir: &ContinuumEdge| {
        if ring {
            cont.record(b, &Block::wrapped(pe, m - (pe - ps), m), ir, il);
        } else {
            cont.record(b, &Block::range(0..ps), &c_outer(0), il);
            cont.record(b, &Block::range(pe..m), ir, &c_outer(1));
        }
    };
    let handshake = |g: Lin, register: usize| ParticleEdge::Handshake {
        g,
        fill: l.handshake,
        register: slot(register),
        rounded,
    };
    match l.coupling {
        Coupling::ParticlesFirst => {
            // 1.-2. handshake from the continuum at the start of the step, particles step.
            let pl = nl.map_or_else(|| p_outer(0), |j| handshake(Lin::slot(j), P_LEFT));
            let pr = nr.map_or_else(|| p_outer(1), |j| handshake(Lin::slot(j), P_RIGHT));
            lattice_step(b, ps..pe, lam_p, dx, (&pl, &pr), react.as_ref());
            // 3. the continuum blocks with the particle transfer at the interface.
            continuum(
                b,
                &ContinuumEdge::Transfer {
                    t: Lin::slot(slot(P_LEFT)),
                },
                &ContinuumEdge::Transfer {
                    t: Lin::slot(slot(P_RIGHT)),
                },
            );
        }
        Coupling::Reflux => {
            // Keep the old handshake-cell densities for the interpolation.
            let mut rows = Vec::new();
            if let Some(j) = nl {
                rows.push((slot(OLD_LEFT), Lin::slot(j)));
            }
            if let Some(j) = nr {
                rows.push((slot(OLD_RIGHT), Lin::slot(j)));
            }
            b.update(&rows);
            // 1. provisional continuum step, ghost = adjacent particle cell at the start.
            continuum(
                b,
                &ContinuumEdge::Density {
                    g: Lin::slot(ps),
                    register: Some(slot(T_LEFT)),
                },
                &ContinuumEdge::Density {
                    g: Lin::slot(pe - 1),
                    register: Some(slot(T_RIGHT)),
                },
            );
            // 2. K particle substeps, handshake interpolated in time.
            let k = l.substeps;
            for s in 0..k {
                let t = s as f64 / k as f64;
                let pl = nl.map_or_else(
                    || p_outer(0),
                    |j| {
                        handshake(
                            Lin::default().with(slot(OLD_LEFT), 1.0 - t).with(j, t),
                            P_LEFT,
                        )
                    },
                );
                let pr = nr.map_or_else(
                    || p_outer(1),
                    |j| {
                        handshake(
                            Lin::default().with(slot(OLD_RIGHT), 1.0 - t).with(j, t),
                            P_RIGHT,
                        )
                    },
                );
                lattice_step(b, ps..pe, lam_p, dx, (&pl, &pr), react.as_ref());
            }
            // 3. reflux: provisional - T_c/dx + P/dx (one row if both ends meet the same
            //    continuum cell).
            let inv = 1.0 / dx;
            let corr = |p: usize, t: usize| Lin::default().with(slot(p), inv).with(slot(t), -inv);
            let mut rows = Vec::new();
            match (nl, nr) {
                (Some(a), Some(c)) if a == c => {
                    rows.push((
                        a,
                        Lin::slot(a)
                            .plus(1.0, &corr(P_LEFT, T_LEFT))
                            .plus(1.0, &corr(P_RIGHT, T_RIGHT)),
                    ));
                }
                _ => {
                    if let Some(a) = nl {
                        rows.push((a, Lin::slot(a).plus(1.0, &corr(P_LEFT, T_LEFT))));
                    }
                    if let Some(c) = nr {
                        rows.push((c, Lin::slot(c).plus(1.0, &corr(P_RIGHT, T_RIGHT))));
                    }
                }
            }
            b.update(&rows);
        }
        Coupling::ImplicitReflux => {
            // Keep the old interface cells for the interpolation.
            let mut rows = Vec::new();
            if ps > 0 {
                rows.push((slot(OLD_LEFT), Lin::slot(ps - 1)));
            }
            if pe < m {
                rows.push((slot(OLD_RIGHT), Lin::slot(pe)));
            }
            b.update(&rows);
            // 1. the continuum step with the interfaces closed.
            let closed = ContinuumEdge::Transfer {
                t: Lin::constant(0.0),
            };
            // (implicit-reflux is refused on rings: the blocks are contiguous.)
            cont.record(b, &Block::range(0..ps), &c_outer(0), &closed);
            cont.record(b, &Block::range(pe..m), &closed, &c_outer(1));
            // The step's response to its interface transfer: rho += w q / dx (the far end's
            // row is Dirichlet at a reservoir, Neumann at a wall).
            let inv = 1.0 / dx;
            let wall = |side: usize| !sys.has_reservoir(side);
            let wl = (ps > 0).then(|| response(l.scheme, cont.lambda, ps, true, wall(0)));
            let wr = (pe < m).then(|| response(l.scheme, cont.lambda, m - pe, false, wall(1)));
            // 2. K particle substeps; handshake s: the interface cell interpolated to s/K,
            //    shifted by the transfer so far at the end cell's response.
            let k = l.substeps;
            for s in 0..k {
                let t = s as f64 / k as f64;
                let pl = match &wl {
                    None => p_outer(0),
                    Some(w) => handshake(
                        Lin::default()
                            .with(slot(OLD_LEFT), 1.0 - t)
                            .with(ps - 1, t)
                            .with(slot(P_LEFT), w[w.len() - 1] * inv),
                        P_LEFT,
                    ),
                };
                let pr = match &wr {
                    None => p_outer(1),
                    Some(w) => handshake(
                        Lin::default()
                            .with(slot(OLD_RIGHT), 1.0 - t)
                            .with(pe, t)
                            .with(slot(P_RIGHT), w[0] * inv),
                        P_RIGHT,
                    ),
                };
                lattice_step(b, ps..pe, lam_p, dx, (&pl, &pr), react.as_ref());
            }
            // 3. the transfer through the implicit operator.
            let mut rows = Vec::new();
            if let Some(w) = &wl {
                for (j, &wj) in w.iter().enumerate() {
                    rows.push((j, Lin::slot(j).with(slot(P_LEFT), wj * inv)));
                }
            }
            if let Some(w) = &wr {
                for (j, &wj) in w.iter().enumerate() {
                    rows.push((pe + j, Lin::slot(pe + j).with(slot(P_RIGHT), wj * inv)));
                }
            }
            b.update(&rows);
        }
    }
}
