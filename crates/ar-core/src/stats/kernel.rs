//! The symmetric rank-k update of a block of samples, folded into the running sums.

/// How a product entry `S[i][j]` is folded into `c[i][j]`: stored (`first`), or added with
/// Chan's correction, `c[i][j] += S[i][j] + (w delta_i) delta_j`.
pub(super) struct Fold<'a> {
    pub(super) w: f64,
    pub(super) delta: &'a [f64],
    pub(super) first: bool,
}

impl Fold<'_> {
    #[inline(always)]
    pub(super) fn row(&self, c: &mut [f64], i: usize, acc: &[f64], j0: usize) {
        if self.first {
            c.copy_from_slice(acc);
        } else {
            let wdi = self.w * self.delta[i];
            for ((c, s), dj) in c.iter_mut().zip(acc).zip(&self.delta[j0..]) {
                *c += s + wdi * dj;
            }
        }
    }
}

/// Folds the upper triangle (`j >= i`, and some entries just below it) of `S = x^T x`, for
/// `x` row-major `rows x d`, into `c` (row-major `d x d`) as `fold` says; the strict lower
/// triangle of `c` is left unspecified. A symmetric rank-k update by `4 x 8` register tiles
/// that read the rows of `x` directly (no packing: a block is `64 x dim` and stays in
/// cache), each tile folded in as it leaves the registers.
///
/// Every entry is the fused multiply-add chain `sum_r x[r][i] x[r][j]` in row order,
/// whatever the instruction set (`f64::mul_add` is correctly rounded everywhere), so the
/// bits do not depend on the machine; AVX2 + FMA are only used when present.
pub(super) fn syrk_upper(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features were just detected.
            unsafe { syrk_upper_avx2(x, rows, d, c, fold) };
            return;
        }
    }
    syrk_upper_generic(x, rows, d, c, fold);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn syrk_upper_avx2(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    syrk_upper_generic(x, rows, d, c, fold);
}

/// Columns of `c` per panel once a 64-row block (`64 d` doubles) outgrows L2: each 4-row
/// strip sweeps the block's columns right of it, and beyond `d = 2048` (1 MiB of block)
/// that sweep left the 2 MiB L2 of the measured machine. With panels of 1024 columns
/// (512 KiB of block) every strip above a panel's right edge passes over the panel while it
/// stays in L2: 25-40 % faster at `d = 5000` (docs/performance.md), no change at `d <= 2048`,
/// which keep one panel. A multiple of 8, so the `4 x 8` tiles are the same as without
/// panels; each entry is the same chain either way.
const PANEL: usize = 1024;
/// Widest `d` done as one panel.
const ONE_PANEL: usize = 2048;

#[inline(always)]
fn syrk_upper_generic(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    let mut p0 = 0;
    while p0 < d {
        let p1 = if d <= ONE_PANEL {
            d
        } else {
            (p0 + PANEL).min(d)
        };
        let mut i0 = 0;
        while i0 < p1 {
            let mi = (d - i0).min(4);
            let mut j0 = (i0 - i0 % 8).max(p0);
            while j0 < p1 {
                let mj = (p1 - j0).min(8);
                match (mi, mj) {
                    (4, 8) => tile::<4, 8>(x, rows, d, i0, j0, c, fold),
                    (4, 4) => tile::<4, 4>(x, rows, d, i0, j0, c, fold),
                    _ => {
                        for i in i0..i0 + mi {
                            for j in j0..j0 + mj {
                                let mut acc = 0.0f64;
                                for r in 0..rows {
                                    acc = x[r * d + i].mul_add(x[r * d + j], acc);
                                }
                                fold.row(&mut c[i * d + j..i * d + j + 1], i, &[acc], j);
                            }
                        }
                    }
                }
                j0 += mj;
            }
            i0 += mi;
        }
        p0 = p1;
    }
}

#[inline(always)]
fn tile<const MI: usize, const MJ: usize>(
    x: &[f64],
    rows: usize,
    d: usize,
    i0: usize,
    j0: usize,
    c: &mut [f64],
    fold: &Fold,
) {
    let mut acc = [[0.0f64; MJ]; MI];
    for xr in x[..rows * d].chunks_exact(d) {
        let xi: &[f64; MI] = xr[i0..i0 + MI].try_into().expect("tile rows");
        let xj: &[f64; MJ] = xr[j0..j0 + MJ].try_into().expect("tile columns");
        for (acc, &a) in acc.iter_mut().zip(xi) {
            for (s, &b) in acc.iter_mut().zip(xj) {
                *s = a.mul_add(b, *s);
            }
        }
    }
    for (a, acc) in acc.iter().enumerate() {
        let i = i0 + a;
        fold.row(&mut c[i * d + j0..i * d + j0 + MJ], i, acc, j0);
    }
}
