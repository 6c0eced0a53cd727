//! The exclusion model in the CLI: its config section, its `arsim check` lines, and the
//! current and shock outputs of its runs (the measurements themselves are the
//! [`ar_driver`] observers [`ar_driver::MiddleCurrent`] and [`ar_driver::ShockTracker`]).

use crate::config::{forbid, need, Config, ConfigError};
use ar_core::system::{ExclusionStart, ExclusionSystem, Layout, System};
use ar_core::Boundary;

impl Config {
    /// Resolve `physics.model = "exclusion"` (docs/exclusion.md: right_rate, left_rate, left_density,
    /// right_density, sites_per_cell; `grid.length` is not read, `dx = sites_per_cell`).
    pub(crate) fn resolve_exclusion(&self, layout: Layout) -> Result<System, ConfigError> {
        let p = &self.physics;
        forbid(
            "exclusion",
            &[
                ("physics.diffusion", p.diffusion.is_some()),
                ("physics.tau", p.tau.is_some()),
                ("physics.left_passengers", p.left_passengers.is_some()),
                ("physics.right_passengers", p.right_passengers.is_some()),
                ("physics.left_velocity", p.left_velocity.is_some()),
                ("physics.right_velocity", p.right_velocity.is_some()),
                ("physics.creation_rate", p.creation_rate.is_some()),
                ("physics.degradation_rate", p.degradation_rate.is_some()),
            ],
        )?;
        let ends = [
            p.left_boundary.unwrap_or_default(),
            p.right_boundary.unwrap_or_default(),
        ];
        for (key, b) in ["physics.left_boundary", "physics.right_boundary"]
            .iter()
            .zip(ends)
        {
            if b == Boundary::Wall {
                return Err(ConfigError(format!(
                    "{key} = \"wall\" is not offered for physics.model = \"exclusion\" (reservoir or periodic)"
                )));
            }
        }
        if (ends[0] == Boundary::Periodic) != (ends[1] == Boundary::Periodic) {
            return Err(ConfigError(
                "physics.left_boundary and physics.right_boundary: periodic is both ends or neither".into(),
            ));
        }
        let periodic = ends[0] == Boundary::Periodic;
        let (left_density, right_density) = if periodic {
            if p.left_density.is_some() || p.right_density.is_some() {
                return Err(ConfigError(
                    "physics.left_density / right_density belong to reservoir ends, not a periodic domain".into(),
                ));
            }
            (0.0, 0.0)
        } else {
            (
                need("physics.left_density", p.left_density)?,
                need("physics.right_density", p.right_density)?,
            )
        };
        let m = &self.measure;
        if m.shock {
            if self.time.burn_in != 0 {
                return Err(ConfigError(format!(
                    "time.burn_in = {} must be 0 with measure.shock = true (the shock is tracked from its start)",
                    self.time.burn_in
                )));
            }
            if right_density <= left_density {
                return Err(ConfigError(format!(
                    "measure.shock needs physics.right_density > left_density (got {right_density} <= {left_density}): a stable shock rises to the right"
                )));
            }
        }
        let mut s = ExclusionSystem {
            cells: self.grid.cells,
            sites_per_cell: p.sites_per_cell.unwrap_or(32),
            right_rate: p.right_rate.unwrap_or(1.0),
            left_rate: p.left_rate.unwrap_or(0.0),
            left_density,
            right_density,
            dt: 0.0,
            layout,
            periodic,
            initial_density: p.initial_density,
            start: if m.shock {
                ExclusionStart::Step
            } else {
                ExclusionStart::Profile
            },
        };
        if m.shock && s.right_rate <= s.left_rate {
            return Err(ConfigError(format!(
                "measure.shock needs physics.right_rate > left_rate (got {} <= {}): the shock is held by the drift",
                s.right_rate, s.left_rate
            )));
        }
        // dt_max of the continuum; 0 sites or rates are reported by validate below.
        let dt_max = if s.sites_per_cell > 0 && s.right_rate + s.left_rate > 0.0 {
            s.dt_max()
        } else {
            f64::NAN
        };
        s.dt = self.dt(dt_max)?;
        s.validate().map_err(|e| self.time.explain(e, dt_max))?;
        Ok(System::Exclusion(s))
    }
}

/// The lines of `arsim check` for an exclusion system.
pub fn check_lines(e: &ExclusionSystem) -> String {
    let (dif, adv) = e.dt_bounds();
    let mut s = format!(
        "model      exclusion, {} cells of {} sites (dx = {}), p = {}, q = {}\n",
        e.cells,
        e.sites_per_cell,
        e.dx(),
        e.right_rate,
        e.left_rate
    );
    s += &format!("dt         {}\n", e.dt);
    s += &format!(
        "dt_max     {} (explicit exclusion PDE: dx^2/(2D) = {dif}, advective {adv})\n",
        e.dt_max()
    );
    s += &format!("lambda     {} (D dt/dx^2, D = (p + q)/2)\n", e.lambda());
    if e.periodic {
        s += &format!(
            "ring       initial occupation {}\n",
            e.initial_density.unwrap_or(f64::NAN)
        );
    } else {
        s += &format!(
            "reservoirs occupation {} | {}\n",
            e.left_density, e.right_density
        );
    }
    let sites = (e.layout.particle_cells.len() * e.sites_per_cell) as f64;
    s += &format!(
        "expected   {:.1} hop attempts per step in the particle block\n",
        (e.right_rate + e.left_rate) * sites * e.dt
    );
    s
}

/// The observers of a run of `sys`: for an open exclusion system the current through the
/// middle face (global face `M / 2`) and, with `measure.shock` (a
/// [`ExclusionStart::Step`] start), the shock tracker; `None` for every other system.
pub fn observers(sys: &System, setup: &ar_driver::Setup) -> crate::run::Measures {
    let System::Exclusion(e) = sys else {
        return None;
    };
    if e.periodic {
        return None;
    }
    let current = ar_driver::MiddleCurrent::new(setup, e.cells / 2, e.dx(), e.dt);
    let shock = (e.start == ExclusionStart::Step)
        .then(|| ar_driver::ShockTracker::new(e.dx(), e.dt, e.right_density - e.left_density));
    Some((current, shock))
}

/// `shock.csv`: `time,mean,var,var_err` of the shock displacement over the replicas.
pub fn shock_csv(t: &ar_driver::ShockTracker) -> String {
    let mut s = String::from("time,mean,var,var_err\n");
    for r in t.rows() {
        s += &format!("{},{},{},{}\n", r.time, r.mean, r.var, r.var_err);
    }
    s
}

/// What an exclusion run adds to its files and `summary.json`: `"current": {"mean", "err",
/// "theory"}` (particles through the middle face per unit time, batch-means error; the
/// exact stationary current where the theory has one) and, with a shock, `shock.csv` and
/// `"shock_diffusion": {"mean", "err", "exact"}` (Ferrari–Fontes `D_s`).
pub fn outputs(
    files: &mut crate::output::Files,
    summary: &mut serde_json::Value,
    sys: &System,
    measures: &crate::run::Measures,
    theory: Option<&ar_theory::Moments>,
) {
    let (System::Exclusion(e), Some((current, shock))) = (sys, measures) else {
        return;
    };
    let th = theory.and_then(|t| t.current);
    if let Some(c) = current.estimate() {
        summary["current"] = serde_json::json!({ "mean": c.mean, "err": c.err, "theory": th });
    }
    if let Some(t) = shock {
        files.text("shock.csv", shock_csv(t));
        let exact = ar_theory::exclusion::shock_diffusion(
            e.right_rate,
            e.left_rate,
            e.left_density,
            e.right_density,
        );
        if let Some(d) = t.diffusion() {
            summary["shock_diffusion"] =
                serde_json::json!({ "mean": d.mean, "err": d.err, "exact": exact });
        }
    }
}
