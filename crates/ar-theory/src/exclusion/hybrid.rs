//! The exact stationary moments of the symmetric (`p = q`) exclusion hybrid: a block of
//! ASEP sites between continuum blocks of the fluctuating exclusion PDE, coupled
//! particles-first through Bernoulli ghost cells (`ar_coupling::exclusion`).
//!
//! For `p = q` the exclusion process is the *stirring* process: every bond swaps the
//! contents of its two sites at rate `p`, and a reservoir bond replaces its end site by a
//! fresh Bernoulli(`rho`) draw at rate `p`. Both moves are linear maps of the state
//! `z = (1, x)` (the swap `z -> Q_b z` also adds the crossing to a counter `J` on an
//! interface bond; the reservoir move `z -> R z + xi e_s` with `E[xi | z] = E[xi^2 | z] =
//! rho`, `rho` a constant or a continuum cell), so the raw second moments `M = E[z z^T]`
//! obey the *closed* linear equation
//!
//! ```text
//! dM/dt = p sum_b (Q_b M Q_b^T - M) + p sum_res (R M R^T + R M w e_s^T + e_s w^T M R^T + (w^T M e_0) e_s e_s^T - M),
//! ```
//!
//! `w` the functional that reads `rho`. One hybrid step is then exactly linear in `M`:
//!
//! 1. fill each ghost site with Bernoulli(`u`) of its continuum neighbour `u`
//!    (`E[g z] = E[u z]`, `E[g g'] = E[u u']`, `E[g^2] = E[u]`; exact while `u` stays in
//!    `[0, 1]`, where the simulation's clamp does nothing);
//! 2. integrate the equation above over `dt` (Taylor series in substeps of `p h <= 1/2`,
//!    summed to round-off);
//! 3. the explicit continuum step: `u' = u + (F_in - F_out) / S`, `F = (D dt / dx)(u_a - u_b)`
//!    plus noise of variance `2 (D dt / dx) [(u_a + u_b)/2 - u_a u_b]` (whose mean is affine
//!    in `M`), the interface faces carrying the crossings `J`.
//!
//! The stationary `M` is the fixed point of this affine map on the symmetric matrices of
//! the persistent state (constant, continuum cells, block sites), solved densely with
//! `M_00 = 1`; its residual `|M - Phi(M)| / |M|` is reported.

use super::system::{flat, ExclusionMoments, ExclusionSolver};
use crate::{Solver, TheoryError};
use ar_core::system::{ContinuumKind, ExclusionSystem};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Largest number of unknowns (the symmetric raw moments of the persistent state) solved.
pub const HYBRID_MAX_UNKNOWNS: usize = 3000;

/// What a reservoir's occupation is: a constant or a slot of the state.
#[derive(Debug, Clone, Copy)]
enum Rho {
    Const(f64),
    Slot(usize),
}

/// A face of a continuum block.
#[derive(Debug, Clone, Copy)]
enum Side {
    /// A slot (a continuum cell) or a reservoir constant.
    Cell(usize),
    Const(f64),
}

/// The index layout of one step.
struct Step {
    /// Extended size: constant, persistent slots, ghosts, counters.
    e: usize,
    /// Persistent size (constant included).
    d1: usize,
    p: f64,
    dt: f64,
    /// Bonds `(i, j, counter)` of the chain.
    bonds: Vec<(usize, usize, Option<usize>)>,
    /// Reservoirs: the chain end site and its occupation.
    res: Vec<(usize, Rho)>,
    /// Source of every extended slot at the fill: `Some(u)` for a ghost of cell slot `u`.
    ghost_of: Vec<Option<usize>>,
    /// Continuum cells: slot and its two faces (left, right), each `(a, b, noisy)` or a
    /// transfer `(counter, sign)`.
    cells: Vec<(usize, Face, Face)>,
    /// `D dt / dx` and `1 / S`.
    fick: f64,
    inv_s: f64,
    noisy: bool,
}

#[derive(Debug, Clone, Copy)]
enum Face {
    /// Fick flux (rightward) between two sides.
    Fick(Side, Side),
    /// The mass `sign * J` enters the cell.
    Transfer(usize, f64),
}

impl Step {
    fn new(sys: &ExclusionSystem) -> Self {
        let l = &sys.layout;
        let (m, s) = (sys.cells, sys.sites_per_cell);
        let blk = l.particle_cells.clone();
        // Persistent slots: 0 the constant, then cells in order (a continuum cell one slot,
        // a particle cell S).
        let mut slot_of_cell = vec![0usize; m];
        let mut next = 1;
        for (i, so) in slot_of_cell.iter_mut().enumerate() {
            *so = next;
            next += if blk.contains(&i) { s } else { 1 };
        }
        let d1 = next;
        let (has_l, has_r) = (blk.start > 0, blk.end < m);
        let mut e = d1;
        let mut ghost_of = vec![None; d1];
        let mut chain = Vec::new();
        let mut ghost = |u: usize, e: &mut usize| -> Vec<usize> {
            let g: Vec<usize> = (*e..*e + s).collect();
            *e += s;
            ghost_of.extend(std::iter::repeat_n(Some(u), s));
            g
        };
        let gl = has_l.then(|| ghost(slot_of_cell[blk.start - 1], &mut e));
        let gr = has_r.then(|| ghost(slot_of_cell[blk.end], &mut e));
        let jl = has_l.then(|| {
            e += 1;
            e - 1
        });
        let jr = has_r.then(|| {
            e += 1;
            e - 1
        });
        ghost_of.resize(e, None);
        if let Some(g) = &gl {
            chain.extend(g.iter().copied());
        }
        let first_block = chain.len();
        let block_start = slot_of_cell[blk.start];
        chain.extend(block_start..block_start + blk.len() * s);
        let last_block = chain.len() - 1;
        if let Some(g) = &gr {
            chain.extend(g.iter().copied());
        }
        let bonds = (0..chain.len() - 1)
            .map(|k| {
                let j = if has_l && k + 1 == first_block {
                    jl
                } else if has_r && k == last_block {
                    jr
                } else {
                    None
                };
                (chain[k], chain[k + 1], j)
            })
            .collect();
        let rho_l = if has_l {
            Rho::Slot(slot_of_cell[blk.start - 1])
        } else {
            Rho::Const(sys.left_density)
        };
        let rho_r = if has_r {
            Rho::Slot(slot_of_cell[blk.end])
        } else {
            Rho::Const(sys.right_density)
        };
        let res = vec![(chain[0], rho_l), (chain[chain.len() - 1], rho_r)];
        // Continuum cells and their faces.
        let side = |i: isize| -> Side {
            if i < 0 {
                Side::Const(sys.left_density)
            } else if i as usize >= m {
                Side::Const(sys.right_density)
            } else {
                Side::Cell(slot_of_cell[i as usize])
            }
        };
        let mut cells = Vec::new();
        for i in (0..m).filter(|i| !blk.contains(i)) {
            let ii = i as isize;
            let left = if blk.end == i && i > 0 {
                Face::Transfer(jr.expect("right interface"), 1.0)
            } else {
                Face::Fick(side(ii - 1), side(ii))
            };
            let right = if blk.start == i + 1 {
                Face::Transfer(jl.expect("left interface"), -1.0)
            } else {
                Face::Fick(side(ii), side(ii + 1))
            };
            cells.push((slot_of_cell[i], left, right));
        }
        let d = sys.diffusion();
        Step {
            e,
            d1,
            p: sys.right_rate,
            dt: sys.dt,
            bonds,
            res,
            ghost_of,
            cells,
            fick: d * sys.dt / sys.dx(),
            inv_s: 1.0 / sys.dx(),
            noisy: l.continuum == ContinuumKind::Stochastic,
        }
    }

    /// The fill: persistent `mp` (`d1 x d1`) to extended (`e x e`).
    fn fill(&self, mp: &[f64]) -> Vec<f64> {
        let (e, d1) = (self.e, self.d1);
        let src = |a: usize| -> Option<usize> {
            if a < d1 {
                Some(a)
            } else {
                self.ghost_of[a]
            }
        };
        let mut out = vec![0.0; e * e];
        for a in 0..e {
            let Some(sa) = src(a) else { continue };
            for c in 0..e {
                let Some(sc) = src(c) else { continue };
                out[a * e + c] = if a == c && a >= d1 {
                    mp[sa * d1] // E[g^2] = E[g] = E[u]
                } else {
                    mp[sa * d1 + sc]
                };
            }
        }
        out
    }

    /// `dM/dt` of the stirring with reservoirs (module page), added into `out`.
    fn generator(&self, m: &[f64], out: &mut [f64]) {
        let e = self.e;
        let p = self.p;
        out.iter_mut().for_each(|x| *x = 0.0);
        let mut rows = [vec![0.0; e], vec![0.0; e], vec![0.0; e]];
        for &(i, j, jc) in &self.bonds {
            // Rows of Q M: i <- j, j <- i, J <- J + i - j.
            let set: &[usize] = match jc {
                Some(jj) => &[i, j, jj],
                None => &[i, j],
            };
            let q = |v: &mut dyn FnMut(usize) -> f64| -> [f64; 3] {
                let (vi, vj) = (v(i), v(j));
                let vjj = jc.map_or(0.0, |jj| v(jj) + vi - vj);
                [vj, vi, vjj]
            };
            for c in 0..e {
                let [a, b, cc] = q(&mut |r| m[r * e + c]);
                rows[0][c] = a;
                rows[1][c] = b;
                rows[2][c] = cc;
            }
            // Rows in the set: the whole row of (Q M) Q^T minus M.
            for (k, &r) in set.iter().enumerate() {
                let row = &rows[k];
                let t = q(&mut |c| row[c]);
                for c in 0..e {
                    let tc = match set.iter().position(|&x| x == c) {
                        Some(pos) => t[pos],
                        None => row[c],
                    };
                    out[r * e + c] += p * (tc - m[r * e + c]);
                }
            }
            // Other rows: only the columns of the set change.
            for r in 0..e {
                if set.contains(&r) {
                    continue;
                }
                let t = q(&mut |c| m[r * e + c]);
                for (k, &c) in set.iter().enumerate() {
                    out[r * e + c] += p * (t[k] - m[r * e + c]);
                }
            }
        }
        for &(s, rho) in &self.res {
            // (M w)_c: E[rho z_c].
            let mw = |c: usize| match rho {
                Rho::Const(r) => r * m[c], // row 0 holds E[z_c]
                Rho::Slot(u) => m[u * e + c],
            };
            for c in 0..e {
                if c == s {
                    out[s * e + s] += p * (mw(0) - m[s * e + s]);
                } else {
                    let d = p * (mw(c) - m[s * e + c]);
                    out[s * e + c] += d;
                    out[c * e + s] += d;
                }
            }
        }
    }

    /// `exp(dt L) m`, Taylor series in substeps of `p h <= 1/2`.
    fn evolve(&self, m: &mut [f64]) {
        let n_sub = (2.0 * self.p * self.dt).ceil().max(1.0) as usize;
        let h = self.dt / n_sub as f64;
        let mut term = vec![0.0; m.len()];
        let mut next = vec![0.0; m.len()];
        for _ in 0..n_sub {
            term.copy_from_slice(m);
            let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for k in 1..200 {
                self.generator(&term, &mut next);
                let f = h / k as f64;
                let mut big = 0.0f64;
                for (t, n) in term.iter_mut().zip(&next) {
                    *t = n * f;
                    big = big.max(t.abs());
                }
                for (x, t) in m.iter_mut().zip(&term) {
                    *x += t;
                }
                if big <= 1e-18 * scale {
                    break;
                }
            }
        }
    }

    /// The continuum step on the extended moments: the persistent `d1 x d1` result.
    fn continuum(&self, m: &[f64]) -> Vec<f64> {
        let (e, d1) = (self.e, self.d1);
        // Rows of A (d1 x e): identity on the persistent slots, continuum cells replaced.
        let mut a: Vec<Vec<(usize, f64)>> = (0..d1).map(|r| vec![(r, 1.0)]).collect();
        let add_side = |row: &mut Vec<(usize, f64)>, s: Side, c: f64| match s {
            Side::Cell(k) => row.push((k, c)),
            Side::Const(r) => row.push((0, c * r)),
        };
        // Noise: per face, its mean variance and the cells it touches (slot, +-1/S).
        let mut noise: Vec<(f64, Vec<(usize, f64)>)> = Vec::new();
        // A side's mean, linear in M (a constant `r` is `r M_00`).
        let val = |s: Side| match s {
            Side::Cell(k) => (Some(k), m[k]),
            Side::Const(r) => (None, r * m[0]),
        };
        let (fk, is) = (self.fick, self.inv_s);
        for &(slot, left, right) in &self.cells {
            let row = &mut a[slot];
            for (face, sign) in [(left, 1.0), (right, -1.0)] {
                match face {
                    Face::Fick(sa, sb) => {
                        add_side(row, sa, sign * fk * is);
                        add_side(row, sb, -sign * fk * is);
                    }
                    Face::Transfer(j, s) => row.push((j, s * is)),
                }
            }
        }
        if self.noisy {
            let mut seen: Vec<(usize, usize)> = Vec::new();
            for &(_, left, right) in &self.cells {
                for face in [left, right] {
                    let Face::Fick(sa, sb) = face else { continue };
                    let (ka, va) = val(sa);
                    let (kb, vb) = val(sb);
                    // An interior face is met from both cells: once.
                    let key = (ka.unwrap_or(usize::MAX), kb.unwrap_or(usize::MAX));
                    if ka.is_some() && kb.is_some() {
                        if seen.contains(&key) {
                            continue;
                        }
                        seen.push(key);
                    }
                    let cross = match (sa, sb, ka, kb) {
                        (_, _, Some(x), Some(y)) => m[x * e + y],
                        // One side constant: E[r u] = r E[u].
                        (Side::Const(r), _, _, Some(y)) => r * m[y],
                        (_, Side::Const(r), Some(x), _) => r * m[x],
                        _ => unreachable!("a continuum face has a cell on one side"),
                    };
                    let sigma = 0.5 * (va + vb) - cross;
                    let mut g = Vec::new();
                    if let Some(x) = ka {
                        g.push((x, -is));
                    }
                    if let Some(y) = kb {
                        g.push((y, is));
                    }
                    noise.push((2.0 * fk * sigma, g));
                }
            }
        }
        // B = A M (d1 x e), then A B^T.
        let mut b = vec![0.0; d1 * e];
        for (r, row) in a.iter().enumerate() {
            for &(k, c) in row {
                for col in 0..e {
                    b[r * e + col] += c * m[k * e + col];
                }
            }
        }
        let mut out = vec![0.0; d1 * d1];
        for r in 0..d1 {
            for (s, row) in a.iter().enumerate() {
                let mut t = 0.0;
                for &(k, c) in row {
                    t += b[r * e + k] * c;
                }
                out[r * d1 + s] = t;
            }
        }
        for (v, g) in &noise {
            for &(x, cx) in g {
                for &(y, cy) in g {
                    out[x * d1 + y] += v * cx * cy;
                }
            }
        }
        out
    }

    /// One hybrid step of the persistent raw moments.
    fn apply(&self, mp: &[f64]) -> Vec<f64> {
        let mut m = self.fill(mp);
        self.evolve(&mut m);
        self.continuum(&m)
    }
}

/// The exact stationary moments of a symmetric open hybrid (module page).
///
/// # Errors
/// [`TheoryError::ExclusionTooLarge`] beyond [`HYBRID_MAX_UNKNOWNS`];
/// [`TheoryError::Singular`] if the fixed-point system is singular.
pub fn symmetric_hybrid(sys: &ExclusionSystem) -> Result<ExclusionMoments, TheoryError> {
    let st = Step::new(sys);
    let d1 = st.d1;
    let pairs: Vec<(usize, usize)> = (0..d1).flat_map(|a| (a..d1).map(move |b| (a, b))).collect();
    let n = pairs.len();
    if n > HYBRID_MAX_UNKNOWNS {
        return Err(TheoryError::ExclusionTooLarge {
            unknowns: n,
            limit: HYBRID_MAX_UNKNOWNS,
        });
    }
    // Phi on the symmetric basis.
    let mut phi = Mat::<f64>::zeros(n, n);
    let mut basis = vec![0.0; d1 * d1];
    for (k, &(a, b)) in pairs.iter().enumerate() {
        basis[a * d1 + b] = 1.0;
        basis[b * d1 + a] = 1.0;
        let out = st.apply(&basis);
        basis[a * d1 + b] = 0.0;
        basis[b * d1 + a] = 0.0;
        for (r, &(x, y)) in pairs.iter().enumerate() {
            phi[(r, k)] = out[x * d1 + y];
        }
    }
    // (I - Phi) v = 0 with v_0 = 1 (pair (0, 0) is index 0).
    let sys_m = Mat::from_fn(n - 1, n - 1, |r, c| {
        f64::from(u8::from(r == c)) - phi[(r + 1, c + 1)]
    });
    let rhs = Mat::from_fn(n - 1, 1, |r, _| phi[(r + 1, 0)]);
    let v = sys_m.partial_piv_lu().solve(&rhs);
    if (0..n - 1).any(|i| !v[(i, 0)].is_finite()) {
        return Err(TheoryError::Singular {
            what: "the exclusion hybrid's moment fixed point (I - Phi)",
        });
    }
    let mut mp = vec![0.0; d1 * d1];
    for (k, &(a, b)) in pairs.iter().enumerate() {
        let x = if k == 0 { 1.0 } else { v[(k - 1, 0)] };
        mp[a * d1 + b] = x;
        mp[b * d1 + a] = x;
    }
    let again = st.apply(&mp);
    let scale = mp.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let residual = again
        .iter()
        .zip(&mp)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
        / scale;
    // Cells: a continuum cell is its slot, a particle cell the mean of its S sites.
    let (m, s) = (sys.cells, sys.sites_per_cell);
    let blk = &sys.layout.particle_cells;
    let mut groups: Vec<Vec<usize>> = Vec::with_capacity(m);
    let mut next = 1;
    for i in 0..m {
        let k = if blk.contains(&i) { s } else { 1 };
        groups.push((next..next + k).collect());
        next += k;
    }
    let w = |g: &Vec<usize>| 1.0 / g.len() as f64;
    let mean: Vec<f64> = groups
        .iter()
        .map(|g| g.iter().map(|&k| mp[k]).sum::<f64>() * w(g))
        .collect();
    let cov = Mat::from_fn(m, m, |i, j| {
        let (gi, gj) = (&groups[i], &groups[j]);
        let mut t = 0.0;
        for &a in gi {
            for &b in gj {
                t += mp[a * d1 + b];
            }
        }
        t * w(gi) * w(gj) - mean[i] * mean[j]
    });
    // The mean current at the left end, per unit time.
    let rl = sys.left_density;
    let current = if blk.start == 0 {
        sys.right_rate * (rl - mp[groups[0][0]])
    } else {
        sys.diffusion() * (rl - mean[0]) / sys.dx()
    };
    Ok(ExclusionMoments {
        mean,
        cov: Some(flat(&cov)),
        current,
        residual,
        solver: Solver::Exclusion(ExclusionSolver::HybridMoments),
    })
}

#[cfg(test)]
mod tests;
