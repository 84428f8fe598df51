//! A seeded prior ensemble: `N` Gaussian random fields with a squared-exponential correlation,
//! turned into the anomaly factor `Z0` of docs/math.md section 7
//! (`Z0 = (X0 - mean) / sqrt(N - 1)`, so `Z0 Z0^T` is the sample covariance).
//!
//! Each field is white noise convolved with a separable Gaussian kernel of standard deviation
//! `L / sqrt(2)` in each direction. Two such kernels convolve to one of standard deviation `L`,
//! so the field's correlation between points a distance `d` apart is `exp(-d² / (2 L²))` (up to
//! the sampling of the kernel on the grid, negligible once `L / sqrt(2)` is a cell or more, and
//! its truncation at four standard deviations). The noise is drawn on a grid padded by the
//! kernel's radius on every side, so the edge cells see as much noise as the inner ones and
//! have the same variance. Every field is scaled so its point variance is exactly `variance`
//! in expectation.
//!
//! The random numbers come from a small generator written here (xoshiro256** seeded through
//! SplitMix64, normals by Box-Muller), so the same seed gives the same bits on every platform
//! and no dependency is needed. All arithmetic is in `f64`; the factor is rounded to `T` once.

use dao_core::Real;

use crate::error::{Error, Result};

/// The kernel is cut at this many of its standard deviations (the weight there is
/// `exp(-8) = 3.4e-4` of the centre's).
const KERNEL_RADIUS_SIGMAS: f64 = 4.0;

/// The largest kernel radius, in cells, the prior accepts (a correlation length of hundreds of
/// thousands of cells is a unit mistake, and its padded noise would not fit in memory).
pub const MAX_KERNEL_RADIUS: usize = 1 << 16;

/// The kernel radius, in cells, of a prior of correlation `length` on a grid of spacing `h`
/// (both length units): `ceil(4 length / (sqrt(2) h))`; each side of the noise field is padded
/// by it. `inf` or NaN for values that overflow.
pub fn kernel_radius(length: f64, h: f64) -> f64 {
    radius_in_cells(length / core::f64::consts::SQRT_2 / h)
}

/// The radius of a kernel of standard deviation `s` cells.
fn radius_in_cells(s: f64) -> f64 {
    (KERNEL_RADIUS_SIGMAS * s).ceil()
}

/// The anomaly factor `Z0` (`n x members`, row-major: `z0[j * members + c]`, cells in the
/// grid's order `j = iy * nx + ix`) of `members` random fields on an `nx x ny` grid of spacing
/// `[hx, hy]` (length units), each with point variance `variance` (field units²) and
/// correlation `exp(-d² / (2 length²))` at distance `d` (`length` in the spacing's units).
///
/// The fields `X` are drawn from `seed` (the same seed gives the same factor), then
/// `Z0 = (X - row mean) / sqrt(members - 1)`: each row of `Z0` sums to zero and `Z0 Z0^T` is
/// the sample covariance, whose diagonal ([`ensemble_variance`]) is near `variance`.
///
/// Memory: the factor plus one padded noise field of `(nx + 2 rx) * (ny + 2 ry)` values, with
/// `r = ceil(4 length / (sqrt(2) h))` cells in each direction.
///
/// # Errors
///
/// [`Error::Shape`] for an empty grid or sizes that overflow; [`Error::TooFewMembers`] for
/// `members < 2`; [`Error::Parameter`] for a spacing, variance or length that is not finite
/// and positive, or a length so large against the spacing that the kernel would be wider
/// than 65536 cells.
pub fn gaussian_prior<T: Real>(
    nx: usize,
    ny: usize,
    spacing: [f64; 2],
    members: usize,
    variance: f64,
    length: f64,
    seed: u64,
) -> Result<Vec<T>> {
    if members < 2 {
        checked_prior(nx, ny, spacing, variance, length)?;
        return Err(Error::TooFewMembers { got: members });
    }
    let x = gaussian_fields(nx, ny, spacing, members, variance, length, seed)?;
    let norm = 1.0 / ((members - 1) as f64).sqrt();
    let mut z0 = Vec::with_capacity(x.len());
    for row in x.chunks_exact(members) {
        let mean = row.iter().sum::<f64>() / members as f64;
        z0.extend(row.iter().map(|v| T::of_f64((v - mean) * norm)));
    }
    Ok(z0)
}

/// `count` independent random fields `X` (`n x count`, row-major: `x[j * count + c]`) drawn from
/// the zero-mean Gaussian of [`gaussian_prior`] (point variance `variance`, correlation
/// `exp(-d² / (2 length²))`) with `seed`: the fields [`gaussian_prior`] centres, uncentred, so
/// each column is one draw (a mission's true field is one). The same seed and `count` give
/// the same fields; the first columns of a larger `count` are not the same draws.
///
/// # Errors
///
/// As [`gaussian_prior`], with [`Error::TooFewMembers`] for `count = 0`.
pub fn gaussian_fields(
    nx: usize,
    ny: usize,
    spacing: [f64; 2],
    count: usize,
    variance: f64,
    length: f64,
    seed: u64,
) -> Result<Vec<f64>> {
    let cells = checked_prior(nx, ny, spacing, variance, length)?;
    let members = count;
    if members == 0 {
        return Err(Error::TooFewMembers { got: 0 });
    }
    let entries = cells.checked_mul(members).ok_or(Error::Shape {
        what: "prior cells x members",
        expected: usize::MAX,
        got: members,
    })?;
    let sigma = length / core::f64::consts::SQRT_2;
    let wx = kernel(sigma / spacing[0])?;
    let wy = kernel(sigma / spacing[1])?;
    let (rx, ry) = (wx.len() / 2, wy.len() / 2);
    // The point variance of unit white noise through the two kernels.
    let gain: f64 = wx.iter().map(|w| w * w).sum::<f64>() * wy.iter().map(|w| w * w).sum::<f64>();
    let scale = (variance / gain).sqrt();

    let (px, py) = (nx + 2 * rx, ny + 2 * ry);
    let padded =
        px.checked_mul(py).ok_or(Error::Shape { what: "padded noise cells", expected: usize::MAX, got: px })?;
    let mut noise = vec![0.0; padded];
    // The noise after the x pass: `ny + 2 ry` rows of `nx`.
    let mut along_x = vec![0.0; py * nx];
    let mut x = vec![0.0; entries];
    let mut normals = Normals::new(seed);
    for c in 0..members {
        noise.iter_mut().for_each(|v| *v = normals.next());
        for (iy, out_row) in along_x.chunks_exact_mut(nx).enumerate() {
            let row = noise.get(iy * px..(iy + 1) * px).unwrap_or(&[]);
            for (ix, o) in out_row.iter_mut().enumerate() {
                *o = row.get(ix..ix + wx.len()).unwrap_or(&[]).iter().zip(&wx).map(|(a, w)| a * w).sum();
            }
        }
        for iy in 0..ny {
            for ix in 0..nx {
                let value: f64 =
                    wy.iter().enumerate().map(|(t, w)| w * along_x.get((iy + t) * nx + ix).unwrap_or(&0.0)).sum();
                if let Some(slot) = x.get_mut((iy * nx + ix) * members + c) {
                    *slot = scale * value;
                }
            }
        }
    }
    Ok(x)
}

/// Eigenvalues of the prior's covariance below this fraction of the largest are dropped by
/// [`covariance_factor`] (they are at the level of the eigen-solver's rounding).
pub const COVARIANCE_TOLERANCE: f64 = 1e-14;

/// The covariance `P0` that [`gaussian_prior`]'s fields are drawn from, as an exact factor
/// `Z0` (`n x r`, row-major, `z0[j * r + c]`) with `Z0 Z0^T = P0` to rounding; returns `(Z0, r)`.
///
/// A field is `scale (Wy (x) Wx) xi` for white noise `xi` on the padded grid, so
/// `P0 = variance (Py (x) Px)` with `Px[a][b] = acf_x(|a - b|) / acf_x(0)`, `acf_x` the
/// autocorrelation of the sampled kernel along x (and the same along y): separable, so it is
/// factored from the eigenvectors of the two small Toeplitz matrices,
/// `Z0 = sqrt(variance) (Uy Ly^(1/2)) (x) (Ux Lx^(1/2))`, keeping the products of eigenvalues
/// above [`COVARIANCE_TOLERANCE`] of the largest. A smooth prior keeps far fewer than `n`
/// columns. Memory: `n r` numbers.
///
/// # Errors
///
/// As [`gaussian_prior`] for the grid, spacing, variance and length; [`Error::Parameter`] if
/// an eigen-decomposition fails to converge.
pub fn covariance_factor(
    nx: usize,
    ny: usize,
    spacing: [f64; 2],
    variance: f64,
    length: f64,
) -> Result<(Vec<f64>, usize)> {
    let cells = checked_prior(nx, ny, spacing, variance, length)?;
    let sigma = length / core::f64::consts::SQRT_2;
    let x = axis_factor(nx, &kernel(sigma / spacing[0])?)?;
    let y = axis_factor(ny, &kernel(sigma / spacing[1])?)?;
    let largest = x.iter().map(|p| p.0).fold(0.0, f64::max) * y.iter().map(|p| p.0).fold(0.0, f64::max);
    let mut kept = Vec::new();
    for (qy, (ly, _)) in y.iter().enumerate() {
        for (qx, (lx, _)) in x.iter().enumerate() {
            if ly * lx > COVARIANCE_TOLERANCE * largest {
                kept.push((qy, qx));
            }
        }
    }
    let r = kept.len();
    let root = variance.sqrt();
    let mut z0 = vec![0.0; cells * r];
    for iy in 0..ny {
        for ix in 0..nx {
            let row = &mut z0[(iy * nx + ix) * r..(iy * nx + ix + 1) * r];
            for (slot, &(qy, qx)) in row.iter_mut().zip(&kept) {
                *slot = root * y[qy].1[iy] * x[qx].1[ix];
            }
        }
    }
    Ok((z0, r))
}

/// The cells of an `nx x ny` grid, once the grid, its spacing and the prior's variance and
/// length are known to be usable.
fn checked_prior(nx: usize, ny: usize, spacing: [f64; 2], variance: f64, length: f64) -> Result<usize> {
    let cells = nx.checked_mul(ny).ok_or(Error::Shape { what: "grid cells nx * ny", expected: usize::MAX, got: nx })?;
    if cells == 0 {
        return Err(Error::Shape { what: "grid cells nx * ny", expected: 1, got: 0 });
    }
    for (what, value) in [
        ("grid spacing hx", spacing[0]),
        ("grid spacing hy", spacing[1]),
        ("prior variance", variance),
        ("prior correlation length", length),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::Parameter { what, value });
        }
    }
    Ok(cells)
}

/// The eigenpairs `(lambda, sqrt(lambda) u)` (positive `lambda` only) of the `n x n` Toeplitz
/// correlation of the noise through `weights` along one axis.
fn axis_factor(n: usize, weights: &[f64]) -> Result<Vec<(f64, Vec<f64>)>> {
    let acf = |d: usize| -> f64 { weights.iter().zip(weights.iter().skip(d)).map(|(a, b)| a * b).sum() };
    let at_zero = acf(0);
    let lags: Vec<f64> = (0..n).map(|d| acf(d) / at_zero).collect();
    let p = faer::Mat::<f64>::from_fn(n, n, |a, b| lags[a.abs_diff(b)]);
    let eigen = p.self_adjoint_eigen(faer::Side::Lower).map_err(|_| Error::Parameter {
        what: "prior covariance eigen-decomposition (no convergence)",
        value: n as f64,
    })?;
    let (u, s) = (eigen.U(), eigen.S().column_vector());
    Ok((0..n)
        .filter(|&q| s[q] > 0.0)
        .map(|q| {
            let root = s[q].sqrt();
            (s[q], (0..n).map(|a| root * u[(a, q)]).collect())
        })
        .collect())
}

/// The diagonal of `Z Z^T` (length `len / members`): the variance each cell has in the
/// row-major `n x members` factor `z` (`z[j * members + c]`), in field units², accumulated in
/// `f64`. For `members == 0` the result is empty; entries past the last whole row are ignored.
pub fn ensemble_variance<T: Real>(z: &[T], members: usize) -> Vec<f64> {
    if members == 0 {
        return Vec::new();
    }
    z.chunks_exact(members).map(|row| row.iter().map(|v| v.as_f64() * v.as_f64()).sum()).collect()
}

/// The sampled Gaussian `exp(-i² / (2 s²))`, `i = -r..=r`, `r = ceil(4 s)` (s in cells).
fn kernel(s: f64) -> Result<Vec<f64>> {
    let radius = radius_in_cells(s);
    if radius.is_nan() || radius > MAX_KERNEL_RADIUS as f64 {
        return Err(Error::Parameter {
            what: "prior correlation length in cells (kernel radius at most 65536)",
            value: s,
        });
    }
    // A non-negative integer no larger than MAX_KERNEL_RADIUS here.
    let r = radius as usize;
    Ok((0..=2 * r)
        .map(|i| {
            let d = i as f64 - r as f64;
            (-d * d / (2.0 * s * s)).exp()
        })
        .collect())
}

/// Standard normal numbers from xoshiro256** (seeded by SplitMix64) and Box-Muller.
struct Normals {
    state: [u64; 4],
    spare: Option<f64>,
}

impl Normals {
    fn new(seed: u64) -> Self {
        let mut s = seed;
        let mut splitmix = || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        // SplitMix64 never yields four zeros in a row, so the state is never all zero.
        Self { state: [splitmix(), splitmix(), splitmix(), splitmix()], spare: None }
    }

    fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let out = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }

    /// Uniform on `(0, 1]` with 53 random bits.
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let radius = (-2.0 * self.uniform().ln()).sqrt();
        let (sin, cos) = (core::f64::consts::TAU * self.uniform()).sin_cos();
        self.spare = Some(radius * sin);
        radius * cos
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_covariance_factor_is_the_generators_covariance() {
        let (nx, ny, spacing, variance, length) = (7, 5, [1.0, 1.3], 2.5, 1.7);
        let (z0, r) = covariance_factor(nx, ny, spacing, variance, length).unwrap();
        let n = nx * ny;
        // The generator written out as a dense map W from the padded noise to the cells (the
        // x pass then the y pass of `gaussian_prior`), P = variance W W^T / gain.
        let sigma = length / core::f64::consts::SQRT_2;
        let (wx, wy) = (kernel(sigma / spacing[0]).unwrap(), kernel(sigma / spacing[1]).unwrap());
        let px = nx + wx.len() - 1;
        let padded = px * (ny + wy.len() - 1);
        let mut w = vec![0.0; n * padded];
        for iy in 0..ny {
            for ix in 0..nx {
                for (b, wb) in wy.iter().enumerate() {
                    for (a, wa) in wx.iter().enumerate() {
                        w[(iy * nx + ix) * padded + (iy + b) * px + ix + a] += wa * wb;
                    }
                }
            }
        }
        let gain: f64 = wx.iter().map(|v| v * v).sum::<f64>() * wy.iter().map(|v| v * v).sum::<f64>();
        let mut worst = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let p: f64 = (0..padded).map(|q| w[i * padded + q] * w[j * padded + q]).sum::<f64>() * variance / gain;
                let zz: f64 = (0..r).map(|c| z0[i * r + c] * z0[j * r + c]).sum();
                worst = worst.max((p - zz).abs() / variance);
            }
        }
        assert!(worst < 1e-12, "Z0 Z0^T vs the generator's covariance: {worst:e} (r = {r} of {n})");
        // And against the fields themselves: the sample covariance of 4,000 members (standard
        // error about 1/sqrt(4000) of the variance, so 0.1 is more than 6 of them).
        let members = 4000;
        let sample = gaussian_prior::<f64>(nx, ny, spacing, members, variance, length, 3).unwrap();
        let mut worst = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..members).map(|c| sample[i * members + c] * sample[j * members + c]).sum();
                let zz: f64 = (0..r).map(|c| z0[i * r + c] * z0[j * r + c]).sum();
                worst = worst.max((s - zz).abs() / variance);
            }
        }
        assert!(worst < 0.1, "sample covariance vs Z0 Z0^T: {worst}");
    }

    /// The sample correlation of cells `a` and `b` in the anomaly factor `z`.
    fn correlation(z: &[f64], m: usize, a: usize, b: usize) -> f64 {
        let (ra, rb) = (&z[a * m..(a + 1) * m], &z[b * m..(b + 1) * m]);
        let dot: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
        let na: f64 = ra.iter().map(|x| x * x).sum();
        let nb: f64 = rb.iter().map(|x| x * x).sum();
        dot / (na * nb).sqrt()
    }

    #[test]
    fn seeded_and_reproducible() {
        let a = gaussian_prior::<f64>(7, 5, [1.0, 1.0], 6, 2.0, 2.0, 42).expect("valid");
        let b = gaussian_prior::<f64>(7, 5, [1.0, 1.0], 6, 2.0, 2.0, 42).expect("valid");
        let c = gaussian_prior::<f64>(7, 5, [1.0, 1.0], 6, 2.0, 2.0, 43).expect("valid");
        assert_eq!(a.len(), 35 * 6);
        assert_eq!(a, b);
        assert!(a.iter().zip(&c).all(|(x, y)| x != y), "another seed gives other numbers everywhere");
        // f32 is the f64 factor rounded.
        let f = gaussian_prior::<f32>(7, 5, [1.0, 1.0], 6, 2.0, 2.0, 42).expect("valid");
        assert!(f.iter().zip(&a).all(|(x, y)| *x == *y as f32));
    }

    #[test]
    fn rows_sum_to_zero() {
        let m = 9;
        let z = gaussian_prior::<f64>(6, 4, [0.5, 2.0], m, 3.0, 1.5, 7).expect("valid");
        for (j, row) in z.chunks_exact(m).enumerate() {
            let sum: f64 = row.iter().sum();
            let size: f64 = row.iter().map(|v| v.abs()).sum();
            assert!(sum.abs() <= 1e-14 * size, "cell {j}: {sum}");
        }
    }

    #[test]
    fn point_variance_is_near_the_given_one() {
        // The sample variance of N Gaussian values has relative standard deviation
        // sqrt(2 / (N - 1)) = 0.032 for N = 2000; every cell within 5 of those (0.16) fails by
        // chance with probability 6e-7 per cell.
        let (nx, ny, m, variance) = (6, 5, 2000, 2.5);
        let z = gaussian_prior::<f64>(nx, ny, [1.0, 0.7], m, variance, 2.0, 11).expect("valid");
        let tolerance = 5.0 * (2.0 / (m as f64 - 1.0)).sqrt();
        for (j, v) in ensemble_variance(&z, m).iter().enumerate() {
            assert!((v / variance - 1.0).abs() <= tolerance, "cell {j}: {v} vs {variance}");
        }
        // Corner cells (where an unpadded convolution would be damped) are no different.
        let corners = ensemble_variance(&z, m);
        assert!((corners[0] / variance - 1.0).abs() <= tolerance);
        assert!((corners[nx * ny - 1] / variance - 1.0).abs() <= tolerance);
    }

    #[test]
    fn correlation_at_one_length_is_exp_minus_half() {
        // Spacing 0.5 x 1.5 and L = 3: lag L is 6 cells along x and 2 along y. The sample
        // correlation of N pairs has standard deviation about (1 - rho²) / sqrt(N) = 0.010 for
        // rho = exp(-1/2), N = 4000; the average over pairs is no less precise than one pair,
        // so 5 standard deviations (0.05) is the tolerance; the kernel's sampling and
        // truncation add less than 1e-3.
        let (nx, ny, m, length) = (30, 8, 4000, 3.0);
        let z = gaussian_prior::<f64>(nx, ny, [0.5, 1.5], m, 1.0, length, 5).expect("valid");
        let expected = (-0.5_f64).exp();
        let tolerance = 5.0 * (1.0 - expected * expected) / (m as f64).sqrt();
        let (mut along_x, mut along_y) = (Vec::new(), Vec::new());
        for iy in 0..ny {
            for ix in 0..nx {
                let j = iy * nx + ix;
                if ix + 6 < nx {
                    along_x.push(correlation(&z, m, j, j + 6));
                }
                if iy + 2 < ny {
                    along_y.push(correlation(&z, m, j, j + 2 * nx));
                }
            }
        }
        for (axis, r) in [("x", along_x), ("y", along_y)] {
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            assert!((mean - expected).abs() <= tolerance, "lag L along {axis}: {mean} vs {expected}");
        }
        // Far apart (lag 4 L along x: exp(-8) = 3e-4) the fields are nearly independent.
        let far = correlation(&z, m, 0, 24);
        assert!(far.abs() <= 5.0 / (m as f64).sqrt(), "{far}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(matches!(gaussian_prior::<f64>(0, 3, [1.0, 1.0], 4, 1.0, 1.0, 0), Err(Error::Shape { .. })));
        assert_eq!(gaussian_prior::<f64>(3, 3, [1.0, 1.0], 1, 1.0, 1.0, 0), Err(Error::TooFewMembers { got: 1 }));
        assert!(matches!(
            gaussian_prior::<f64>(3, 3, [1.0, -1.0], 4, 1.0, 1.0, 0),
            Err(Error::Parameter { what: "grid spacing hy", .. })
        ));
        assert!(matches!(
            gaussian_prior::<f64>(3, 3, [1.0, 1.0], 4, 0.0, 1.0, 0),
            Err(Error::Parameter { what: "prior variance", .. })
        ));
        assert!(matches!(
            gaussian_prior::<f64>(3, 3, [1.0, 1.0], 4, 1.0, f64::NAN, 0),
            Err(Error::Parameter { what: "prior correlation length", .. })
        ));
        assert!(matches!(gaussian_prior::<f64>(3, 3, [1e-9, 1.0], 4, 1.0, 1.0, 0), Err(Error::Parameter { .. })));
        assert_eq!(ensemble_variance::<f64>(&[1.0, 2.0, 3.0], 0), Vec::<f64>::new());
        assert_eq!(ensemble_variance::<f64>(&[1.0, 2.0, 3.0, 4.0, 5.0], 2), vec![5.0, 25.0]);
    }
}
