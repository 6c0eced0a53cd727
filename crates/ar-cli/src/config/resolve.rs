//! From a parsed [`Config`] to a validated [`System`]: every key checked once, errors
//! naming the key the user wrote.

use super::*;

impl Config {
    /// Resolve into a validated system.
    ///
    /// # Errors
    /// One line naming the key and the limit.
    pub fn resolve(&self) -> Result<System, ConfigError> {
        let cells = self.grid.cells;
        if cells == 0 {
            return bad("grid.cells = 0 must be at least 1");
        }
        let t = &self.time;
        if t.steps == 0 {
            return bad("time.steps = 0 must be at least 1");
        }
        if t.sample_every == 0 {
            return bad("time.sample_every = 0 must be at least 1");
        }
        if self.run.replicas == 0 {
            return bad("run.replicas = 0 must be at least 1");
        }
        if self.measure.lags.contains(&0) {
            return bad("measure.lags: lag 0 is the covariance itself; lags must be at least 1");
        }
        self.measure.spectrum(cells, t.steps)?;
        let layout = self.layout(cells)?;
        let p = &self.physics;
        let sys = match p.model {
            Model::Diffusion => {
                forbid(
                    "diffusion",
                    &[
                        ("physics.tau", p.tau.is_some()),
                        ("physics.left_passengers", p.left_passengers.is_some()),
                        ("physics.right_passengers", p.right_passengers.is_some()),
                        ("physics.left_velocity", p.left_velocity.is_some()),
                        ("physics.right_velocity", p.right_velocity.is_some()),
                        ("physics.right_rate", p.right_rate.is_some()),
                        ("physics.left_rate", p.left_rate.is_some()),
                        ("physics.sites_per_cell", p.sites_per_cell.is_some()),
                        ("measure.shock", self.measure.shock),
                    ],
                )?;
                let boundaries = [
                    p.left_boundary.unwrap_or_default(),
                    p.right_boundary.unwrap_or_default(),
                ];
                let density = |side: usize,
                               key: &str,
                               v: Option<f64>|
                 -> Result<f64, ConfigError> {
                    let (bkey, b) = (
                        ["physics.left_boundary", "physics.right_boundary"][side],
                        boundaries[side],
                    );
                    match (b, v) {
                        (Boundary::Reservoir, v) => need(key, v),
                        (_, None) => Ok(0.0),
                        (_, Some(_)) => bad(format!(
                            "{key} is given but {bkey} = \"{}\": a density belongs to a reservoir end only",
                            b.name()
                        )),
                    }
                };
                let left_density = density(0, "physics.left_density", p.left_density)?;
                let right_density = density(1, "physics.right_density", p.right_density)?;
                let length = self.grid.length.unwrap_or(1.0);
                let grid = Grid::new(cells, length).map_err(|e| ConfigError(e.to_string()))?;
                let diffusion = need("physics.diffusion", p.diffusion)?;
                let dt_max = grid.dt_max(diffusion);
                let dt = self.dt(dt_max)?;
                let s = DiffusionSystem {
                    grid,
                    diffusion,
                    left_density,
                    right_density,
                    dt,
                    layout,
                    boundaries,
                    initial_density: p.initial_density,
                    reactions: Reactions {
                        creation: p.creation_rate.unwrap_or(0.0),
                        degradation: p.degradation_rate.unwrap_or(0.0),
                    },
                };
                s.validate().map_err(|e| t.explain(e, dt_max))?;
                System::Diffusion(s)
            }
            Model::Train => {
                forbid(
                    "train",
                    &[
                        ("physics.diffusion", p.diffusion.is_some()),
                        ("physics.left_density", p.left_density.is_some()),
                        ("physics.right_density", p.right_density.is_some()),
                        ("physics.left_boundary", p.left_boundary.is_some()),
                        ("physics.right_boundary", p.right_boundary.is_some()),
                        ("physics.initial_density", p.initial_density.is_some()),
                        ("physics.creation_rate", p.creation_rate.is_some()),
                        ("physics.degradation_rate", p.degradation_rate.is_some()),
                        ("physics.right_rate", p.right_rate.is_some()),
                        ("physics.left_rate", p.left_rate.is_some()),
                        ("physics.sites_per_cell", p.sites_per_cell.is_some()),
                        ("measure.shock", self.measure.shock),
                    ],
                )?;
                let tau = need("physics.tau", p.tau)?;
                let s = TrainSystem {
                    trains: cells,
                    tau,
                    left: Platform {
                        passengers: need("physics.left_passengers", p.left_passengers)?,
                        velocity: need("physics.left_velocity", p.left_velocity)?,
                    },
                    right: Platform {
                        passengers: need("physics.right_passengers", p.right_passengers)?,
                        velocity: need("physics.right_velocity", p.right_velocity)?,
                    },
                    dt: self.dt(tau)?,
                    layout,
                };
                s.validate().map_err(|e| t.explain(e, tau))?;
                System::Train(s)
            }
            Model::Exclusion => self.resolve_exclusion(layout)?,
        };
        Ok(sys)
    }

    pub(crate) fn dt(&self, dt_max: f64) -> Result<f64, ConfigError> {
        match (self.time.dt, self.time.dt_fraction) {
            (Some(_), Some(_)) => bad("time.dt and time.dt_fraction are both given: give one"),
            (None, None) => bad("missing key time.dt (or time.dt_fraction)"),
            (Some(dt), None) => Ok(dt),
            (None, Some(f)) => {
                if !(f.is_finite() && f > 0.0) {
                    return bad(format!(
                        "time.dt_fraction = {f} must be positive and finite"
                    ));
                }
                Ok(f * dt_max)
            }
        }
    }

    fn layout(&self, cells: usize) -> Result<Layout, ConfigError> {
        let m = &self.method;
        let hybrid = m.particle != ParticleKind::None && m.continuum != ContinuumKind::None;
        let particle_cells = match (m.interface, m.particle_cells.as_deref()) {
            (Some(_), Some(_)) => {
                return bad("method.interface and method.particle_cells are both given: give one")
            }
            (Some(i), None) => {
                if i == 0 || i > cells {
                    return bad(format!("method.interface = {i} must be within 1..{cells}"));
                }
                0..i
            }
            (None, Some(&[a, b])) => {
                if a == 0 || b < a || b > cells {
                    return bad(format!(
                        "method.particle_cells = [{a}, {b}] must satisfy 1 <= a <= b <= {cells}"
                    ));
                }
                a - 1..b
            }
            (None, Some(other)) => {
                return bad(format!(
                    "method.particle_cells = {other:?} must be two cells [first, last]"
                ))
            }
            (None, None) if hybrid => {
                return bad("missing key method.interface (or method.particle_cells) for a hybrid")
            }
            (None, None) if m.particle == ParticleKind::None => 0..0,
            (None, None) => 0..cells,
        };
        Ok(Layout {
            particle: m.particle,
            continuum: m.continuum,
            scheme: m.scheme,
            particle_cells,
            noisy_faces: m.noisy_faces,
            handshake: m.handshake,
            reservoir: m.reservoir,
            coupling: m.coupling,
            substeps: m.substeps,
        })
    }
}
