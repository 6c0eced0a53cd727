//! The tables of docs/refluxing.md, from the exact theory (no simulation):
//!
//! ```text
//! cargo run --release -p ar-theory --example reflux_study
//! ```
//!
//! 20 cells on [0, 1], D = 1, lattice walkers in cells 1..10, a stochastic continuum in
//! 11..20; equilibrium rho = 1000 at both ends, or the gradient 500 | 1500.

use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};
use ar_theory::diffusion::designs::{reflux_design, RefluxDesign};
use ar_theory::diffusion::diffusion;
use ar_theory::Stationary;

const M: usize = 20;
const I: usize = 10;

fn system(lambda: f64, k: usize, scheme: Scheme, fill: Fill, gradient: bool) -> DiffusionSystem {
    let grid = Grid::new(M, 1.0).expect("grid");
    let dx = grid.dx();
    let (l, r) = if gradient {
        (500.0, 1500.0)
    } else {
        (1000.0, 1000.0)
    };
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: l,
        right_density: r,
        dt: lambda * dx * dx,
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme,
            particle_cells: 0..I,
            noisy_faces: None,
            handshake: fill,
            reservoir: Fill::Poisson,
            coupling: Coupling::Reflux,
            substeps: k,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// The reference variance of every cell: Poisson (`mean/dx`) for Crank–Nicolson; for the
/// explicit scheme Poisson in the particle cells and the pure explicit continuum's own
/// stationary variance (same `lambda_c`) in the continuum cells.
fn reference(s: &DiffusionSystem) -> Vec<f64> {
    let dx = s.grid.dx();
    let lin = s.linear_profile();
    let mut v: Vec<f64> = lin.iter().map(|m| m / dx).collect();
    if s.layout.scheme == Scheme::Explicit {
        let mut pure = s.clone();
        pure.layout.particle = ParticleKind::None;
        pure.layout.particle_cells = 0..0;
        pure.layout.coupling = Coupling::ParticlesFirst;
        pure.layout.substeps = 1;
        pure.dt = s.continuum_dt();
        let th = diffusion(&pure).expect("pure continuum");
        for (i, x) in v.iter_mut().enumerate().skip(I) {
            *x = th.cov_at(i, i);
        }
    }
    v
}

/// Worst-cell relative variance error and worst relative mean error.
fn worst(s: &DiffusionSystem, th: &Stationary) -> (f64, f64) {
    let r = reference(s);
    let lin = s.linear_profile();
    let v = (0..M)
        .map(|i| (th.cov_at(i, i) / r[i] - 1.0).abs())
        .fold(0.0, f64::max);
    let mu = (0..M)
        .map(|i| ((th.mean[i] - lin[i]) / lin[i]).abs())
        .fold(0.0, f64::max);
    (v, mu)
}

fn spike() {
    println!("## reflux: first continuum cell (cell 11), equilibrium, Poisson handshake\n");
    println!(
        "var(11) / (rho/dx) [cov(10, 11) / (rho/dx)]; explicit rows also give the pure explicit"
    );
    println!("continuum's own var(11) at the same lambda_c, in parentheses.\n");
    let ks = [1usize, 2, 3, 4, 6, 8, 12, 16];
    print!("| scheme | lambda_p |");
    for k in ks {
        print!(" K = {k} |");
    }
    println!("\n|---|---:|{}", "---:|".repeat(ks.len()));
    for scheme in [Scheme::CrankNicolson, Scheme::Explicit] {
        for lambda in [0.025, 0.05, 0.1] {
            let name = match scheme {
                Scheme::CrankNicolson => "Crank–Nicolson",
                Scheme::Explicit => "explicit",
            };
            print!("| {name} | {lambda} |");
            for k in ks {
                if scheme == Scheme::Explicit && lambda * k as f64 > 0.5 {
                    print!(" — |");
                    continue;
                }
                let s = system(lambda, k, scheme, Fill::Poisson, false);
                let th = reflux_design(&s, RefluxDesign::Reflux).expect("theory");
                let scale = 1000.0 / s.grid.dx();
                let v = th.cov_at(I, I) / scale;
                let c = th.cov_at(I - 1, I) / scale;
                if scheme == Scheme::Explicit {
                    let own = reference(&s)[I] / scale;
                    print!(" {v:.3} [{c:+.3}] ({own:.3}) |");
                } else {
                    print!(" {v:.3} [{c:+.3}] |");
                }
            }
            println!();
        }
    }
    println!();
}

fn candidates(lambda: f64, scheme: Scheme, fill: Fill, kmax: usize) {
    let designs = RefluxDesign::ALL;
    println!(
        "## {} continuum, lambda_p = {lambda}, {} handshake: worst-cell |var/ref - 1| in %, equilibrium / gradient; worst |mean/linear - 1| (gradient)\n",
        match scheme {
            Scheme::CrankNicolson => "Crank–Nicolson",
            Scheme::Explicit => "explicit",
        },
        fill.name()
    );
    print!("| K |");
    for d in designs {
        print!(" {} var % |", d.name());
    }
    for d in designs {
        print!(" {} mean |", d.name());
    }
    println!("\n|---:|{}", "---:|".repeat(2 * designs.len()));
    let mut worst_all = vec![(0.0f64, 0.0f64); designs.len()];
    for k in 1..=kmax {
        print!("| {k} |");
        let mut means = String::new();
        for (j, d) in designs.iter().enumerate() {
            let eq = system(lambda, k, scheme, fill, false);
            let gr = system(lambda, k, scheme, fill, true);
            let (ve, _) = worst(&eq, &reflux_design(&eq, *d).expect("theory"));
            let (vg, mg) = worst(&gr, &reflux_design(&gr, *d).expect("theory"));
            print!(" {:.2} / {:.2} |", 100.0 * ve, 100.0 * vg);
            means += &format!(" {mg:.0e} |");
            worst_all[j].0 = worst_all[j].0.max(ve.max(vg));
            worst_all[j].1 = worst_all[j].1.max(mg);
        }
        println!("{means}");
    }
    print!("| worst |");
    let mut means = String::new();
    for w in &worst_all {
        print!(" {:.2} |", 100.0 * w.0);
        means += &format!(" {:.0e} |", w.1);
    }
    println!("{means}\n");
}

/// The covariance between the interface cells, and the closed-interface response `w`.
fn interface_covariances(lambda: f64, k: usize) {
    println!("## Interface covariances, Crank–Nicolson, lambda_p = {lambda}, K = {k}, equilibrium, poisson handshake (units rho/dx)\n");
    println!("| design | var(10) | var(11) | var(12) | cov(9, 10) | cov(10, 11) | cov(11, 12) | cov(10, 12) |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for d in RefluxDesign::ALL {
        let s = system(lambda, k, Scheme::CrankNicolson, Fill::Poisson, false);
        let th = reflux_design(&s, d).expect("theory");
        let c = |i: usize, j: usize| th.cov_at(i - 1, j - 1) * s.grid.dx() / 1000.0;
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:+.3} | {:+.3} | {:+.3} | {:+.3} |",
            d.name(),
            c(10, 10),
            c(11, 11),
            c(12, 12),
            c(9, 10),
            c(10, 11),
            c(11, 12),
            c(10, 12)
        );
    }
    let lc = lambda * k as f64;
    let h = 0.5 * lc;
    // w = (I - h Lap_closed)^{-1} e_0 on the 10 continuum cells (closed left, reservoir right).
    let n = M - I;
    let (mut cp, mut dp) = (vec![0.0; n], vec![0.0; n]);
    let diag = |i: usize| 1.0 + h * if i == 0 { 1.0 } else { 2.0 };
    cp[0] = -h / diag(0);
    dp[0] = 1.0 / diag(0);
    for i in 1..n {
        let den = diag(i) + h * cp[i - 1];
        cp[i] = -h / den;
        dp[i] = h * dp[i - 1] / den;
    }
    let mut w = vec![0.0; n];
    w[n - 1] = dp[n - 1];
    for i in (0..n - 1).rev() {
        w[i] = dp[i] - cp[i] * w[i + 1];
    }
    println!(
        "\nlambda_c = {lc}: w = (I - (lambda_c/2) Lap)^-1 e_11 = {:.3} {:.3} {:.3} {:.3} ...\n",
        w[0], w[1], w[2], w[3]
    );
}

fn main() {
    spike();
    interface_covariances(0.05, 8);
    for fill in [Fill::Poisson, Fill::Rounded] {
        candidates(0.05, Scheme::CrankNicolson, fill, 16);
    }
    candidates(0.025, Scheme::CrankNicolson, Fill::Poisson, 16);
    candidates(0.025, Scheme::CrankNicolson, Fill::Rounded, 16);
    candidates(0.05, Scheme::Explicit, Fill::Poisson, 10);
}
