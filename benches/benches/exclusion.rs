//! The exclusion process: the attempt loop of the particle block, per attempted hop
//! (criterion's throughput is the expected attempts per step, `(p + q) n dt`), against the
//! cost of the random numbers the loop draws (the same words, summed instead of used); the
//! same TASEP per *accepted* hop, against a rejection-free event loop written here only for
//! the comparison; and one step of the fluctuating exclusion PDE per cell.

use ar_core::exp::standard_exponential;
use ar_core::seed;
use ar_core::Edge;
use ar_particles::exclusion::{Exclusion, ExclusionBoundary, ExclusionParams};
use ar_spde::exclusion::{ExclusionPde, ExclusionPdeParams};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::RngCore;
use std::hint::black_box;

/// 64 cells of 32 sites, `dt = 10`: about 4e4 attempts per step for TASEP.
fn params(p: f64, q: f64) -> ExclusionParams {
    ExclusionParams {
        cells: 64,
        sites_per_cell: 32,
        right_rate: p,
        left_rate: q,
        dt: 10.0,
        boundary: ExclusionBoundary::default(),
    }
}

/// `(name, p, q, r_L, r_R)`: TASEP in the maximal-current phase, SSEP in a gradient, the
/// shock ASEP of the validation.
const CASES: [(&str, f64, f64, f64, f64); 3] = [
    ("tasep", 1.0, 0.0, 0.75, 0.25),
    ("ssep", 1.0, 1.0, 0.9, 0.1),
    ("asep", 1.0, 1.0 / 16.0, 0.2, 0.8),
];

fn attempts(c: &mut Criterion) {
    let mut group = c.benchmark_group("exclusion_attempts");
    for (name, p, q, rl, rr) in CASES {
        let par = params(p, q);
        let mut rng = seed::stream(1, 0, seed::Component::Particles);
        let mut e = Exclusion::new(par, &[0.5; 64], &mut rng).unwrap();
        for _ in 0..2000 {
            e.step_counts(rl, rr, &mut rng);
        }
        let per_step = (p + q) * par.choosable_sites() as f64 * par.dt;
        group.throughput(Throughput::Elements(per_step as u64));
        group.bench_function(BenchmarkId::new("step", name), |b| {
            b.iter(|| black_box(e.step_counts(rl, rr, &mut rng)))
        });
    }
    group.finish();
}

/// The words an attempt draws: one Lemire unit over the sites (over `2 n` units for
/// `p = q`), and for `p != q` with both positive a second word for the direction.
fn random_numbers(c: &mut Criterion) {
    let mut group = c.benchmark_group("exclusion_random_numbers");
    for (name, p, q, _, _) in CASES {
        let par = params(p, q);
        let n = par.choosable_sites() as u64;
        let units = if p == q { 2 * n } else { n };
        let two = p != q && q > 0.0;
        let per_step = ((p + q) * n as f64 * par.dt) as u64;
        let mut rng = seed::stream(2, 0, seed::Component::Particles);
        group.throughput(Throughput::Elements(per_step));
        group.bench_function(BenchmarkId::new("words", name), |b| {
            b.iter(|| {
                let mut acc = 0u64;
                for _ in 0..per_step {
                    let m = (rng.next_u64() as u128) * (units as u128);
                    acc = acc.wrapping_add((m >> 64) as u64);
                    if two {
                        acc ^= rng.next_u64() >> 11;
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

/// A rejection-free open TASEP (injection `alpha`, extraction `beta`, hop rate 1), for the
/// comparison only: the bonds that can move (`10` pairs) in a sparse set, one exponential
/// and one uniform per event, up to three set updates per hop.
struct RejectionFree {
    occ: Vec<u8>,
    active: Vec<u32>,
    /// Position of bond `b` in `active`, `u32::MAX` if absent.
    pos: Vec<u32>,
    alpha: f64,
    beta: f64,
    pending: f64,
    hops: u64,
}

impl RejectionFree {
    fn new(sites: &[u8], alpha: f64, beta: f64) -> Self {
        let l = sites.len();
        let mut r = Self {
            occ: sites.to_vec(),
            active: Vec::with_capacity(l),
            pos: vec![u32::MAX; l],
            alpha,
            beta,
            pending: 1.0,
            hops: 0,
        };
        for b in 0..l - 1 {
            r.refresh(b);
        }
        r
    }

    /// Put bond `b` (sites `b`, `b + 1`) in the set iff it can move.
    #[inline(always)]
    fn refresh(&mut self, b: usize) {
        let can = self.occ[b] == 1 && self.occ[b + 1] == 0;
        let at = self.pos[b];
        if can && at == u32::MAX {
            self.pos[b] = self.active.len() as u32;
            self.active.push(b as u32);
        } else if !can && at != u32::MAX {
            let last = self.active.pop().unwrap();
            if last as usize != b {
                self.active[at as usize] = last;
                self.pos[last as usize] = at;
            }
            self.pos[b] = u32::MAX;
        }
    }

    fn step<R: RngCore>(&mut self, dt: f64, rng: &mut R) {
        let l = self.occ.len();
        let mut left = dt;
        loop {
            let inj = if self.occ[0] == 0 { self.alpha } else { 0.0 };
            let ext = if self.occ[l - 1] == 1 { self.beta } else { 0.0 };
            let rate = self.active.len() as f64 + inj + ext;
            let wait = self.pending / rate;
            if wait > left {
                self.pending -= left * rate;
                return;
            }
            left -= wait;
            self.pending = standard_exponential(rng);
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64) * rate;
            let n = self.active.len() as f64;
            if u < n {
                let b = self.active[u as usize] as usize;
                self.occ[b] = 0;
                self.occ[b + 1] = 1;
                self.hops += 1;
                self.refresh(b);
                if b > 0 {
                    self.refresh(b - 1);
                }
                if b + 2 < l {
                    self.refresh(b + 1);
                }
            } else if u < n + inj {
                self.occ[0] = 1;
                self.hops += 1;
                self.refresh(0);
            } else {
                self.occ[l - 1] = 0;
                self.hops += 1;
                self.refresh(l - 2);
            }
        }
    }
}

/// TASEP in the maximal-current phase, per accepted hop: the attempt loop (whose
/// acceptance there is about 1/4) against the rejection-free loop.
fn accepted(c: &mut Criterion) {
    let mut group = c.benchmark_group("exclusion_accepted_hops");
    let (alpha, beta) = (0.75, 0.75);
    let par = params(1.0, 0.0);
    let mut rng = seed::stream(3, 0, seed::Component::Particles);
    let mut e = Exclusion::new(par, &[0.5; 64], &mut rng).unwrap();
    for _ in 0..2000 {
        e.step_counts(alpha, 1.0 - beta, &mut rng);
    }
    // Accepted hops per step: the stationary J (sites + 1) dt, measured.
    let (h0, a0) = (e.net_hops(), e.attempts());
    for _ in 0..500 {
        e.step_counts(alpha, 1.0 - beta, &mut rng);
    }
    let per_step = (e.net_hops() - h0) as f64 / 500.0;
    let acceptance = (e.net_hops() - h0) as f64 / (e.attempts() - a0) as f64;
    eprintln!(
        "TASEP maximal current: {per_step:.0} accepted hops per step, acceptance {acceptance:.3}"
    );
    group.throughput(Throughput::Elements(per_step as u64));
    group.bench_function("attempt_loop", |b| {
        b.iter(|| black_box(e.step_counts(alpha, 1.0 - beta, &mut rng)))
    });
    let mut r = RejectionFree::new(e.sites(), alpha, beta);
    for _ in 0..2000 {
        r.step(par.dt, &mut rng);
    }
    let h = r.hops;
    for _ in 0..500 {
        r.step(par.dt, &mut rng);
    }
    let per_step_rf = (r.hops - h) as f64 / 500.0;
    group.throughput(Throughput::Elements(per_step_rf as u64));
    group.bench_function("rejection_free", |b| {
        b.iter(|| r.step(black_box(par.dt), &mut rng))
    });
    group.finish();
}

/// One step of the stochastic exclusion PDE, per cell (central drift, `p = 1`,
/// `q = 1/16`, `S = 32`, `dt = 0.5`).
fn pde(c: &mut Criterion) {
    let mut group = c.benchmark_group("exclusion_pde_step");
    for cells in [64usize, 1024] {
        let par = ExclusionPdeParams::stochastic(cells, 32, 1.0, 1.0 / 16.0, 0.5);
        let mut b = ExclusionPde::new(par, &vec![0.5; cells]).unwrap();
        let mut rng = seed::stream(4, 0, seed::Component::Continuum);
        group.throughput(Throughput::Elements(cells as u64));
        group.bench_function(BenchmarkId::new("stochastic", cells), |bch| {
            bch.iter(|| black_box(b.step(Edge::Density(0.2), Edge::Density(0.8), &mut rng)))
        });
    }
    group.finish();
}

criterion_group!(benches, attempts, random_numbers, accepted, pde);
criterion_main!(benches);
