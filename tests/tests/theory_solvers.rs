//! The Lyapunov solvers of `ar-theory` against the Kronecker-product oracle, and their
//! residuals at n = 500. Run with `cargo test --release -p ar-validation --test theory_solvers`.

use ar_theory::lyapunov::{self, Lyapunov};
use ar_theory::TheoryError;
use faer::Mat;

/// SplitMix64: a fixed, dependency-free stream of test matrices.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn mat(&mut self, n: usize) -> Mat<f64> {
        Mat::from_fn(n, n, |_, _| self.next())
    }

    /// A random matrix scaled to `||A||_F = radius` (so the spectral radius is below it).
    fn stable(&mut self, n: usize, radius: f64, symmetric: bool) -> Mat<f64> {
        let g = self.mat(n);
        let g = if symmetric {
            Mat::from_fn(n, n, |i, j| g[(i, j)] + g[(j, i)])
        } else {
            g
        };
        let f = radius / g.norm_l2();
        Mat::from_fn(n, n, |i, j| f * g[(i, j)])
    }

    /// `R R^T + I`: symmetric positive definite.
    fn spd(&mut self, n: usize) -> Mat<f64> {
        let r = self.mat(n);
        &r * r.transpose() + Mat::<f64>::identity(n, n)
    }
}

fn shifted(a: &Mat<f64>, s: f64) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(n, n, |i, j| a[(i, j)] + if i == j { s } else { 0.0 })
}

fn rel(a: &Lyapunov, b: &Lyapunov) -> f64 {
    (&a.c - &b.c).norm_l2() / b.c.norm_l2()
}

const SIZES: [usize; 6] = [1, 2, 3, 8, 21, 40];

#[test]
fn discrete_paths_match_the_kronecker_oracle() {
    let mut rng = Rng(1);
    for &n in &SIZES {
        let s = rng.spd(n);
        let sym = rng.stable(n, 0.97, true);
        let oracle = lyapunov::discrete_kronecker(sym.as_ref(), s.as_ref()).unwrap();
        for sol in [
            lyapunov::discrete_symmetric(sym.as_ref(), s.as_ref()),
            lyapunov::discrete(sym.as_ref(), s.as_ref()),
        ] {
            let sol = sol.unwrap();
            assert_eq!(sol.solver, "symmetric-eigen");
            assert!(
                rel(&sol, &oracle) < 1e-10,
                "symmetric n = {n}: {}",
                rel(&sol, &oracle)
            );
        }
        let gen = rng.stable(n, 0.97, false);
        let oracle = lyapunov::discrete_kronecker(gen.as_ref(), s.as_ref()).unwrap();
        for sol in [
            lyapunov::discrete_general(gen.as_ref(), s.as_ref()).unwrap(),
            lyapunov::discrete(gen.as_ref(), s.as_ref()).unwrap(),
            lyapunov::discrete_doubling(gen.as_ref(), s.as_ref()).unwrap(),
        ] {
            assert!(
                rel(&sol, &oracle) < 1e-10,
                "general n = {n} ({}): {}",
                sol.solver,
                rel(&sol, &oracle)
            );
            assert!(sol.residual < 1e-12);
        }
        // The general path also solves symmetric problems.
        let sol = lyapunov::discrete_general(sym.as_ref(), s.as_ref()).unwrap();
        let oracle = lyapunov::discrete_kronecker(sym.as_ref(), s.as_ref()).unwrap();
        assert!(rel(&sol, &oracle) < 1e-10);
    }
}

#[test]
fn continuous_paths_match_the_kronecker_oracle() {
    let mut rng = Rng(2);
    for &n in &SIZES {
        let b = rng.spd(n);
        let sym = shifted(&rng.stable(n, 1.0, true), -1.05);
        let oracle = lyapunov::continuous_kronecker(sym.as_ref(), b.as_ref()).unwrap();
        let sol = lyapunov::continuous(sym.as_ref(), b.as_ref()).unwrap();
        assert_eq!(sol.solver, "symmetric-eigen");
        assert!(
            rel(&sol, &oracle) < 1e-10,
            "symmetric n = {n}: {}",
            rel(&sol, &oracle)
        );
        let gen = shifted(&rng.stable(n, 1.0, false), -1.05);
        let oracle = lyapunov::continuous_kronecker(gen.as_ref(), b.as_ref()).unwrap();
        for sol in [
            lyapunov::continuous_general(gen.as_ref(), b.as_ref()).unwrap(),
            lyapunov::continuous(gen.as_ref(), b.as_ref()).unwrap(),
            lyapunov::continuous_cayley_doubling(gen.as_ref(), b.as_ref()).unwrap(),
        ] {
            assert!(
                rel(&sol, &oracle) < 1e-10,
                "general n = {n} ({}): {}",
                sol.solver,
                rel(&sol, &oracle)
            );
        }
    }
}

/// A Jordan block (`0.5 I + 0.45 N`, `N` the shift): defective, so the eigenvector matrix is
/// singular and the general path must fall back to doubling and still be right.
#[test]
fn defective_matrices_fall_back_to_doubling() {
    let n = 12;
    let a = Mat::from_fn(n, n, |i, j| match j as isize - i as isize {
        0 => 0.5,
        1 => 0.45,
        _ => 0.0,
    });
    let s = Rng(3).spd(n);
    let oracle = lyapunov::discrete_kronecker(a.as_ref(), s.as_ref()).unwrap();
    let sol = lyapunov::discrete(a.as_ref(), s.as_ref()).unwrap();
    eprintln!(
        "defective n = {n}: solver {}, residual {:e}, error {:e}",
        sol.solver,
        sol.residual,
        rel(&sol, &oracle)
    );
    assert!(rel(&sol, &oracle) < 1e-10);
    let ac = shifted(&a, -1.0);
    let oracle = lyapunov::continuous_kronecker(ac.as_ref(), s.as_ref()).unwrap();
    let sol = lyapunov::continuous(ac.as_ref(), s.as_ref()).unwrap();
    eprintln!(
        "defective continuous: solver {}, residual {:e}",
        sol.solver, sol.residual
    );
    assert!(rel(&sol, &oracle) < 1e-10);
}

#[test]
fn unstable_systems_are_errors() {
    let n = 6;
    let a = Mat::from_fn(n, n, |i, j| if i == j { 1.01 } else { 0.0 });
    let s = Mat::<f64>::identity(n, n);
    assert!(matches!(
        lyapunov::discrete(a.as_ref(), s.as_ref()),
        Err(TheoryError::Unstable { .. })
    ));
    let mut g = Rng(4).stable(n, 1.0, false);
    g[(0, 0)] += 2.0; // some eigenvalue now beyond the unit circle
    assert!(matches!(
        lyapunov::discrete_general(g.as_ref(), s.as_ref()),
        Err(TheoryError::Unstable { .. })
    ));
    assert!(matches!(
        lyapunov::continuous(a.as_ref(), s.as_ref()),
        Err(TheoryError::UnstableContinuous { .. })
    ));
    let nan = Mat::from_fn(n, n, |_, _| f64::NAN);
    assert!(matches!(
        lyapunov::discrete(nan.as_ref(), s.as_ref()),
        Err(TheoryError::NonFinite { .. })
    ));
}

#[test]
fn residuals_at_n_500() {
    let n = 500;
    let mut rng = Rng(5);
    let s = rng.spd(n);
    let sym = rng.stable(n, 0.999 * 2f64.sqrt() * 0.5, true);
    let gen = rng.stable(n, 0.99, false);
    let t = std::time::Instant::now();
    let cases: Vec<(&str, Result<Lyapunov, TheoryError>)> = vec![
        (
            "discrete symmetric",
            lyapunov::discrete(sym.as_ref(), s.as_ref()),
        ),
        (
            "discrete general",
            lyapunov::discrete(gen.as_ref(), s.as_ref()),
        ),
        (
            "continuous symmetric",
            lyapunov::continuous(shifted(&sym, -1.0).as_ref(), s.as_ref()),
        ),
        (
            "continuous general",
            lyapunov::continuous(shifted(&gen, -1.0).as_ref(), s.as_ref()),
        ),
    ];
    for (name, sol) in cases {
        let sol = sol.unwrap();
        // Recompute the residual independently of the solver.
        let r = if name.starts_with("discrete") {
            let a = if name.ends_with("symmetric") {
                &sym
            } else {
                &gen
            };
            lyapunov::discrete_residual(a.as_ref(), s.as_ref(), sol.c.as_ref())
        } else {
            let a = shifted(
                if name.ends_with("symmetric") {
                    &sym
                } else {
                    &gen
                },
                -1.0,
            );
            lyapunov::continuous_residual(a.as_ref(), s.as_ref(), sol.c.as_ref())
        };
        eprintln!(
            "n = {n} {name}: solver {}, residual {:e} (recomputed {:e})",
            sol.solver, sol.residual, r
        );
        assert!(r < 1e-10 && (r - sol.residual).abs() <= 1e-3 * r + 1e-18);
    }
    eprintln!("n = {n}: four solves in {:?}", t.elapsed());
    // The realistic, ill-conditioned case: the explicit diffusion map at lambda = 0.025
    // (spectral radius 1 - 1e-6), by both paths.
    let lam = 0.025;
    let a = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 1.0 - 2.0 * lam,
        1 => lam,
        _ => 0.0,
    });
    let s = Mat::<f64>::identity(n, n);
    let sym = lyapunov::discrete_symmetric(a.as_ref(), s.as_ref()).unwrap();
    let gen = lyapunov::discrete_general(a.as_ref(), s.as_ref()).unwrap();
    eprintln!(
        "n = {n} diffusion map: symmetric residual {:e} (backward {:e}), general residual {:e}, difference {:e}",
        sym.residual,
        sym.backward_error,
        gen.residual,
        rel(&gen, &sym)
    );
    assert!(sym.residual < 1e-10 && gen.residual < 1e-10 && rel(&gen, &sym) < 1e-9);
}
