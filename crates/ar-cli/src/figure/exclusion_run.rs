//! Running a shipped exclusion config with its observers (the current, the shock).

use super::Shipped;
use crate::config::System;
use crate::run::{self, Measures, RunResult};
use anyhow::Context;
use ar_driver::Plan;

/// A finished exclusion run of a shipped config.
#[derive(Debug)]
pub struct Measured {
    /// Which config.
    pub shipped: Shipped,
    /// Its resolved system.
    pub sys: System,
    /// The plan it ran with.
    pub opt: Plan,
    /// The built-in statistics.
    pub res: RunResult,
    /// The current and shock observers.
    pub measures: Measures,
}

impl Measured {
    /// Run `shipped` (quick: its quick steps, and `quick_replicas` replicas when given).
    ///
    /// # Errors
    /// A broken shipped config or a run failure.
    pub fn run(shipped: Shipped, quick: bool, quick_replicas: Option<u64>) -> anyhow::Result<Self> {
        let (cfg, sys) = shipped.load()?;
        let mut opt = shipped.options(&cfg, &sys, quick);
        if let (true, Some(r)) = (quick, quick_replicas) {
            opt.replicas = 0..r.min(cfg.run.replicas);
        }
        let (res, measures) =
            run::run_measured(&sys, &opt).with_context(|| format!("running {}", shipped.file))?;
        super::announce(shipped.file, &opt, &res);
        Ok(Self {
            shipped,
            sys,
            opt,
            res,
            measures,
        })
    }

    /// The run's record for a figure summary.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "config": format!("configs/figures/{}", self.shipped.file),
            "seed": self.opt.seed,
            "replicas": self.opt.replicas.end - self.opt.replicas.start,
            "steps": self.opt.steps,
            "burn_in": self.opt.burn_in,
            "sample_every": self.opt.sample_every,
            "samples": self.res.density.count(),
            "wall_seconds": self.res.wall_seconds,
            "negative_density_events": self.res.negative_events,
        })
    }
}
