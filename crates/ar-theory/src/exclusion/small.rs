//! A test oracle: the stationary law of a short open ASEP chain from its full `2^L`-state
//! generator, solved densely.

use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// The rates of an open ASEP chain: bulk hops right at `p` and left at `q` into empty
/// sites; the four end rates. With reservoir occupations `r_L`, `r_R`:
/// [`ChainRates::reservoirs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainRates {
    /// Right hop rate `p`.
    pub p: f64,
    /// Left hop rate `q`.
    pub q: f64,
    /// Into the first site when empty.
    pub inject_left: f64,
    /// Out of the first site to the left.
    pub remove_left: f64,
    /// Into the last site when empty.
    pub inject_right: f64,
    /// Out of the last site to the right.
    pub remove_right: f64,
}

impl ChainRates {
    /// Bernoulli reservoirs of occupations `r_L`, `r_R` beyond the ends: inject `p r_L`,
    /// remove `q (1 - r_L)` at the left, inject `q r_R`, remove `p (1 - r_R)` at the right.
    pub fn reservoirs(p: f64, q: f64, r_l: f64, r_r: f64) -> Self {
        Self {
            p,
            q,
            inject_left: p * r_l,
            remove_left: q * (1.0 - r_l),
            inject_right: q * r_r,
            remove_right: p * (1.0 - r_r),
        }
    }
}

/// The exact stationary moments of a short chain.
#[derive(Debug, Clone)]
pub struct SmallChain {
    /// `<tau_i>`, sites `0..L`.
    pub profile: Vec<f64>,
    /// Mean net current through bond `b = 0..=L` (bond `b` left of site `b`; bonds `0` and
    /// `L` are the end faces).
    pub current: Vec<f64>,
    /// `Cov(tau_i, tau_j)`.
    pub cov: Mat<f64>,
    /// The stationary probability of every configuration (bit `i` = site `i`).
    pub law: Vec<f64>,
}

/// Largest chain [`small_chain`] accepts (`2^10` states, a dense solve of about `4e8`
/// flops).
pub const SMALL_CHAIN_MAX: usize = 10;

/// Solve `pi Q = 0`, `sum pi = 1` for the open chain of `sites` sites.
///
/// # Errors
/// [`TheoryError::Parameter`] for `sites` outside `1..=SMALL_CHAIN_MAX` or a negative or
/// non-finite rate; [`TheoryError::Singular`] if the chain is reducible.
pub fn small_chain(sites: usize, r: ChainRates) -> Result<SmallChain, TheoryError> {
    if !(1..=SMALL_CHAIN_MAX).contains(&sites) {
        return Err(TheoryError::Parameter {
            name: "sites",
            value: sites as f64,
            limit: "must lie in 1..=10 for the dense generator",
        });
    }
    let rates = [
        r.p,
        r.q,
        r.inject_left,
        r.remove_left,
        r.inject_right,
        r.remove_right,
    ];
    if let Some(&v) = rates.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(TheoryError::Parameter {
            name: "rate",
            value: v,
            limit: "must be non-negative and finite",
        });
    }
    let l = sites;
    let ns = 1usize << l;
    let occ = |x: usize, i: usize| (x >> i) & 1 == 1;
    // Transitions (from, to, rate).
    let mut moves: Vec<(usize, usize, f64)> = Vec::new();
    for x in 0..ns {
        for i in 0..l.saturating_sub(1) {
            let (a, b) = (occ(x, i), occ(x, i + 1));
            let y = x ^ (1 << i) ^ (1 << (i + 1));
            if a && !b {
                moves.push((x, y, r.p));
            } else if b && !a {
                moves.push((x, y, r.q));
            }
        }
        if occ(x, 0) {
            moves.push((x, x ^ 1, r.remove_left));
        } else {
            moves.push((x, x ^ 1, r.inject_left));
        }
        let last = 1 << (l - 1);
        if occ(x, l - 1) {
            moves.push((x, x ^ last, r.remove_right));
        } else {
            moves.push((x, x ^ last, r.inject_right));
        }
    }
    // Q^T pi = 0 with the last equation replaced by the normalisation.
    let mut qt = Mat::<f64>::zeros(ns, ns);
    for &(x, y, w) in &moves {
        qt[(y, x)] += w;
        qt[(x, x)] -= w;
    }
    for x in 0..ns {
        qt[(ns - 1, x)] = 1.0;
    }
    let rhs = Mat::from_fn(ns, 1, |i, _| f64::from(u8::from(i == ns - 1)));
    let pi = qt.partial_piv_lu().solve(&rhs);
    let law: Vec<f64> = (0..ns).map(|i| pi[(i, 0)]).collect();
    if law.iter().any(|v| !v.is_finite()) {
        return Err(TheoryError::Singular {
            what: "the chain's generator",
        });
    }
    let mut profile = vec![0.0; l];
    let mut second = Mat::<f64>::zeros(l, l);
    for (x, &w) in law.iter().enumerate() {
        for i in 0..l {
            if occ(x, i) {
                profile[i] += w;
                for j in 0..l {
                    if occ(x, j) {
                        second[(i, j)] += w;
                    }
                }
            }
        }
    }
    let cov = Mat::from_fn(l, l, |i, j| second[(i, j)] - profile[i] * profile[j]);
    let mut current = vec![0.0; l + 1];
    for (x, &w) in law.iter().enumerate() {
        for (b, c) in current.iter_mut().enumerate() {
            *c += w * if b == 0 {
                if occ(x, 0) {
                    -r.remove_left
                } else {
                    r.inject_left
                }
            } else if b == l {
                if occ(x, l - 1) {
                    r.remove_right
                } else {
                    -r.inject_right
                }
            } else {
                let (a, bb) = (occ(x, b - 1), occ(x, b));
                if a && !bb {
                    r.p
                } else if bb && !a {
                    -r.q
                } else {
                    0.0
                }
            };
        }
    }
    Ok(SmallChain {
        profile,
        current,
        cov,
        law,
    })
}
