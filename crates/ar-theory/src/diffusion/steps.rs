//! One lattice-walker step and one continuum step as [`StepBuilder`] recordings, exactly as
//! docs/algorithms.md defines them (0-based cells; densities `rho = N / dx` in the slots,
//! transfers in the register slots in units of mass).

use crate::affine::{Lin, StepBuilder};
use ar_core::system::Scheme;
use ar_core::Fill;
use std::ops::Range;

/// The variance used for `f (1 - f)` of a `rounded` handshake fill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RoundedHandshake {
    /// `E[f (1 - f)] = 1/6`: `f = frac(g dx)` uniform on `[0, 1)`, right when the handshake
    /// cell's count fluctuates over many units (the default).
    #[default]
    Uniform,
    /// `f (1 - f)` at the mean handshake density (right when it barely fluctuates).
    AtMean,
}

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
}

impl ParticleEdge {
    fn density(&self) -> Lin {
        match self {
            ParticleEdge::Reservoir { g, .. } => Lin::constant(*g),
            ParticleEdge::Handshake { g, .. } => g.clone(),
        }
    }

    fn register(&self) -> Option<usize> {
        match self {
            ParticleEdge::Reservoir { .. } => None,
            ParticleEdge::Handshake { register, .. } => Some(*register),
        }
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
        };
        match fill {
            // Poisson(g dx) thinned by lambda.
            Fill::Poisson => lambda * m,
            // Bin(floor(g dx + U), lambda).
            Fill::Rounded => lambda * lambda * ff + lambda * (1.0 - lambda) * m,
        }
    }
}

/// One lattice-walker step of the block `cells` with hop probability `lambda` each way.
pub(crate) fn lattice_step(
    b: &mut StepBuilder,
    cells: Range<usize>,
    lambda: f64,
    dx: f64,
    left: &ParticleEdge,
    right: &ParticleEdge,
) {
    let (s, e) = (cells.start, cells.end);
    let (gl, gr) = (left.density(), right.density());
    // Noise covariances at the mean before the step.
    let hop: Vec<f64> = (s..e).map(|i| b.mean(i).max(0.0) * dx).collect();
    let var_l = left.injection_variance(lambda, dx, b.mean_of(&gl));
    let var_r = right.injection_variance(lambda, dx, b.mean_of(&gr));
    // Means: N_i' = (1 - 2 lambda) N_i + lambda N_{i-1} + lambda N_{i+1}, reservoirs/handshakes
    // at the ends.
    let mut rows = Vec::with_capacity(e - s + 2);
    for i in s..e {
        let mut r = Lin::slot(i);
        r.terms[0].1 = 1.0 - 2.0 * lambda;
        r = if i > s {
            r.with(i - 1, lambda)
        } else {
            r.plus(lambda, &gl)
        };
        r = if i + 1 < e {
            r.with(i + 1, lambda)
        } else {
            r.plus(lambda, &gr)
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
    // Multinomial hop noise (R_i, L_i): Var = m lambda (1 - lambda), Cov = -m lambda^2.
    let inv = 1.0 / dx;
    for (k, i) in (s..e).enumerate() {
        let m = hop[k];
        if m == 0.0 {
            continue;
        }
        let mut gr_ = vec![(i, -inv)];
        if i + 1 < e {
            gr_.push((i + 1, inv));
        } else if let Some(p) = right.register() {
            gr_.push((p, 1.0));
        }
        let mut gl_ = vec![(i, -inv)];
        if i > s {
            gl_.push((i - 1, inv));
        } else if let Some(p) = left.register() {
            gl_.push((p, 1.0));
        }
        let v = m * lambda * (1.0 - lambda);
        let c = -m * lambda * lambda;
        b.add_noise(&[&gr_, &gl_], &[v, c, c, v]);
    }
    // Injections, independent of everything else.
    let mut g = vec![(s, inv)];
    if let Some(p) = left.register() {
        g.push((p, -1.0));
    }
    b.add_noise1(&g, var_l);
    let mut g = vec![(e - 1, inv)];
    if let Some(p) = right.register() {
        g.push((p, -1.0));
    }
    b.add_noise1(&g, var_r);
}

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
}

impl ContinuumStep<'_> {
    /// One step of the block `cells` (docs/algorithms.md, "Continuum diffusion").
    pub(crate) fn record(
        &self,
        b: &mut StepBuilder,
        cells: Range<usize>,
        left: &ContinuumEdge,
        right: &ContinuumEdge,
    ) {
        let (s, e) = (cells.start, cells.end);
        let n = e - s;
        if n == 0 {
            return;
        }
        let (lam, dx) = (self.lambda, self.dx);
        let inv = 1.0 / dx;
        // Face noise variances from the old means; the end faces only at Density edges.
        let mut faces: Vec<(usize, f64)> = Vec::new();
        for f in 0..=n {
            let end_ok = (f != 0 || matches!(left, ContinuumEdge::Density { .. }))
                && (f != n || matches!(right, ContinuumEdge::Density { .. }));
            if !end_ok || !(self.noisy)(s + f) {
                continue;
            }
            let ma = if f == 0 {
                ghost_mean(b, left)
            } else {
                b.mean(s + f - 1)
            };
            let mb = if f == n {
                ghost_mean(b, right)
            } else {
                b.mean(s + f)
            };
            faces.push((f, self.noise * (0.5 * (ma + mb)).max(0.0)));
        }
        let reg_l = match left {
            ContinuumEdge::Density { register, .. } => *register,
            ContinuumEdge::Transfer { .. } => None,
        };
        let reg_r = match right {
            ContinuumEdge::Density { register, .. } => *register,
            ContinuumEdge::Transfer { .. } => None,
        };
        let noise_g = |f: usize| {
            let mut g = Vec::with_capacity(3);
            if f >= 1 {
                g.push((s + f - 1, -inv));
            }
            if f < n {
                g.push((s + f, inv));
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
            g
        };
        match self.scheme {
            Scheme::Explicit => {
                // Face transfers (mass, left to right), old state.
                let face = |f: usize| -> Lin {
                    if f == 0 {
                        match left {
                            ContinuumEdge::Density { g, .. } => {
                                Lin::default().plus(lam * dx, g).with(s, -lam * dx)
                            }
                            ContinuumEdge::Transfer { t } => t.clone(),
                        }
                    } else if f == n {
                        match right {
                            ContinuumEdge::Density { g, .. } => {
                                Lin::default().with(e - 1, lam * dx).plus(-lam * dx, g)
                            }
                            ContinuumEdge::Transfer { t } => Lin::default().plus(-1.0, t),
                        }
                    } else {
                        Lin::default()
                            .with(s + f - 1, lam * dx)
                            .with(s + f, -lam * dx)
                    }
                };
                let mut rows = Vec::with_capacity(n + 2);
                for i in s..e {
                    let f = i - s;
                    rows.push((i, Lin::slot(i).plus(inv, &face(f)).plus(-inv, &face(f + 1))));
                }
                if let Some(r) = reg_l {
                    rows.push((r, face(0)));
                }
                if let Some(r) = reg_r {
                    rows.push((r, Lin::default().plus(-1.0, &face(n))));
                }
                b.update(&rows);
                for &(f, var) in &faces {
                    b.add_noise1(&noise_g(f), var);
                }
            }
            Scheme::CrankNicolson => {
                let h = 0.5 * lam;
                let coupled_l = matches!(left, ContinuumEdge::Density { .. });
                let coupled_r = matches!(right, ContinuumEdge::Density { .. });
                let k: Vec<f64> = (s..e)
                    .map(|i| {
                        let l = if i > s {
                            1.0
                        } else {
                            f64::from(u8::from(coupled_l))
                        };
                        let r = if i + 1 < e {
                            1.0
                        } else {
                            f64::from(u8::from(coupled_r))
                        };
                        l + r
                    })
                    .collect();
                // Right-hand side (I + h Lap) rho + boundary terms.
                let mut rows = Vec::with_capacity(n + 2);
                for i in s..e {
                    let mut r = Lin::slot(i);
                    r.terms[0].1 = 1.0 - h * k[i - s];
                    if i > s {
                        r = r.with(i - 1, h);
                    } else {
                        r = match left {
                            ContinuumEdge::Density { g, .. } => r.plus(lam, g),
                            ContinuumEdge::Transfer { t } => r.plus(inv, t),
                        };
                    }
                    if i + 1 < e {
                        r = r.with(i + 1, h);
                    } else {
                        r = match right {
                            ContinuumEdge::Density { g, .. } => r.plus(lam, g),
                            ContinuumEdge::Transfer { t } => r.plus(inv, t),
                        };
                    }
                    rows.push((i, r));
                }
                // Registers, old-level part: lambda dx (g - rho_end / 2).
                if let (Some(r), ContinuumEdge::Density { g, .. }) = (reg_l, left) {
                    rows.push((r, Lin::default().plus(lam * dx, g).with(s, -0.5 * lam * dx)));
                }
                if let (Some(r), ContinuumEdge::Density { g, .. }) = (reg_r, right) {
                    rows.push((
                        r,
                        Lin::default()
                            .plus(lam * dx, g)
                            .with(e - 1, -0.5 * lam * dx),
                    ));
                }
                b.update(&rows);
                for &(f, var) in &faces {
                    b.add_noise1(&noise_g(f), var);
                }
                let diag: Vec<f64> = k.iter().map(|k| 1.0 + h * k).collect();
                let off = vec![-h; n];
                b.tridiagonal_solve(s, &off, &diag, &off);
                // Registers, new-level part: - lambda dx rho_end' / 2.
                let mut rows = Vec::new();
                if let Some(r) = reg_l {
                    rows.push((r, Lin::slot(r).with(s, -0.5 * lam * dx)));
                }
                if let Some(r) = reg_r {
                    rows.push((r, Lin::slot(r).with(e - 1, -0.5 * lam * dx)));
                }
                b.update(&rows);
            }
        }
    }
}

fn ghost_mean(b: &StepBuilder, edge: &ContinuumEdge) -> f64 {
    match edge {
        ContinuumEdge::Density { g, .. } => b.mean_of(g),
        ContinuumEdge::Transfer { .. } => 0.0,
    }
}
