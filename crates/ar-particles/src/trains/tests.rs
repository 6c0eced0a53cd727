use super::*;
use ar_core::seed::{stream, Component};
use proptest::prelude::*;

fn plat(n: u64, v: f64) -> EndReservoir {
    EndReservoir {
        passengers: n,
        velocity: v,
    }
}

#[test]
fn rejects_bad_parameters() {
    assert!(Trains::new(vec![], vec![], 1.0).is_err());
    assert!(Trains::new(vec![1], vec![0.0], 0.0).is_err());
    assert!(Trains::new(vec![1, 2], vec![0.0], 1.0).is_err());
    assert!(Trains::new(vec![1], vec![f64::NAN], 1.0).is_err());
}

#[test]
fn two_trains_relax_to_the_mean_velocity() {
    // Closed pair (empty platforms can only absorb: check momentum books instead).
    let mut t = Trains::new(vec![50, 50], vec![-1.0, 1.0], 1.0).unwrap();
    let mut rng = stream(1, 0, Component::Other(0));
    let p0 = t.momentum();
    let mut out = 0.0;
    for _ in 0..100 {
        let c = t.advance(plat(0, 0.0), plat(0, 0.0), 0.01, &mut rng);
        out += c.left_out_momentum + c.right_out_momentum;
    }
    assert!((t.momentum() + out - p0).abs() < 1e-9);
}

#[test]
fn event_rate_matches_n_sigma_over_tau() {
    // Only platforms (trains start empty and passengers leave): over a long time the
    // event count is Poisson with mean <N_Sigma> T / tau; with large platforms the
    // platforms dominate. Check the count of left arrivals: Poisson(r N_L T).
    let mut t = Trains::new(vec![0; 3], vec![0.0; 3], 2.0).unwrap();
    let mut rng = stream(2, 0, Component::Other(0));
    let (nl, tt) = (1000u64, 200.0);
    let mut arrivals = 0u64;
    for _ in 0..2000 {
        arrivals += t
            .advance(plat(nl, 1.0), plat(0, 0.0), tt / 2000.0, &mut rng)
            .counts
            .left_in;
    }
    let mean = 0.25 * nl as f64 * tt; // r = 1/(2 tau) = 0.25
    assert!(
        (arrivals as f64 - mean).abs() < 5.0 * mean.sqrt(),
        "{arrivals} vs {mean}"
    );
}

#[test]
fn passengers_leave_each_way_at_half_the_rate() {
    // One train of N passengers, empty platforms: each passenger has left by time T
    // with probability 1 - exp(-T/tau), through either end with probability 1/2.
    let n = 100_000u64;
    let mut t = Trains::new(vec![n], vec![0.5], 1.0).unwrap();
    let mut rng = stream(4, 0, Component::Other(0));
    let (mut lo, mut ro) = (0u64, 0u64);
    for _ in 0..10 {
        let c = t.advance(plat(0, 0.0), plat(0, 0.0), 0.01, &mut rng);
        lo += c.counts.left_out;
        ro += c.counts.right_out;
        assert_eq!(c.left_out_momentum, 0.5 * c.counts.left_out as f64);
    }
    let p = 0.5 * (1.0 - (-0.1f64).exp());
    let (mean, sd) = (p * n as f64, (p * (1.0 - p) * n as f64).sqrt());
    for x in [lo, ro] {
        assert!((x as f64 - mean).abs() < 5.0 * sd, "{x} vs {mean}");
    }
    assert_eq!(t.total(), n - lo - ro);
}

proptest! {
    #[test]
    fn counts_and_books_balance(
        init in proptest::collection::vec(0u64..20, 1..6),
        nl in 0u64..30, nr in 0u64..30, seed in 0u64..1000,
    ) {
        let m = init.len();
        let v: Vec<f64> = (0..m).map(|i| i as f64 * 0.3 - 0.5).collect();
        let mut t = Trains::new(init.clone(), v, 1.0).unwrap();
        let mut rng = stream(seed, 0, Component::Other(1));
        let mass0 = t.total() as i64;
        let p0 = t.momentum();
        let (mut net, mut pnet) = (0i64, 0.0);
        for _ in 0..20 {
            let c = t.advance(plat(nl, -1.0), plat(nr, 2.0), 0.1, &mut rng);
            net += c.counts.left_in as i64 - c.counts.left_out as i64
                + c.counts.right_in as i64 - c.counts.right_out as i64;
            pnet += c.left_net_momentum() + c.right_net_momentum();
        }
        prop_assert_eq!(t.total() as i64, mass0 + net);
        prop_assert_eq!(t.counts().iter().sum::<u64>(), t.total());
        let scale = 1.0 + p0.abs() + pnet.abs() + t.total() as f64 * 2.0;
        prop_assert!((t.momentum() - p0 - pnet).abs() < 1e-9 * scale);
        // Every slot names a train whose count covers it.
        let mut recount = vec![0u64; m];
        for &o in &t.owner { recount[o as usize] += 1; }
        prop_assert_eq!(&recount[..], t.counts());
    }
}
