//! The step map of a whole diffusion system: pure continuum, pure lattice walkers, and the
//! lattice-walker hybrids (`particles-first`, `reflux` and `implicit-reflux`), per
//! docs/algorithms.md.

use super::implicit_reflux::response;
use super::steps::{lattice_step, ContinuumEdge, ContinuumStep, ParticleEdge, RoundedHandshake};
use crate::affine::{Lin, StepBuilder};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, ParticleKind};

/// Auxiliary slots after the `M` cells: registers, continuum transfers, old handshake cells.
pub(crate) const AUX: usize = 6;
const P_LEFT: usize = 0;
const P_RIGHT: usize = 1;
const T_LEFT: usize = 2;
const T_RIGHT: usize = 3;
const OLD_LEFT: usize = 4;
const OLD_RIGHT: usize = 5;

/// Record one continuum step (`substeps` particle steps) of `sys`. The caller has checked
/// that the particle kind is `none` or `lattice-walkers`.
pub(crate) fn record(sys: &DiffusionSystem, rounded: RoundedHandshake, b: &mut StepBuilder) {
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let l = &sys.layout;
    let slot = |k: usize| m + k;
    let noisy = |f: usize| l.face_is_noisy(f);
    let cont = ContinuumStep {
        scheme: l.scheme,
        lambda: sys.grid.lambda(sys.diffusion, sys.continuum_dt()),
        dx,
        noise: 2.0 * sys.diffusion * sys.continuum_dt() / dx,
        noisy: &noisy,
    };
    let rho_l = ContinuumEdge::Density {
        g: Lin::constant(sys.left_density),
        register: None,
    };
    let rho_r = ContinuumEdge::Density {
        g: Lin::constant(sys.right_density),
        register: None,
    };
    let lam_p = sys.lambda();
    let res_l = ParticleEdge::Reservoir {
        g: sys.left_density,
        fill: l.reservoir,
    };
    let res_r = ParticleEdge::Reservoir {
        g: sys.right_density,
        fill: l.reservoir,
    };
    if l.particle == ParticleKind::None {
        cont.record(b, 0..m, &rho_l, &rho_r);
        return;
    }
    if l.continuum == ContinuumKind::None {
        lattice_step(b, 0..m, lam_p, dx, &res_l, &res_r);
        return;
    }
    let (ps, pe) = (l.particle_cells.start, l.particle_cells.end);
    let [lb, rb] = l.continuum_blocks(m);
    let handshake = |g: Lin, register: usize| ParticleEdge::Handshake {
        g,
        fill: l.handshake,
        register: slot(register),
        rounded,
    };
    match l.coupling {
        Coupling::ParticlesFirst => {
            // 1.-2. handshake from the continuum at the start of the step, particles step.
            let pl = if ps == 0 {
                res_l.clone()
            } else {
                handshake(Lin::slot(ps - 1), P_LEFT)
            };
            let pr = if pe == m {
                res_r.clone()
            } else {
                handshake(Lin::slot(pe), P_RIGHT)
            };
            lattice_step(b, ps..pe, lam_p, dx, &pl, &pr);
            // 3. the continuum blocks with the particle transfer at the interface.
            cont.record(
                b,
                lb,
                &rho_l,
                &ContinuumEdge::Transfer {
                    t: Lin::slot(slot(P_LEFT)),
                },
            );
            cont.record(
                b,
                rb,
                &ContinuumEdge::Transfer {
                    t: Lin::slot(slot(P_RIGHT)),
                },
                &rho_r,
            );
        }
        Coupling::Reflux => {
            // Keep the old handshake-cell densities for the interpolation.
            let mut rows = Vec::new();
            if ps > 0 {
                rows.push((slot(OLD_LEFT), Lin::slot(ps - 1)));
            }
            if pe < m {
                rows.push((slot(OLD_RIGHT), Lin::slot(pe)));
            }
            b.update(&rows);
            // 1. provisional continuum step, ghost = adjacent particle cell at the start.
            if ps > 0 {
                let ghost = ContinuumEdge::Density {
                    g: Lin::slot(ps),
                    register: Some(slot(T_LEFT)),
                };
                cont.record(b, lb, &rho_l, &ghost);
            }
            if pe < m {
                let ghost = ContinuumEdge::Density {
                    g: Lin::slot(pe - 1),
                    register: Some(slot(T_RIGHT)),
                };
                cont.record(b, rb, &ghost, &rho_r);
            }
            // 2. K particle substeps, handshake interpolated in time.
            let k = l.substeps;
            for s in 0..k {
                let t = s as f64 / k as f64;
                let pl = if ps == 0 {
                    res_l.clone()
                } else {
                    handshake(
                        Lin::default().with(slot(OLD_LEFT), 1.0 - t).with(ps - 1, t),
                        P_LEFT,
                    )
                };
                let pr = if pe == m {
                    res_r.clone()
                } else {
                    handshake(
                        Lin::default().with(slot(OLD_RIGHT), 1.0 - t).with(pe, t),
                        P_RIGHT,
                    )
                };
                lattice_step(b, ps..pe, lam_p, dx, &pl, &pr);
            }
            // 3. reflux: provisional - T_c/dx + P/dx.
            let mut rows = Vec::new();
            let inv = 1.0 / dx;
            if ps > 0 {
                rows.push((
                    ps - 1,
                    Lin::slot(ps - 1)
                        .with(slot(P_LEFT), inv)
                        .with(slot(T_LEFT), -inv),
                ));
            }
            if pe < m {
                rows.push((
                    pe,
                    Lin::slot(pe)
                        .with(slot(P_RIGHT), inv)
                        .with(slot(T_RIGHT), -inv),
                ));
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
            cont.record(b, lb.clone(), &rho_l, &closed);
            cont.record(b, rb.clone(), &closed, &rho_r);
            // The step's response to its interface transfer: rho += w q / dx.
            let inv = 1.0 / dx;
            let wl = (ps > 0).then(|| response(l.scheme, cont.lambda, lb.len(), true));
            let wr = (pe < m).then(|| response(l.scheme, cont.lambda, rb.len(), false));
            // 2. K particle substeps; handshake s: the interface cell interpolated to s/K,
            //    shifted by the transfer so far at the end cell's response.
            let k = l.substeps;
            for s in 0..k {
                let t = s as f64 / k as f64;
                let pl = match &wl {
                    None => res_l.clone(),
                    Some(w) => handshake(
                        Lin::default()
                            .with(slot(OLD_LEFT), 1.0 - t)
                            .with(ps - 1, t)
                            .with(slot(P_LEFT), w[w.len() - 1] * inv),
                        P_LEFT,
                    ),
                };
                let pr = match &wr {
                    None => res_r.clone(),
                    Some(w) => handshake(
                        Lin::default()
                            .with(slot(OLD_RIGHT), 1.0 - t)
                            .with(pe, t)
                            .with(slot(P_RIGHT), w[0] * inv),
                        P_RIGHT,
                    ),
                };
                lattice_step(b, ps..pe, lam_p, dx, &pl, &pr);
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
