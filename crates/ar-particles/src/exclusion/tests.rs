use super::*;
use ar_core::seed::{stream, Component};
use ar_core::{Crossings, ParticleMethod, Side};
use proptest::prelude::*;
use rand::RngCore;

/// Net counts into the block through the left and right faces.
fn net(c: &Crossings<u64>) -> (i64, i64) {
    (
        c.left_in as i64 - c.left_out as i64,
        c.right_in as i64 - c.right_out as i64,
    )
}

fn params(cells: usize, s: usize, p: f64, q: f64, boundary: ExclusionBoundary) -> ExclusionParams {
    ExclusionParams {
        cells,
        sites_per_cell: s,
        right_rate: p,
        left_rate: q,
        dt: 0.5,
        boundary,
    }
}

fn open(left: SiteEnd, right: SiteEnd) -> ExclusionBoundary {
    ExclusionBoundary::Open { left, right }
}

#[test]
fn rejects_bad_parameters() {
    let good = ExclusionParams::default();
    assert!(good.validate().is_ok());
    let key = |p: ExclusionParams| match p.validate() {
        Err(ParticleError::OutOfRange { key, .. }) => key,
        other => panic!("expected an error, got {other:?}"),
    };
    assert_eq!(key(ExclusionParams { cells: 0, ..good }), "cells");
    assert_eq!(
        key(ExclusionParams {
            sites_per_cell: 0,
            ..good
        }),
        "sites_per_cell"
    );
    assert_eq!(
        key(ExclusionParams {
            right_rate: -1.0,
            ..good
        }),
        "right_rate"
    );
    assert_eq!(
        key(ExclusionParams {
            left_rate: f64::NAN,
            ..good
        }),
        "left_rate"
    );
    assert_eq!(
        key(ExclusionParams {
            right_rate: 0.0,
            ..good
        }),
        "right_rate"
    );
    assert_eq!(key(ExclusionParams { dt: 0.0, ..good }), "dt");
    assert_eq!(key(ExclusionParams { dt: 1e300, ..good }), "dt");
    let mut rng = stream(1, 0, Component::Other(0));
    let err = Exclusion::new(good, &[1.5; 64], &mut rng).unwrap_err();
    assert_eq!(
        err.to_string(),
        "initial occupation of cell 0 = 1.5 must lie in [0, 1]"
    );
}

#[test]
fn geometry_and_initial_fill() {
    let p = params(3, 4, 1.0, 0.0, open(SiteEnd::Ghost, SiteEnd::Reservoir));
    assert_eq!(p.choosable_sites(), 12 + 2 + 4);
    let mut rng = stream(2, 0, Component::Other(0));
    let e = Exclusion::new(p, &[0.0, 1.0, 0.0], &mut rng).unwrap();
    assert_eq!(e.counts(), &[0, 4, 0]);
    assert_eq!(e.sites(), &[0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0]);
    assert_eq!(e.dx(), 4.0);
    assert_eq!(e.occupation(1), 1.0);
    assert_eq!(e.occupations().collect::<Vec<_>>(), vec![0.0, 1.0, 0.0]);
    assert_eq!(e.face_hops(3), FaceHops::default());
}

#[test]
fn full_block_behind_an_empty_reservoir_empties_through_the_right() {
    // TASEP, block full, left reservoir empty, right reservoir empty: particles leave only
    // to the right; after a long time the block is empty and every particle was counted.
    let p = params(2, 3, 1.0, 0.0, ExclusionBoundary::default());
    let mut e = Exclusion::from_sites(p, &[true; 6]).unwrap();
    let mut rng = stream(3, 0, Component::Other(0));
    let mut out = 0;
    for _ in 0..400 {
        let c = e.step_counts(0.0, 0.0, &mut rng);
        assert_eq!((c.left_in, c.left_out, c.right_in), (0, 0, 0));
        out += c.right_out;
    }
    assert_eq!(out, 6);
    assert_eq!(e.total(), 0);
    assert_eq!(e.face_hops(2).right, 6);
    // Every bond of the block was crossed by the particles to its left.
    assert_eq!(e.net_hops(), (1..=6).sum::<i64>());
}

#[test]
fn one_site_between_reservoirs_has_the_exact_occupation() {
    // A single site: filled at rate p r_L + q r_R, emptied at q (1 - r_L) + p (1 - r_R).
    // The time average of its occupation, sampled every step, against the exact stationary
    // value; steps are 0.5 time units, the relaxation time 1 / (in + out) < 1, so samples
    // are nearly independent (batch means of 100 samples make sure).
    let (pr, qr, rl, rr) = (1.0, 0.4, 0.7, 0.2);
    let rate_in = pr * rl + qr * rr;
    let rate_out = qr * (1.0 - rl) + pr * (1.0 - rr);
    let exact = rate_in / (rate_in + rate_out);
    let current = pr * rl * (1.0 - exact) - qr * (1.0 - rl) * exact;
    let mut e = Exclusion::from_sites(params(1, 1, pr, qr, ExclusionBoundary::default()), &[false])
        .unwrap();
    let mut rng = stream(4, 0, Component::Other(0));
    let (batches, len) = (200, 1000);
    let mut means = Vec::new();
    let mut net_in = 0i64;
    for _ in 0..batches {
        let mut s = 0.0;
        for _ in 0..len {
            let c = e.step_counts(rl, rr, &mut rng);
            net_in += net(&c).0;
            s += e.total() as f64;
        }
        means.push(s / len as f64);
    }
    let m = means.iter().sum::<f64>() / batches as f64;
    let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (batches - 1) as f64;
    let err = (var / batches as f64).sqrt();
    assert!((m - exact).abs() < 5.0 * err, "{m} +- {err} vs {exact}");
    // The current into the site through its left face: Poisson-like count, sd ~ sqrt(rate T).
    let t = (batches * len) as f64 * 0.5;
    let j = net_in as f64 / t;
    let sd = ((rate_in + rate_out) * 0.5 * t).sqrt() / t;
    assert!((j - current).abs() < 5.0 * sd, "{j} vs {current}");
}

#[test]
fn fair_attempts_pick_directions_evenly() {
    // SSEP on a ring of 2 sites with one particle: every attempt on the occupied site
    // moves it (both neighbours are the empty site), so hops = attempts on that site, half
    // of them through each bond direction.
    let p = params(1, 2, 0.7, 0.7, ExclusionBoundary::Periodic);
    let mut e = Exclusion::from_sites(p, &[true, false]).unwrap();
    let mut rng = stream(5, 0, Component::Other(0));
    for _ in 0..20_000 {
        e.step_counts(0.0, 0.0, &mut rng);
    }
    let (r, l) = (e.hops[1] + e.hops[3], e.hops[0] + e.hops[2]);
    let n = (r + l) as f64;
    assert!(
        ((r as f64) - n / 2.0).abs() < 5.0 * (n / 4.0).sqrt(),
        "{r} {l}"
    );
    // The expected number of hops: rate (p + q) for the one particle over 10^4 time units.
    let mean = 1.4 * 20_000.0 * 0.5;
    assert!((n - mean).abs() < 5.0 * mean.sqrt(), "{n} vs {mean}");
}

#[test]
fn biased_attempts_split_in_the_rate_ratio() {
    let p = params(1, 2, 1.0, 0.25, ExclusionBoundary::Periodic);
    let mut e = Exclusion::from_sites(p, &[true, false]).unwrap();
    let mut rng = stream(6, 0, Component::Other(0));
    for _ in 0..20_000 {
        e.step_counts(0.0, 0.0, &mut rng);
    }
    let (r, l) = (e.hops[1] + e.hops[3], e.hops[0] + e.hops[2]);
    let n = (r + l) as f64;
    let f = 0.8;
    assert!(
        ((r as f64) - f * n).abs() < 5.0 * (n * f * (1.0 - f)).sqrt(),
        "{r} {l}"
    );
}

#[test]
fn restores_bit_exactly() {
    for boundary in [
        open(SiteEnd::Ghost, SiteEnd::Reservoir),
        ExclusionBoundary::Periodic,
    ] {
        let p = params(4, 5, 1.0, 0.3, boundary);
        let mut rng = stream(7, 0, Component::Other(0));
        let mut a = Exclusion::new(p, &[0.2, 0.5, 0.9, 0.4], &mut rng).unwrap();
        for _ in 0..50 {
            a.step_counts(0.3, 0.6, &mut rng);
        }
        let json = serde_json::to_string(&a).unwrap();
        let mut b: Exclusion = serde_json::from_str(&json).unwrap();
        let mut rng_b = rng.clone();
        for _ in 0..50 {
            let ca = a.step_counts(0.3, 0.6, &mut rng);
            let cb = b.step_counts(0.3, 0.6, &mut rng_b);
            assert_eq!(ca, cb);
        }
        assert_eq!(a.occ, b.occ);
        assert_eq!(a.hops, b.hops);
        assert_eq!(a.attempts(), b.attempts());
        assert_eq!(rng.next_u64(), rng_b.next_u64());
        // A damaged checkpoint is refused.
        let bad = json.replacen("\"occ\":[1,", "\"occ\":[2,", 1);
        assert!(serde_json::from_str::<Exclusion>(&bad).is_err());
    }
}

#[test]
fn the_particle_method_reports_mass() {
    let p = params(2, 4, 1.0, 0.5, open(SiteEnd::Reservoir, SiteEnd::Ghost));
    let mut e =
        Exclusion::from_sites(p, &[true, true, false, true, false, false, true, false]).unwrap();
    assert_eq!(ParticleMethod::content(&e), 4.0);
    assert_eq!(e.end_state(Side::Left), 0.75);
    assert_eq!(e.end_state(Side::Right), 0.25);
    let mut out = [0.0; 2];
    assert!(e.observe(&mut out, 2));
    assert_eq!(out, [0.75, 0.25]);
    let mut a = e.clone();
    let mut r1 = stream(9, 0, Component::Other(0));
    let mut r2 = r1.clone();
    let c = ParticleMethod::step(&mut e, 0.4, 0.6, &mut r1);
    assert_eq!(c, a.step_counts(0.4, 0.6, &mut r2).as_f64());
    assert_eq!(ParticleMethod::dt(&e), 0.5);
}

#[test]
fn value_stability() {
    // Pinned outputs: part of the reproducibility contract (change only with the draw order).
    let p = params(4, 8, 1.0, 0.25, open(SiteEnd::Reservoir, SiteEnd::Ghost));
    let mut rng = stream(11, 0, Component::Particles);
    let mut e = Exclusion::new(p, &[0.5; 4], &mut rng).unwrap();
    let mut c = Crossings::<u64>::default();
    for _ in 0..10 {
        c.add(&e.step_counts(0.6, 0.3, &mut rng));
    }
    assert_eq!(e.counts(), PINNED_COUNTS);
    assert_eq!(
        [c.left_in, c.left_out, c.right_in, c.right_out],
        PINNED_CROSSINGS
    );
    assert_eq!(e.attempts(), PINNED_ATTEMPTS);
}
const PINNED_COUNTS: &[u64] = &[6, 4, 6, 3];
const PINNED_CROSSINGS: [u64; 4] = [2, 0, 0, 2];
const PINNED_ATTEMPTS: u64 = 279;

proptest! {
    #[test]
    fn particles_are_conserved_and_counted(
        cells in 1usize..5, s in 1usize..6, q in 0.0f64..1.5, seed in 0u64..1000,
        ends in 0usize..5, rl in 0.0f64..1.0, rr in 0.0f64..1.0,
    ) {
        let boundary = match ends {
            0 => open(SiteEnd::Reservoir, SiteEnd::Reservoir),
            1 => open(SiteEnd::Ghost, SiteEnd::Reservoir),
            2 => open(SiteEnd::Reservoir, SiteEnd::Ghost),
            3 => open(SiteEnd::Ghost, SiteEnd::Ghost),
            _ => ExclusionBoundary::Periodic,
        };
        let p = params(cells, s, 1.0, q, boundary);
        let mut rng = stream(seed, 0, Component::Other(1));
        let mut e = Exclusion::new(p, &vec![0.5; cells], &mut rng).unwrap();
        let mut total = e.total() as i64;
        let mut faces: Vec<i64> = (0..=cells).map(|f| e.face_hops(f).net()).collect();
        for _ in 0..20 {
            let c = e.step_counts(rl, rr, &mut rng);
            let (l, r) = net(&c);
            total += l + r;
            prop_assert_eq!(e.total() as i64, total);
            // Counts are the sites' sum; each cell changed by what crossed its faces.
            let sum: u64 = e.sites().iter().map(|&x| u64::from(x)).sum();
            prop_assert_eq!(sum, e.total());
            let now: Vec<i64> = (0..=cells).map(|f| e.face_hops(f).net()).collect();
            prop_assert_eq!(l, now[0] - faces[0]);
            prop_assert_eq!(r, -(now[cells] - faces[cells]));
            faces = now;
            if ends == 4 {
                prop_assert_eq!(c.left_in, c.right_out);
                prop_assert_eq!(c.left_out, c.right_in);
            }
        }
    }
}
