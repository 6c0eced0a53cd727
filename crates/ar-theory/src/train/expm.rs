//! The matrix exponential (faer 0.24 has none) and Van Loan's block-exponential formula for
//! the covariance a linear SDE / linear-noise jump process accumulates over a time `t`.
//!
//! [`expm`] is the scaling-and-squaring method with the `[13/13]` Padé approximant
//! (Higham, SIAM J. Matrix Anal. Appl. 26 (2005) 1179; the algorithm of MATLAB's `expm`):
//! with `s = max(0, ceil(log2(||A||_1 / theta_13)))`, `theta_13 = 5.371920351148152`,
//! `e^A = r_13(A / 2^s)^(2^s)`, `r_13 = (V - U)^{-1} (V + U)`, `U` the odd and `V` the even
//! part of the Padé numerator. Backward error at most the unit round-off in exact arithmetic.
//!
//! [`van_loan`]: for `dZ = A Z dt + dM`, `d<M M^T> = B dt` (constant `B`), the covariance
//! accumulated over `[0, t]` from a fixed start is `W(t) = int_0^t e^{A s} B e^{A^T s} ds`.
//! With `F = exp([[-A, B], [0, A^T]] t) = [[F11, F12], [0, F22]]`, `F22 = e^{A^T t}` and
//! `W = F22^T F12` (Van Loan, IEEE Trans. Autom. Control 23 (1978) 395).

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Padé `[13/13]` coefficients `b_0..b_13` (Higham 2005, table 2.3).
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// `theta_13`: the largest `||A||_1` for which `r_13` needs no scaling.
const THETA13: f64 = 5.371_920_351_148_152;

/// `||A||_1 = max_j sum_i |a_ij|`.
fn norm1(a: MatRef<'_, f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `sum_k c_k M_k` for matrices of one shape.
fn comb(terms: &[(f64, &Mat<f64>)]) -> Mat<f64> {
    let (r, c) = (terms[0].1.nrows(), terms[0].1.ncols());
    Mat::from_fn(r, c, |i, j| terms.iter().map(|(w, m)| w * m[(i, j)]).sum())
}

/// The matrix exponential `e^A` of a square `A` by scaling and squaring with the `[13/13]`
/// Padé approximant (module page). Non-finite input gives non-finite output.
///
/// # Panics
/// If `A` is not square.
#[track_caller]
pub fn expm(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "expm: A must be square");
    if n == 0 {
        return Mat::zeros(0, 0);
    }
    let nrm = norm1(a);
    let s = if nrm > THETA13 {
        (nrm / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(s);
    let a1 = Mat::from_fn(n, n, |i, j| a[(i, j)] * scale);
    let id = Mat::<f64>::identity(n, n);
    let a2 = &a1 * &a1;
    let a4 = &a2 * &a2;
    let a6 = &a2 * &a4;
    let b = &B13;
    let u_in = comb(&[(b[13], &a6), (b[11], &a4), (b[9], &a2)]);
    let u_in = &a6 * &u_in + comb(&[(b[7], &a6), (b[5], &a4), (b[3], &a2), (b[1], &id)]);
    let u = &a1 * &u_in;
    let v_in = comb(&[(b[12], &a6), (b[10], &a4), (b[8], &a2)]);
    let v = &a6 * &v_in + comb(&[(b[6], &a6), (b[4], &a4), (b[2], &a2), (b[0], &id)]);
    let num = &v + &u;
    let den = &v - &u;
    let mut r = den.partial_piv_lu().solve(&num);
    for _ in 0..s {
        r = &r * &r;
    }
    r
}

/// Van Loan's formula: `(e^{A t}, W)` with `W = int_0^t e^{A s} B e^{A^T s} ds`, the
/// covariance that noise of constant intensity `B` accumulates over `t` under the drift `A`
/// (module page). `W` is symmetrised.
///
/// # Panics
/// If `A` and `B` are not square of one size.
#[track_caller]
pub fn van_loan(a: MatRef<'_, f64>, b: MatRef<'_, f64>, t: f64) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    assert!(
        a.ncols() == n && b.nrows() == n && b.ncols() == n,
        "van_loan: A and B must be square of one size"
    );
    let big = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => -a[(i, j)] * t,
        (true, false) => b[(i, j - n)] * t,
        (false, true) => 0.0,
        (false, false) => a[(j - n, i - n)] * t,
    });
    let f = expm(big.as_ref());
    let f12 = f.as_ref().submatrix(0, n, n, n);
    let f22 = f.as_ref().submatrix(n, n, n, n);
    let e = f22.transpose().to_owned();
    let w = &e * f12;
    let w = Mat::from_fn(n, n, |i, j| 0.5 * (w[(i, j)] + w[(j, i)]));
    (e, w)
}
