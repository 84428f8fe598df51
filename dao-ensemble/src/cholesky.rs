//! The `m x m` algebra of one evaluation, in `f64` whatever the evaluation's precision: the
//! Cholesky factorisation of `C`, its inverse, and the products `trace(Q C^-1)` and
//! `S = C^-1 Q C^-1` (docs/math.md section 7, "The filter in m x m" and "The gradient"). It is `O(m^3)` once per evaluation,
//! against `O(K n m^2)` for the sums over cells, so it costs nothing to do it in double.

use crate::error::{Error, Result};

/// The lower Cholesky factor `L` (`C = L L^T`, `m x m` row-major, zero above the diagonal) of
/// the symmetric positive definite `c` (only its upper triangle is read).
///
/// # Errors
///
/// [`Error::NotPositiveDefinite`] naming the first pivot that is not positive and finite.
pub fn factor(c: &[f64], m: usize) -> Result<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut sum = c[j * m + i];
            for k in 0..j {
                sum -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if !(sum > 0.0 && sum.is_finite()) {
                    return Err(Error::NotPositiveDefinite { pivot: i });
                }
                l[i * m + i] = sum.sqrt();
            } else {
                l[i * m + j] = sum / l[j * m + j];
            }
        }
    }
    Ok(l)
}

/// `x = C^-1 b` from the factor `l` of [`factor`] (`b` of length `m`; two triangular solves).
pub fn solve(l: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut y = vec![0.0; m];
    for i in 0..m {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i * m + k] * y[k];
        }
        y[i] = sum / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut sum = y[i];
        for k in i + 1..m {
            sum -= l[k * m + i] * y[k];
        }
        y[i] = sum / l[i * m + i];
    }
    y
}

/// The inverse of the symmetric positive definite `c` (`m x m`, row-major; only the upper
/// triangle is read), row-major and symmetric.
///
/// # Errors
///
/// [`Error::NotPositiveDefinite`] naming the first pivot that is not positive and finite.
pub fn inverse(c: &[f64], m: usize) -> Result<Vec<f64>> {
    let l = factor(c, m)?;
    // L^-1 (lower triangular), by forward substitution on the identity.
    let mut li = vec![0.0; m * m];
    for col in 0..m {
        for i in col..m {
            let mut sum = if i == col { 1.0 } else { 0.0 };
            for k in col..i {
                sum -= l[i * m + k] * li[k * m + col];
            }
            li[i * m + col] = sum / l[i * m + i];
        }
    }
    // C^-1 = L^-T L^-1: entry (r, c) = sum_{k >= max(r, c)} Li[k][r] Li[k][c].
    let mut inv = vec![0.0; m * m];
    for r in 0..m {
        for col in r..m {
            let mut sum = 0.0;
            for k in col..m {
                sum += li[k * m + r] * li[k * m + col];
            }
            inv[r * m + col] = sum;
            inv[col * m + r] = sum;
        }
    }
    Ok(inv)
}

/// `trace(A B) = sum_rc A_rc B_cr` for `m x m` row-major matrices.
pub fn trace_of_product(a: &[f64], b: &[f64], m: usize) -> f64 {
    let mut t = 0.0;
    for r in 0..m {
        for c in 0..m {
            t += a[r * m + c] * b[c * m + r];
        }
    }
    t
}

/// `A B` for `m x m` row-major matrices.
pub fn product(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * m];
    for r in 0..m {
        for k in 0..m {
            let x = a[r * m + k];
            for c in 0..m {
                out[r * m + c] += x * b[k * m + c];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_the_identity() {
        let m = 6;
        let mut c = vec![0.0; m * m];
        for r in 0..m {
            for k in 0..m {
                c[r * m + k] = 1.0 / (1.0 + r as f64 + k as f64) + if r == k { 2.0 } else { 0.0 };
            }
        }
        let inv = inverse(&c, m).expect("definite");
        let id = product(&c, &inv, m);
        for r in 0..m {
            for k in 0..m {
                let want = if r == k { 1.0 } else { 0.0 };
                assert!((id[r * m + k] - want).abs() < 1e-13);
            }
        }
        assert!((trace_of_product(&c, &inv, m) - m as f64).abs() < 1e-12);
        let b: Vec<f64> = (0..m).map(|i| 1.0 - i as f64 * 0.3).collect();
        let x = solve(&factor(&c, m).expect("definite"), &b, m);
        for r in 0..m {
            let cx: f64 = (0..m).map(|k| c[r * m + k] * x[k]).sum();
            assert!((cx - b[r]).abs() < 1e-13, "row {r}: {cx} vs {}", b[r]);
        }
    }

    #[test]
    fn an_indefinite_matrix_is_reported() {
        assert_eq!(inverse(&[1.0, 2.0, 2.0, 1.0], 2), Err(Error::NotPositiveDefinite { pivot: 1 }));
    }
}
