//! One continuum step (explicit or Crank–Nicolson) of a block as a [`StepBuilder`]
//! recording: Fick fluxes, face noises, the reaction term, ghost or transfer ends and the
//! register slots.

use super::StepReactions;
use crate::affine::{Lin, StepBuilder};
use ar_core::system::Scheme;
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;
use std::ops::Range;

/// One end of a continuum block.
#[derive(Debug, Clone)]
pub(crate) enum ContinuumEdge {
    /// A ghost cell of density `g` at distance `dx`; if `register` is given, the continuum's
    /// own transfer into the block through this face (noise included) is stored there.
    Density { g: Lin, register: Option<usize> },
    /// A prescribed net mass `t` entering through this face (no Fick flux, no noise).
    Transfer { t: Lin },
}

/// Parameters of one continuum step.
pub(crate) struct ContinuumStep<'a> {
    pub scheme: Scheme,
    /// `lambda_c = D dt_c / dx^2`.
    pub lambda: f64,
    pub dx: f64,
    /// `2 D dt_c / dx`: the face noise variance per unit `rhobar`.
    pub noise: f64,
    /// Whether global face `f` carries noise.
    pub noisy: &'a dyn Fn(usize) -> bool,
    /// The reaction term, if any.
    pub reactions: Option<StepReactions>,
}

/// The cells of a continuum block: global slots in block order (consecutive modulo `M`)
/// and the global face number left of each local face, `faces.len() = cells.len() + 1`.
pub(crate) struct Block {
    pub cells: Vec<usize>,
    pub faces: Vec<usize>,
    /// A ring of its own (a pure continuum on a periodic domain): local face 0 is the seam
    /// between the last and the first cell; the edges are not read.
    pub ring: bool,
}

impl Block {
    /// The contiguous block `r` (global faces `r.start..=r.end`).
    pub(crate) fn range(r: Range<usize>) -> Self {
        Self {
            cells: r.clone().collect(),
            faces: (r.start..=r.end).collect(),
            ring: false,
        }
    }

    /// Cells `start, start + 1, .. (mod m)`, `n` of them; face numbers modulo `m`.
    pub(crate) fn wrapped(start: usize, n: usize, m: usize) -> Self {
        Self {
            cells: (0..n).map(|k| (start + k) % m).collect(),
            faces: (0..=n).map(|k| (start + k) % m).collect(),
            ring: false,
        }
    }
}

impl ContinuumStep<'_> {
    /// One step of `block` (docs/algorithms.md, "Continuum diffusion").
    pub(crate) fn record(
        &self,
        b: &mut StepBuilder,
        block: &Block,
        left: &ContinuumEdge,
        right: &ContinuumEdge,
    ) {
        let c = &block.cells;
        let n = c.len();
        if n == 0 {
            return;
        }
        let (lam, dx) = (self.lambda, self.dx);
        let inv = 1.0 / dx;
        let half = self.scheme == Scheme::CrankNicolson;
        // A ring's seam: the old-level Fick transfer (half of it for Crank-Nicolson),
        // prescribed at both ends, and its noise below.
        let fick = if half { 0.5 * lam * dx } else { lam * dx };
        let seam = Lin::default().with(c[n - 1], fick).with(c[0], -fick);
        let (ring_l, ring_r);
        let (left, right) = if block.ring {
            ring_l = ContinuumEdge::Transfer { t: seam.clone() };
            ring_r = ContinuumEdge::Transfer {
                t: Lin::default().plus(-1.0, &seam),
            };
            (&ring_l, &ring_r)
        } else {
            (left, right)
        };
        // Face noise variances from the old means; the end faces only at Density edges,
        // a ring's seam as local face 0.
        let mut faces: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
        let reg_l = match left {
            ContinuumEdge::Density { register, .. } => *register,
            ContinuumEdge::Transfer { .. } => None,
        };
        let reg_r = match right {
            ContinuumEdge::Density { register, .. } => *register,
            ContinuumEdge::Transfer { .. } => None,
        };
        for f in 0..=n {
            if !(self.noisy)(block.faces[f]) {
                continue;
            }
            let (ma, mb, g) = if block.ring {
                if f == n {
                    continue;
                }
                let (a, bb) = if f == 0 {
                    (c[n - 1], c[0])
                } else {
                    (c[f - 1], c[f])
                };
                (b.mean(a), b.mean(bb), vec![(a, -inv), (bb, inv)])
            } else {
                let end_ok = (f != 0 || matches!(left, ContinuumEdge::Density { .. }))
                    && (f != n || matches!(right, ContinuumEdge::Density { .. }));
                if !end_ok {
                    continue;
                }
                let ma = if f == 0 {
                    ghost_mean(b, left)
                } else {
                    b.mean(c[f - 1])
                };
                let mb = if f == n {
                    ghost_mean(b, right)
                } else {
                    b.mean(c[f])
                };
                let mut g = Vec::with_capacity(3);
                if f >= 1 {
                    g.push((c[f - 1], -inv));
                }
                if f < n {
                    g.push((c[f], inv));
                }
                if f == 0 {
                    if let Some(r) = reg_l {
                        g.push((r, 1.0));
                    }
                }
                if f == n {
                    if let Some(r) = reg_r {
                        g.push((r, -1.0));
                    }
                }
                (ma, mb, g)
            };
            faces.push((g, self.noise * (0.5 * (ma + mb)).max(0.0)));
        }
        // The reaction noise of each cell, from the old means.
        let react_var: Vec<f64> = match &self.reactions {
            Some(r) if r.noise => c
                .iter()
                .map(|&i| (r.k1_dt + r.k2_dt * b.mean(i).max(0.0)) * inv)
                .collect(),
            _ => Vec::new(),
        };
        let (k1_dt, k2_dt) = self.reactions.map_or((0.0, 0.0), |r| (r.k1_dt, r.k2_dt));
        match self.scheme {
            Scheme::Explicit => {
                // Face transfers (mass, left to right), old state.
                let face = |f: usize| -> Lin {
                    if f == 0 {
                        match left {
                            ContinuumEdge::Density { g, .. } => {
                                Lin::default().plus(lam * dx, g).with(c[0], -lam * dx)
                            }
                            ContinuumEdge::Transfer { t } => t.clone(),
                        }
                    } else if f == n {
                        match right {
                            ContinuumEdge::Density { g, .. } => {
                                Lin::default().with(c[n - 1], lam * dx).plus(-lam * dx, g)
                            }
                            ContinuumEdge::Transfer { t } => Lin::default().plus(-1.0, t),
                        }
                    } else {
                        Lin::default()
                            .with(c[f - 1], lam * dx)
                            .with(c[f], -lam * dx)
                    }
                };
                let mut rows = Vec::with_capacity(n + 2);
                for (f, &i) in c.iter().enumerate() {
                    let mut r = Lin::slot(i).plus(inv, &face(f)).plus(-inv, &face(f + 1));
                    if self.reactions.is_some() {
                        r = r.with(i, -k2_dt);
                        r.constant += k1_dt;
                    }
                    rows.push((i, r));
                }
                if let Some(r) = reg_l {
                    rows.push((r, face(0)));
                }
                if let Some(r) = reg_r {
                    rows.push((r, Lin::default().plus(-1.0, &face(n))));
                }
                b.update(&rows);
            }
            Scheme::CrankNicolson => {
                let h = 0.5 * lam;
                let a = 0.5 * k2_dt;
                let coupled_l = matches!(left, ContinuumEdge::Density { .. });
                let coupled_r = matches!(right, ContinuumEdge::Density { .. });
                let k: Vec<f64> = (0..n)
                    .map(|f| {
                        let l = if f > 0 {
                            1.0
                        } else {
                            f64::from(u8::from(coupled_l))
                        };
                        let r = if f + 1 < n {
                            1.0
                        } else {
                            f64::from(u8::from(coupled_r))
                        };
                        l + r
                    })
                    .collect();
                // Right-hand side ((1 - a) I + h Lap) rho + boundary terms + k1 dt.
                let mut rows = Vec::with_capacity(n + 2);
                for (f, &i) in c.iter().enumerate() {
                    let mut r = Lin::slot(i);
                    r.terms[0].1 = 1.0 - h * k[f] - a;
                    if f > 0 {
                        r = r.with(c[f - 1], h);
                    } else {
                        r = match left {
                            ContinuumEdge::Density { g, .. } => r.plus(lam, g),
                            ContinuumEdge::Transfer { t } => r.plus(inv, t),
                        };
                    }
                    if f + 1 < n {
                        r = r.with(c[f + 1], h);
                    } else {
                        r = match right {
                            ContinuumEdge::Density { g, .. } => r.plus(lam, g),
                            ContinuumEdge::Transfer { t } => r.plus(inv, t),
                        };
                    }
                    r.constant += k1_dt;
                    rows.push((i, r));
                }
                // Registers, old-level part: lambda dx (g - rho_end / 2).
                if let (Some(r), ContinuumEdge::Density { g, .. }) = (reg_l, left) {
                    rows.push((
                        r,
                        Lin::default().plus(lam * dx, g).with(c[0], -0.5 * lam * dx),
                    ));
                }
                if let (Some(r), ContinuumEdge::Density { g, .. }) = (reg_r, right) {
                    rows.push((
                        r,
                        Lin::default()
                            .plus(lam * dx, g)
                            .with(c[n - 1], -0.5 * lam * dx),
                    ));
                }
                b.update(&rows);
                for (g, var) in &faces {
                    b.add_noise1(g, *var);
                }
                for (&i, &v) in c.iter().zip(&react_var) {
                    b.add_noise1(&[(i, 1.0)], v);
                }
                let contiguous = c.iter().enumerate().all(|(f, &i)| i == c[0] + f);
                if block.ring || !contiguous {
                    // The matrix (1 + a) I - h Lap: cyclic on a ring (the seam an ordinary
                    // face), else tridiagonal; applied as its dense inverse.
                    let mut t = Mat::<f64>::zeros(n, n);
                    for f in 0..n {
                        t[(f, f)] = 1.0 + a + if block.ring { 0.0 } else { h * k[f] };
                    }
                    let faces = if block.ring { n } else { n - 1 };
                    for f in 0..faces {
                        let (p, q) = (f, (f + 1) % n);
                        if block.ring {
                            t[(p, p)] += h;
                            t[(q, q)] += h;
                        }
                        t[(p, q)] -= h;
                        t[(q, p)] -= h;
                    }
                    let tinv = t.partial_piv_lu().inverse();
                    let rows: Vec<(usize, Lin)> = (0..n)
                        .map(|p| {
                            let mut l = Lin::default();
                            for q in 0..n {
                                l = l.with(c[q], tinv[(p, q)]);
                            }
                            (c[p], l)
                        })
                        .collect();
                    b.update(&rows);
                } else {
                    let diag: Vec<f64> = k.iter().map(|k| 1.0 + h * k + a).collect();
                    let off = vec![-h; n];
                    b.tridiagonal_solve(c[0], &off, &diag, &off);
                }
                // Registers, new-level part: - lambda dx rho_end' / 2.
                let mut rows = Vec::new();
                if let Some(r) = reg_l {
                    rows.push((r, Lin::slot(r).with(c[0], -0.5 * lam * dx)));
                }
                if let Some(r) = reg_r {
                    rows.push((r, Lin::slot(r).with(c[n - 1], -0.5 * lam * dx)));
                }
                b.update(&rows);
                return;
            }
        }
        for (g, var) in &faces {
            b.add_noise1(g, *var);
        }
        for (&i, &v) in c.iter().zip(&react_var) {
            b.add_noise1(&[(i, 1.0)], v);
        }
    }
}

fn ghost_mean(b: &StepBuilder, edge: &ContinuumEdge) -> f64 {
    match edge {
        ContinuumEdge::Density { g, .. } => b.mean_of(g),
        ContinuumEdge::Transfer { .. } => 0.0,
    }
}
