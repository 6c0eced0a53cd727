//! The handshake fill and the particle step of the discrete-time train theory (equations on
//! the [`hybrid`](super) module page).

use super::{vel, HybridOptions, PEdge, Slots, H, PM, PP, Q};
use crate::affine::{Lin, StepBuilder};
use crate::diffusion::RoundedHandshake;
use ar_core::Fill;
use faer::Mat;
use std::ops::Range;

/// Fill the handshake of `side` from `(n_src, p_src)` (hybrid module page).
pub(super) fn fill(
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

/// One particle step of length `dt` on `block` (hybrid module page): `Y <- e^{A dt} Y + c + w`.
pub(super) fn particle_step(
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
    let e_aug = crate::train::expm(aug.as_ref());
    let (_, w) = crate::train::van_loan(a.as_ref(), bm.as_ref(), dt);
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
