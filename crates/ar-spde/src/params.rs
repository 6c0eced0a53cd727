use crate::SpdeError;
use ar_core::system::Scheme;
use ar_core::Reactions;
use serde::{Deserialize, Serialize};

/// Parameters of one continuum diffusion block (docs/algorithms.md, docs/algorithms.md "Continuum
/// diffusion").
///
/// The block has `cells` cells numbered locally `0..cells` and `cells + 1` faces; face `f`
/// separates cells `f - 1` and `f`, faces `0` and `cells` are its end faces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiffusionParams {
    /// Number of cells `n` of the block.
    pub cells: usize,
    /// Cell width `dx`.
    pub dx: f64,
    /// Diffusion coefficient `D`.
    pub diffusion: f64,
    /// The continuum's time step `dt_c`.
    pub dt: f64,
    /// Time scheme of the diffusive part.
    pub scheme: Scheme,
    /// Noise flag of every local face `0..=cells` (length `cells + 1`): face `f` carries the
    /// white flux noise iff `noisy[f]` (from `Layout::face_is_noisy` of its global number).
    /// An end face whose edge is [`Edge::Transfer`](ar_core::Edge::Transfer) never does.
    /// On a ring `noisy[0]` is the seam face between the last and the first cell and
    /// `noisy[cells]` is not read.
    pub noisy: Vec<bool>,
    /// A ring: the last cell's right neighbour is the first cell, through an ordinary face
    /// (the seam, local face `0`); the step's edges are then not read.
    #[serde(default)]
    pub periodic: bool,
    /// The chemical Langevin reaction term of `0 -> A`, `A -> 0`.
    #[serde(default)]
    pub reactions: Reactions,
    /// Whether the reaction term carries its noise (a stochastic continuum) or is the mean
    /// rate alone (a deterministic one).
    #[serde(default)]
    pub reaction_noise: bool,
}

impl Default for DiffusionParams {
    /// The article's stochastic block: 20 cells on `[0, 1]`, `D = 1`, explicit,
    /// `dt = dt_max / 20` (`lambda = 0.025`), every face noisy.
    fn default() -> Self {
        Self::stochastic(20, 0.05, 1.0, 0.05 * 0.05 / 2.0 / 20.0, Scheme::Explicit)
    }
}

impl DiffusionParams {
    /// A fully stochastic block: every face noisy.
    pub fn stochastic(cells: usize, dx: f64, diffusion: f64, dt: f64, scheme: Scheme) -> Self {
        Self {
            cells,
            dx,
            diffusion,
            dt,
            scheme,
            noisy: vec![true; cells + 1],
            periodic: false,
            reactions: Reactions::NONE,
            reaction_noise: true,
        }
    }

    /// A deterministic block (Fick's law only): no face noisy.
    pub fn deterministic(cells: usize, dx: f64, diffusion: f64, dt: f64, scheme: Scheme) -> Self {
        Self {
            cells,
            dx,
            diffusion,
            dt,
            scheme,
            noisy: vec![false; cells + 1],
            periodic: false,
            reactions: Reactions::NONE,
            reaction_noise: false,
        }
    }

    /// The same block closed into a ring.
    pub fn ring(self) -> Self {
        Self {
            periodic: true,
            ..self
        }
    }

    /// The same block with the reaction term of `reactions`.
    pub fn with_reactions(self, reactions: Reactions) -> Self {
        Self { reactions, ..self }
    }

    /// `lambda = D dt / dx^2`.
    pub fn lambda(&self) -> f64 {
        ar_core::grid::lambda(self.diffusion, self.dt, self.dx)
    }

    /// The explicit scheme's stability bound `dt_max = dx^2 / (2 D)`.
    pub fn dt_max(&self) -> f64 {
        ar_core::grid::dt_max(self.diffusion, self.dx)
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// [`SpdeError::NoCells`] for `cells == 0`; [`SpdeError::NotPositive`] for a `dx`, `D` or
    /// `dt` that is not positive and finite; [`SpdeError::ExplicitUnstable`] for the explicit
    /// scheme with `lambda > 1/2`; [`SpdeError::ExplicitDecayUnstable`] for the explicit
    /// scheme with decay beyond `4 lambda + k2 dt <= 2`; [`SpdeError::NoiseMaskLength`] unless
    /// `noisy.len() == cells + 1`.
    pub fn validate(&self) -> Result<(), SpdeError> {
        if self.cells == 0 {
            return Err(SpdeError::NoCells);
        }
        for (key, value) in [
            ("dx", self.dx),
            ("diffusion", self.diffusion),
            ("dt", self.dt),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SpdeError::NotPositive { key, value });
            }
        }
        let lambda = self.lambda();
        if !lambda.is_finite() {
            return Err(SpdeError::NotPositive {
                key: "dt",
                value: self.dt,
            });
        }
        if self.scheme == Scheme::Explicit && lambda > 0.5 {
            return Err(SpdeError::ExplicitUnstable {
                dt: self.dt,
                dt_max: self.dt_max(),
                lambda,
            });
        }
        let k2 = self.reactions.degradation;
        if self.scheme == Scheme::Explicit
            && k2.is_finite()
            && !ar_core::grid::explicit_stable(self.diffusion, self.dx, k2, self.dt)
        {
            return Err(SpdeError::ExplicitDecayUnstable {
                dt: self.dt,
                dt_max: ar_core::grid::dt_max_decay(self.diffusion, self.dx, k2),
                degradation: k2,
            });
        }
        if self.noisy.len() != self.cells + 1 {
            return Err(SpdeError::NoiseMaskLength {
                cells: self.cells,
                got: self.noisy.len(),
            });
        }
        for (key, value) in [
            ("creation_rate", self.reactions.creation),
            ("degradation_rate", self.reactions.degradation),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SpdeError::NegativeRate { key, value });
            }
        }
        Ok(())
    }
}

/// Coefficients of the step, precomputed once from validated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coeffs {
    /// `lambda dx = D dt / dx`: Fick transfer per unit density difference (explicit).
    pub(crate) lambda_dx: f64,
    /// `lambda dx / 2`: the same at each of the two Crank–Nicolson time levels.
    pub(crate) half_lambda_dx: f64,
    /// `1 / dx`.
    pub(crate) inv_dx: f64,
    /// Noise amplitude `sqrt(D dt / dx)` (see [`crate::noise::face_noise`]).
    pub(crate) amp: f64,
    /// Whether the reaction term is on, and whether it draws noise.
    pub(crate) react: bool,
    pub(crate) react_noise: bool,
    /// `k1 dt`: density created per step.
    pub(crate) k1_dt: f64,
    /// `k2 dt`: the explicit death term per unit density.
    pub(crate) k2_dt: f64,
    /// `k2 dt / 2`: the death term at each Crank–Nicolson time level.
    pub(crate) half_k2_dt: f64,
    /// `k1`, `k2` and the reaction noise amplitude `sqrt(dt / dx)` (0 without reaction
    /// noise): the noise is `sqrt(dt / dx) sqrt(k1 + k2 max(0, rho)) xi`.
    pub(crate) k1: f64,
    pub(crate) k2: f64,
    pub(crate) react_amp: f64,
}

impl Coeffs {
    pub(crate) fn new(p: &DiffusionParams) -> Self {
        let lambda_dx = p.diffusion * p.dt / p.dx;
        let r = p.reactions;
        Self {
            lambda_dx,
            half_lambda_dx: 0.5 * lambda_dx,
            inv_dx: 1.0 / p.dx,
            amp: lambda_dx.sqrt(),
            react: r.is_active(),
            react_noise: r.is_active() && p.reaction_noise,
            k1_dt: r.creation * p.dt,
            k2_dt: r.degradation * p.dt,
            half_k2_dt: 0.5 * r.degradation * p.dt,
            k1: r.creation,
            k2: r.degradation,
            react_amp: if p.reaction_noise {
                (p.dt / p.dx).sqrt()
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_article_block() {
        let p = DiffusionParams::default();
        assert!(p.validate().is_ok());
        assert!((p.lambda() - 0.025).abs() < 1e-12);
        assert_eq!(p.noisy.len(), 21);
    }

    #[test]
    fn rejects_bad_parameters() {
        let good = DiffusionParams::stochastic(4, 0.1, 1.0, 0.001, Scheme::Explicit);
        assert_eq!(
            DiffusionParams {
                cells: 0,
                noisy: vec![true],
                ..good.clone()
            }
            .validate(),
            Err(SpdeError::NoCells)
        );
        for (bad, key) in [
            (
                DiffusionParams {
                    dx: 0.0,
                    ..good.clone()
                },
                "dx",
            ),
            (
                DiffusionParams {
                    diffusion: f64::NAN,
                    ..good.clone()
                },
                "diffusion",
            ),
            (
                DiffusionParams {
                    dt: -1.0,
                    ..good.clone()
                },
                "dt",
            ),
            (
                DiffusionParams {
                    dt: f64::INFINITY,
                    ..good.clone()
                },
                "dt",
            ),
        ] {
            match bad.validate() {
                Err(SpdeError::NotPositive { key: k, .. }) => assert_eq!(k, key),
                other => panic!("expected NotPositive for {key}, got {other:?}"),
            }
        }
        let short = DiffusionParams {
            noisy: vec![true; 4],
            ..good.clone()
        };
        assert_eq!(
            short.validate(),
            Err(SpdeError::NoiseMaskLength { cells: 4, got: 4 })
        );
    }

    #[test]
    fn explicit_decay_bound() {
        // lambda = 0.45 leaves 4 lambda = 1.8: k2 dt may be at most 0.2.
        let p = DiffusionParams::deterministic(3, 0.1, 1.0, 0.0045, Scheme::Explicit);
        let ok = p.clone().with_reactions(Reactions {
            creation: 0.0,
            degradation: 0.19 / 0.0045,
        });
        assert!(ok.validate().is_ok());
        let bad = p.clone().with_reactions(Reactions {
            creation: 0.0,
            degradation: 0.21 / 0.0045,
        });
        let err = bad.validate().unwrap_err();
        assert!(
            matches!(err, SpdeError::ExplicitDecayUnstable { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("degradation_rate"), "{err}");
        // Crank-Nicolson takes any decay.
        let cn = DiffusionParams {
            scheme: Scheme::CrankNicolson,
            ..bad
        };
        assert!(cn.validate().is_ok());
    }

    #[test]
    fn explicit_limit_names_time_dt_and_the_bound() {
        // lambda = 0.5 exactly is stable; just above is not.
        let edge = DiffusionParams::deterministic(3, 0.1, 2.0, 0.0025, Scheme::Explicit);
        assert!((edge.lambda() - 0.5).abs() < 1e-12);
        assert!(edge.validate().is_ok());
        let over = DiffusionParams {
            dt: 0.003,
            ..edge.clone()
        };
        let err = over.validate().unwrap_err();
        assert!(matches!(err, SpdeError::ExplicitUnstable { .. }));
        let msg = err.to_string();
        assert!(msg.starts_with("dt"), "{msg}");
        assert!(
            msg.contains("explicit stability limit dt_max = 0.0025"),
            "{msg}"
        );
        assert!(msg.contains("1/2"), "{msg}");
        // Crank-Nicolson takes any step.
        assert!(DiffusionParams {
            scheme: Scheme::CrankNicolson,
            dt: 1.0,
            ..edge
        }
        .validate()
        .is_ok());
    }
}
