//! The two dynamic-correlation figures, two descriptions (a `LagFigure`) of the one lag
//! figure in `figure/lagged/`: pure particles, the stochastic hybrid and the deterministic
//! hybrid (particles in cells or trains 1..10), two-time correlations measured with
//! batch-means errors and overlaid with the exact theory (see `docs/dynamics.md`).
//!
//! | | `arsim figure dynamics` | `arsim figure dynamics-train` |
//! |---|---|---|
//! | system | open equilibrium diffusion: 20 cells, `rho = 1000` at both ends, `lambda = 0.025`, lattice walkers | 20 trains, `tau = 1`, platforms of 100 passengers at velocities -1 (left) and +1 (right) |
//! | quantity | `<d rho_i(t + k) d rho_j(t)>` normalised by `rho/dx` | `<dv_i(t + k) dv_j(t)>` (lag `k` in steps of `dt = 0.05 tau`), unnormalised as in Figures 6 and 7 |
//! | theory | `A^k C` | `J A^k C J^T` from the discrete-time step map of the driver's own step ([`ar_theory::train::discrete_hybrid`], every layout) |
//! | (a)–(d) | the diagonal `(i, i)` across the grid at `k = 1, 10, 100, 1000` | row `j = 6` across the trains at `k = 1, 10, 100, 1000` |
//! | (e), (f) | autocorrelation of cell 5 (particle region) and cell 15 (continuum) against the lag | autocorrelation of train 6 (particle region) and train 15 (continuum of the hybrids) against the lag |
//! | (g), (h) | the interface pair `(11, 10)` and `(10, 11)` against the lag, stochastic and deterministic hybrid (equal for a time-reversible system; the pure particle theory, dashed grey, is the reference) | — |
//! | files | `dynamics.{png,svg}`, `dynamics.csv`, `dynamics_theory.csv`, `dynamics_summary.json` | `dynamics_train.{png,svg}`, `dynamics_train.csv`, `dynamics_train_theory.csv`, `dynamics_train_summary.json` |
//!
//! Cells and trains are 1-based. `STEM.csv` holds every plotted measured entry
//! (`system,panel,lag,i,j,measured,error,theory,z`), `STEM_theory.csv` the theory lines on
//! a dense set of lags, `STEM_summary.json` the runs, max |z| per system and key numbers.

use super::lagged::{lag_figure, Column, LagFigure, Panels, Quantity};
use super::{shipped, Shipped};
use std::path::Path;

/// Lags of the diagonal panels of `dynamics`.
pub const DIAGONAL_LAGS: [usize; 4] = [1, 10, 100, 1000];

/// `arsim figure dynamics`.
const DIFFUSION: LagFigure = LagFigure {
    name: "dynamics",
    stem: "dynamics",
    title: "Two-time correlations, open equilibrium diffusion, lattice walkers",
    configs: [
        shipped!("dynamics-particles.toml", 6_000_000),
        shipped!("dynamics-stochastic-hybrid.toml", 6_000_000),
        shipped!("dynamics-deterministic-hybrid.toml", 6_000_000),
    ],
    quantity: Quantity::Density,
    panels: &[
        Panels::Profile {
            lags: &DIAGONAL_LAGS,
            column: Column::Diagonal,
            theory: "lines: exact theory A^k C",
        },
        Panels::Auto {
            cells: &[5, 15],
            theory: "lines: exact theory",
        },
        Panels::Pair {
            pair: (11, 10),
            systems: &[1, 2],
        },
    ],
    theory_entries: &[(5, 5), (10, 10), (15, 15), (15, 5), (11, 10), (10, 11)],
    key_entries: &[
        (1000, 5, 5),
        (1000, 10, 10),
        (1000, 15, 5),
        (100, 5, 5),
        (10, 15, 15),
        (10, 11, 10),
        (10, 10, 11),
        (1, 11, 10),
        (1, 10, 11),
    ],
    printed: &[
        ("k=1000 (5,5) ", 1000, 5, 5),
        (", (10,10) ", 1000, 10, 10),
        ("; k=10 (11,10) ", 10, 11, 10),
        (", (10,11) ", 10, 10, 11),
    ],
};

/// `arsim figure dynamics-train`.
const TRAIN: LagFigure = LagFigure {
    name: "dynamics-train",
    stem: "dynamics_train",
    title: "Two-time velocity correlations, train model, platforms v = -1 / +1",
    configs: [
        shipped!("dynamics-train-particles.toml", 4_000_000),
        shipped!("dynamics-train-stochastic-hybrid.toml", 4_000_000),
        shipped!("dynamics-train-deterministic-hybrid.toml", 4_000_000),
    ],
    quantity: Quantity::Velocity,
    panels: &[
        Panels::Profile {
            lags: &[1, 10, 100, 1000],
            column: Column::Row(6),
            theory: "lines: exact theory J A^k C J^T",
        },
        Panels::Auto {
            cells: &[6, 15],
            theory: "lines: exact theory J A^k C J^T",
        },
    ],
    theory_entries: &[(6, 6), (15, 15), (10, 6), (15, 6), (20, 6)],
    key_entries: &[
        (1, 6, 6),
        (10, 6, 6),
        (100, 6, 6),
        (1000, 6, 6),
        (10, 15, 15),
        (100, 15, 15),
        (1000, 15, 15),
        (100, 15, 6),
        (1000, 15, 6),
        (1000, 20, 6),
    ],
    printed: &[
        ("(6,6) k=10 ", 10, 6, 6),
        (", k=1000 ", 1000, 6, 6),
        ("; (15,6) k=1000 ", 1000, 15, 6),
        ("; (15,15) k=100 ", 100, 15, 15),
    ],
};

/// The shipped configs of `dynamics`.
pub fn configs() -> [Shipped; 3] {
    DIFFUSION.configs
}

/// The shipped configs of `dynamics-train`.
pub fn train_configs() -> [Shipped; 3] {
    TRAIN.configs
}

/// Run `arsim figure dynamics` and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn dynamics(out: &Path, quick: bool) -> anyhow::Result<()> {
    lag_figure(&DIFFUSION, out, quick)
}

/// Run `arsim figure dynamics-train` and write its files into `out` (see
/// [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn dynamics_train(out: &Path, quick: bool) -> anyhow::Result<()> {
    lag_figure(&TRAIN, out, quick)
}
