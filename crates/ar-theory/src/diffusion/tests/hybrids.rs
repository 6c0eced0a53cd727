//! Lattice-walker hybrids: the deterministic hybrid's deficit, the block anywhere, mirror
//! symmetry, `reflux` and `implicit-reflux` against `particles-first`, and the rounded
//! handshake's approximation.

use super::*;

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
