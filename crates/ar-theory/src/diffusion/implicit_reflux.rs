//! The continuum's response to the interface transfer of the `implicit-reflux` coupling
//! (docs/refluxing.md): the vector `w` that one unit of density source in the end cell next
//! to the interface becomes after the step's implicit solve.

use ar_core::system::Scheme;

/// `w = A^{-1} e_end` for a continuum block of `n` cells whose end face at the interface
/// (the right end if `interface_right`, else the left) is closed (a Neumann row) and whose
/// other end face touches an outer reservoir (a Dirichlet row) or, if `far_wall`, a wall
/// (a Neumann row too): `A = I - (lambda/2) Lap`
/// for Crank–Nicolson, `A = I` for the explicit scheme (the transfer enters the end cell
/// only). The amendment of the step by a mass `q` is `rho += w q / dx`.
///
/// # Panics
/// If `n == 0`.
pub(crate) fn response(
    scheme: Scheme,
    lambda: f64,
    n: usize,
    interface_right: bool,
    far_wall: bool,
) -> Vec<f64> {
    assert!(n > 0, "response: empty block");
    let end = if interface_right { n - 1 } else { 0 };
    let far = n - 1 - end;
    let mut w = vec![0.0; n];
    w[end] = 1.0;
    if scheme == Scheme::Explicit {
        return w;
    }
    let h = 0.5 * lambda;
    // Diagonal 1 + h k_i, k_i the number of Fick faces (a closed face has none).
    let diag: Vec<f64> = (0..n)
        .map(|i| {
            let faces = 2 - usize::from(i == end) - usize::from(far_wall && i == far);
            1.0 + h * faces as f64
        })
        .collect();
    // Thomas algorithm on the symmetric tridiagonal (-h, diag, -h).
    let mut cp = vec![0.0; n];
    let mut dp = vec![0.0; n];
    cp[0] = -h / diag[0];
    dp[0] = w[0] / diag[0];
    for i in 1..n {
        let den = diag[i] + h * cp[i - 1];
        cp[i] = -h / den;
        dp[i] = (w[i] + h * dp[i - 1]) / den;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = dp[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = dp[i] - cp[i] * x[i + 1];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn response_solves_the_closed_interface_matrix() {
        for (n, right, wall) in [1usize, 2, 9]
            .into_iter()
            .flat_map(|n| [(n, false), (n, true)])
            .flat_map(|(n, r)| [(n, r, false), (n, r, true)])
        {
            {
                let (lambda, h) = (0.8, 0.4);
                let w = response(Scheme::CrankNicolson, lambda, n, right, wall);
                let end = if right { n - 1 } else { 0 };
                let far = n - 1 - end;
                for i in 0..n {
                    let faces =
                        2.0 - f64::from(u8::from(i == end)) - f64::from(u8::from(wall && i == far));
                    let mut a = (1.0 + h * faces) * w[i];
                    if i > 0 {
                        a -= h * w[i - 1];
                    }
                    if i + 1 < n {
                        a -= h * w[i + 1];
                    }
                    let want = f64::from(u8::from(i == end));
                    assert!((a - want).abs() < 1e-14, "n {n} right {right} row {i}: {a}");
                }
                let ex = response(Scheme::Explicit, lambda, n, right, wall);
                assert_eq!(ex.iter().sum::<f64>(), 1.0);
                assert_eq!(ex[end], 1.0);
            }
        }
    }
}
