//! The attempt loops of the exclusion block (module page of `exclusion`).
//!
//! One attempt: a site `s` and a direction from [`Picker`], the target `t = s +- 1`, and
//! the branch-free move `m = occ[s] & !occ[t]`, `occ[s] ^= m`, `occ[t] ^= m`, counted on the
//! bond between them. Site contents are 0 or 1, so no branch depends on the (random)
//! outcome; the only branches are the rare Lemire rejection and, on an open block, the
//! well-predicted test whether the attempt touched a reservoir site.

use rand::Rng;

/// `2^53` as the scale of a Bernoulli threshold.
const TWO_53: f64 = (1u64 << 53) as f64;

/// The threshold `T` with `P(w >> 11 < T) = T / 2^53` nearest to `r` (clamped into
/// `[0, 1]`; `NaN` as `0`): exact for `r = 0` and `r = 1`, within `2^-54` otherwise.
#[inline]
pub(super) fn bernoulli_threshold(r: f64) -> u64 {
    let r = if r.is_nan() { 0.0 } else { r.clamp(0.0, 1.0) };
    (r * TWO_53).round() as u64
}

/// How an attempt's direction is drawn, fixed by the rates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Mode {
    /// `q = 0`: always right, one word per attempt.
    #[default]
    Right,
    /// `p = 0`: always left.
    Left,
    /// `p = q`: site and direction from one uniform unit of `2 n` (unit `u`: site `u / 2`,
    /// right iff `u` is odd), one word per attempt.
    Fair,
    /// Otherwise: right iff a second word's 53 high bits fall below `round(2^53 p/(p+q))`.
    Biased,
}

/// Draws attempts over `n` sites: an exact uniform unit by Lemire's multiply-and-reject,
/// with the rejection bound precomputed.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Picker {
    mode: Mode,
    /// Units: `n`, or `2 n` in [`Mode::Fair`].
    units: u64,
    /// Lemire's bound `2^64 mod units`: a product whose low word falls below it is redrawn.
    reject: u64,
    /// [`Mode::Biased`]: the right-hop threshold.
    right_below: u64,
}

impl Picker {
    pub(super) fn new(p: f64, q: f64, n: u64) -> Self {
        let mode = if q == 0.0 {
            Mode::Right
        } else if p == 0.0 {
            Mode::Left
        } else if p == q {
            Mode::Fair
        } else {
            Mode::Biased
        };
        let units = if mode == Mode::Fair { 2 * n } else { n };
        Self {
            mode,
            units,
            reject: units.wrapping_neg() % units,
            right_below: bernoulli_threshold(p / (p + q)),
        }
    }

    /// A uniform unit in `0..units`.
    #[inline(always)]
    fn unit<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let mut m = (rng.next_u64() as u128) * (self.units as u128);
        while (m as u64) < self.reject {
            m = (rng.next_u64() as u128) * (self.units as u128);
        }
        (m >> 64) as usize
    }

    /// A site in `0..n` and the direction (`1` right, `0` left).
    #[inline(always)]
    fn pick<R: Rng + ?Sized, const MODE: u8>(&self, rng: &mut R) -> (usize, usize) {
        let u = self.unit(rng);
        match MODE {
            RIGHT => (u, 1),
            LEFT => (u, 0),
            FAIR => (u >> 1, u & 1),
            _ => (u, usize::from((rng.next_u64() >> 11) < self.right_below)),
        }
    }
}

const RIGHT: u8 = 0;
const LEFT: u8 = 1;
const FAIR: u8 = 2;
const BIASED: u8 = 3;

/// `k` attempts on an open extended array `[wall, reservoir, ..., reservoir, wall]`
/// (`n = occ.len() - 2` choosable sites `1..=n`); `thr` are the reservoirs' Bernoulli
/// thresholds.
pub(super) fn open<R: Rng + ?Sized>(
    occ: &mut [u8],
    hops: &mut [u64],
    k: u64,
    picker: &Picker,
    thr: [u64; 2],
    rng: &mut R,
) {
    match picker.mode {
        Mode::Right => open_loop::<R, RIGHT>(occ, hops, k, picker, thr, rng),
        Mode::Left => open_loop::<R, LEFT>(occ, hops, k, picker, thr, rng),
        Mode::Fair => open_loop::<R, FAIR>(occ, hops, k, picker, thr, rng),
        Mode::Biased => open_loop::<R, BIASED>(occ, hops, k, picker, thr, rng),
    }
}

#[inline(always)]
fn open_loop<R: Rng + ?Sized, const MODE: u8>(
    occ: &mut [u8],
    hops: &mut [u64],
    k: u64,
    picker: &Picker,
    thr: [u64; 2],
    rng: &mut R,
) {
    let n = occ.len() - 2;
    let hops = &mut hops[..2 * (n + 1)];
    for _ in 0..k {
        let (u, right) = picker.pick::<R, MODE>(rng);
        let s = u + 1;
        // Target s + 1 or s - 1, and the bond between them, min(s, t).
        let t = s + 2 * right - 1;
        let b = s + right - 1;
        let m = occ[s] & (occ[t] ^ 1);
        occ[s] ^= m;
        occ[t] ^= m;
        hops[2 * b + right] += u64::from(m);
        // Bonds 0, 1 touch the left reservoir site (index 1), bonds n - 1, n the right one
        // (index n): its next use must see a fresh draw.
        if b <= 1 || b >= n - 1 {
            let (i, th) = if b <= 1 { (1, thr[0]) } else { (n, thr[1]) };
            occ[i] = u8::from((rng.next_u64() >> 11) < th);
        }
    }
}

/// `k` attempts on a ring of `occ.len()` sites.
pub(super) fn ring<R: Rng + ?Sized>(
    occ: &mut [u8],
    hops: &mut [u64],
    k: u64,
    picker: &Picker,
    rng: &mut R,
) {
    match picker.mode {
        Mode::Right => ring_loop::<R, RIGHT>(occ, hops, k, picker, rng),
        Mode::Left => ring_loop::<R, LEFT>(occ, hops, k, picker, rng),
        Mode::Fair => ring_loop::<R, FAIR>(occ, hops, k, picker, rng),
        Mode::Biased => ring_loop::<R, BIASED>(occ, hops, k, picker, rng),
    }
}

#[inline(always)]
fn ring_loop<R: Rng + ?Sized, const MODE: u8>(
    occ: &mut [u8],
    hops: &mut [u64],
    k: u64,
    picker: &Picker,
    rng: &mut R,
) {
    let n = occ.len();
    let hops = &mut hops[..2 * n];
    for _ in 0..k {
        let (s, right) = picker.pick::<R, MODE>(rng);
        let t = if right == 1 {
            if s + 1 == n {
                0
            } else {
                s + 1
            }
        } else if s == 0 {
            n - 1
        } else {
            s - 1
        };
        // Bond b joins b and b + 1 (mod n).
        let b = if right == 1 { s } else { t };
        let m = occ[s] & (occ[t] ^ 1);
        occ[s] ^= m;
        occ[t] ^= m;
        hops[2 * b + right] += u64::from(m);
    }
}
