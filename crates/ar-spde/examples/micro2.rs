use ar_core::seed::{stream, Component};
use rand::Rng;
use rand_distr::StandardNormal;
use std::hint::black_box;
use std::time::Instant;

#[inline(never)]
fn fused<R: Rng + ?Sized>(rho: &mut [f64], ld: f64, inv_dx: f64, amp: f64, g: f64, rng: &mut R) -> f64 {
    let n = rho.len();
    let xi: f64 = rng.sample(StandardNormal);
    let j0 = ld * (g - rho[0]) + amp * (g + rho[0]).max(0.0).sqrt() * xi;
    let mut jl = j0;
    let mut a = rho[0];
    for i in 1..n {
        let b = rho[i];
        let xi: f64 = rng.sample(StandardNormal);
        let j = ld * (a - b) + amp * (a + b).max(0.0).sqrt() * xi;
        rho[i - 1] = a + (jl - j) * inv_dx;
        jl = j;
        a = b;
    }
    let xi: f64 = rng.sample(StandardNormal);
    let jn = ld * (a - g) + amp * (a + g).max(0.0).sqrt() * xi;
    rho[n - 1] = a + (jl - jn) * inv_dx;
    j0 - jn
}

#[inline(never)]
fn two_pass<R: Rng + ?Sized>(rho: &mut [f64], buf: &mut [f64], ld: f64, inv_dx: f64, amp: f64, g: f64, rng: &mut R) -> f64 {
    let n = rho.len();
    for x in buf.iter_mut() { *x = rng.sample(StandardNormal); }
    let j0 = ld * (g - rho[0]) + amp * (g + rho[0]).max(0.0).sqrt() * buf[0];
    for i in 1..n {
        let (a, b) = (rho[i - 1], rho[i]);
        buf[i] = ld * (a - b) + amp * (a + b).max(0.0).sqrt() * buf[i];
    }
    let a = rho[n - 1];
    buf[n] = ld * (a - g) + amp * (a + g).max(0.0).sqrt() * buf[n];
    buf[0] = j0;
    for i in 0..n { rho[i] += (buf[i] - buf[i + 1]) * inv_dx; }
    j0 - buf[n]
}

#[inline(never)]
fn normals<R: Rng + ?Sized>(buf: &mut [f64], rng: &mut R) {
    for x in buf.iter_mut() { *x = rng.sample(StandardNormal); }
}

fn main() {
    let mut r = stream(1, 0, Component::Other(0));
    let n = 1000;
    let dx = 1e-3;
    let rho0 = 1e6;
    let (ld, inv_dx, amp) = (0.025 * dx, 1.0 / dx, (0.025f64 * dx).sqrt());
    let mut buf = vec![0.0; n + 1];
    for _ in 0..4 {
        let mut rho = vec![rho0; n];
        let steps = 50_000;
        let t = Instant::now();
        for _ in 0..steps { black_box(fused(&mut rho, ld, inv_dx, amp, rho0, &mut r)); }
        let a = t.elapsed().as_nanos() as f64 / (steps * n) as f64;
        let mut rho = vec![rho0; n];
        let t = Instant::now();
        for _ in 0..steps { black_box(two_pass(&mut rho, &mut buf, ld, inv_dx, amp, rho0, &mut r)); }
        let b = t.elapsed().as_nanos() as f64 / (steps * n) as f64;
        let t = Instant::now();
        for _ in 0..steps { normals(&mut buf, &mut r); black_box(&buf); }
        let c = t.elapsed().as_nanos() as f64 / (steps * n) as f64;
        println!("fused {a:.3}  two-pass {b:.3}  normals only {c:.3}");
    }
}
