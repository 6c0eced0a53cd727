//! The TOML config of SPEC §8: parsing (unknown keys are errors that name the key) and
//! resolution into a validated [`System`].

pub use ar_core::system::System;
use ar_core::system::{
    ContinuumKind, Coupling, DiffusionSystem, Layout, Param, ParticleKind, Platform, Scheme,
    SystemError, TrainSystem,
};
use ar_core::{Boundary, Fill, Grid, Reactions};
use serde::{Deserialize, Serialize};

/// A config error: one line that names the key and the limit (exit code 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

impl From<SystemError> for ConfigError {
    fn from(e: SystemError) -> Self {
        ConfigError(e.to_string())
    }
}

impl TimeConfig {
    /// A system error in the words of this `[time]` section: an error about the time step
    /// names `time.dt_fraction` (with its value) when that is what the config gave.
    pub(crate) fn explain(&self, e: SystemError, dt_max: f64) -> ConfigError {
        let Some(f) = self.dt_fraction else {
            return e.into();
        };
        match e {
            SystemError::Unstable {
                bound,
                dt,
                step,
                step_max,
                lambda,
            } => ConfigError(format!(
                "time.dt_fraction = {f} (dt = {dt}) {}",
                ar_core::system::unstable_text(bound, step, step_max, lambda)
            )),
            SystemError::OutOfRange {
                param: Param::Dt,
                value,
                limit,
            } => ConfigError(format!(
                "time.dt_fraction = {f} gives dt = {value} (dt_max = {dt_max}), which {limit}"
            )),
            e => e.into(),
        }
    }
}

fn bad<T>(s: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError(s.into()))
}

/// The whole config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[grid]`
    pub grid: GridConfig,
    /// `[physics]`
    pub physics: PhysicsConfig,
    /// `[method]`
    pub method: MethodConfig,
    /// `[time]`
    pub time: TimeConfig,
    /// `[run]`
    #[serde(default)]
    pub run: RunConfig,
    /// `[measure]`
    #[serde(default)]
    pub measure: MeasureConfig,
}

/// `[grid]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridConfig {
    /// Number of cells (trains).
    pub cells: usize,
    /// Domain length (ignored by the train model, where `dx = 1`).
    #[serde(default)]
    pub length: Option<f64>,
}

/// The physical model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Linear diffusion.
    Diffusion,
    /// The generalized train model.
    Train,
    /// The exclusion process (ASEP on sites) and its fluctuating PDE.
    Exclusion,
}

/// `[physics]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// `diffusion` or `train`.
    pub model: Model,
    /// Diffusion coefficient.
    pub diffusion: Option<f64>,
    /// Left reservoir density.
    pub left_density: Option<f64>,
    /// Right reservoir density.
    pub right_density: Option<f64>,
    /// Train model: mean time between a passenger's jumps.
    pub tau: Option<f64>,
    /// Passengers on the left platform.
    pub left_passengers: Option<f64>,
    /// Passengers on the right platform.
    pub right_passengers: Option<f64>,
    /// Velocity of the left platform.
    pub left_velocity: Option<f64>,
    /// Velocity of the right platform.
    pub right_velocity: Option<f64>,
    /// What lies beyond the left end: `reservoir` (default), `wall` or `periodic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_boundary: Option<Boundary>,
    /// What lies beyond the right end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_boundary: Option<Boundary>,
    /// Uniform initial density (required where no reservoir and no degradation fix the
    /// mass).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_density: Option<f64>,
    /// `k1`: particles created per unit length per unit time (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub creation_rate: Option<f64>,
    /// `k2`: the death rate of each particle (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degradation_rate: Option<f64>,
    /// Exclusion: right hop rate `p` (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_rate: Option<f64>,
    /// Exclusion: left hop rate `q` (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_rate: Option<f64>,
    /// Exclusion: lattice sites per cell `S` (default 32).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sites_per_cell: Option<usize>,
}

/// `[method]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodConfig {
    /// Particle method.
    pub particle: ParticleKind,
    /// Continuum method.
    pub continuum: ContinuumKind,
    /// Continuum scheme (default explicit).
    #[serde(default)]
    pub scheme: Scheme,
    /// Particle cells counted from the left.
    pub interface: Option<usize>,
    /// Particle block `[a, b]`, 1-based inclusive.
    pub particle_cells: Option<Vec<usize>>,
    /// Half-stochastic: faces `0..noisy_faces` carry noise.
    pub noisy_faces: Option<usize>,
    /// Handshake fill (default poisson).
    #[serde(default)]
    pub handshake: Fill,
    /// Outer reservoir fill (default poisson).
    #[serde(default)]
    pub reservoir: Fill,
    /// Time coupling (default particles-first).
    #[serde(default)]
    pub coupling: Coupling,
    /// Particle steps per continuum step (default 1).
    #[serde(default = "one")]
    pub substeps: usize,
}

fn one() -> usize {
    1
}

/// `[time]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    /// Particle time step.
    pub dt: Option<f64>,
    /// Particle time step as a fraction of `dt_max`.
    pub dt_fraction: Option<f64>,
    /// Measured continuum steps (run after `burn_in`).
    pub steps: u64,
    /// Continuum steps discarded first.
    #[serde(default)]
    pub burn_in: u64,
    /// Sample every this many continuum steps.
    #[serde(default = "one_u64")]
    pub sample_every: u64,
}

fn one_u64() -> u64 {
    1
}

/// `[run]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Master seed.
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Independent replicas.
    #[serde(default = "one_u64")]
    pub replicas: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            replicas: 1,
        }
    }
}

/// `[measure]`
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasureConfig {
    /// Lags (in continuum steps) of two-time correlations.
    #[serde(default)]
    pub lags: Vec<usize>,
    /// Sine modes (1-based) whose dynamic structure factor `S(k, omega)` is measured.
    #[serde(default)]
    pub spectrum_modes: Vec<usize>,
    /// Periodogram segment length `L` in continuum steps (default 4096).
    pub spectrum_segment: Option<usize>,
    /// Fourier indices `m` (`omega = 2 pi m / L`, `1 <= m <= L/2`); default the powers of two.
    #[serde(default)]
    pub spectrum_frequencies: Vec<usize>,
    /// Exclusion: start from a Bernoulli step and track the shock (`shock.csv`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub shock: bool,
}

impl MeasureConfig {
    /// The spectrum layout (modes, frequencies, segment), if spectra are asked for.
    ///
    /// # Errors
    /// Modes outside the grid, frequencies outside `1..=L/2`, a segment shorter than 2 or
    /// longer than the measured steps.
    pub fn spectrum(
        &self,
        cells: usize,
        steps: u64,
    ) -> Result<Option<ar_driver::Spectrum>, ConfigError> {
        if self.spectrum_modes.is_empty() {
            if self.spectrum_segment.is_some() || !self.spectrum_frequencies.is_empty() {
                return bad(
                    "measure.spectrum_segment / spectrum_frequencies need measure.spectrum_modes",
                );
            }
            return Ok(None);
        }
        let l = self.spectrum_segment.unwrap_or(4096);
        if l < 2 || l as u64 > steps {
            return bad(format!(
                "measure.spectrum_segment = {l} must be within 2..=time.steps ({steps})"
            ));
        }
        if let Some(&k) = self.spectrum_modes.iter().find(|&&k| k == 0 || k > cells) {
            return bad(format!(
                "measure.spectrum_modes: mode {k} must be within 1..={cells}"
            ));
        }
        let freqs: Vec<usize> = if self.spectrum_frequencies.is_empty() {
            (0..)
                .map(|e| 1usize << e)
                .take_while(|&m| 2 * m <= l)
                .collect()
        } else {
            self.spectrum_frequencies.clone()
        };
        if let Some(&m) = freqs.iter().find(|&&m| m == 0 || 2 * m > l) {
            return bad(format!(
                "measure.spectrum_frequencies: index {m} must be within 1..={}",
                l / 2
            ));
        }
        Ok(Some(ar_driver::Spectrum {
            modes: self.spectrum_modes.clone(),
            frequencies: freqs,
            segment: l,
        }))
    }
}

/// Turn a TOML parse error into one line: the message and the section and line it is in.
/// The line and `[section]` of a byte offset of the config text.
fn place(text: &str, at: usize) -> (usize, String) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let section = before
        .lines()
        .rev()
        .find_map(|l| {
            let t = l.trim();
            (t.starts_with('[') && t.ends_with(']')).then(|| t.to_string())
        })
        .unwrap_or_else(|| "top level".into());
    (line, section)
}

/// One line for a parse failure: the key the user wrote (`section.key`, from the path the
/// deserializer had reached), what is wrong with it in plain words, and its line.
fn parse_error(text: &str, e: &serde_path_to_error::Error<toml::de::Error>) -> ConfigError {
    let inner = e.inner();
    let msg = inner.message().trim().replace('\n', " ");
    let path = e.path().to_string();
    let path = (path != ".").then_some(path);
    // serde names the missing or unknown field in the message; the path is its table.
    let field = |prefix: &str| {
        msg.strip_prefix(prefix)
            .and_then(|r| r.split('`').next())
            .map(str::to_string)
    };
    let join = |table: &Option<String>, f: &str| match table {
        Some(t) => format!("{t}.{f}"),
        None => f.to_string(),
    };
    let (key, what) = if let Some(f) = field("missing field `") {
        (Some(join(&path, &f)), "is required".to_string())
    } else if let Some(f) = field("unknown field `") {
        let rest = msg
            .split_once(", expected")
            .map_or(String::new(), |(_, r)| format!(" (expected{r})"));
        let key = match &path {
            Some(p) if p == &f || p.ends_with(&format!(".{f}")) => p.clone(),
            _ => join(&path, &f),
        };
        (Some(key), format!("is not a known key{rest}"))
    } else {
        let plain = msg
            .replace("expected usize", "expected a whole number")
            .replace("expected u64", "expected a whole number")
            .replace("expected f64", "expected a number");
        (path, format!("is not valid: {plain}"))
    };
    let at = inner.span().map(|s| place(text, s.start));
    match (key, at) {
        (Some(k), Some((line, _))) => ConfigError(format!("config: {k} {what} (line {line})")),
        (Some(k), None) => ConfigError(format!("config: {k} {what}")),
        (None, Some((line, section))) => {
            ConfigError(format!("config: {what} (in {section}, line {line})"))
        }
        (None, None) => ConfigError(format!("config: {what}")),
    }
}

/// Parse a config text.
///
/// # Errors
/// Unknown or missing keys, wrong types, unknown method names: one line each, naming the
/// key as `section.key`.
pub fn parse(text: &str) -> Result<Config, ConfigError> {
    serde_path_to_error::deserialize(toml::Deserializer::new(text))
        .map_err(|e| parse_error(text, &e))
}

pub(crate) fn need(key: &str, v: Option<f64>) -> Result<f64, ConfigError> {
    v.ok_or_else(|| ConfigError(format!("missing key {key}")))
}

pub(crate) fn forbid(model: &str, keys: &[(&str, bool)]) -> Result<(), ConfigError> {
    for (k, present) in keys {
        if *present {
            return bad(format!("{k} does not apply to physics.model = \"{model}\""));
        }
    }
    Ok(())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[grid]
cells = 20
length = 1.0
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 1000.0
right_density = 1000.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 10
[time]
dt_fraction = 0.05
steps = 100
"#;

    fn err(text: &str) -> String {
        match parse(text).and_then(|c| c.resolve()) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e.0,
        }
    }

    #[test]
    fn base_resolves() {
        let s = parse(BASE).unwrap().resolve().unwrap();
        let System::Diffusion(d) = s else { panic!() };
        assert!((d.lambda() - 0.025).abs() < 1e-12);
        assert_eq!(d.layout.particle_cells, 0..10);
    }

    #[test]
    fn errors_name_the_key() {
        let e = err(&BASE.replace("cells = 20", "cells = 20\ncelss = 3"));
        assert!(e.contains("grid.celss"), "{e}");
        assert!(!e.contains('\n'));
        let e = err(&BASE.replace("diffusion = 1.0\n", ""));
        assert!(e.contains("physics.diffusion"), "{e}");
        let e = err(&BASE.replace("cells = 20", "cells = 0"));
        assert!(e.contains("grid.cells"), "{e}");
        let e = err(&BASE.replace("diffusion = 1.0", "diffusion = -1.0"));
        assert!(e.contains("physics.diffusion"), "{e}");
        let e = err(&BASE.replace("dt_fraction = 0.05", "dt_fraction = 1.5"));
        assert!(
            e.starts_with("time.dt_fraction = 1.5") && e.contains("1/2"),
            "{e}"
        );
        let e = err(&BASE.replace("dt_fraction = 0.05", "dt = 0.01"));
        assert!(e.starts_with("time.dt = 0.01") && e.contains("1/2"), "{e}");
        let e = err(&BASE.replace("steps = 100", "steps = 0"));
        assert!(e.contains("time.steps"), "{e}");
        let e = err(&BASE.replace("lattice-walkers", "latice-walkers"));
        assert!(e.contains("latice-walkers"), "{e}");
        let e = err(&BASE.replace("left_density = 1000.0", "left_density = nan"));
        assert!(e.contains("physics.left_density"), "{e}");
    }

    /// The boundary and reaction keys: each error is one line naming the key.
    #[test]
    fn boundary_and_reaction_keys() {
        let walls = BASE
            .replace("left_density = 1000.0\n", "left_boundary = \"wall\"\n")
            .replace(
                "right_density = 1000.0\n",
                "right_boundary = \"wall\"\ninitial_density = 1000.0\n",
            );
        let System::Diffusion(d) = parse(&walls).unwrap().resolve().unwrap() else {
            panic!()
        };
        assert_eq!(d.boundaries, [Boundary::Wall; 2]);
        assert!(d.is_closed());
        let cases = [
            (
                walls.replace("initial_density = 1000.0\n", ""),
                "physics.initial_density is required",
            ),
            (
                walls.replace("initial_density = 1000.0", "initial_density = 1001.0"),
                "physics.initial_density = 1001",
            ),
            (
                walls.replace("left_boundary = \"wall\"", "left_boundary = \"periodic\""),
                "periodic is both ends or neither",
            ),
            (
                walls.replace("left_boundary = \"wall\"", "left_boundary = \"wal\""),
                "wal",
            ),
            (
                walls.replace(
                    "initial_density = 1000.0",
                    "initial_density = 1000.0\nleft_density = 5.0",
                ),
                "physics.left_density is given but physics.left_boundary = \"wall\"",
            ),
            (
                BASE.replace(
                    "left_density = 1000.0\n",
                    "left_density = 1000.0\ndegradation_rate = -1.0\n",
                ),
                "physics.degradation_rate = -1",
            ),
            (
                BASE.replace("right_density = 1000.0\n", ""),
                "missing key physics.right_density",
            ),
        ];
        for (text, want) in cases {
            let e = err(&text);
            assert!(e.contains(want), "{e} (wanted {want})");
            assert!(!e.contains('\n'), "{e}");
        }
        // With degradation no initial density is needed; a ring with creation and decay.
        let ring = walls.replace("\"wall\"", "\"periodic\"").replace(
            "initial_density = 1000.0",
            "creation_rate = 3000.0\ndegradation_rate = 3.0",
        );
        let System::Diffusion(d) = parse(&ring).unwrap().resolve().unwrap() else {
            panic!()
        };
        assert!(d.is_periodic() && !d.is_closed());
        assert_eq!(d.initial_profile(), vec![1000.0; 20]);
    }
}
