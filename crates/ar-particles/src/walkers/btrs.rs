//! Binomial variates by transformed rejection with squeeze, BTRS (W. Hörmann, "The
//! generation of binomial random variates", J. Statist. Comput. Simul. 46 (1993) 101–110),
//! for `n min(p, 1-p) >= 10`.
//!
//! A proposal `k` is accepted on the cheap squeeze (about 90 % of draws at large `n p`,
//! 60 % near `n p = 25`), otherwise by comparing `ln v` with the exact `ln(f(k) / f(m))` of
//! the binomial pmf `f` (mode `m`), whose factorials are written as Stirling's formula plus
//! its error term `fc`: tabulated to double precision for `k < 10`, five terms of the
//! asymptotic series beyond (truncation error below `1e-14`). The accepted `k` therefore has
//! the binomial distribution to double precision, as rand_distr's BTPE, at about half its
//! cost.

use rand::Rng;

/// `fc(k) = ln k! - [(k + 1/2) ln(k + 1) - (k + 1) + ln(2 pi)/2]`, `k = 0..10`.
const FC: [f64; 10] = [
    0.081_061_466_795_327_26,
    0.041_340_695_955_409_29,
    0.027_677_925_684_998_34,
    0.020_790_672_103_765_09,
    0.016_644_691_189_821_19,
    0.013_876_128_823_070_75,
    0.011_896_709_945_891_77,
    0.010_411_265_261_972_09,
    0.009_255_462_182_712_733,
    0.008_330_563_433_362_87,
];

/// The Stirling error `fc(k)` (see [`FC`]).
pub(crate) fn fc(k: f64) -> f64 {
    if k < 10.0 {
        return FC[k as usize];
    }
    let x = k + 1.0;
    let x2 = 1.0 / (x * x);
    // 1/(12x) - 1/(360x^3) + 1/(1260x^5) - 1/(1680x^7) + 1/(1188x^9)
    (1.0 / 12.0 - x2 * (1.0 / 360.0 - x2 * (1.0 / 1260.0 - x2 * (1.0 / 1680.0 - x2 / 1188.0)))) / x
}

/// Entries of the [`fc`] table ([`fc_cached`]): 64 KB, covering the `k` and `n - k` of every
/// `n` the per-`n` set-up tables of [`crate::walkers::BinomialTable`] hold.
const FC_TABLE_LEN: usize = 1 << 13;

/// [`fc`] by table lookup where tabulated: the table holds `fc(k)` itself, so the value is
/// bit-identical.
#[inline]
fn fc_cached(k: f64) -> f64 {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| (0..FC_TABLE_LEN).map(|k| fc(k as f64)).collect());
    match t.get(k as usize) {
        Some(&v) => v,
        None => fc(k),
    }
}

/// Everything a BTRS draw needs that depends on `(n, p)` alone: built once per `n` and kept
/// by the caller when `p` is fixed and `n` recurs (a pure function of `(n, p)`, so a kept and
/// a fresh set-up give the same draws).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BtrsSetup {
    nf: f64,
    a: f64,
    b: f64,
    c: f64,
    alpha: f64,
    v_r: f64,
    m: f64,
    /// `ln f(m)` up to the terms that cancel against `ln f(k)` (slow path only).
    h: f64,
}

impl BtrsSetup {
    /// A placeholder that is the set-up of no `n` (see [`BtrsSetup::is_for`]).
    pub(crate) const EMPTY: Self = Self {
        nf: f64::NAN,
        a: 0.0,
        b: 0.0,
        c: 0.0,
        alpha: 0.0,
        v_r: 0.0,
        m: 0.0,
        h: 0.0,
    };

    /// Whether this is a set-up for `n` (never for [`BtrsSetup::EMPTY`]).
    #[inline]
    pub(crate) fn is_for(&self, n: u64) -> bool {
        self.nf == n as f64
    }

    /// The set-up of `Bin(n, p)`, `0 < p <= 1/2`, `n p >= 10`, `lpq = ln(p / (1 - p))`.
    pub(crate) fn new(n: u64, p: f64, lpq: f64) -> Self {
        let nf = n as f64;
        let q = 1.0 - p;
        let spq = (nf * p * q).sqrt();
        let b = 1.15 + 2.53 * spq;
        let a = -0.0873 + 0.0248 * b + 0.01 * p;
        let c = nf * p + 0.5;
        let alpha = (2.83 + 5.1 / b) * spq;
        let v_r = 0.92 - 4.2 / b;
        let m = trunc_non_negative((nf + 1.0) * p);
        let h = (m + 0.5) * (((m + 1.0) / (nf - m + 1.0)).ln() - lpq) + fc(m) + fc(nf - m);
        Self {
            nf,
            a,
            b,
            c,
            alpha,
            v_r,
            m,
            h,
        }
    }
}

/// `floor(t)` for `t >= 0`, by truncation below 2^52 (every larger double is an integer).
#[inline(always)]
fn trunc_non_negative(t: f64) -> f64 {
    if t < 4_503_599_627_370_496.0 {
        t as i64 as f64
    } else {
        t
    }
}

/// One draw of `Bin(n, p)` for `0 < p <= 1/2` and `n p >= 10`; `lpq = ln(p / (1 - p))`.
#[cfg(test)]
pub(crate) fn btrs<R: Rng + ?Sized>(n: u64, p: f64, lpq: f64, rng: &mut R) -> u64 {
    btrs_with(&BtrsSetup::new(n, p, lpq), lpq, rng)
}

/// One BTRS draw with a prepared set-up ([`BtrsSetup::new`] with the same `lpq`).
#[inline]
pub(crate) fn btrs_with<R: Rng + ?Sized>(s: &BtrsSetup, lpq: f64, rng: &mut R) -> u64 {
    let BtrsSetup {
        nf,
        a,
        b,
        c,
        alpha,
        v_r,
        m,
        h,
    } = *s;
    loop {
        let u = rng.random::<f64>() - 0.5;
        let v: f64 = rng.random();
        let us = 0.5 - u.abs();
        let t = (2.0 * a / us + b) * u + c;
        // `0 <= floor(t) <= nf` is `0 <= t < nf + 1` for every `n` below 2^53 (every count a
        // simulation can hold), and also rejects the NaN/-inf of us = 0. Then `floor(t)` is
        // the truncation: a conversion, where `floor` is a library call on baseline x86-64.
        if !(t >= 0.0 && t < nf + 1.0) {
            continue;
        }
        let k = trunc_non_negative(t);
        if us >= 0.07 && v <= v_r {
            return k as u64;
        }
        let lv = (v * alpha / (a / (us * us) + b)).ln();
        let lf = h
            + (nf + 1.0) * ((nf - m + 1.0) / (nf - k + 1.0)).ln()
            + (k + 0.5) * (((nf - k + 1.0) / (k + 1.0)).ln() + lpq)
            - fc_cached(k)
            - fc_cached(nf - k);
        if lv <= lf {
            return k as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walkers::chi2::assert_fits;
    use ar_core::seed;

    #[test]
    fn stirling_error_matches_log_factorials() {
        let mut ln_fact = 0.0f64;
        let half_ln_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
        for k in 0..40u32 {
            if k > 0 {
                ln_fact += (k as f64).ln();
            }
            let kf = k as f64;
            let direct = ln_fact - ((kf + 0.5) * (kf + 1.0).ln() - (kf + 1.0) + half_ln_2pi);
            // Direct evaluation loses ~1e-14 to cancellation; the series is better.
            assert!(
                (fc(kf) - direct).abs() < 1e-13,
                "k = {k}: {} vs {direct}",
                fc(kf)
            );
        }
    }

    /// Chi-square goodness of fit against the exact pmf (ratio recursion from k = 0), cells
    /// with expected count >= 20, tails pooled. Threshold: the Wilson–Hilferty upper
    /// quantile at a false-positive rate of 1e-6 per case (z = 4.75).
    #[test]
    fn btrs_has_the_binomial_distribution() {
        let mut rng = seed::stream(77, 0, seed::Component::Other(3));
        for (n, p) in [
            (40u64, 0.25f64),
            (1000, 0.025),
            (1000, 0.5),
            (100_000, 0.025),
        ] {
            let draws = 100_000usize;
            let lpq = (p / (1.0 - p)).ln();
            let mut hist = std::collections::HashMap::new();
            for _ in 0..draws {
                *hist.entry(btrs(n, p, lpq, &mut rng)).or_insert(0usize) += 1;
            }
            // Exact pmf by ratios from k = 0 in log space.
            let nf = n as f64;
            let mut lpmf = vec![nf * (1.0 - p).ln()];
            for k in 1..=n {
                let kf = k as f64;
                lpmf.push(lpmf[k as usize - 1] + ((nf - kf + 1.0) / kf).ln() + lpq);
            }
            let observed: Vec<f64> = (0..=n)
                .map(|k| *hist.get(&k).unwrap_or(&0) as f64)
                .collect();
            let expected: Vec<f64> = lpmf.iter().map(|l| l.exp() * draws as f64).collect();
            assert_fits(&observed, &expected, &format!("n = {n}, p = {p}"));
        }
    }
}
