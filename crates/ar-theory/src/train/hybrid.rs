//! (c) Discrete-time linear-noise theory of every train layout, built step for step from what
//! the driver `ar_coupling::train::TrainRun` does (the hybrid's own step, not the particle
//! system it approximates).
//!
//! State `X = (n_0..n_{M-1}, p_0..p_{M-1})` of all trains (particle trains: `N_i`, `N_i v_i`),
//! sampled at the ends of continuum steps. One continuum step is recorded with
//! [`StepBuilder`] on `X` plus 8 auxiliary slots per interface side `s` (left, right):
//! handshake count `H_s`, handshake momentum `Q_s = H_s v_c`, the particles' net mass and
//! momentum into the continuum block `P^m_s`, `P^p_s` (the measured crossings), and for
//! `reflux` the continuum train's start-of-step `(n, p)` and the continuum's own interface
//! transfer `T^m_s`, `T^p_s` (the flux register).
//!
//! **Handshake fill** (before each particle step, from the continuum train's `(n_c, p_c)`, or
//! for reflux substep `j` from `(1 - j/K) (n, p)_old + (j/K) (n, p)_prov`):
//!
//! ```text
//! H = n_c + eps,   Q = H v_c ~ p_c + vbar_c eps,   E[eps | X] = 0,
//! Var eps = nbar_c (poisson),   E[f (1 - f)] (rounded, see HybridOptions).
//! ```
//!
//! `E[Q] = E[p_c]` and every covariance of `Q` with `X` and `H` are exact; only
//! `Var(Q) ~ nbar_c vbar_c^2 + Var(p_c)` linearises `E[p_c^2 / n_c]` (the linear-noise
//! approximation of the momentum noise).
//!
//! **Particle step** (length `dt`, `H`, `Q` fixed): the block `(n, p)` and the counters `P`
//! form a linear jump process, `dY = (A Y + b) dt + dM`:
//!
//! ```text
//! dn_i/dt = r (n_{i-1} + n_{i+1} - 2 n_i),   dp_i/dt = r (p_{i-1} + p_{i+1} - 2 p_i),
//! ```
//!
//! with `(n, p)` beyond a block end the platform's `(N, N v)` (constants in `b`) or the
//! handshake's `(H, Q)`, and `dP^m/dt = r n_edge - r H`, `dP^p/dt = r p_edge - r Q`. The
//! martingale `M` has intensity `B = sum_channels rate e e^T` over every face and direction
//! (train `a` -> `b`: rate `r nbar_a`, `e = (dn_a, dp_a, dn_b, dp_b) = (-1, -vbar_a, 1,
//! vbar_a)`; a train leaving into a continuum block adds `(dP^m, dP^p) = (1, vbar_a)`; a
//! handshake passenger: rate `r Hbar`, `e = (dn, dp, dP^m, dP^p) = (1, v_c, -1, -v_c)`;
//! a platform passenger: rate `r N`, `e = (1, v)`), all at the mean. Then
//!
//! ```text
//! Y(dt) = e^{A dt} Y(0) + int_0^dt e^{A s} b ds + w,   Cov w = int_0^dt e^{A s} B e^{A^T s} ds,
//! ```
//!
//! by [`expm`](super::expm()) of the augmented generator `[[A, b], [0, 0]]` and
//! [`van_loan`](super::van_loan). `B` is constant over the step because the stationary means
//! (the straight lines) make the block's drift vanish.
//!
//! **Continuum step** (`dt_c = K dt`, `rdt = r dt_c`), exactly the article's eq. (2) as
//! `ar_spde::train::TrainContinuum::step` does it, from the old state: across face `f` with
//! sources `a` (left) and `b` (right),
//!
//! ```text
//! F_f = rdt n_a - rdt n_b + xi_a - xi_b,   G_f = rdt p_a - rdt p_b + vbar_a xi_a - vbar_b xi_b,
//! Var xi_a = rdt max(nbar_a, 0) on noisy faces (else 0),   n_i += F_i - F_{i+1},  p_i += G_i - G_{i+1},
//! ```
//!
//! a `Transfer` end face carrying the particles' `(P^m, P^p)` (no noise), a platform end the
//! constants `(N, N v)`, a reflux ghost end the particle train's `(N, p)`.
//!
//! **Order** (`particles-first`): fill `H, Q` from the continuum at the step start; one
//! particle step; the continuum blocks step with the transfers `P`. (`reflux`): store the
//! continuum's interface trains; provisional continuum step with the particle trains next to
//! the interfaces as ghost platforms, the interface transfer into `T`; `K` particle substeps,
//! each with a fresh fill from the interpolated interface train, the counters `P` summed;
//! reflux `(n, p)_c += P - T`. (`implicit-reflux`): store the continuum's interface
//! trains; the continuum step with the interfaces closed (a `Transfer` of nothing); `K`
//! particle substeps, the fill of substep `j` from `(1 - j/K) (n, p)_old + (j/K) (n, p)_new
//! + (P^m, P^p)` so far (the explicit continuum's response to its interface transfer is the
//! end train alone); then `(n, p)_c += P`.
//!
//! The composed map `X' = A X + b + eta` gives the mean `(I - A) Xbar = b` and
//! `C = A C A^T + Sigma(Xbar)` ([`crate::lyapunov::discrete`]). Exact for the passenger
//! numbers (Poisson handshake, away from the `max(n, 0)` clamps); the momentum noise and the
//! velocity `v = p/n` are linearised at the mean, `O(1/nbar)`, as in (a).

use super::{moments, TrainMoments, TrainTheoryKind};
use crate::affine::{Lin, LinearStep, StepBuilder};
use crate::diffusion::RoundedHandshake;
use crate::TheoryError;
use ar_core::system::{ContinuumKind, Coupling, ParticleKind, TrainSystem};
use ar_core::Fill;
use faer::Mat;
use std::ops::Range;

/// Choices of the discrete-time train theory where the model is not exactly linear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HybridOptions {
    /// `Var eps = E[f (1 - f)]`, `f = frac(n_c)`, of a `rounded` handshake fill. The default
    /// [`RoundedHandshake::Uniform`] takes `f` uniform: `1/6`. For a Gaussian `n_c` of
    /// standard deviation `sigma` the exact value is
    /// `1/6 - sum_k cos(2 pi k nbar_c) e^{-2 pi^2 k^2 sigma^2} / (pi^2 k^2)`, within
    /// `0.11 e^{-19.7 sigma^2}` of `1/6` (below `3e-10` for `sigma >= 1`).
    pub rounded_handshake: RoundedHandshake,
}

/// Auxiliary slots per interface side.
const AUX: usize = 8;
/// Handshake count `H`.
const H: usize = 0;
/// Handshake momentum `Q = H v_c`.
const Q: usize = 1;
/// Particles' net mass into the continuum block.
const PM: usize = 2;
/// Particles' net momentum into the continuum block.
const PP: usize = 3;
/// Continuum train's start-of-step `n` (reflux).
const OLD_N: usize = 4;
/// Continuum train's start-of-step `p` (reflux).
const OLD_P: usize = 5;
/// Continuum's own interface mass transfer (reflux register).
const TC_M: usize = 6;
/// Continuum's own interface momentum transfer (reflux register).
const TC_P: usize = 7;

/// Slot numbering: `n_i = i`, `p_i = M + i`, side `s` auxiliary `k` at `2M + 8 s + k`.
#[derive(Debug, Clone, Copy)]
struct Slots {
    m: usize,
}

impl Slots {
    fn n(self, i: usize) -> usize {
        i
    }
    fn p(self, i: usize) -> usize {
        self.m + i
    }
    fn aux(self, side: usize, k: usize) -> usize {
        2 * self.m + AUX * side + k
    }
}

/// What lies beyond one end of a continuum block during its step.
#[derive(Debug, Clone, Copy)]
enum CEdge {
    /// Outer platform: constants.
    Platform { n: f64, v: f64 },
    /// Reflux ghost platform: the particle train in slots `(n, p)`.
    Ghost { n: usize, p: usize },
    /// Particles-first: the net `(mass, momentum)` into the block in slots `(m, p)`.
    Transfer { m: usize, p: usize },
}

/// One end of the particle block during a particle step.
#[derive(Debug, Clone, Copy)]
enum PEdge {
    /// Outer platform `(N, v)`.
    Platform { n: f64, v: f64 },
    /// Handshake of side `s` (slots `H`, `Q`, `PM`, `PP`).
    Handshake(usize),
}

fn vel(n: f64, p: f64) -> f64 {
    if n > 0.0 {
        p / n
    } else {
        0.0
    }
}

/// Fill the handshake of `side` from `(n_src, p_src)` (module page).
fn fill(
    b: &mut StepBuilder,
    s: Slots,
    side: usize,
    n_src: Lin,
    p_src: Lin,
    rule: Fill,
    opts: &HybridOptions,
) {
    let (nm, pm) = (b.mean_of(&n_src), b.mean_of(&p_src));
    let v = vel(nm, pm);
    let var = match rule {
        Fill::Poisson => nm.max(0.0),
        Fill::Rounded => match opts.rounded_handshake {
            RoundedHandshake::Uniform if nm > 0.0 => 1.0 / 6.0,
            RoundedHandshake::Uniform => 0.0,
            RoundedHandshake::AtMean => Fill::Rounded.variance(nm),
        },
    };
    let (hs, qs) = (s.aux(side, H), s.aux(side, Q));
    b.update(&[(hs, n_src), (qs, p_src)]);
    b.add_noise1(&[(hs, 1.0), (qs, v)], var);
}

/// One particle step of length `dt` on `block` (module page): `Y <- e^{A dt} Y + c + w`.
fn particle_step(
    b: &mut StepBuilder,
    s: Slots,
    block: Range<usize>,
    ends: [PEdge; 2],
    r: f64,
    dt: f64,
) {
    let np = block.len();
    // Segment variables: n of the block, p of the block, then H, Q, PM, PP per handshake.
    let mut vars: Vec<usize> = block.clone().map(|i| s.n(i)).collect();
    vars.extend(block.clone().map(|i| s.p(i)));
    let mut hs_base = [0usize; 2];
    for (e, base) in ends.iter().zip(hs_base.iter_mut()) {
        if let PEdge::Handshake(side) = *e {
            *base = vars.len();
            vars.extend([H, Q, PM, PP].map(|k| s.aux(side, k)));
        }
    }
    let k = vars.len();
    let ln = |i: usize| i - block.start;
    let lp = |i: usize| np + i - block.start;
    let mut a = Mat::<f64>::zeros(k, k);
    let mut c = vec![0.0; k];
    let (first, last) = (block.start, block.end - 1);
    for i in block.clone() {
        a[(ln(i), ln(i))] -= 2.0 * r;
        a[(lp(i), lp(i))] -= 2.0 * r;
        for (nb, end) in [(i.checked_sub(1), 0usize), (Some(i + 1), 1)] {
            let inside = nb.filter(|&j| block.contains(&j));
            match (inside, ends[end]) {
                (Some(j), _) => {
                    a[(ln(i), ln(j))] += r;
                    a[(lp(i), lp(j))] += r;
                }
                (None, PEdge::Platform { n, v }) => {
                    c[ln(i)] += r * n;
                    c[lp(i)] += r * n * v;
                }
                (None, PEdge::Handshake(_)) => {
                    let h = hs_base[end];
                    a[(ln(i), h)] += r;
                    a[(lp(i), h + 1)] += r;
                }
            }
        }
    }
    for (end, edge_cell) in [(0usize, first), (1, last)] {
        if let PEdge::Handshake(_) = ends[end] {
            let h = hs_base[end];
            a[(h + 2, ln(edge_cell))] += r;
            a[(h + 2, h)] -= r;
            a[(h + 3, lp(edge_cell))] += r;
            a[(h + 3, h + 1)] -= r;
        }
    }
    // Noise intensity at the running mean: every face of the block, both directions.
    let mut bm = Mat::<f64>::zeros(k, k);
    let mut chan = |rate: f64, e: &[(usize, f64)]| {
        for &(i, x) in e {
            for &(j, y) in e {
                bm[(i, j)] += rate * x * y;
            }
        }
    };
    let nbar = |i: usize| b.mean(s.n(i));
    let vbar = |i: usize| vel(b.mean(s.n(i)), b.mean(s.p(i)));
    // (rate, velocity, counter entries) of a reservoir's passengers.
    let reservoir = |end: usize| -> (f64, f64, Option<usize>) {
        match ends[end] {
            PEdge::Platform { n, v } => (r * n, v, None),
            PEdge::Handshake(side) => {
                let (hm, qm) = (b.mean(s.aux(side, H)), b.mean(s.aux(side, Q)));
                (r * hm.max(0.0), vel(hm, qm), Some(hs_base[end]))
            }
        }
    };
    for f in block.start..=block.end {
        let left = (f > block.start).then(|| f - 1);
        let right = (f < block.end).then_some(f);
        // Left to right, then right to left.
        for (src, dst, dst_end) in [(left, right, 1usize), (right, left, 0usize)] {
            let mut e: Vec<(usize, f64)> = Vec::with_capacity(4);
            let (rate, v) = match src {
                Some(a_) => {
                    let v = vbar(a_);
                    e.push((ln(a_), -1.0));
                    e.push((lp(a_), -v));
                    (r * nbar(a_).max(0.0), v)
                }
                None => {
                    let (rate, v, h) = reservoir(1 - dst_end);
                    if let Some(h) = h {
                        e.push((h + 2, -1.0));
                        e.push((h + 3, -v));
                    }
                    (rate, v)
                }
            };
            match dst {
                Some(d) => {
                    e.push((ln(d), 1.0));
                    e.push((lp(d), v));
                }
                None => {
                    if let PEdge::Handshake(_) = ends[dst_end] {
                        let h = hs_base[dst_end];
                        e.push((h + 2, 1.0));
                        e.push((h + 3, v));
                    }
                }
            }
            chan(rate, &e);
        }
    }
    // Mean map: exp of the augmented generator [[A, c], [0, 0]] dt.
    let aug = Mat::from_fn(k + 1, k + 1, |i, j| {
        if i == k {
            0.0
        } else if j == k {
            c[i] * dt
        } else {
            a[(i, j)] * dt
        }
    });
    let e_aug = super::expm(aug.as_ref());
    let (_, w) = super::van_loan(a.as_ref(), bm.as_ref(), dt);
    let rows: Vec<(usize, Lin)> = (0..k)
        .map(|t| {
            let terms = (0..k)
                .filter(|&u| e_aug[(t, u)] != 0.0)
                .map(|u| (vars[u], e_aug[(t, u)]))
                .collect();
            (
                vars[t],
                Lin {
                    terms,
                    constant: e_aug[(t, k)],
                },
            )
        })
        .collect();
    b.update(&rows);
    let g: Vec<[(usize, f64); 1]> = vars.iter().map(|&v| [(v, 1.0)]).collect();
    let g_refs: Vec<&[(usize, f64)]> = g.iter().map(|x| &x[..]).collect();
    let cov: Vec<f64> = (0..k * k).map(|x| w[(x / k, x % k)]).collect();
    b.add_noise(&g_refs, &cov);
}

/// One explicit continuum step on `block` (module page). `reg[0]` / `reg[1]` receive the
/// `(mass, momentum)` that entered the block through its left / right end face.
fn continuum_step(
    b: &mut StepBuilder,
    s: Slots,
    block: Range<usize>,
    ends: [CEdge; 2],
    noisy: impl Fn(usize) -> bool,
    rdt: f64,
    reg: [Option<(usize, usize)>; 2],
) {
    let m = block.len();
    let lo = block.start;
    // Per face: deterministic (F, G) and noises (sign, variance, velocity).
    let mut det: Vec<(Lin, Lin)> = Vec::with_capacity(m + 1);
    let mut noise: Vec<Vec<(f64, f64, f64)>> = Vec::with_capacity(m + 1);
    // A source: (n expression, p expression, nbar, vbar).
    let source = |f: usize, left_side: bool| -> Option<(Lin, Lin, f64, f64)> {
        let at_end = if left_side { f == 0 } else { f == m };
        if at_end {
            match ends[usize::from(!left_side)] {
                CEdge::Platform { n, v } => Some((Lin::constant(n), Lin::constant(n * v), n, v)),
                CEdge::Ghost { n, p } => {
                    let (nm, pm) = (b.mean(n), b.mean(p));
                    Some((Lin::slot(n), Lin::slot(p), nm, vel(nm, pm)))
                }
                CEdge::Transfer { .. } => None,
            }
        } else {
            let i = if left_side { lo + f - 1 } else { lo + f };
            let (nm, pm) = (b.mean(s.n(i)), b.mean(s.p(i)));
            Some((Lin::slot(s.n(i)), Lin::slot(s.p(i)), nm, vel(nm, pm)))
        }
    };
    for f in 0..=m {
        let transfer = match (f, ends[0], ends[1]) {
            (0, CEdge::Transfer { m: ms, p: ps }, _) => Some((Lin::slot(ms), Lin::slot(ps))),
            (f, _, CEdge::Transfer { m: ms, p: ps }) if f == m => Some((
                Lin::constant(0.0).with(ms, -1.0),
                Lin::constant(0.0).with(ps, -1.0),
            )),
            _ => None,
        };
        if let Some(t) = transfer {
            det.push(t);
            noise.push(Vec::new());
            continue;
        }
        let (na, pa, nam, va) = source(f, true).expect("not a transfer face");
        let (nb, pb, nbm, vb) = source(f, false).expect("not a transfer face");
        let fl = Lin::constant(0.0).plus(rdt, &na).plus(-rdt, &nb);
        let gl = Lin::constant(0.0).plus(rdt, &pa).plus(-rdt, &pb);
        det.push((fl, gl));
        noise.push(if noisy(lo + f) {
            vec![
                (1.0, rdt * nam.max(0.0), va),
                (-1.0, rdt * nbm.max(0.0), vb),
            ]
        } else {
            Vec::new()
        });
    }
    let mut rows: Vec<(usize, Lin)> = Vec::with_capacity(2 * m + 4);
    for i in 0..m {
        let g = lo + i;
        rows.push((
            s.n(g),
            Lin::slot(s.n(g))
                .plus(1.0, &det[i].0)
                .plus(-1.0, &det[i + 1].0),
        ));
        rows.push((
            s.p(g),
            Lin::slot(s.p(g))
                .plus(1.0, &det[i].1)
                .plus(-1.0, &det[i + 1].1),
        ));
    }
    if let Some((ms, ps)) = reg[0] {
        rows.push((ms, Lin::constant(0.0).plus(1.0, &det[0].0)));
        rows.push((ps, Lin::constant(0.0).plus(1.0, &det[0].1)));
    }
    if let Some((ms, ps)) = reg[1] {
        rows.push((ms, Lin::constant(0.0).plus(-1.0, &det[m].0)));
        rows.push((ps, Lin::constant(0.0).plus(-1.0, &det[m].1)));
    }
    b.update(&rows);
    for (f, list) in noise.iter().enumerate() {
        for &(sign, var, v) in list {
            // xi adds sign * (1, v) to (F_f, G_f).
            let mut g: Vec<(usize, f64)> = Vec::with_capacity(6);
            if f > 0 {
                g.push((s.n(lo + f - 1), -sign));
                g.push((s.p(lo + f - 1), -sign * v));
            }
            if f < m {
                g.push((s.n(lo + f), sign));
                g.push((s.p(lo + f), sign * v));
            }
            if f == 0 {
                if let Some((ms, ps)) = reg[0] {
                    g.push((ms, sign));
                    g.push((ps, sign * v));
                }
            }
            if f == m {
                if let Some((ms, ps)) = reg[1] {
                    g.push((ms, -sign));
                    g.push((ps, -sign * v));
                }
            }
            b.add_noise1(&g, var);
        }
    }
}

/// Record one continuum step of `sys` (module page) on `b`.
fn record(sys: &TrainSystem, opts: &HybridOptions, b: &mut StepBuilder) {
    let m = sys.trains;
    let s = Slots { m };
    let l = &sys.layout;
    let r = sys.rate();
    let rdt = r * sys.continuum_dt();
    let (pl, pr) = (sys.left, sys.right);
    let plat_c = |p: ar_core::system::Platform| CEdge::Platform {
        n: p.passengers,
        v: p.velocity,
    };
    let plat_p = |p: ar_core::system::Platform| PEdge::Platform {
        n: p.passengers,
        v: p.velocity,
    };
    let noisy = |f: usize| l.face_is_noisy(f);
    if l.particle == ParticleKind::None {
        continuum_step(b, s, 0..m, [plat_c(pl), plat_c(pr)], noisy, rdt, [None; 2]);
        return;
    }
    let block = l.particle_cells.clone();
    if l.continuum == ContinuumKind::None {
        particle_step(b, s, block, [plat_p(pl), plat_p(pr)], r, sys.dt);
        return;
    }
    let [lb, rb] = l.continuum_blocks(m);
    let sides = [!lb.is_empty(), !rb.is_empty()];
    // Continuum train next to each interface, particle train next to it.
    let adj = [block.start.wrapping_sub(1), block.end];
    let edge = [block.start, block.end - 1];
    let pends = [
        if sides[0] {
            PEdge::Handshake(0)
        } else {
            plat_p(pl)
        },
        if sides[1] {
            PEdge::Handshake(1)
        } else {
            plat_p(pr)
        },
    ];
    let reg = |side: usize, k1: usize, k2: usize| Some((s.aux(side, k1), s.aux(side, k2)));
    match l.coupling {
        Coupling::ParticlesFirst => {
            for side in (0..2).filter(|&x| sides[x]) {
                let (n, p) = (s.n(adj[side]), s.p(adj[side]));
                fill(b, s, side, Lin::slot(n), Lin::slot(p), l.handshake, opts);
            }
            particle_step(b, s, block.clone(), pends, r, sys.dt);
            if sides[0] {
                let t = CEdge::Transfer {
                    m: s.aux(0, PM),
                    p: s.aux(0, PP),
                };
                continuum_step(b, s, lb, [plat_c(pl), t], noisy, rdt, [None; 2]);
            }
            if sides[1] {
                let t = CEdge::Transfer {
                    m: s.aux(1, PM),
                    p: s.aux(1, PP),
                };
                continuum_step(b, s, rb, [t, plat_c(pr)], noisy, rdt, [None; 2]);
            }
        }
        Coupling::Reflux => {
            for side in (0..2).filter(|&x| sides[x]) {
                let (n, p) = (s.n(adj[side]), s.p(adj[side]));
                b.update(&[
                    (s.aux(side, OLD_N), Lin::slot(n)),
                    (s.aux(side, OLD_P), Lin::slot(p)),
                ]);
            }
            let ghost = |side: usize| CEdge::Ghost {
                n: s.n(edge[side]),
                p: s.p(edge[side]),
            };
            if sides[0] {
                let rg = [None, reg(0, TC_M, TC_P)];
                continuum_step(b, s, lb.clone(), [plat_c(pl), ghost(0)], noisy, rdt, rg);
            }
            if sides[1] {
                let rg = [reg(1, TC_M, TC_P), None];
                continuum_step(b, s, rb.clone(), [ghost(1), plat_c(pr)], noisy, rdt, rg);
            }
            let k = l.substeps as f64;
            for j in 0..l.substeps {
                let t = j as f64 / k;
                for side in (0..2).filter(|&x| sides[x]) {
                    let lerp = |old: usize, now: usize| {
                        Lin::constant(0.0)
                            .with(s.aux(side, old), 1.0 - t)
                            .with(now, t)
                    };
                    let n_src = lerp(OLD_N, s.n(adj[side]));
                    let p_src = lerp(OLD_P, s.p(adj[side]));
                    fill(b, s, side, n_src, p_src, l.handshake, opts);
                }
                particle_step(b, s, block.clone(), pends, r, sys.dt);
            }
            for side in (0..2).filter(|&x| sides[x]) {
                let (n, p) = (s.n(adj[side]), s.p(adj[side]));
                b.update(&[
                    (
                        n,
                        Lin::slot(n)
                            .with(s.aux(side, PM), 1.0)
                            .with(s.aux(side, TC_M), -1.0),
                    ),
                    (
                        p,
                        Lin::slot(p)
                            .with(s.aux(side, PP), 1.0)
                            .with(s.aux(side, TC_P), -1.0),
                    ),
                ]);
            }
        }
        Coupling::ImplicitReflux => {
            // The explicit train continuum's response to its interface transfer is the end
            // train alone: the handshake is the interpolated interface train plus the
            // (mass, momentum) the particles carried into it so far, and the transfer is
            // added to that train at the end.
            for side in (0..2).filter(|&x| sides[x]) {
                let (n, p) = (s.n(adj[side]), s.p(adj[side]));
                b.update(&[
                    (s.aux(side, OLD_N), Lin::slot(n)),
                    (s.aux(side, OLD_P), Lin::slot(p)),
                ]);
            }
            // The counters are zero here: a closed interface.
            let closed = |side: usize| CEdge::Transfer {
                m: s.aux(side, PM),
                p: s.aux(side, PP),
            };
            if sides[0] {
                continuum_step(b, s, lb, [plat_c(pl), closed(0)], noisy, rdt, [None; 2]);
            }
            if sides[1] {
                continuum_step(b, s, rb, [closed(1), plat_c(pr)], noisy, rdt, [None; 2]);
            }
            let k = l.substeps as f64;
            for j in 0..l.substeps {
                let t = j as f64 / k;
                for side in (0..2).filter(|&x| sides[x]) {
                    let src = |old: usize, now: usize, so_far: usize| {
                        Lin::constant(0.0)
                            .with(s.aux(side, old), 1.0 - t)
                            .with(now, t)
                            .with(s.aux(side, so_far), 1.0)
                    };
                    let n_src = src(OLD_N, s.n(adj[side]), PM);
                    let p_src = src(OLD_P, s.p(adj[side]), PP);
                    fill(b, s, side, n_src, p_src, l.handshake, opts);
                }
                particle_step(b, s, block.clone(), pends, r, sys.dt);
            }
            for side in (0..2).filter(|&x| sides[x]) {
                let (n, p) = (s.n(adj[side]), s.p(adj[side]));
                b.update(&[
                    (n, Lin::slot(n).with(s.aux(side, PM), 1.0)),
                    (p, Lin::slot(p).with(s.aux(side, PP), 1.0)),
                ]);
            }
        }
    }
}

/// The one-continuum-step map of any train layout, `X' = A X + b + eta` with
/// `Sigma = Cov(eta)` at the stationary mean `(I - A) Xbar = b` (module page): what
/// [`discrete_hybrid`] solves, also the source of two-time correlations `A^k C`.
///
/// # Errors
/// The system's validation error; [`TheoryError::Singular`] if `I - A` is singular.
pub fn step_map(sys: &TrainSystem, opts: &HybridOptions) -> Result<LinearStep, TheoryError> {
    sys.validate()?;
    let m = sys.trains;
    LinearStep::build(2 * m, 2 * AUX, |b| {
        record(sys, opts, b);
        Ok(())
    })
}

/// (c) The discrete-time theory of `sys` as its driver runs it ([`step_map`], then
/// `C = A C A^T + Sigma(Xbar)` by [`crate::lyapunov::discrete`]), with default
/// [`HybridOptions`]. Any layout: hybrids (stochastic or deterministic continuum,
/// `particles-first` or `reflux` with `K` substeps, the particle block anywhere), pure
/// particles (then equal to (a) at any `dt`: the particle process sampled every `dt`), pure
/// continua (then equal to (b)).
///
/// # Errors
/// As [`step_map`]; solver errors as [`crate::lyapunov::discrete`];
/// [`TheoryError::EmptyTrain`] if a mean train is empty.
pub fn discrete_hybrid(sys: &TrainSystem) -> Result<TrainMoments, TheoryError> {
    discrete_hybrid_with(sys, &HybridOptions::default())
}

/// [`discrete_hybrid`] with explicit [`HybridOptions`].
///
/// # Errors
/// As [`discrete_hybrid`].
pub fn discrete_hybrid_with(
    sys: &TrainSystem,
    opts: &HybridOptions,
) -> Result<TrainMoments, TheoryError> {
    let step = step_map(sys, opts)?;
    let ly = step.covariance()?;
    let m = sys.trains;
    let nbar = step.mean[..m].to_vec();
    let pbar = step.mean[m..].to_vec();
    let mut t = moments(
        TrainTheoryKind::DiscreteHybrid,
        nbar,
        &pbar,
        ly.c,
        ly.residual,
    )?;
    t.step = Some(step);
    Ok(t)
}
