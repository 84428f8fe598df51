//! The two inner loops of an ensemble evaluation, over one band of cells at one step.
//!
//! Rows are *padded*: a band's rows `e_j` are copied into a buffer of `mp` columns per row
//! (`mp` = `m` rounded up to [`PAD`], the extra columns zero), so the tiles below never need a
//! remainder loop and the compiler keeps each tile's accumulators in vector registers.
//!
//! - [`accumulate`]: `C += sum_j w_j e_j e_j^T` on the upper triangle of `C`, in tiles of
//!   [`ROWS`] rows by `COLS` columns (16 for `f32`, 8 for `f64`: eight 256-bit accumulators
//!   either way). Each tile runs over all the band's cells before it is added into `C`.
//! - [`quadratic`]: `s_j = e_j^T S e_j` for every cell of the band, from the upper triangle of
//!   `U = 2 S - diag(S)` stored by columns: `(U e)_r = sum_{c >= r} U_rc e_c`, so that
//!   `s_j = e_j . (U e_j)` costs the same triangle of tiles as `accumulate`.
//!
//! Both are plain multiplies and adds in a fixed order (no fused multiply-add), so the portable
//! and the AVX2 builds give the same bits.

use dao_core::Real;

/// Columns are padded to a multiple of this.
pub const PAD: usize = 16;

/// Rows per tile.
pub const ROWS: usize = 4;

/// `m` rounded up to [`PAD`].
pub fn padded(m: usize) -> usize {
    m.div_ceil(PAD) * PAD
}

/// The tile width for `T`: 16 columns of `f32` or 8 of `f64` (two 256-bit registers per row).
fn cols<T>() -> usize {
    if core::mem::size_of::<T>() <= 4 { 16 } else { 8 }
}

/// `c[r * mp + col] += sum_j w_j e_j[r] e_j[col]` for `r <= col` (the upper triangle, plus the
/// entries below the diagonal inside the diagonal tiles, which the caller ignores).
///
/// `e` holds the band's padded rows (`cells * mp`), `we` the same rows scaled by their weights
/// (`we_j = w_j e_j`), `c` is `mp x mp`. `mp` must be a multiple of [`PAD`].
pub fn accumulate<T: Real>(e: &[T], we: &[T], mp: usize, c: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor reported AVX2 at run time.
        #[allow(unsafe_code)]
        return unsafe { accumulate_avx2(e, we, mp, c) };
    }
    accumulate_any(e, we, mp, c);
}

#[inline(always)]
fn accumulate_any<T: Real>(e: &[T], we: &[T], mp: usize, c: &mut [T]) {
    if cols::<T>() == 16 {
        accumulate_with::<T, 16>(e, we, mp, c);
    } else {
        accumulate_with::<T, 8>(e, we, mp, c);
    }
}

/// [`accumulate`] compiled with AVX2 (no FMA: the bits are the portable build's).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn accumulate_avx2<T: Real>(e: &[T], we: &[T], mp: usize, c: &mut [T]) {
    accumulate_any(e, we, mp, c);
}

/// Whether the kernels run their AVX2 build: the processor has AVX2 and `DAO_PORTABLE` is not
/// set in the environment (read once).
pub fn avx2() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::env::var_os("DAO_PORTABLE").is_none() && std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

#[inline(always)]
fn accumulate_with<T: Real, const C: usize>(e: &[T], we: &[T], mp: usize, c: &mut [T]) {
    for r0 in (0..mp).step_by(ROWS) {
        for c0 in ((r0 / C) * C..mp).step_by(C) {
            let mut acc = [[T::ZERO; C]; ROWS];
            for (row, wrow) in e.chunks_exact(mp).zip(we.chunks_exact(mp)) {
                let (Some(ec), Some(wr)) = (row.get(c0..c0 + C), wrow.get(r0..r0 + ROWS)) else { continue };
                for (a, &w) in acc.iter_mut().zip(wr) {
                    for (x, &y) in a.iter_mut().zip(ec) {
                        *x += w * y;
                    }
                }
            }
            for (r, a) in acc.iter().enumerate() {
                let start = (r0 + r) * mp + c0;
                if let Some(out) = c.get_mut(start..start + C) {
                    for (o, x) in out.iter_mut().zip(a) {
                        *o += *x;
                    }
                }
            }
        }
    }
}

/// Lanes of [`dot`]'s partial sums.
const LANES: usize = 8;

/// `a . b` over the shorter of the two, in [`LANES`] partial sums (lane `l` takes the entries
/// `l, l + LANES, ...`) added in lane order at the end: a fixed order the compiler can
/// vectorise.
pub fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut lanes = [T::ZERO; LANES];
    for (x, y) in a.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
        for ((acc, x), y) in lanes.iter_mut().zip(x).zip(y) {
            *acc += *x * *y;
        }
    }
    let tail = n - n % LANES;
    for ((acc, x), y) in lanes.iter_mut().zip(&a[tail..]).zip(&b[tail..]) {
        *acc += *x * *y;
    }
    lanes.iter().fold(T::ZERO, |sum, x| sum + *x)
}

/// `s[j] = e_j . (U e_j)` for the band's padded rows `e` (`cells * mp`), where `ut` is the
/// upper triangle of `U` stored by columns (`ut[col * mp + r] = U_r,col` for `r <= col`, zero
/// below the diagonal). `s.len()` is the band's cell count.
pub fn quadratic<T: Real>(e: &[T], ut: &[T], mp: usize, s: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor reported AVX2 at run time.
        #[allow(unsafe_code)]
        return unsafe { quadratic_avx2(e, ut, mp, s) };
    }
    quadratic_any(e, ut, mp, s);
}

/// [`quadratic`] compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn quadratic_avx2<T: Real>(e: &[T], ut: &[T], mp: usize, s: &mut [T]) {
    quadratic_any(e, ut, mp, s);
}

#[inline(always)]
fn quadratic_any<T: Real>(e: &[T], ut: &[T], mp: usize, s: &mut [T]) {
    if cols::<T>() == 16 {
        quadratic_with::<T, 16>(e, ut, mp, s);
    } else {
        quadratic_with::<T, 8>(e, ut, mp, s);
    }
}

/// Cells handled together by [`quadratic`] (they share each loaded column of `U`).
const GROUP: usize = 4;

#[inline(always)]
fn quadratic_with<T: Real, const C: usize>(e: &[T], ut: &[T], mp: usize, s: &mut [T]) {
    let group = GROUP * mp;
    let full = s.len() / GROUP;
    for (rows, out) in e.chunks_exact(group).zip(s.chunks_exact_mut(GROUP)).take(full) {
        quadratic_group::<T, C>(rows, ut, mp, out);
    }
    // The last, partial group: its rows copied beside zero rows.
    let done = full * GROUP;
    let left = s.len() - done;
    if left > 0 {
        let mut rows = vec![T::ZERO; group];
        rows[..left * mp].copy_from_slice(&e[done * mp..(done + left) * mp]);
        let mut out = [T::ZERO; GROUP];
        quadratic_group::<T, C>(&rows, ut, mp, &mut out);
        s[done..].copy_from_slice(&out[..left]);
    }
}

/// [`quadratic`] for exactly [`GROUP`] cells (`rows.len() == GROUP * mp`).
#[inline(always)]
fn quadratic_group<T: Real, const C: usize>(rows: &[T], ut: &[T], mp: usize, out: &mut [T]) {
    let mut total = [T::ZERO; GROUP];
    for r0 in (0..mp).step_by(C) {
        // v_g[r0..r0 + C] = sum_{col >= r0} U[r0.., col] e_g[col].
        let mut acc = [[T::ZERO; C]; GROUP];
        for (col, u) in ut.chunks_exact(mp).enumerate().skip(r0) {
            let Some(u) = u.get(r0..r0 + C) else { continue };
            let x = [rows[col], rows[mp + col], rows[2 * mp + col], rows[3 * mp + col]];
            for (a, &xg) in acc.iter_mut().zip(&x) {
                for (v, &uc) in a.iter_mut().zip(u) {
                    *v += uc * xg;
                }
            }
        }
        for (g, (a, t)) in acc.iter().zip(total.iter_mut()).enumerate() {
            let Some(eg) = rows.get(g * mp + r0..g * mp + r0 + C) else { continue };
            let mut dot = T::ZERO;
            for (v, x) in a.iter().zip(eg) {
                dot += *v * *x;
            }
            *t += dot;
        }
    }
    out.copy_from_slice(&total);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(cells: usize, m: usize, mp: usize) -> Vec<f64> {
        let mut e = vec![0.0; cells * mp];
        for j in 0..cells {
            for c in 0..m {
                e[j * mp + c] = ((j * 7 + c * 3) % 11) as f64 / 5.0 - 1.0;
            }
        }
        e
    }

    #[test]
    fn accumulate_is_the_weighted_gram_matrix_on_the_upper_triangle() {
        for m in [1, 5, 16, 21, 40] {
            let (cells, mp) = (9, padded(m));
            let e = rows(cells, m, mp);
            let w: Vec<f64> = (0..cells).map(|j| 0.5 + j as f64).collect();
            let we: Vec<f64> = e.iter().enumerate().map(|(i, x)| x * w[i / mp]).collect();
            let mut c = vec![0.0; mp * mp];
            accumulate(&e, &we, mp, &mut c);
            for r in 0..m {
                for col in r..m {
                    let direct: f64 = (0..cells).map(|j| w[j] * e[j * mp + r] * e[j * mp + col]).sum();
                    assert!((c[r * mp + col] - direct).abs() <= 1e-12 * (1.0 + direct.abs()), "m {m} ({r}, {col})");
                }
            }
        }
    }

    #[test]
    fn quadratic_is_e_s_e_for_a_symmetric_s() {
        for m in [1, 3, 16, 19, 33] {
            let (cells, mp) = (7, padded(m));
            let e = rows(cells, m, mp);
            let s_at = |r: usize, c: usize| 1.0 / (1.0 + r as f64 + c as f64);
            let mut ut = vec![0.0; mp * mp];
            for col in 0..m {
                for r in 0..=col {
                    ut[col * mp + r] = if r == col { s_at(r, r) } else { 2.0 * s_at(r, col) };
                }
            }
            let mut s = vec![0.0; cells];
            quadratic(&e, &ut, mp, &mut s);
            for j in 0..cells {
                let direct: f64 = (0..m)
                    .flat_map(|r| (0..m).map(move |c| (r, c)))
                    .map(|(r, c)| e[j * mp + r] * s_at(r, c) * e[j * mp + c])
                    .sum();
                assert!((s[j] - direct).abs() <= 1e-12 * (1.0 + direct.abs()), "m {m} cell {j}: {} vs {direct}", s[j]);
            }
        }
    }
}
