use rand::Rng;
use rand_distr::{Distribution, Poisson};
use serde::{Deserialize, Serialize};

/// How a reservoir, handshake or initial cell is filled with particles from a mean count
/// `m = rho dx` (docs/algorithms.md).
///
/// The article stresses that both the mean and the variance near a coupling interface
/// depend on this choice, so both rules are offered and neither is hidden.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fill {
    /// `N ~ Poisson(m)`: the equilibrium distribution of ideal particles; variance `m`.
    #[default]
    Poisson,
    /// `N = floor(m + U)`, `U ~ U(0,1)`: mean-exact, variance `f (1 - f)` with
    /// `f = m - floor(m)` (sub-Poisson).
    Rounded,
}

impl Fill {
    /// Draw a particle count with mean `mean` (negative means are clamped to zero: a
    /// continuum density that a fluctuation drove negative sends no particles).
    pub fn sample<R: Rng + ?Sized>(&self, mean: f64, rng: &mut R) -> u64 {
        if mean.is_nan() || mean <= 0.0 {
            return 0;
        }
        match self {
            Fill::Poisson => match Poisson::new(mean) {
                Ok(p) => p.sample(rng) as u64,
                // rand_distr refuses means beyond ~1.8e19; no physical cell holds that many.
                Err(_) => mean.round() as u64,
            },
            Fill::Rounded => (mean + rng.random::<f64>()).floor() as u64,
        }
    }

    /// Variance of the count drawn for mean `mean`: `m` (Poisson) or `f (1 - f)` (rounded).
    pub fn variance(&self, mean: f64) -> f64 {
        if mean.is_nan() || mean <= 0.0 {
            return 0.0;
        }
        match self {
            Fill::Poisson => mean,
            Fill::Rounded => {
                let f = mean - mean.floor();
                f * (1.0 - f)
            }
        }
    }

    /// The config name of the rule (`"poisson"` or `"rounded"`).
    pub fn name(&self) -> &'static str {
        match self {
            Fill::Poisson => "poisson",
            Fill::Rounded => "rounded",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed;

    #[test]
    fn rounded_is_mean_exact_and_sub_poisson() {
        let mut rng = seed::stream(1, 0, seed::Component::Particles);
        let n = 200_000;
        let m = 3.3;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = Fill::Rounded.sample(m, &mut rng) as f64;
            assert!(x == 3.0 || x == 4.0);
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // 5 sigma: sd of the mean is sqrt(0.21 / n) ~ 1.0e-3.
        assert!((mean - m).abs() < 5.0 * (0.21f64 / n as f64).sqrt());
        assert!((var - Fill::Rounded.variance(m)).abs() < 0.01);
    }

    #[test]
    fn zero_and_negative_means_give_nothing() {
        let mut rng = seed::stream(1, 0, seed::Component::Particles);
        assert_eq!(Fill::Poisson.sample(0.0, &mut rng), 0);
        assert_eq!(Fill::Rounded.sample(-2.0, &mut rng), 0);
        assert_eq!(Fill::Poisson.sample(f64::NAN, &mut rng), 0);
    }
}
