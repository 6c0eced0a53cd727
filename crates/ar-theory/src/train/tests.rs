use super::*;
use crate::diffusion::RoundedHandshake;
use crate::lyapunov;
use ar_core::system::{ContinuumKind, Coupling, Layout, Platform, Scheme};
use ar_core::Fill;
use faer::linalg::solvers::DenseSolveCore;

pub(super) fn sys(m: usize, nl: f64, nr: f64, vl: f64, vr: f64) -> TrainSystem {
    TrainSystem {
        trains: m,
        tau: 1.0,
        left: Platform {
            passengers: nl,
            velocity: vl,
        },
        right: Platform {
            passengers: nr,
            velocity: vr,
        },
        dt: 0.025,
        layout: Layout {
            particle: ParticleKind::Trains,
            continuum: ContinuumKind::None,
            scheme: Scheme::Explicit,
            particle_cells: 0..m,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
    }
}

fn hybrid_sys(
    cells: std::ops::Range<usize>,
    kind: ContinuumKind,
    coupling: Coupling,
    k: usize,
    dt: f64,
) -> TrainSystem {
    let mut s = sys(10, 200.0, 600.0, -1.0, 1.0);
    s.layout.particle_cells = cells;
    s.layout.continuum = kind;
    s.layout.coupling = coupling;
    s.layout.substeps = k;
    s.dt = dt;
    s
}

/// `||X - Y||_F / ||Y||_F`.
fn rel(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
    frobenius(&(x - y)) / frobenius(y)
}

// ---------------------------------------------------------------- expm and Van Loan

#[test]
fn expm_of_a_rotation_generator_is_the_rotation() {
    for w in [0.3, 2.0, 40.0] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => -w,
            (1, 0) => w,
            _ => 0.0,
        });
        let e = expm(a.as_ref());
        let (c, s) = (w.cos(), w.sin());
        let want = [[c, -s], [s, c]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((e[(i, j)] - want[i][j]).abs() < 1e-13 * (1.0 + w), "w {w}");
            }
        }
    }
}

#[test]
fn expm_of_a_jordan_block_and_of_a_similarity() {
    // exp([[a, 1], [0, a]] t) = e^{a t} [[1, t], [0, 1]].
    let (a, t) = (-1.7, 3.0);
    let m = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) | (1, 1) => a * t,
        (0, 1) => t,
        _ => 0.0,
    });
    let e = expm(m.as_ref());
    let f = (a * t).exp();
    assert!((e[(0, 0)] - f).abs() < 1e-15 && (e[(1, 1)] - f).abs() < 1e-15);
    assert!((e[(0, 1)] - t * f).abs() < 1e-14 && e[(1, 0)].abs() < 1e-15);
    // S diag(d) S^{-1} with a norm far beyond theta_13 (8 squarings).
    let s = Mat::from_fn(3, 3, |i, j| {
        [[1.0f64, 2.0, 0.0], [0.0, 1.0, -1.0], [1.0, 0.0, 3.0]][i][j]
    });
    let d: [f64; 3] = [-30.0, 0.5, 2.0];
    let sinv = s.partial_piv_lu().inverse();
    let a = &s * Mat::from_fn(3, 3, |i, j| if i == j { d[i] } else { 0.0 }) * &sinv;
    let want = &s * Mat::from_fn(3, 3, |i, j| if i == j { d[i].exp() } else { 0.0 }) * &sinv;
    assert!(rel(&expm(a.as_ref()), &want) < 1e-12);
    assert_eq!(expm(Mat::<f64>::zeros(0, 0).as_ref()).nrows(), 0);
}

#[test]
fn van_loan_gives_the_ornstein_uhlenbeck_variance_and_the_lyapunov_identity() {
    // dX = -k X dt + sqrt(q) dW: W(t) = q (1 - e^{-2 k t}) / (2 k).
    let (k, q, t) = (1.3, 0.7, 0.9);
    let a = Mat::from_fn(1, 1, |_, _| -k);
    let b = Mat::from_fn(1, 1, |_, _| q);
    let (e, w) = van_loan(a.as_ref(), b.as_ref(), t);
    assert!((e[(0, 0)] - (-k * t).exp()).abs() < 1e-15);
    let want = q * (1.0 - (-2.0 * k * t).exp()) / (2.0 * k);
    assert!((w[(0, 0)] - want).abs() < 1e-14 * want);
    // Non-normal 4x4: A W + W A^T + B = e^{A t} B e^{A^T t} (integrate d/ds e^{As} B e^{A^T s}).
    let a = Mat::from_fn(4, 4, |i, j| {
        if i == j {
            -1.0 - i as f64
        } else {
            0.3 * (i as f64 - 2.0 * j as f64).sin()
        }
    });
    let g = Mat::from_fn(4, 2, |i, j| (1.0 + i as f64 * j as f64).cos());
    let b = &g * g.transpose();
    let (e, w) = van_loan(a.as_ref(), b.as_ref(), 0.4);
    assert!(
        rel(
            &e,
            &expm(Mat::from_fn(4, 4, |i, j| 0.4 * a[(i, j)]).as_ref())
        ) < 1e-13
    );
    let lhs = &a * &w + &w * a.transpose() + &b;
    let rhs = &e * &b * e.transpose();
    assert!(rel(&lhs, &rhs) < 1e-12);
}

// ---------------------------------------------------------------- (a) and (b)

#[test]
fn closed_form_tent_at_uniform_density() {
    let m = 20;
    let s = sys(m, 100.0, 100.0, -1.0, 1.0);
    let t = linear_noise(&s).unwrap();
    assert!(t.residual < 1e-12, "residual {}", t.residual);
    let g = 2.0 / (m + 1) as f64;
    let exact = uniform_velocity_covariance(m, 100.0, g);
    let scale = exact[(m / 2, m / 2)];
    for i in 0..m {
        for j in 0..m {
            assert!(
                (t.cov_v[(i, j)] - exact[(i, j)]).abs() < 1e-10 * scale,
                "({i},{j})"
            );
        }
        // Uniform density: product-Poisson passengers.
        for j in 0..m {
            let e = if i == j { 100.0 } else { 0.0 };
            assert!((t.cov_n[(i, j)] - e).abs() < 1e-9, "n ({i},{j})");
        }
        assert!((t.mean_v[i] - (-1.0 + (i + 1) as f64 * g)).abs() < 1e-12);
    }
    // (c) of the same pure particle system, at any dt, is the same closed form.
    let c = discrete_hybrid(&sys(m, 100.0, 100.0, -1.0, 1.0)).unwrap();
    assert!(rel(&c.cov_v, &exact) < 1e-9, "{}", rel(&c.cov_v, &exact));
}

#[test]
fn equal_velocities_have_no_velocity_noise() {
    let t = linear_noise(&sys(8, 50.0, 300.0, 0.7, 0.7)).unwrap();
    let big = t.cov_n[(4, 4)];
    for i in 0..8 {
        for j in 0..8 {
            assert!(t.cov_v[(i, j)].abs() < 1e-12 * big);
        }
        assert!((t.mean_v[i] - 0.7).abs() < 1e-12);
        // Poisson passengers even with a density gradient.
        assert!((t.cov_n[(i, i)] - t.mean_n[i]).abs() < 1e-9 * t.mean_n[i]);
    }
}

#[test]
fn discrete_theory_tends_to_continuous_as_dt_shrinks() {
    let mut s = sys(6, 80.0, 200.0, -1.0, 2.0);
    s.layout.particle = ParticleKind::None;
    s.layout.continuum = ContinuumKind::Stochastic;
    s.layout.particle_cells = 0..0;
    let a = linear_noise(&s).unwrap();
    let mut prev = f64::INFINITY;
    for dt in [0.4, 0.1, 0.025] {
        s.dt = dt;
        let b = discrete_continuum(&s, &layout_faces(&s)).unwrap();
        assert!(b.residual < 1e-12);
        let d = frobenius(&(&b.cov_v - &a.cov_v)) / frobenius(&a.cov_v);
        assert!(d < prev && d < dt, "dt {dt}: relative difference {d}");
        prev = d;
    }
    // No noise: no fluctuations.
    let z = discrete_continuum(&s, &[false; 7]).unwrap();
    assert!(frobenius(&z.cov_state) == 0.0);
}

// ---------------------------------------------------------------- (c)

#[test]
fn pure_particles_equal_the_continuous_theory_at_every_dt() {
    // Sampling the stationary linear-noise process every dt: C = e^{A dt} C e^{A^T dt} + W
    // has the continuous solution for every dt.
    let s0 = sys(7, 150.0, 400.0, -1.0, 2.0);
    let a = linear_noise(&s0).unwrap();
    for dt in [1.0, 0.1, 0.003] {
        let mut s = s0.clone();
        s.dt = dt;
        let c = discrete_hybrid(&s).unwrap();
        assert_eq!(c.kind, TrainTheoryKind::DiscreteHybrid);
        assert!(c.residual < 1e-10, "dt {dt}: residual {}", c.residual);
        let d = rel(&c.cov_state, &a.cov_state);
        assert!(d < 1e-9, "dt {dt}: {d}");
        for i in 0..7 {
            assert!((c.mean_n[i] - a.mean_n[i]).abs() < 1e-9 * a.mean_n[i]);
        }
    }
}

#[test]
fn empty_particle_block_equals_the_continuum_theory() {
    for (kind, noisy) in [
        (ContinuumKind::Stochastic, None),
        (ContinuumKind::Stochastic, Some(4)),
        (ContinuumKind::Deterministic, None),
    ] {
        let mut s = sys(9, 80.0, 300.0, -1.0, 0.5);
        s.layout.particle = ParticleKind::None;
        s.layout.particle_cells = 0..0;
        s.layout.continuum = kind;
        s.layout.noisy_faces = noisy;
        s.dt = 0.3;
        let b = discrete_continuum(&s, &layout_faces(&s)).unwrap();
        let c = discrete_hybrid(&s).unwrap();
        let scale = frobenius(&b.cov_state).max(1.0);
        assert!(
            frobenius(&(&c.cov_state - &b.cov_state)) < 1e-10 * scale,
            "{kind:?} {noisy:?}"
        );
        let st = c.step.as_ref().unwrap();
        for i in 0..9 {
            assert!((st.mean[i] - b.mean_n[i]).abs() < 1e-9 * b.mean_n[i]);
        }
    }
}

#[test]
fn stationary_mean_is_the_straight_line_in_every_hybrid() {
    for (cells, kind, coupling, k) in [
        (0..5, ContinuumKind::Stochastic, Coupling::ParticlesFirst, 1),
        (
            3..7,
            ContinuumKind::Deterministic,
            Coupling::ParticlesFirst,
            1,
        ),
        (3..7, ContinuumKind::Stochastic, Coupling::Reflux, 3),
        (5..10, ContinuumKind::Deterministic, Coupling::Reflux, 2),
        (3..7, ContinuumKind::Stochastic, Coupling::ImplicitReflux, 3),
        (
            0..4,
            ContinuumKind::Deterministic,
            Coupling::ImplicitReflux,
            4,
        ),
    ] {
        let s = hybrid_sys(cells, kind, coupling, k, 0.05);
        let (nbar, pbar) = mean_state(&s);
        let t = discrete_hybrid(&s).unwrap();
        assert!(t.residual < 1e-10, "residual {}", t.residual);
        let x = &t.step.as_ref().unwrap().mean;
        for i in 0..10 {
            assert!((x[i] - nbar[i]).abs() < 1e-9 * nbar[i], "n_{i}");
            assert!((x[10 + i] - pbar[i]).abs() < 1e-9 * nbar[i], "p_{i}");
        }
        // The Lyapunov solve agrees with the Kronecker oracle.
        let st = t.step.as_ref().unwrap();
        let o = lyapunov::discrete_kronecker(st.a.as_ref(), st.sigma.as_ref()).unwrap();
        assert!(rel(&t.cov_state, &o.c) < 1e-9);
    }
}

#[test]
fn reflux_with_one_substep_is_particles_first() {
    // K = 1: the provisional interface transfer (noise included) is replaced entirely.
    for kind in [ContinuumKind::Stochastic, ContinuumKind::Deterministic] {
        let a =
            discrete_hybrid(&hybrid_sys(2..6, kind, Coupling::ParticlesFirst, 1, 0.05)).unwrap();
        let b = discrete_hybrid(&hybrid_sys(2..6, kind, Coupling::Reflux, 1, 0.05)).unwrap();
        assert!(rel(&b.cov_state, &a.cov_state) < 1e-11, "{kind:?}");
        // implicit-reflux, K = 1: the closed step plus the transfer is the step with it.
        let c =
            discrete_hybrid(&hybrid_sys(2..6, kind, Coupling::ImplicitReflux, 1, 0.05)).unwrap();
        assert!(rel(&c.cov_state, &a.cov_state) < 1e-11, "{kind:?}");
    }
}

#[test]
fn stochastic_hybrid_tends_to_the_particle_theory_as_dt_shrinks() {
    let full = linear_noise(&hybrid_sys(
        0..5,
        ContinuumKind::Stochastic,
        Coupling::ParticlesFirst,
        1,
        0.05,
    ))
    .unwrap();
    let mut prev = f64::INFINITY;
    for dt in [0.1, 0.025, 0.00625] {
        let s = hybrid_sys(
            0..5,
            ContinuumKind::Stochastic,
            Coupling::ParticlesFirst,
            1,
            dt,
        );
        let c = discrete_hybrid(&s).unwrap();
        let dn = rel(&c.cov_n, &full.cov_n);
        let dv = rel(&c.cov_v, &full.cov_v);
        println!("dt {dt}: relative difference to (a): <dn dn> {dn:.3e}, <dv dv> {dv:.3e}");
        assert!(dn < prev && dn < dt && dv < dt, "dt {dt}");
        prev = dn;
    }
}

#[test]
fn explicit_continuum_excess_shows_on_the_continuum_side() {
    // Particles-first at dt = tau/20 (lambda = r dt = 0.025): particle-side passenger
    // variances are near Poisson, continuum-side ones carry the explicit scheme's excess.
    let s = hybrid_sys(
        0..5,
        ContinuumKind::Stochastic,
        Coupling::ParticlesFirst,
        1,
        0.05,
    );
    let c = discrete_hybrid(&s).unwrap();
    let excess: Vec<f64> = (0..10)
        .map(|i| c.cov_n[(i, i)] / c.mean_n[i] - 1.0)
        .collect();
    println!("relative passenger-variance excess over Poisson: {excess:.4?}");
    for (i, &e) in excess.iter().enumerate().skip(6).take(3) {
        assert!(e > 0.005 && e < 0.03, "train {i}: {e}");
    }
    for &e in &excess[..4] {
        assert!(e.abs() < 0.01);
    }
}

#[test]
fn deterministic_hybrid_against_the_half_noise_stand_in() {
    for cells in [0..5, 3..7] {
        let s = hybrid_sys(
            cells.clone(),
            ContinuumKind::Deterministic,
            Coupling::ParticlesFirst,
            1,
            0.05,
        );
        let c = theory(&s).unwrap();
        assert_eq!(c.kind, TrainTheoryKind::DiscreteHybrid);
        let h = half_noise(&s).unwrap();
        let full = linear_noise(&s).unwrap();
        let amp = |t: &TrainMoments| -> f64 {
            (0..10)
                .flat_map(|i| (0..10).map(move |j| (i, j)))
                .map(|(i, j)| t.cov_v[(i, j)])
                .sum()
        };
        let (dv, dn) = (rel(&c.cov_v, &h.cov_v), rel(&c.cov_n, &h.cov_n));
        println!(
            "cells {cells:?}: exact vs half-noise relative difference <dv dv> {dv:.3e}, <dn dn> {dn:.3e}; \
             amplitude exact/full {:.4}, half-noise/full {:.4}",
            amp(&c) / amp(&full),
            amp(&h) / amp(&full)
        );
        // Both halve the correlations roughly; they are different models.
        assert!(amp(&c) < 0.8 * amp(&full) && amp(&c) > 0.2 * amp(&full));
        assert!(dv > 1e-6);
    }
}

#[test]
fn rounded_handshake_is_sub_poisson_at_the_interface() {
    let mut s = hybrid_sys(
        0..5,
        ContinuumKind::Deterministic,
        Coupling::ParticlesFirst,
        1,
        0.05,
    );
    let p = discrete_hybrid(&s).unwrap();
    s.layout.handshake = Fill::Rounded;
    let r = discrete_hybrid(&s).unwrap();
    let at_mean = discrete_hybrid_with(
        &s,
        &HybridOptions {
            rounded_handshake: RoundedHandshake::AtMean,
        },
    )
    .unwrap();
    assert!(r.cov_n[(4, 4)] < p.cov_n[(4, 4)]);
    // 600 - 200 over 11 trains: the continuum train next to the interface has a
    // fractional mean, so AtMean differs from Uniform.
    assert!(at_mean.cov_n[(4, 4)] != r.cov_n[(4, 4)]);
}

#[test]
fn dispatch() {
    let mut s = sys(10, 100.0, 100.0, -1.0, 1.0);
    assert_eq!(theory(&s).unwrap().kind, TrainTheoryKind::LinearNoise);
    s.layout.continuum = ContinuumKind::Deterministic;
    s.layout.particle_cells = 0..5;
    assert_eq!(theory(&s).unwrap().kind, TrainTheoryKind::DiscreteHybrid);
    assert_eq!(half_noise_faces(&s).iter().filter(|&&f| f).count(), 6);
    assert_eq!(
        half_noise(&s).unwrap().kind,
        TrainTheoryKind::DiscreteContinuum
    );
    s.layout.continuum = ContinuumKind::Stochastic;
    assert_eq!(theory(&s).unwrap().kind, TrainTheoryKind::DiscreteHybrid);
    s.layout.particle = ParticleKind::None;
    s.layout.particle_cells = 0..0;
    assert_eq!(theory(&s).unwrap().kind, TrainTheoryKind::DiscreteContinuum);
}
