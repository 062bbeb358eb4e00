//! Eigenvalues of a small dense real matrix: balancing, then nalgebra's real Schur form.

use nalgebra::{Complex, DMatrix, Schur};

/// Balances `a` in place by an exact diagonal similarity `D⁻¹ A D` with powers of two
/// (Parlett & Reinsch, as LAPACK's `gebal`): rows and columns of very different scale — metres
/// next to newtons times `k_e` — get comparable norms, so the eigenvalues lose less accuracy.
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    let mut converged = false;
    while !converged {
        converged = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                c2 *= 2.0;
                r2 /= 2.0;
                f *= 2.0;
            }
            while c2 >= r2 * 2.0 {
                c2 /= 2.0;
                r2 *= 2.0;
                f /= 2.0;
            }
            if (c2 + r2) < 0.95 * (c + r) {
                converged = false;
                a.row_mut(i).scale_mut(1.0 / f);
                a.column_mut(i).scale_mut(f);
            }
        }
    }
}

/// The eigenvalues of the square matrix `a`.
///
/// # Panics
/// If `a` is not square, has non-finite entries, or the QR iteration does not converge (it has
/// not on any period map tried).
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    assert!(a.is_square(), "eigenvalues of a non-square matrix");
    assert!(a.iter().all(|v| v.is_finite()), "non-finite matrix entry");
    let mut b = a.clone();
    balance(&mut b);
    let n = b.nrows();
    let schur = Schur::try_new(b.clone(), f64::EPSILON, 1000 * n.max(1))
        .or_else(|| Schur::try_new(b.transpose(), f64::EPSILON, 1000 * n.max(1)))
        .expect("the real Schur decomposition did not converge");
    schur.complex_eigenvalues().iter().copied().collect()
}

/// The spectral radius `ρ(A) = max |λ_i|` (0 for an empty matrix). A matrix with a non-finite
/// entry — a period map whose run overflowed within one period — has `ρ = ∞`.
pub fn spectral_radius(a: &DMatrix<f64>) -> f64 {
    if !a.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    eigenvalues(a).iter().map(|l| l.norm()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_eigenvalues_of_a_badly_scaled_companion_matrix() {
        // Roots 0.9 ± 0.1i and 1e-3, with rows scaled by 1e6 and columns by 1e-6.
        let c = DMatrix::from_row_slice(
            3,
            3,
            &[1.801, -0.8218, 0.00082, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        );
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e6, 1.0, 1e-6]));
        let a = &d * c * d.try_inverse().unwrap();
        let rho = spectral_radius(&a);
        assert!((rho - 0.82f64.sqrt()).abs() < 1e-12, "ρ = {rho}");
        let mut inf = a.clone();
        inf[(0, 0)] = f64::NAN;
        assert_eq!(spectral_radius(&inf), f64::INFINITY);
    }
}
