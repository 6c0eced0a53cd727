//! Pure continua and pure particles: the closed-form equilibria of the explicit and
//! Crank–Nicolson continua, product-Poisson lattice walkers, rounded reservoirs, the
//! deterministic and half-stochastic continua, and Gaussian walkers.

use super::*;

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
