//! The chi-square test shared by the samplers' distribution tests.

/// Chi-square goodness of fit of `observed` against `expected` (same order), adjacent
/// entries pooled until each expected count reaches 20 (the leftover joins the last).
/// Threshold: the Wilson–Hilferty upper quantile at a false-positive rate of 1e-6 (z = 4.75).
pub(crate) fn assert_fits(observed: &[f64], expected: &[f64], what: &str) {
    let mut bins: Vec<(f64, f64)> = Vec::new();
    let (mut o, mut e) = (0.0, 0.0);
    for (&oi, &ei) in observed.iter().zip(expected) {
        (o, e) = (o + oi, e + ei);
        if e >= 20.0 {
            bins.push((o, e));
            (o, e) = (0.0, 0.0);
        }
    }
    let last = bins.last_mut().unwrap();
    (last.0, last.1) = (last.0 + o, last.1 + e);
    let chi2: f64 = bins.iter().map(|(o, e)| (o - e) * (o - e) / e).sum();
    let df = (bins.len() - 1) as f64;
    let t = 2.0 / (9.0 * df);
    let limit = df * (1.0 - t + 4.75 * t.sqrt()).powi(3);
    assert!(
        chi2 < limit,
        "{what}: chi2 = {chi2} over {df} dof, limit {limit}"
    );
}
