//! The facts of docs/models.md and the structure of the step maps.

use super::*;
use ar_core::system::{ContinuumKind, Coupling, Layout, Scheme};
use ar_core::Grid;
use std::ops::Range;

fn system(m: usize, lambda: f64, rho: (f64, f64), layout: Layout) -> DiffusionSystem {
    let grid = Grid::new(m, 1.0).unwrap();
    let dx = grid.dx();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: rho.0,
        right_density: rho.1,
        dt: lambda * dx * dx,
        layout,
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

fn layout(
    particle: ParticleKind,
    continuum: ContinuumKind,
    scheme: Scheme,
    cells: Range<usize>,
) -> Layout {
    Layout {
        particle,
        continuum,
        scheme,
        particle_cells: cells,
        noisy_faces: None,
        handshake: Fill::Poisson,
        reservoir: Fill::Poisson,
        coupling: Coupling::ParticlesFirst,
        substeps: 1,
    }
}

fn continuum(kind: ContinuumKind, scheme: Scheme) -> Layout {
    layout(ParticleKind::None, kind, scheme, 0..0)
}

fn hybrid(kind: ContinuumKind, scheme: Scheme, cells: Range<usize>) -> Layout {
    layout(ParticleKind::LatticeWalkers, kind, scheme, cells)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// `(rho/dx) (I + (lambda/2) Lap)^{-1}`, Lap the Dirichlet second difference.
fn explicit_equilibrium(m: usize, lambda: f64, rho: f64, dx: f64) -> Vec<f64> {
    let t = Mat::from_fn(m, m, |i, j| match i.abs_diff(j) {
        0 => 1.0 - lambda,
        1 => 0.5 * lambda,
        _ => 0.0,
    });
    use faer::linalg::solvers::DenseSolveCore;
    let inv = t.partial_piv_lu().inverse();
    (0..m * m).map(|k| rho / dx * inv[(k / m, k % m)]).collect()
}

#[test]
fn explicit_euler_equilibrium_covariance() {
    for (lambda, excess) in [(0.025, 0.026), (0.1, 0.118)] {
        let sys = system(
            20,
            lambda,
            (1000.0, 1000.0),
            continuum(ContinuumKind::Stochastic, Scheme::Explicit),
        );
        let th = diffusion(&sys).unwrap();
        let dx = sys.grid.dx();
        let want = explicit_equilibrium(20, lambda, 1000.0, dx);
        let scale = 1000.0 / dx;
        assert!(
            max_abs_diff(&th.cov, &want) < 1e-10 * scale,
            "lambda {lambda}"
        );
        assert!(max_abs_diff(&th.mean, &[1000.0; 20]) < 1e-9);
        let mid = th.cov_at(10, 10) / scale - 1.0;
        assert!(
            (mid - excess).abs() < 0.002,
            "lambda {lambda}: excess {mid}"
        );
        assert!(
            th.cov_at(10, 11) < -0.001 * scale,
            "nearest-neighbour correlation {}",
            th.cov_at(10, 11)
        );
        assert_eq!(th.solver, "symmetric-eigen");
        assert!(th.residual < 1e-12);
    }
}

#[test]
fn crank_nicolson_equilibrium_is_poisson_at_any_lambda() {
    for lambda in [0.025, 0.4, 2.0] {
        let sys = system(
            16,
            lambda,
            (800.0, 800.0),
            continuum(ContinuumKind::Stochastic, Scheme::CrankNicolson),
        );
        let th = diffusion(&sys).unwrap();
        let dx = sys.grid.dx();
        let mut want = vec![0.0; 256];
        for i in 0..16 {
            want[i * 17] = 800.0 / dx;
        }
        assert!(
            max_abs_diff(&th.cov, &want) < 1e-10 * 800.0 / dx,
            "lambda {lambda}"
        );
        for s in th.structure_factor() {
            assert!((s - 800.0 / dx).abs() < 1e-9 * 800.0 / dx);
        }
    }
}

#[test]
fn lattice_walkers_are_product_poisson_for_unequal_reservoirs() {
    let sys = system(
        20,
        0.025,
        (1000.0, 200.0),
        layout(
            ParticleKind::LatticeWalkers,
            ContinuumKind::None,
            Scheme::Explicit,
            0..20,
        ),
    );
    let th = diffusion(&sys).unwrap();
    let dx = sys.grid.dx();
    let lin = sys.linear_profile();
    assert!(max_abs_diff(&th.mean, &lin) < 1e-9 * 1000.0);
    let mut want = vec![0.0; 400];
    for i in 0..20 {
        want[i * 21] = lin[i] / dx;
    }
    assert!(max_abs_diff(&th.cov, &want) < 1e-10 * 1000.0 / dx);
}

#[test]
fn rounded_reservoirs_are_sub_poisson_at_the_boundary() {
    let mut l = layout(
        ParticleKind::LatticeWalkers,
        ContinuumKind::None,
        Scheme::Explicit,
        0..20,
    );
    l.reservoir = Fill::Rounded;
    let sys = system(20, 0.025, (1000.0, 1000.0), l);
    let th = diffusion(&sys).unwrap();
    let dx = sys.grid.dx();
    // rho dx = 50 exactly: f = 0, injections binomial, variance below Poisson near the ends.
    // Each step cell 0 receives Bin(50, lambda) instead of Poisson(50 lambda): a deficit of
    // lambda^2 * 50 in the injection variance, ~0.8 % of the variance at the end cell.
    let r = th.cov_at(0, 0) * dx / 1000.0;
    assert!(r < 0.995 && r > 0.98, "{r}");
    assert!(th.cov_at(0, 0) < th.cov_at(10, 10));
    assert!(max_abs_diff(&th.mean, &[1000.0; 20]) < 1e-9);
}

#[test]
fn deterministic_pde_has_no_fluctuations() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let sys = system(
            12,
            0.2,
            (1000.0, 100.0),
            continuum(ContinuumKind::Deterministic, scheme),
        );
        let th = diffusion(&sys).unwrap();
        assert!(th.cov.iter().all(|&c| c == 0.0));
        assert!(max_abs_diff(&th.mean, &sys.linear_profile()) < 1e-9 * 1000.0);
    }
}

#[test]
fn half_stochastic_noise_only_on_the_left() {
    let mut l = continuum(ContinuumKind::Stochastic, Scheme::Explicit);
    l.noisy_faces = Some(11);
    let sys = system(20, 0.025, (1000.0, 1000.0), l);
    let th = diffusion(&sys).unwrap();
    let v = th.variance();
    let scale = 1000.0 / sys.grid.dx();
    assert!(
        v[2] > 0.9 * scale && v[19] < 0.1 * scale && v[19] > 0.0,
        "{v:?}"
    );
}

#[test]
fn deterministic_lattice_hybrid_variance_deficit() {
    let sys = system(
        20,
        0.025,
        (1000.0, 1000.0),
        hybrid(ContinuumKind::Deterministic, Scheme::Explicit, 0..10),
    );
    let th = diffusion(&sys).unwrap();
    let scale = 1000.0 / sys.grid.dx();
    let v: Vec<f64> = th.variance().iter().map(|x| x / scale).collect();
    assert!(max_abs_diff(&th.mean, &[1000.0; 20]) < 1e-9);
    eprintln!(
        "deterministic hybrid var/(rho/dx): cell0 {:.4} cell9 {:.4} cell10 {:.4} cell19 {:.4}",
        v[0], v[9], v[10], v[19]
    );
    assert!(v[19] < 0.1, "deep continuum {}", v[19]);
    assert!(
        v[9] < 0.95 && v[9] > 0.3,
        "particle cell at the interface {}",
        v[9]
    );
    assert!((v[0] - 1.0).abs() < 0.05, "far particle cell {}", v[0]);
    for i in 1..10 {
        assert!(v[i] < v[i - 1] + 1e-12, "{v:?}");
    }
    assert!(th.residual < 1e-10);
}

#[test]
fn stochastic_explicit_hybrid_with_the_block_anywhere() {
    for cells in [0..8, 5..12, 12..20] {
        let sys = system(
            20,
            0.025,
            (1000.0, 1000.0),
            hybrid(ContinuumKind::Stochastic, Scheme::Explicit, cells.clone()),
        );
        let th = diffusion(&sys).unwrap();
        let scale = 1000.0 / sys.grid.dx();
        assert!(max_abs_diff(&th.mean, &[1000.0; 20]) < 1e-9);
        assert!(th.residual < 1e-10, "{}", th.residual);
        let v: Vec<f64> = th.variance().iter().map(|x| x / scale).collect();
        // Particles: Poisson up to the interface's small disturbance; continuum: the
        // explicit scheme's ~2.6 % excess.
        for (i, &x) in v.iter().enumerate() {
            assert!((0.97..1.04).contains(&x), "{cells:?} cell {i}: {x}");
        }
        let c = th.cov_mat();
        for i in 0..20 {
            for j in 0..20 {
                assert!((c[(i, j)] - c[(j, i)]).abs() < 1e-9 * scale);
            }
        }
    }
}

#[test]
fn mirrored_blocks_give_mirrored_moments() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let a = diffusion(&system(
            16,
            0.05,
            (900.0, 300.0),
            hybrid(ContinuumKind::Stochastic, scheme, 0..6),
        ))
        .unwrap();
        let b = diffusion(&system(
            16,
            0.05,
            (300.0, 900.0),
            hybrid(ContinuumKind::Stochastic, scheme, 10..16),
        ))
        .unwrap();
        for i in 0..16 {
            assert!((a.mean[i] - b.mean[15 - i]).abs() < 1e-9 * 900.0);
            for j in 0..16 {
                assert!((a.cov_at(i, j) - b.cov_at(15 - i, 15 - j)).abs() < 1e-9 * 900.0 * 16.0);
            }
        }
    }
}

#[test]
fn explicit_reflux_with_one_substep_is_particles_first() {
    for cells in [0..7, 4..11] {
        let pf = hybrid(ContinuumKind::Stochastic, Scheme::Explicit, cells.clone());
        let mut rf = pf.clone();
        rf.coupling = Coupling::Reflux;
        let a = diffusion(&system(16, 0.05, (900.0, 300.0), pf)).unwrap();
        let b = diffusion(&system(16, 0.05, (900.0, 300.0), rf)).unwrap();
        let (sa, sb) = (a.step.unwrap(), b.step.unwrap());
        for i in 0..16 {
            assert!((sa.b[i] - sb.b[i]).abs() < 1e-9);
            for j in 0..16 {
                assert!((sa.a[(i, j)] - sb.a[(i, j)]).abs() < 1e-14);
                assert!(
                    (sa.sigma[(i, j)] - sb.sigma[(i, j)]).abs()
                        < 1e-9 * sa.sigma[(i, i)].abs().max(1.0)
                );
            }
        }
    }
}

/// `implicit-reflux` with one substep is `particles-first` (the closed-interface step
/// amended by the transfer is the step with that transfer), for both schemes and a block
/// with two interfaces.
#[test]
fn implicit_reflux_with_one_substep_is_particles_first() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        for cells in [0..7, 4..11] {
            let pf = hybrid(ContinuumKind::Stochastic, scheme, cells.clone());
            let mut ir = pf.clone();
            ir.coupling = Coupling::ImplicitReflux;
            let a = diffusion(&system(16, 0.05, (900.0, 300.0), pf)).unwrap();
            let b = diffusion(&system(16, 0.05, (900.0, 300.0), ir)).unwrap();
            let (sa, sb) = (a.step.unwrap(), b.step.unwrap());
            for i in 0..16 {
                assert!((sa.b[i] - sb.b[i]).abs() < 1e-9);
                for j in 0..16 {
                    assert!((sa.a[(i, j)] - sb.a[(i, j)]).abs() < 1e-13, "{scheme:?}");
                    assert!(
                        (sa.sigma[(i, j)] - sb.sigma[(i, j)]).abs()
                            < 1e-9 * sa.sigma[(i, i)].abs().max(1.0)
                    );
                }
            }
        }
    }
}

/// `implicit-reflux` keeps the mean exact (the linear profile) for any `K`, with the block
/// anywhere, and at `lambda_c = K lambda_p = 0.4` keeps every variance within 1 % of
/// Poisson where `reflux` is 17 % off (docs/refluxing.md).
#[test]
fn implicit_reflux_mean_is_exact_and_its_variance_flat() {
    for cells in [0..8, 5..11] {
        for k in [2, 5, 16] {
            let mut l = hybrid(
                ContinuumKind::Stochastic,
                Scheme::CrankNicolson,
                cells.clone(),
            );
            l.coupling = Coupling::ImplicitReflux;
            l.substeps = k;
            let sys = system(16, 0.025, (900.0, 300.0), l);
            let th = diffusion(&sys).unwrap();
            assert!(max_abs_diff(&th.mean, &sys.linear_profile()) < 1e-9 * 900.0);
            assert!(th.residual < 1e-10);
        }
    }
    let worst = |coupling: Coupling| {
        let mut l = hybrid(ContinuumKind::Stochastic, Scheme::CrankNicolson, 0..10);
        l.coupling = coupling;
        l.substeps = 8;
        let sys = system(20, 0.05, (1000.0, 1000.0), l);
        let th = diffusion(&sys).unwrap();
        let dx = sys.grid.dx();
        (0..20)
            .map(|i| (th.cov_at(i, i) * dx / 1000.0 - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let (r, ir) = (worst(Coupling::Reflux), worst(Coupling::ImplicitReflux));
    assert!(r > 0.3 && ir < 0.01, "reflux {r}, implicit-reflux {ir}");
}

#[test]
fn reflux_mean_is_the_linear_profile_and_poisson_in_the_particles() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let mut l = hybrid(ContinuumKind::Stochastic, scheme, 0..8);
        l.coupling = Coupling::Reflux;
        l.substeps = 4;
        let sys = system(16, 0.025, (900.0, 300.0), l);
        let th = diffusion(&sys).unwrap();
        assert!(max_abs_diff(&th.mean, &sys.linear_profile()) < 1e-8 * 900.0);
        assert!(th.residual < 1e-10);
        let dx = sys.grid.dx();
        assert!(
            (th.cov_at(0, 0) * dx / th.mean[0] - 1.0).abs() < 0.02,
            "{}",
            th.cov_at(0, 0) * dx / th.mean[0]
        );
    }
}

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

#[test]
fn gaussian_walkers() {
    let l = layout(
        ParticleKind::GaussianWalkers,
        ContinuumKind::None,
        Scheme::Explicit,
        0..10,
    );
    let th = diffusion(&system(10, 0.025, (600.0, 600.0), l.clone())).unwrap();
    assert!(max_abs_diff(&th.mean, &[600.0; 10]) < 1e-8 * 600.0);
    assert!((th.cov_at(3, 3) - 600.0 / 0.1).abs() < 1e-6 && th.cov_at(3, 4) == 0.0);
    assert!(th.lag(1).is_err());
    let hy = layout(
        ParticleKind::GaussianWalkers,
        ContinuumKind::Deterministic,
        Scheme::Explicit,
        0..10,
    );
    match diffusion(&system(20, 0.025, (600.0, 600.0), hy)) {
        Err(e @ TheoryError::GaussianHybrid { noisy_faces: 11 }) => {
            let reason = e.to_string();
            assert!(
                reason.contains("noisy_faces = 11") && reason.contains("half-stochastic"),
                "{reason}"
            )
        }
        other => panic!("{other:?}"),
    }
}

/// The rounded handshake's `f (1 - f)` is the one nonlinearity: its two approximations
/// (`1/6`, or at the mean with `rho dx = 50` so `f = 0`) bound the effect, which is
/// `lambda^2 / 6` per step in the injection variance, a fraction of a percent of `rho/dx`.
#[test]
fn rounded_handshake_approximation_is_small() {
    let mut l = hybrid(ContinuumKind::Stochastic, Scheme::Explicit, 0..10);
    l.handshake = Fill::Rounded;
    let sys = system(20, 0.025, (1000.0, 1000.0), l);
    let uni = diffusion(&sys).unwrap();
    let at = diffusion_with(
        &sys,
        &Options {
            rounded_handshake: RoundedHandshake::AtMean,
            ..Options::default()
        },
    )
    .unwrap();
    let scale = 1000.0 / sys.grid.dx();
    let d = max_abs_diff(&uni.cov, &at.cov) / scale;
    eprintln!("rounded handshake: max |C(1/6) - C(f(1-f) at mean)| = {d:e} rho/dx");
    assert!(d > 0.0 && d < 1e-3, "{d}");
    // Sub-Poisson handshake: the interface particle cell's variance is below rho/dx.
    assert!(uni.cov_at(9, 9) < scale);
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
