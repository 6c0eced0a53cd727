//! `arsim check`: a config's validation and the derived numbers it implies.

use crate::config::System;
use crate::plan::{check_runnable, load};
use std::path::Path;

/// `arsim check`: validate, check the run fits, print the derived numbers.
///
/// # Errors
/// [`crate::config::ConfigError`] for invalid input.
pub fn check(config: &Path) -> anyhow::Result<()> {
    let (cfg, sys) = load(config)?;
    check_runnable(&cfg, &sys)?;
    print!("{}", check_text(&sys));
    Ok(())
}

/// The derived numbers of a config that `arsim check` prints.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckNumbers {
    /// Cell width (1 for the train model).
    pub dx: f64,
    /// Particle time step.
    pub dt: f64,
    /// Continuum time step (`substeps * dt`).
    pub continuum_dt: f64,
    /// Largest stable particle step: the explicit bound `dx^2 / (2 D)` (diffusion), `tau`
    /// (trains).
    pub dt_max: f64,
    /// `D dt / dx^2` of the particle step (`D = 1/(2 tau)` for trains).
    pub lambda: f64,
    /// `D dt / dx^2` of the continuum step (diffusion).
    pub continuum_lambda: Option<f64>,
    /// Expected walkers per cell at the left and right reservoirs (diffusion).
    pub expected_walkers: Option<[f64; 2]>,
    /// Expected jump events per particle step per train (trains).
    pub expected_jumps: Option<f64>,
}

/// The numbers of [`check_text`].
pub fn check_numbers(sys: &System) -> CheckNumbers {
    match sys {
        System::Diffusion(d) => CheckNumbers {
            dx: d.grid.dx(),
            dt: d.dt,
            continuum_dt: d.continuum_dt(),
            dt_max: d.grid.dt_max(d.diffusion),
            lambda: d.lambda(),
            continuum_lambda: Some(d.grid.lambda(d.diffusion, d.continuum_dt())),
            expected_walkers: Some([d.left_density * d.grid.dx(), d.right_density * d.grid.dx()]),
            expected_jumps: None,
        },
        System::Train(t) => CheckNumbers {
            dx: 1.0,
            dt: t.dt,
            continuum_dt: t.continuum_dt(),
            dt_max: t.dt_max(),
            lambda: t.dt * t.rate(),
            continuum_lambda: None,
            expected_walkers: None,
            expected_jumps: Some(t.dt / t.tau * 0.5 * (t.left.passengers + t.right.passengers)),
        },
        System::Exclusion(e) => CheckNumbers {
            dx: e.dx(),
            dt: e.dt,
            continuum_dt: e.dt,
            dt_max: e.dt_max(),
            lambda: e.lambda(),
            continuum_lambda: Some(e.lambda()),
            expected_walkers: Some([e.left_density * e.dx(), e.right_density * e.dx()]),
            expected_jumps: None,
        },
    }
}

/// The text `arsim check` prints.
pub fn check_text(sys: &System) -> String {
    let l = sys.layout();
    let n = check_numbers(sys);
    let mut s = String::new();
    let region = if l.particle_cells.is_empty() {
        "none".to_string()
    } else {
        format!(
            "cells {}..={} (1-based)",
            l.particle_cells.start + 1,
            l.particle_cells.end
        )
    };
    let dt_line = format!(
        "dt         {} (particle step); continuum step {}\n",
        n.dt, n.continuum_dt
    );
    match sys {
        System::Diffusion(d) => {
            s += &format!(
                "model      diffusion, {} cells, length {}\n",
                d.grid.cells, d.grid.length
            );
            s += &format!("dx         {}\n", n.dx);
            s += &dt_line;
            s += &format!(
                "dt_max     {} (explicit stability, lambda = 1/2)\n",
                n.dt_max
            );
            s += &format!(
                "lambda     {} (continuum {})\n",
                n.lambda,
                n.continuum_lambda.unwrap_or(f64::NAN)
            );
            let [left, right] = n.expected_walkers.unwrap_or([f64::NAN; 2]);
            s += &format!(
                "expected   {left} walkers per cell at the left reservoir, {right} at the right\n"
            );
        }
        System::Train(t) => {
            s += &format!("model      train, {} trains (dx = 1)\n", t.trains);
            s += &dt_line;
            s += &format!("dt_max     {} (= tau)\n", n.dt_max);
            s += &format!("lambda     {} (D dt/dx^2 with D = 1/(2 tau))\n", n.lambda);
            s += &format!(
                "platforms  {} passengers at v = {} | {} passengers at v = {}\n",
                t.left.passengers, t.left.velocity, t.right.passengers, t.right.velocity
            );
            s += &format!(
                "expected   {:.1} jump events per particle step per train\n",
                n.expected_jumps.unwrap_or(f64::NAN)
            );
        }
        System::Exclusion(e) => s += &crate::exclusion::check_lines(e),
    }
    s += &format!(
        "methods    particle {:?}, continuum {:?}, scheme {:?}\n",
        l.particle, l.continuum, l.scheme
    );
    s += &format!("particles  {region}\n");
    s += &format!(
        "coupling   {:?}, substeps {}, handshake {}, reservoir {}\n",
        l.coupling,
        l.substeps,
        l.handshake.name(),
        l.reservoir.name()
    );
    s += "config ok\n";
    s
}
