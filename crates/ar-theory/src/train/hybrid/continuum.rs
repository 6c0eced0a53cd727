//! The explicit continuum step of the discrete-time train theory (equations on the
//! [`hybrid`](super) module page).

use super::{vel, CEdge, Slots};
use crate::affine::{Lin, StepBuilder};
use std::ops::Range;

/// One explicit continuum step on `block` (hybrid module page). `reg[0]` / `reg[1]` receive the
/// `(mass, momentum)` that entered the block through its left / right end face.
pub(super) fn continuum_step(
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
