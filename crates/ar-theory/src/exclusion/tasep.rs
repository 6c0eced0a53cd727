//! TASEP with open ends: the exact finite-`L` stationary current and density profile of
//! Derrida, Evans, Hakim and Pasquier (J. Phys. A 26 (1993) 1493), by the matrix product
//! `DE = D + E`, `D|V> = (1/beta)|V>`, `<W|E = (1/alpha)<W|`, `Z_L = <W|(D + E)^L|V>`.
//!
//! Normal ordering `(D + E)^N = sum_{p=1}^{N} B_{N,p} sum_{k=0}^{p} E^k D^{p-k}` with the
//! ballot numbers `B_{N,p} = p (2N - 1 - p)! / (N! (N - p)!)` gives
//!
//! ```text
//! Z_N = sum_{p=1}^{N} B_{N,p} sum_{k=0}^{p} alpha^{-k} beta^{-(p-k)},   Z_0 = 1,
//! J   = Z_{L-1} / Z_L,
//! ```
//!
//! and `D (D + E)^n = sum_{k=0}^{n-1} Cat_k (D + E)^{n-k} + sum_{p=2}^{n+1} c_{n,p} D^p`
//! (`n >= 1`; `Cat_k = (2k)!/(k!(k+1)!)`, `c_{n,p} = (p-1)(2n-p)!/(n!(n+1-p)!)`), the site
//! density, sites `i = 1..L`, `n = L - i`:
//!
//! ```text
//! <tau_i> = sum_{k=0}^{n-1} Cat_k Z_{L-1-k}/Z_L + (Z_{i-1}/Z_L) sum_{p=2}^{n+1} c_{n,p} beta^{-p}   (i < L),
//! <tau_L> = Z_{L-1} / (beta Z_L).
//! ```
//!
//! Every term is positive, so the sums are taken in logarithms (`ln Z_N` by log-sum-exp,
//! `ln n!` by summed logarithms, `sum_k a^k b^{p-k}` as `m^p expm1((p+1) d)/expm1(d)`):
//! no overflow at any `L`. The logarithms of the factorials are of order `2L ln 2L`, so
//! their rounding limits the relative error to about `1e-15 L` (`1e-12` at `L = 1000`).

use crate::TheoryError;

/// The exact stationary state of the open TASEP (hop rate 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Tasep {
    /// Injection rate `alpha` (into the first site when empty).
    pub alpha: f64,
    /// Extraction rate `beta` (from the last site).
    pub beta: f64,
    /// The current `J = Z_{L-1} / Z_L` through every bond.
    pub current: f64,
    /// `<tau_i>`, sites `1..=L` at indices `0..L`.
    pub profile: Vec<f64>,
    /// `ln Z_N`, `N = 0..=L`.
    pub log_z: Vec<f64>,
}

/// The phases of the open TASEP in the limit `L -> infinity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TasepPhase {
    /// `alpha < beta`, `alpha < 1/2`: bulk density `alpha`, `J = alpha (1 - alpha)`.
    LowDensity,
    /// `beta < alpha`, `beta < 1/2`: bulk density `1 - beta`, `J = beta (1 - beta)`.
    HighDensity,
    /// `alpha, beta >= 1/2`: bulk density `1/2`, `J = 1/4`.
    MaximalCurrent,
    /// `alpha = beta < 1/2`: a domain wall between `alpha` and `1 - beta` wandering over the
    /// whole chain (a linear mean profile), `J = alpha (1 - alpha)`.
    Coexistence,
}

impl TasepPhase {
    /// The phase of `(alpha, beta)`.
    pub fn of(alpha: f64, beta: f64) -> Self {
        if alpha >= 0.5 && beta >= 0.5 {
            TasepPhase::MaximalCurrent
        } else if alpha == beta {
            TasepPhase::Coexistence
        } else if alpha < beta {
            TasepPhase::LowDensity
        } else {
            TasepPhase::HighDensity
        }
    }

    /// The current in the limit `L -> infinity` (hop rate 1).
    pub fn current(alpha: f64, beta: f64) -> f64 {
        match Self::of(alpha, beta) {
            TasepPhase::MaximalCurrent => 0.25,
            TasepPhase::LowDensity | TasepPhase::Coexistence => alpha * (1.0 - alpha),
            TasepPhase::HighDensity => beta * (1.0 - beta),
        }
    }
}

/// `ln(e^a + e^b)` without overflow.
fn log_add(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY {
        return b;
    }
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    hi + (lo - hi).exp().ln_1p()
}

/// The exact stationary current and profile of the open TASEP of `sites` sites with hop
/// rate 1, injection `alpha` and extraction `beta`. For hop rate `p` and reservoir
/// occupations `r_L`, `r_R` (`alpha = p r_L`, `beta = p (1 - r_R)`) call it with
/// `(r_L, 1 - r_R)` and multiply the current by `p`.
///
/// # Errors
/// [`TheoryError::Parameter`] for no sites, or an `alpha` or `beta` that is not positive
/// and finite.
pub fn tasep(sites: usize, alpha: f64, beta: f64) -> Result<Tasep, TheoryError> {
    if sites == 0 {
        return Err(TheoryError::Parameter {
            name: "sites",
            value: 0.0,
            limit: "must be at least 1",
        });
    }
    for (name, value) in [("alpha", alpha), ("beta", beta)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(TheoryError::Parameter {
                name,
                value,
                limit: "must be positive and finite",
            });
        }
    }
    let l = sites;
    // ln k! for k = 0..=2L.
    let mut lf = vec![0.0f64; 2 * l + 1];
    for k in 1..lf.len() {
        lf[k] = lf[k - 1] + (k as f64).ln();
    }
    // ln sum_{k=0}^{p} a^k b^{p-k}, a = 1/alpha, b = 1/beta.
    let (la, lb) = (-alpha.ln(), -beta.ln());
    let (m, d) = (la.max(lb), -(la - lb).abs());
    let log_s = |p: usize| {
        let pf = p as f64;
        if d == 0.0 {
            pf * m + (pf + 1.0).ln()
        } else {
            pf * m + (((pf + 1.0) * d).exp_m1() / d.exp_m1()).ln()
        }
    };
    let mut log_z = vec![0.0f64; l + 1];
    for (nn, lz) in log_z.iter_mut().enumerate().skip(1) {
        let mut acc = f64::NEG_INFINITY;
        for p in 1..=nn {
            let b = (p as f64).ln() + lf[2 * nn - 1 - p] - lf[nn] - lf[nn - p];
            acc = log_add(acc, b + log_s(p));
        }
        *lz = acc;
    }
    let lzl = log_z[l];
    let ln_beta = beta.ln();
    let profile = (1..=l)
        .map(|i| {
            let n = l - i;
            if n == 0 {
                return (log_z[l - 1] - lzl - ln_beta).exp();
            }
            let mut sum = 0.0;
            for k in 0..n {
                let cat = lf[2 * k] - lf[k] - lf[k + 1];
                sum += (cat + log_z[l - 1 - k] - lzl).exp();
            }
            let base = log_z[i - 1] - lzl;
            for p in 2..=n + 1 {
                let c = ((p - 1) as f64).ln() + lf[2 * n - p] - lf[n] - lf[n + 1 - p];
                sum += (c + base - p as f64 * ln_beta).exp();
            }
            sum
        })
        .collect();
    Ok(Tasep {
        alpha,
        beta,
        current: (log_z[l - 1] - lzl).exp(),
        profile,
        log_z,
    })
}
