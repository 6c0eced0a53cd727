//! Measured dynamic structure factor `S(k, omega)` of the cell densities on the Dirichlet
//! sine modes, by averaged periodograms (Bartlett's method).
//!
//! Mode amplitudes `a_k(t) = sum_i phi_k(i) x_i(t)`, `phi_k(i) = sqrt(2/(M+1)) sin(pi k (i+1)/(M+1))`
//! (sine modes because the boundary values are fixed). Each segment of `L` consecutive steps
//! gives the periodogram `I_k(omega_m) = |sum_t a_k(t) e^{-i omega_m t}|^2 / L` at the Fourier
//! frequencies `omega_m = 2 pi m / L`, `m >= 1`; at those frequencies a constant (the mean)
//! contributes nothing, so no mean has to be known or subtracted. Its expectation is the
//! Fejér-smoothed spectrum `sum_{|s|<L} (1 - |s|/L) gamma_k(s) cos(omega_m s)`, which
//! `ar-theory` computes exactly for comparison. Segments are independent samples of a
//! [`CovarianceStats`], so errors come from their spread and replicas merge exactly.

use crate::stats::CovarianceStats;
use serde::{Deserialize, Serialize};

/// The layout of a dynamic structure factor: averaged periodograms of the sine modes
/// `modes` (1-based) of the first `M` observables at Fourier indices `frequencies`
/// (`omega = 2 pi m / segment` per step) over segments of `segment` steps. The run driver
/// measures it, the theory predicts it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpectrumLayout {
    /// Sine modes, each within `1..=M`.
    pub modes: Vec<usize>,
    /// Fourier indices, each within `1..=segment/2`.
    pub frequencies: Vec<usize>,
    /// Segment length in steps, within `2..=steps`.
    pub segment: usize,
}

/// The Dirichlet sine mode `phi_k` (1-based `k`) on `m` cells.
pub fn sine_mode(m: usize, k: usize) -> Vec<f64> {
    let norm = (2.0 / (m + 1) as f64).sqrt();
    (0..m)
        .map(|i| norm * (std::f64::consts::PI * (k * (i + 1)) as f64 / (m + 1) as f64).sin())
        .collect()
}

/// Averaged periodograms of chosen sine modes at chosen Fourier indices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeSpectrum {
    modes: Vec<usize>,
    freqs: Vec<usize>,
    seg_len: usize,
    /// `phi_k(i)`, one row per mode.
    basis: Vec<Vec<f64>>,
    /// Step within the current segment.
    t: usize,
    /// Running DFT sums of the current segment, (re, im) per (mode, frequency).
    acc: Vec<(f64, f64)>,
    /// One sample per finished segment: the periodograms, mode-major.
    stats: CovarianceStats,
    /// `(cos, sin)` of `omega_m t` for every frequency and `t < L`, frequency-major: a pure
    /// function of the layout, so it is rebuilt rather than saved in checkpoints.
    #[serde(skip)]
    twiddles: Vec<(f64, f64)>,
}

fn twiddles(freqs: &[usize], seg_len: usize) -> Vec<(f64, f64)> {
    let mut tw = Vec::with_capacity(freqs.len() * seg_len);
    for &m in freqs {
        for t in 0..seg_len {
            // Phase from the integer product reduced mod L: exact, no drift.
            let ph = ((m * t) % seg_len) as f64 * std::f64::consts::TAU / seg_len as f64;
            tw.push((ph.cos(), ph.sin()));
        }
    }
    tw
}

impl ModeSpectrum {
    /// Spectra of `modes` (1-based) on `cells` cells at Fourier indices `freqs`
    /// (`1 <= m <= seg_len / 2`) over segments of `seg_len` steps.
    ///
    /// # Panics
    /// If a mode is outside `1..=cells` or a frequency index outside `1..=seg_len/2`.
    #[track_caller]
    pub fn new(cells: usize, modes: &[usize], freqs: &[usize], seg_len: usize) -> Self {
        assert!(
            modes.iter().all(|&k| (1..=cells).contains(&k)),
            "modes within 1..=cells"
        );
        assert!(
            freqs.iter().all(|&m| m >= 1 && 2 * m <= seg_len),
            "frequency indices within 1..=L/2"
        );
        Self {
            modes: modes.to_vec(),
            freqs: freqs.to_vec(),
            seg_len,
            basis: modes.iter().map(|&k| sine_mode(cells, k)).collect(),
            t: 0,
            acc: vec![(0.0, 0.0); modes.len() * freqs.len()],
            stats: CovarianceStats::new(modes.len() * freqs.len(), 1),
            twiddles: twiddles(freqs, seg_len),
        }
    }

    /// Record the state of one step.
    pub fn push(&mut self, x: &[f64]) {
        let nf = self.freqs.len();
        if self.twiddles.is_empty() {
            self.twiddles = twiddles(&self.freqs, self.seg_len);
        }
        for (km, phi) in self.basis.iter().enumerate() {
            let a: f64 = phi.iter().zip(x).map(|(p, v)| p * v).sum();
            for fm in 0..nf {
                let (c, sn) = self.twiddles[fm * self.seg_len + self.t];
                let e = &mut self.acc[km * nf + fm];
                e.0 += a * c;
                e.1 -= a * sn;
            }
        }
        self.t += 1;
        if self.t == self.seg_len {
            let l = self.seg_len as f64;
            let p: Vec<f64> = self
                .acc
                .iter()
                .map(|(re, im)| (re * re + im * im) / l)
                .collect();
            self.stats.push(&p);
            self.acc.iter_mut().for_each(|e| *e = (0.0, 0.0));
            self.t = 0;
        }
    }

    /// Fold in buffered segments (a partial segment is dropped).
    pub fn finish(&mut self) {
        self.stats.finish();
    }

    /// Merge another replica's segments.
    ///
    /// # Panics
    /// If the modes, frequencies or segment lengths differ.
    #[track_caller]
    pub fn merge(&mut self, other: &ModeSpectrum) {
        assert!(
            self.modes == other.modes && self.freqs == other.freqs && self.seg_len == other.seg_len,
            "spectrum layout"
        );
        self.stats.merge(&other.stats);
    }

    /// Modes (1-based).
    pub fn modes(&self) -> &[usize] {
        &self.modes
    }

    /// Fourier indices.
    pub fn freqs(&self) -> &[usize] {
        &self.freqs
    }

    /// Segment length `L` in steps.
    pub fn segment(&self) -> usize {
        self.seg_len
    }

    /// Finished segments.
    pub fn segments(&self) -> u64 {
        self.stats.count()
    }

    /// Mean periodogram of mode number `km`, frequency number `fm`, with its standard error
    /// (independent segments: standard deviation / sqrt(segments)).
    pub fn value(&self, km: usize, fm: usize) -> crate::stats::Estimate {
        let j = km * self.freqs.len() + fm;
        let t = self.stats.total();
        let n = t.count().max(1) as f64;
        crate::stats::Estimate {
            value: t.mean()[j],
            err: (t.cov(j, j) / n).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pure_tone_lands_in_its_bin_and_a_constant_nowhere() {
        let (m, l) = (5, 64);
        let mut s = ModeSpectrum::new(m, &[1], &[1, 4], l);
        let phi = sine_mode(m, 1);
        for t in 0..(4 * l) {
            let a = 7.0 + (std::f64::consts::TAU * 4.0 * t as f64 / l as f64).cos();
            let x: Vec<f64> = phi.iter().map(|p| p * a).collect();
            s.push(&x);
        }
        s.finish();
        assert_eq!(s.segments(), 4);
        // |sum cos(w t) e^{-i w t}|^2 / L = (L/2)^2 / L = L/4 at m = 4; nothing at m = 1.
        assert!((s.value(0, 1).value - l as f64 / 4.0).abs() < 1e-9);
        assert!(s.value(0, 0).value.abs() < 1e-9);
    }
}
