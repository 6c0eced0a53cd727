use super::*;
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::Mat;

fn tasep_rates(alpha: f64, beta: f64) -> ChainRates {
    ChainRates {
        p: 1.0,
        q: 0.0,
        inject_left: alpha,
        remove_left: 0.0,
        inject_right: 0.0,
        remove_right: beta,
    }
}

#[test]
fn tasep_one_site() {
    let t = tasep(1, 0.3, 0.6).unwrap();
    assert!((t.current - 0.3 * 0.6 / 0.9).abs() < 1e-15);
    assert!((t.profile[0] - 0.3 / 0.9).abs() < 1e-15);
    assert!(tasep(0, 0.3, 0.6).is_err());
    assert!(tasep(3, 0.0, 0.6).is_err());
    assert!(tasep(3, 0.3, f64::NAN).is_err());
}

#[test]
fn tasep_matches_the_generator_of_short_chains() {
    let pairs = [
        (0.3, 0.6),
        (0.6, 0.3),
        (0.75, 0.75),
        (0.3, 0.3),
        (1.0, 1.0),
        (1.7, 0.4),
        (0.1, 2.5),
    ];
    for l in 1..=8 {
        for &(a, b) in &pairs {
            let t = tasep(l, a, b).unwrap();
            let s = small_chain(l, tasep_rates(a, b)).unwrap();
            for (bond, j) in s.current.iter().enumerate() {
                assert!(
                    (j - t.current).abs() < 1e-12,
                    "L = {l}, ({a}, {b}), bond {bond}: {j} vs {}",
                    t.current
                );
            }
            for i in 0..l {
                assert!(
                    (s.profile[i] - t.profile[i]).abs() < 1e-12,
                    "L = {l}, ({a}, {b}), site {i}: {} vs {}",
                    s.profile[i],
                    t.profile[i]
                );
            }
        }
    }
}

#[test]
fn tasep_boundary_balances_and_the_alpha_beta_one_current() {
    // <tau_1> = 1 - J/alpha, <tau_L> = J/beta at any L; alpha = beta = 1 has the closed
    // form J = (L + 2) / (2 (2L + 1)).
    for l in [2usize, 10, 100, 1000] {
        for (a, b) in [(0.2, 0.7), (0.9, 0.35), (0.4, 0.4), (1.0, 1.0)] {
            let t = tasep(l, a, b).unwrap();
            // Sums of about L terms, each within ~1e-15 L (see the module page).
            let tol = 4e-15 * l as f64;
            assert!((t.profile[0] - (1.0 - t.current / a)).abs() < tol);
            assert!((t.profile[l - 1] - t.current / b).abs() < tol);
            assert!(t.profile.iter().all(|x| (0.0..=1.0).contains(x)));
        }
        let t = tasep(l, 1.0, 1.0).unwrap();
        let exact = (l + 2) as f64 / (2.0 * (2 * l + 1) as f64);
        assert!(
            (t.current - exact).abs() < 1e-12 * exact,
            "L = {l}: {} vs {exact}",
            t.current
        );
    }
}

#[test]
fn tasep_tends_to_the_phase_diagram() {
    let l = 2000;
    // Low and high density: exponentially close; the bulk at alpha or 1 - beta.
    for (a, b, rho) in [(0.2, 0.6, 0.2), (0.6, 0.2, 0.8), (0.1, 0.3, 0.1)] {
        let t = tasep(l, a, b).unwrap();
        let j = TasepPhase::current(a, b);
        assert!(
            (t.current - j).abs() < 1e-9,
            "({a}, {b}): {} vs {j}",
            t.current
        );
        assert!(
            (t.profile[l / 2] - rho).abs() < 1e-9,
            "{}",
            t.profile[l / 2]
        );
    }
    assert_eq!(TasepPhase::of(0.2, 0.6), TasepPhase::LowDensity);
    assert_eq!(TasepPhase::of(0.6, 0.2), TasepPhase::HighDensity);
    assert_eq!(TasepPhase::of(0.3, 0.3), TasepPhase::Coexistence);
    // Maximal current: J = 1/4 + O(1/L), the bulk 1/2 + O(L^-1/2) below the middle.
    let t = tasep(l, 0.75, 0.8).unwrap();
    assert_eq!(TasepPhase::of(0.75, 0.8), TasepPhase::MaximalCurrent);
    assert!(t.current > 0.25 && t.current - 0.25 < 1.0 / l as f64);
    assert!((t.profile[l / 2] - 0.5).abs() < 2.0 / (l as f64).sqrt());
    // Coexistence: J -> alpha (1 - alpha), a linear mean profile from alpha to 1 - alpha.
    let t = tasep(l, 0.3, 0.3).unwrap();
    assert!((t.current - 0.21).abs() < 2.0 / l as f64, "{}", t.current);
    for (x, want) in [(0.25, 0.4), (0.5, 0.5), (0.75, 0.6)] {
        let got = t.profile[(x * l as f64) as usize];
        assert!((got - want).abs() < 0.01, "x = {x}: {got} vs {want}");
    }
    // No overflow at a small alpha and a long chain (Z_L ~ (1/(alpha (1 - alpha)))^L).
    let t = tasep(5000, 0.02, 0.9).unwrap();
    assert!((t.current - 0.02 * 0.98).abs() < 1e-12);
}

#[test]
fn ssep_closed_form_matches_the_generator() {
    for l in 2..=7 {
        for (rl, rr) in [(1.0, 0.0), (0.8, 0.3), (0.25, 0.25)] {
            let s = small_chain(l, ChainRates::reservoirs(1.3, 1.3, rl, rr)).unwrap();
            let rho = ssep_profile(l, rl, rr);
            let c = ssep_covariance_closed(l, rl, rr);
            for i in 0..l {
                assert!((s.profile[i] - rho[i]).abs() < 1e-12);
                for j in 0..l {
                    assert!(
                        (s.cov[(i, j)] - c[(i, j)]).abs() < 1e-12,
                        "L = {l}, ({i}, {j}): {} vs {}",
                        s.cov[(i, j)],
                        c[(i, j)]
                    );
                }
            }
        }
    }
}

#[test]
fn ssep_second_moment_equation_gives_spohn() {
    for (l, rl, rr) in [(3usize, 1.0, 0.0), (24, 0.9, 0.1), (60, 0.2, 0.7)] {
        let m = ssep_moments(l, 0.7, rl, rr).unwrap();
        assert!(m.residual < 1e-10, "residual {}", m.residual);
        let c = ssep_covariance_closed(l, rl, rr);
        let scale = 0.25;
        for i in 0..l {
            for j in 0..l {
                assert!(
                    (m.cov[(i, j)] - c[(i, j)]).abs() < 1e-11 * scale,
                    "L = {l}, ({i}, {j}): {} vs {}",
                    m.cov[(i, j)],
                    c[(i, j)]
                );
            }
        }
    }
    assert!(ssep_moments(1, 1.0, 0.5, 0.5).is_err());
    assert!(ssep_moments(4, 1.0, 1.5, 0.5).is_err());
}

#[test]
fn asep_generator_conserves_the_current_and_rings_are_hypergeometric() {
    // Any short open chain: the same mean current through every bond.
    let s = small_chain(6, ChainRates::reservoirs(1.0, 0.3, 0.7, 0.2)).unwrap();
    for j in &s.current {
        assert!((j - s.current[0]).abs() < 1e-13);
    }
    assert!((s.law.iter().sum::<f64>() - 1.0).abs() < 1e-13);
    // Equal reservoirs: the Bernoulli product law, whatever p and q.
    let s = small_chain(5, ChainRates::reservoirs(1.0, 0.3, 0.35, 0.35)).unwrap();
    for i in 0..5 {
        assert!((s.profile[i] - 0.35).abs() < 1e-13);
        for j in 0..5 {
            let want = if i == j { 0.35 * 0.65 } else { 0.0 };
            assert!((s.cov[(i, j)] - want).abs() < 1e-13);
        }
    }
    // Two cells of two sites, two particles: counts 2/1/0 with weights 1/4/1.
    let (m, v, c) = ring_cells(2, 2, 2);
    assert!((m - 1.0).abs() < 1e-15 && (v - 1.0 / 3.0).abs() < 1e-15);
    assert!((c + 1.0 / 3.0).abs() < 1e-15);
}

#[test]
fn lumping_sums_blocks() {
    let c = Mat::from_fn(4, 4, |i, j| (i * 4 + j) as f64);
    let g = lump_covariance(c.as_ref(), 2);
    assert_eq!(g[(0, 1)], 2.0 + 3.0 + 6.0 + 7.0);
    assert_eq!(lump_mean(&[1.0, 2.0, 3.0, 4.0], 2), vec![3.0, 7.0]);
}

/// The closed equation of the symmetric PDE solved by brute force on `vec(C)`.
fn pde_kronecker(sys: &SymmetricPde) -> Mat<f64> {
    let n = sys.cells;
    let th = symmetric_pde(sys).unwrap();
    let step = th.step.as_ref().unwrap();
    let a = &step.a;
    let (inv_s, fick) = (
        1.0 / sys.sites_per_cell as f64,
        sys.rate * sys.dt / sys.sites_per_cell as f64,
    );
    let w = 2.0 * fick;
    let idx = |i: usize, j: usize| i * n + j;
    let mut big = Mat::<f64>::zeros(n * n, n * n);
    let mut rhs = Mat::<f64>::zeros(n * n, 1);
    for i in 0..n {
        for j in 0..n {
            big[(idx(i, j), idx(i, j))] += 1.0;
            for k in 0..n {
                for l in 0..n {
                    big[(idx(i, j), idx(k, l))] -= a[(i, k)] * a[(j, l)];
                }
            }
            rhs[(idx(i, j), 0)] = step.sigma[(i, j)];
        }
    }
    // Interior face f between cells f-1 and f: noise vector g = (-1/S, +1/S).
    for f in 1..n {
        let g = |i: usize| {
            if i == f - 1 {
                -inv_s
            } else if i == f {
                inv_s
            } else {
                0.0
            }
        };
        for i in 0..n {
            for j in 0..n {
                big[(idx(i, j), idx(f - 1, f))] += w * g(i) * g(j);
            }
        }
    }
    let x = big.partial_piv_lu().solve(&rhs);
    Mat::from_fn(n, n, |i, j| x[(idx(i, j), 0)])
}

#[test]
fn symmetric_pde_closure_matches_the_kronecker_solve() {
    let sys = SymmetricPde {
        cells: 5,
        sites_per_cell: 4,
        rate: 1.0,
        dt: 3.0,
        left: 0.9,
        right: 0.2,
    };
    let th = symmetric_pde(&sys).unwrap();
    assert!(th.residual < 1e-12, "{}", th.residual);
    let k = pde_kronecker(&sys);
    for i in 0..5 {
        assert!((th.mean[i] - (0.9 - 0.7 * (i + 1) as f64 / 6.0)).abs() < 1e-13);
        for j in 0..5 {
            assert!(
                (th.cov_at(i, j) - k[(i, j)]).abs() < 1e-13,
                "({i}, {j}): {} vs {}",
                th.cov_at(i, j),
                k[(i, j)]
            );
        }
    }
}

#[test]
fn symmetric_pde_equilibrium_variance_is_s_u_one_minus_u_up_to_the_step() {
    // Equilibrium at u: Var(n_i) = S u (1 - u) times the explicit step's factor, the
    // diagonal of (I + lambda/2 Lap)^{-1}, up to O(lambda / S); and -> S u (1 - u) as
    // lambda -> 0, linearly.
    let (n, s, u) = (12usize, 32usize, 0.3);
    let su = s as f64 * u * (1.0 - u);
    let mut excess = Vec::new();
    for lambda in [0.1, 0.05, 0.025] {
        let sys = SymmetricPde {
            cells: n,
            sites_per_cell: s,
            rate: 1.0,
            dt: lambda * (s * s) as f64,
            left: u,
            right: u,
        };
        let th = symmetric_pde(&sys).unwrap();
        let lap = Mat::from_fn(n, n, |i, j| {
            if i == j {
                1.0 - lambda
            } else if i.abs_diff(j) == 1 {
                0.5 * lambda
            } else {
                0.0
            }
        });
        let inv = lap.partial_piv_lu().inverse();
        for i in 0..n {
            let var_n = th.cov_at(i, i) * (s * s) as f64;
            let step = su * inv[(i, i)];
            assert!(
                (var_n / step - 1.0).abs() < lambda / s as f64,
                "lambda = {lambda}, cell {i}: {var_n} vs {step}"
            );
        }
        excess.push(th.cov_at(n / 2, n / 2) * (s * s) as f64 / su - 1.0);
    }
    // In the middle of the block the step's factor is that of the infinite lattice,
    // (1 - 2 lambda)^{-1/2} = 1 + lambda + 3 lambda^2 / 2 + ...: first order in dt.
    for (e, lambda) in excess.iter().zip([0.1, 0.05, 0.025]) {
        let lattice = (1.0f64 - 2.0 * lambda).powf(-0.5) - 1.0;
        assert!((e - lattice).abs() < 0.1 * lambda, "{excess:?}");
    }
}
