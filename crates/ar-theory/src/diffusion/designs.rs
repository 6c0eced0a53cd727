//! The exact theory of the refluxing designs compared in docs/refluxing.md: every way the
//! study tried to give a Crank–Nicolson (or explicit) continuum that steps `K dt` the
//! particles' transfer over `K` lattice-walker steps of `dt`, each recorded from its
//! elementary draws like the shipped couplings. Two of them *are* shipped couplings
//! (`reflux`, `implicit-reflux`) and are taken from the main builder, so the study and the
//! simulators cannot drift apart.
//!
//! Layout: lattice walkers in cells `0..I` (the particle block at the left end), one
//! continuum block `I..M` to its right, the outer reservoirs as in the system.

use super::steps::{
    lattice_step, Block, ContinuumEdge, ContinuumStep, ParticleEdge, RoundedHandshake,
};
use super::{diffusion, implicit_reflux::response};
use crate::affine::{Lin, LinearStep, StepBuilder};
use crate::{Solver, Stationary, TheoryError};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, ParticleKind};
use ar_core::Boundary;

/// A refluxing design (docs/refluxing.md). In every one the summed particle transfer ends
/// up in the continuum block, so mass is conserved exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefluxDesign {
    /// `coupling = "reflux"` as pinned: provisional step with the last particle cell as the
    /// ghost, handshake interpolated between the old and provisional interface cell, the
    /// interface cell set to `provisional - T_c/dx + P/dx`.
    Reflux,
    /// The particles' transfer as the implicit solve's boundary flux: `K` substeps against
    /// the old interface cell (no provisional step), then one continuum step with
    /// `Edge::Transfer(P)`.
    TransferInSolve,
    /// `reflux` with the correction `P - T_c` spread by the implicit operator
    /// (`w (P - T_c) / dx`, `w = (I - (lambda/2) Lap_closed)^{-1} e_0`): the same as
    /// re-solving the step with `Edge::Transfer(P)` and the same noise; the handshake still
    /// that of `reflux`.
    ImplicitCorrection,
    /// `coupling = "implicit-reflux"`: the step with the interface closed, the handshake
    /// interpolated between the old and new interface cell and shifted by `w_0 P_{<s}/dx`,
    /// then `+ w P / dx`.
    ImplicitReflux,
    /// Interleaved: the first `K/2` (rounded down) substeps exchange with the interface
    /// cell directly (handshake = its current density, transfer added at once), then the
    /// continuum steps with the interface closed, then the remaining substeps likewise.
    Interleaved,
}

impl RefluxDesign {
    /// Every design, in the order of the tables.
    pub const ALL: [RefluxDesign; 5] = [
        RefluxDesign::Reflux,
        RefluxDesign::TransferInSolve,
        RefluxDesign::ImplicitCorrection,
        RefluxDesign::ImplicitReflux,
        RefluxDesign::Interleaved,
    ];

    /// A short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            RefluxDesign::Reflux => "reflux",
            RefluxDesign::TransferInSolve => "transfer in the solve",
            RefluxDesign::ImplicitCorrection => "implicit correction",
            RefluxDesign::ImplicitReflux => "implicit-reflux",
            RefluxDesign::Interleaved => "interleaved",
        }
    }
}

// Auxiliary slots: particle transfer, continuum transfer, old interface cell.
const P_R: usize = 0;
const T_R: usize = 1;
const OLD: usize = 2;
const AUX: usize = 3;

/// The exact stationary moments of `sys` run with `design` (its `coupling` is ignored; its
/// `substeps` is `K`).
///
/// # Errors
/// [`TheoryError::Parameter`] unless `sys` has lattice walkers on `0..I` (`0 < I < M`)
/// and a continuum on `I..M`, and, for the designs not shipped, reservoirs at both ends and
/// no reactions; otherwise as [`diffusion`].
pub fn reflux_design(
    sys: &DiffusionSystem,
    design: RefluxDesign,
) -> Result<Stationary, TheoryError> {
    let l = &sys.layout;
    let m = sys.grid.cells;
    if l.particle != ParticleKind::LatticeWalkers
        || l.continuum == ContinuumKind::None
        || l.particle_cells.start != 0
        || l.particle_cells.end == 0
        || l.particle_cells.end >= m
    {
        return Err(TheoryError::Parameter {
            name: "method.particle_cells (start)",
            value: (l.particle_cells.start + 1) as f64,
            limit: "must be 1: the designs are modelled for lattice walkers on cells 1..I and a continuum on I+1..M",
        });
    }
    let shipped = |coupling: Coupling| {
        let mut s = sys.clone();
        s.layout.coupling = coupling;
        diffusion(&s)
    };
    match design {
        RefluxDesign::Reflux => return shipped(Coupling::Reflux),
        RefluxDesign::ImplicitReflux => return shipped(Coupling::ImplicitReflux),
        _ => {}
    }
    sys.validate()?;
    if sys.boundaries != [Boundary::Reservoir; 2] || sys.reactions.is_active() {
        return Err(TheoryError::Parameter {
            name: "physics.degradation_rate + creation_rate",
            value: sys.reactions.degradation + sys.reactions.creation,
            limit: "must be 0, with reservoir ends: the other designs are modelled between two reservoirs without reactions",
        });
    }
    let step = LinearStep::build(m, AUX, |b| {
        record(sys, design, b);
        Ok(())
    })?;
    let sol = step.covariance()?;
    Ok(Stationary::new(
        step.mean.clone(),
        &sol.c,
        sol.residual,
        Solver::Lyapunov(sol.solver),
        Some(step),
    ))
}

fn record(sys: &DiffusionSystem, design: RefluxDesign, b: &mut StepBuilder) {
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let inv = 1.0 / dx;
    let l = &sys.layout;
    let slot = |k: usize| m + k;
    let noisy = |f: usize| l.face_is_noisy(f);
    let cont = ContinuumStep {
        scheme: l.scheme,
        lambda: sys.grid.lambda(sys.diffusion, sys.continuum_dt()),
        dx,
        noise: 2.0 * sys.diffusion * sys.continuum_dt() / dx,
        noisy: &noisy,
        reactions: None,
    };
    let rho_r = ContinuumEdge::Density {
        g: Lin::constant(sys.right_density),
        register: None,
    };
    let res_l = ParticleEdge::Reservoir {
        g: sys.left_density,
        fill: l.reservoir,
    };
    let lam_p = sys.lambda();
    let pe = l.particle_cells.end;
    let (rb, n, k) = (Block::range(pe..m), m - pe, l.substeps);
    let hs = |g: Lin| ParticleEdge::Handshake {
        g,
        fill: l.handshake,
        register: slot(P_R),
        rounded: RoundedHandshake::Uniform,
    };
    let closed = ContinuumEdge::Transfer {
        t: Lin::constant(0.0),
    };
    match design {
        RefluxDesign::Reflux | RefluxDesign::ImplicitReflux => {
            unreachable!("taken from the main builder")
        }
        RefluxDesign::TransferInSolve => {
            for _ in 0..k {
                lattice_step(b, 0..pe, lam_p, dx, (&res_l, &hs(Lin::slot(pe))), None);
            }
            let t = ContinuumEdge::Transfer {
                t: Lin::slot(slot(P_R)),
            };
            cont.record(b, &rb, &t, &rho_r);
        }
        RefluxDesign::ImplicitCorrection => {
            b.update(&[(slot(OLD), Lin::slot(pe))]);
            let ghost = ContinuumEdge::Density {
                g: Lin::slot(pe - 1),
                register: Some(slot(T_R)),
            };
            cont.record(b, &rb, &ghost, &rho_r);
            for s in 0..k {
                let t = s as f64 / k as f64;
                let g = Lin::default().with(slot(OLD), 1.0 - t).with(pe, t);
                lattice_step(b, 0..pe, lam_p, dx, (&res_l, &hs(g)), None);
            }
            let w = response(l.scheme, cont.lambda, n, false, false);
            let rows: Vec<(usize, Lin)> = (0..n)
                .map(|j| {
                    let r = Lin::slot(pe + j)
                        .with(slot(P_R), w[j] * inv)
                        .with(slot(T_R), -w[j] * inv);
                    (pe + j, r)
                })
                .collect();
            b.update(&rows);
        }
        RefluxDesign::Interleaved => {
            let exchange = |b: &mut StepBuilder| {
                b.update(&[(slot(P_R), Lin::constant(0.0))]);
                lattice_step(b, 0..pe, lam_p, dx, (&res_l, &hs(Lin::slot(pe))), None);
                b.update(&[(pe, Lin::slot(pe).with(slot(P_R), inv))]);
            };
            for _ in 0..k / 2 {
                exchange(b);
            }
            cont.record(b, &rb, &closed, &rho_r);
            for _ in k / 2..k {
                exchange(b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::system::{Layout, Scheme};
    use ar_core::{Fill, Grid};

    fn sys(k: usize, gradient: bool, fill: Fill) -> DiffusionSystem {
        let grid = Grid::new(12, 1.0).unwrap();
        let dx = grid.dx();
        DiffusionSystem {
            grid,
            diffusion: 1.0,
            left_density: if gradient { 500.0 } else { 1000.0 },
            right_density: if gradient { 1500.0 } else { 1000.0 },
            dt: 0.05 * dx * dx,
            layout: Layout {
                particle: ParticleKind::LatticeWalkers,
                continuum: ContinuumKind::Stochastic,
                scheme: Scheme::CrankNicolson,
                particle_cells: 0..6,
                noisy_faces: None,
                handshake: fill,
                reservoir: Fill::Poisson,
                coupling: Coupling::Reflux,
                substeps: k,
            },
            boundaries: Default::default(),
            initial_density: None,
            reactions: Default::default(),
        }
    }

    fn worst(s: &DiffusionSystem, th: &Stationary) -> (f64, f64) {
        let lin = s.linear_profile();
        let dx = s.grid.dx();
        let v = (0..lin.len())
            .map(|i| (th.cov_at(i, i) * dx / lin[i] - 1.0).abs())
            .fold(0.0, f64::max);
        let mu = (0..lin.len())
            .map(|i| ((th.mean[i] - lin[i]) / lin[i]).abs())
            .fold(0.0, f64::max);
        (v, mu)
    }

    /// The facts docs/refluxing.md rests on: every design but the interleaved one keeps the
    /// mean exact; the interleaved one is exactly Poisson at equilibrium with the rounded
    /// (thinning) handshake but biased in a gradient; `implicit-reflux` beats `reflux` by
    /// far at large K.
    #[test]
    fn the_designs_as_tabulated() {
        for k in [1, 3, 8] {
            for d in RefluxDesign::ALL {
                let s = sys(k, true, Fill::Poisson);
                let (_, mu) = worst(&s, &reflux_design(&s, d).unwrap());
                if d == RefluxDesign::Interleaved {
                    assert!(mu > 1e-4, "{d:?} K {k}: {mu}");
                } else {
                    assert!(mu < 1e-12, "{d:?} K {k}: {mu}");
                }
            }
            let s = sys(k, false, Fill::Rounded);
            let (v, _) = worst(&s, &reflux_design(&s, RefluxDesign::Interleaved).unwrap());
            assert!(v < 1e-4, "interleaved K {k}: {v}");
        }
        let s = sys(8, false, Fill::Poisson);
        let (vr, _) = worst(&s, &reflux_design(&s, RefluxDesign::Reflux).unwrap());
        let (vi, _) = worst(
            &s,
            &reflux_design(&s, RefluxDesign::ImplicitReflux).unwrap(),
        );
        assert!(vr > 0.2 && vi < 0.02, "reflux {vr}, implicit-reflux {vi}");
    }

    #[test]
    fn other_layouts_are_refused() {
        let mut s = sys(2, false, Fill::Poisson);
        s.layout.particle_cells = 3..6;
        assert!(matches!(
            reflux_design(&s, RefluxDesign::Interleaved),
            Err(TheoryError::Parameter { .. })
        ));
    }
}
