//! The step maps over time: mass conservation of the one-step map, lags and the dynamic
//! structure factor, the expected periodograms, and the entry point's answer to a request
//! with lags and a spectrum.

use super::*;

/// Column sums of the one-step map: `d(sum rho')/d rho_j = 1` minus what leaks through the
/// two outer faces: `lambda` from an explicit or particle end cell, `(lambda/2)(delta_ej +
/// A_ej)` from a Crank–Nicolson end cell `e` (old and new level).
#[test]
fn step_maps_conserve_mass() {
    let (cn, ex) = (true, false);
    let mut cases = vec![
        (continuum(ContinuumKind::Stochastic, Scheme::Explicit), ex),
        (
            continuum(ContinuumKind::Stochastic, Scheme::CrankNicolson),
            cn,
        ),
        (
            layout(
                ParticleKind::LatticeWalkers,
                ContinuumKind::None,
                Scheme::Explicit,
                0..14,
            ),
            ex,
        ),
        (
            hybrid(ContinuumKind::Deterministic, Scheme::Explicit, 0..7),
            ex,
        ),
        (
            hybrid(ContinuumKind::Stochastic, Scheme::Explicit, 7..14),
            ex,
        ),
        (
            hybrid(ContinuumKind::Stochastic, Scheme::CrankNicolson, 4..9),
            cn,
        ),
    ];
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        for coupling in [Coupling::Reflux, Coupling::ImplicitReflux] {
            let mut l = hybrid(ContinuumKind::Stochastic, scheme, 3..9);
            l.coupling = coupling;
            l.substeps = 3;
            cases.push((l, scheme == Scheme::CrankNicolson));
        }
    }
    for (l, crank) in cases {
        let sys = system(14, 0.04, (700.0, 200.0), l.clone());
        let lam = sys.grid.lambda(1.0, sys.continuum_dt());
        let th = diffusion(&sys).unwrap();
        let a = &th.step.as_ref().unwrap().a;
        for j in 0..14 {
            let s: f64 = (0..14).map(|i| a[(i, j)]).sum();
            let mut want = 1.0;
            for e in [0, 13] {
                let d = f64::from(u8::from(j == e));
                let cn_end = crank && !l.particle_cells.contains(&e);
                want -= if cn_end {
                    0.5 * lam * (d + a[(e, j)])
                } else {
                    lam * d
                };
            }
            assert!((s - want).abs() < 1e-13, "{l:?} column {j}: {s} vs {want}");
        }
        let sg = &th.step.as_ref().unwrap().sigma;
        for i in 0..14 {
            assert!(sg[(i, i)] >= 0.0);
        }
    }
}

#[test]
fn lag_and_dynamic_structure_factor() {
    let sys = system(
        10,
        0.1,
        (500.0, 500.0),
        continuum(ContinuumKind::Stochastic, Scheme::CrankNicolson),
    );
    let th = diffusion(&sys).unwrap();
    assert_eq!(th.lag(0).unwrap(), th.cov);
    let a = &th.step.as_ref().unwrap().a;
    let l1 = th.lag(1).unwrap();
    let ac = a * th.cov_mat();
    for k in 0..100 {
        assert!((l1[k] - ac[(k / 10, k % 10)]).abs() < 1e-9);
    }
    // Sum over omega of S(k, omega) d omega / 2 pi = S(k): trapezoid on a fine grid.
    let n = 2000;
    let omegas: Vec<f64> = (0..n)
        .map(|q| -std::f64::consts::PI + 2.0 * std::f64::consts::PI * q as f64 / n as f64)
        .collect();
    let skw = th.dynamic_structure_factor(2, &omegas).unwrap();
    let integral = skw.iter().sum::<f64>() / n as f64;
    let s2 = th.structure_factor()[1];
    assert!((integral - s2).abs() < 1e-6 * s2, "{integral} vs {s2}");
    assert!(skw.iter().all(|&x| x > 0.0));
}
/// The expected periodogram as it was first written: dense row sums of `A w`, the whole
/// recursion once per (mode, frequency). The grouped version must give the same bits.
fn periodogram_reference(th: &Stationary, k: usize, m: usize, seg_len: usize) -> f64 {
    let a = &th.step.as_ref().unwrap().a;
    let n = th.cells();
    let phi = ar_core::sine_mode(n, k);
    let mut w: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| th.cov[i * n + j] * phi[j]).sum())
        .collect();
    let mut next = vec![0.0; n];
    let omega = std::f64::consts::TAU * m as f64 / seg_len as f64;
    let l = seg_len as f64;
    let mut total = 0.0;
    for s in 0..seg_len {
        let gamma: f64 = phi.iter().zip(&w).map(|(p, x)| p * x).sum();
        let weight = if s == 0 {
            1.0
        } else {
            2.0 * (1.0 - s as f64 / l)
        };
        total += weight * gamma * (omega * s as f64).cos();
        for (i, o) in next.iter_mut().enumerate() {
            *o = (0..n).map(|j| a[(i, j)] * w[j]).sum();
        }
        std::mem::swap(&mut w, &mut next);
    }
    total
}

#[test]
fn grouped_periodograms_are_the_per_mode_recursion_bit_for_bit() {
    let mut l = hybrid(ContinuumKind::Stochastic, Scheme::Explicit, 0..6);
    l.coupling = Coupling::Reflux;
    l.substeps = 2;
    let th = diffusion(&system(13, 0.025, (800.0, 300.0), l)).unwrap();
    let (modes, freqs, seg) = ([1, 4, 13], [1, 3, 32], 64);
    let all = th.expected_periodograms(&modes, &freqs, seg).unwrap();
    for (km, &k) in modes.iter().enumerate() {
        for (fm, &f) in freqs.iter().enumerate() {
            let want = periodogram_reference(&th, k, f, seg);
            assert_eq!(
                all[km * freqs.len() + fm].to_bits(),
                want.to_bits(),
                "k {k} m {f}"
            );
            assert_eq!(th.expected_periodogram(k, f, seg).unwrap(), want);
        }
    }
    assert_eq!(
        th.expected_periodograms(&[14], &[1], seg),
        Err(TheoryError::Mode {
            mode: 14,
            cells: 13
        })
    );
    assert!(matches!(
        th.expected_periodograms(&[1], &[33], seg),
        Err(TheoryError::Frequency {
            index: 33,
            max: 32,
            ..
        })
    ));
}

#[test]
fn the_entry_point_answers_the_request() {
    use crate::{moments, Request, SpectrumLayout, TheoryKind};
    use ar_core::system::System;
    let mut l = hybrid(ContinuumKind::Stochastic, Scheme::Explicit, 0..5);
    l.handshake = Fill::Rounded;
    let d = system(10, 0.025, (700.0, 700.0), l);
    let st = diffusion(&d).unwrap();
    let sys = System::Diffusion(d);
    let spectrum = SpectrumLayout {
        modes: vec![2, 1],
        frequencies: vec![4, 1],
        segment: 16,
    };
    let request = Request {
        lags: vec![7, 0, 2, 7],
        spectrum: Some(spectrum.clone()),
    };
    let th = moments(&sys, &request).unwrap();
    assert!(matches!(th.kind, TheoryKind::RoundedHandshake(_)));
    assert_eq!(th.solver, st.solver);
    assert_eq!(th.mean, st.mean);
    assert_eq!(th.cov, st.cov);
    assert_eq!(th.structure_factor, st.structure_factor());
    for (lag, &k) in th.lags.iter().zip(&request.lags) {
        assert_eq!(lag.k, k);
        assert_eq!(lag.density, st.lag(k).unwrap());
        assert!(lag.velocity.is_none());
    }
    assert_eq!(
        th.spectrum.unwrap(),
        st.expected_periodograms(&[2, 1], &[4, 1], 16).unwrap()
    );
    // Gaussian walkers: static moments, no step map, so no lags and no spectrum.
    let g = System::Diffusion(system(
        10,
        0.025,
        (600.0, 600.0),
        layout(
            ParticleKind::GaussianWalkers,
            ContinuumKind::None,
            Scheme::Explicit,
            0..10,
        ),
    ));
    let static_only = Request {
        spectrum: Some(spectrum),
        ..Request::default()
    };
    let th = moments(&g, &static_only).unwrap();
    assert_eq!(th.kind, TheoryKind::GaussianBoundaryLayer);
    assert!(th.spectrum.is_none() && th.lags.is_empty());
    let lagged = Request {
        lags: vec![1],
        ..Request::default()
    };
    assert_eq!(moments(&g, &lagged).unwrap_err(), TheoryError::NoStepMap);
}
