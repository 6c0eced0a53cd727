//! The TOML config of docs/user-guide.md: parsing (unknown keys are errors that name the key) and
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
    ) -> Result<Option<ar_driver::SpectrumLayout>, ConfigError> {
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
        Ok(Some(ar_driver::SpectrumLayout {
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

mod resolve;
#[cfg(test)]
mod tests;
