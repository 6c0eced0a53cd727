use super::*;
use proptest::prelude::*;

fn naive(xs: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len() as f64;
    let d = xs[0].len();
    let mut m = vec![0.0; d];
    for x in xs {
        for i in 0..d {
            m[i] += x[i] / n;
        }
    }
    let mut c = vec![0.0; d * d];
    for x in xs {
        for i in 0..d {
            for j in 0..d {
                c[i * d + j] += (x[i] - m[i]) * (x[j] - m[j]) / (n - 1.0);
            }
        }
    }
    (m, c)
}

proptest! {
    #[test]
    fn blocked_batched_and_merged_agree_with_naive(
        rows in proptest::collection::vec(proptest::collection::vec(-1e3f64..1e3, 3), 2..300),
        batch in 1u64..100,
        split in 0usize..300,
    ) {
        let (m, c) = naive(&rows);
        let split = split.min(rows.len());
        let mut a = CovarianceStats::new(3, batch);
        let mut b = CovarianceStats::new(3, batch);
        let mut w = Moments::new(3);
        for (k, x) in rows.iter().enumerate() {
            if k < split { a.push(x) } else { b.push(x) }
            w.push(x);
        }
        a.merge(&b);
        let t = a.total();
        prop_assert_eq!(t.count(), rows.len() as u64);
        for i in 0..3 {
            prop_assert!((t.mean()[i] - m[i]).abs() <= 1e-9 * (1.0 + m[i].abs()));
            prop_assert!((w.mean()[i] - m[i]).abs() <= 1e-9 * (1.0 + m[i].abs()));
            for j in 0..3 {
                let s = 1e-8 * (1.0 + c[i * 3 + j].abs() + c[i * 3 + i].abs());
                prop_assert!((t.cov(i, j) - c[i * 3 + j]).abs() <= s);
                prop_assert!((w.cov(i, j) - c[i * 3 + j]).abs() <= s);
            }
        }
    }
}

/// Dimensions that exercise every tile shape of `syrk_upper` (full `4 x 8` tiles, the
/// `4 x 4` edge and the scalar edges), partial blocks and several blocks per batch.
#[test]
fn blocked_agrees_with_naive_for_tiled_dimensions() {
    use rand::Rng;
    let mut rng = crate::seed::stream(5, 0, crate::seed::Component::Other(0));
    for d in [1usize, 4, 7, 8, 12, 13, 37, 100] {
        for n in [2usize, 63, 64, 65, 200] {
            let xs: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..d).map(|_| 5.0 + rng.random::<f64>()).collect())
                .collect();
            let (m, c) = naive(&xs);
            let mut s = CovarianceStats::new(d, 150);
            for x in &xs {
                s.push(x);
            }
            s.finish();
            let t = s.total();
            for i in 0..d {
                assert!((t.mean()[i] - m[i]).abs() <= 1e-12, "d {d} n {n} mean {i}");
                for j in 0..d {
                    assert!(
                        (t.cov(i, j) - c[i * d + j]).abs() <= 1e-12,
                        "d {d} n {n} cov ({i}, {j}): {} vs {}",
                        t.cov(i, j),
                        c[i * d + j]
                    );
                    // One batch: no general `Moments::merge` (whose `w di dj` rounds
                    // differently from `w dj di`), so exactly symmetric.
                    if n <= 150 {
                        assert_eq!(t.cov(i, j).to_bits(), t.cov(j, i).to_bits());
                    }
                }
            }
        }
    }
}

/// The deferred mirror is invisible: a stale accumulator equals, totals and continues
/// bit-identically as a settled copy of it.
#[test]
fn deferred_mirror_is_invisible() {
    let d = 13;
    let x = |k: usize| -> Vec<f64> { (0..d).map(|i| ((k * d + i) as f64 * 0.61).sin()).collect() };
    let mut a = CovarianceStats::new(d, 1000);
    for k in 0..100 {
        a.push(&x(k));
    }
    assert!(a.stale);
    let mut b = a.clone();
    b.settle();
    assert!(!b.stale);
    assert_eq!(a, b);
    assert_eq!(a.total(), b.total());
    for k in 100..1300 {
        a.push(&x(k));
        b.push(&x(k));
        if k % 97 == 0 {
            b.settle();
        }
    }
    assert_eq!(a, b);
    a.finish();
    b.finish();
    assert_eq!(a.batches(), b.batches());
    let t = a.total();
    for i in 0..d {
        for j in 0..d {
            assert_eq!(t.cov(i, j).to_bits(), t.cov(j, i).to_bits());
        }
    }
}

#[test]
fn vector_batch_errors_are_the_scalar_ones_bit_for_bit() {
    let mut st = CovarianceStats::new(3, 7);
    let mut x = 0.3f64;
    for t in 0..100 {
        x = (x * 3.7 * (1.0 - x)).abs();
        st.push(&[x, x * x, t as f64 * 0.01]);
    }
    st.finish();
    let f = |m: &Moments| vec![m.mean()[0], m.cov(0, 1), m.cov(2, 2)];
    let errs = st.batch_errors(3, f);
    let one = [
        st.batch_error(|m| m.mean()[0]),
        st.batch_error(|m| m.cov(0, 1)),
        st.batch_error(|m| m.cov(2, 2)),
    ];
    for (a, b) in errs.iter().zip(&one) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    let few = CovarianceStats::new(2, 10);
    assert!(few
        .batch_errors(2, |_| vec![0.0; 2])
        .iter()
        .all(|e| e.is_nan()));
}

#[test]
fn covariance_errors_are_the_batch_errors_of_every_entry() {
    use rand::Rng;
    let mut rng = crate::seed::stream(4, 0, crate::seed::Component::Other(0));
    let mut st = CovarianceStats::new(3, 50);
    for _ in 0..1000 {
        let a: f64 = rng.random();
        st.push(&[a, a + rng.random::<f64>(), rng.random()]);
    }
    let e = st.covariance_errors();
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(e[i * 3 + j], st.batch_error(|b| b.cov(i, j)), "({i}, {j})");
        }
    }
    assert!(e.iter().all(|x| x.is_finite() && *x > 0.0));
}

#[test]
fn batch_error_of_iid_mean_is_about_sd_over_sqrt_n() {
    use rand::Rng;
    let mut rng = crate::seed::stream(3, 0, crate::seed::Component::Other(0));
    let n = 100_000u64;
    let mut s = CovarianceStats::new(1, n / 50);
    for _ in 0..n {
        let x: f64 = rng.random::<f64>() - 0.5; // variance 1/12
        s.push(&[x]);
    }
    s.finish();
    let e = s.mean(0).err;
    let expect = (1.0f64 / 12.0 / n as f64).sqrt();
    // With 50 batches the error estimate itself has a relative spread of 1/sqrt(98) ~ 10%.
    assert!((e / expect - 1.0).abs() < 0.5, "{e} vs {expect}");
}

/// Every entry of the upper triangle is the fused multiply-add chain over the rows in row
/// order, bit for bit, with and without the column panels of `syrk_upper` (1024 columns
/// beyond `d = 2048`: one panel, two and a ragged end) and with Chan's fold.
#[test]
fn panels_give_every_entry_its_chain() {
    use super::kernel::{syrk_upper, Fold};
    use rand::Rng;
    let mut rng = crate::seed::stream(8, 0, crate::seed::Component::Other(0));
    for d in [300usize, 2048, 2051] {
        for rows in [64usize, 5] {
            let x: Vec<f64> = (0..rows * d).map(|_| rng.random::<f64>() - 0.5).collect();
            let delta: Vec<f64> = (0..d).map(|_| rng.random::<f64>()).collect();
            let start: Vec<f64> = (0..d * d).map(|_| rng.random::<f64>()).collect();
            for first in [true, false] {
                let fold = Fold {
                    w: 0.3,
                    delta: &delta,
                    first,
                };
                let mut c = start.clone();
                syrk_upper(&x, rows, d, &mut c, &fold);
                for i in 0..d {
                    for j in i..d {
                        let mut acc = 0.0f64;
                        for r in 0..rows {
                            acc = x[r * d + i].mul_add(x[r * d + j], acc);
                        }
                        let want = if first {
                            acc
                        } else {
                            start[i * d + j] + (acc + 0.3 * delta[i] * delta[j])
                        };
                        assert_eq!(
                            c[i * d + j].to_bits(),
                            want.to_bits(),
                            "d {d} rows {rows} first {first} ({i}, {j})"
                        );
                    }
                }
            }
        }
    }
}
