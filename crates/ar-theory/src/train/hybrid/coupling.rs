//! One continuum step of each coupling, `particles-first`, `reflux` and `implicit-reflux`:
//! the order of fills, particle steps and continuum steps (the **Order** paragraph of the
//! [`hybrid`](super) module page).

use super::continuum::continuum_step;
use super::particle::{fill, particle_step};
use super::{CEdge, HybridOptions, PEdge, Slots, OLD_N, OLD_P, PM, PP, TC_M, TC_P};
use crate::affine::{Lin, StepBuilder};
use ar_core::system::{ContinuumKind, Coupling, ParticleKind, TrainSystem};

/// Record one continuum step of `sys` (hybrid module page) on `b`.
pub(super) fn record(sys: &TrainSystem, opts: &HybridOptions, b: &mut StepBuilder) {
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
