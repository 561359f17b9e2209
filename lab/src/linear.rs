//! Least squares by the normal equations, for the lab's linear fits (the offline text table, the
//! image-feature probe).

/// Solves `A X = R` for a symmetric positive definite `A` (`n x n`, row-major) by Cholesky;
/// `r` is `n x width`. `None` if `A` is not positive definite.
pub fn cholesky_solve(a: &[f64], r: &[f64], n: usize, width: usize) -> Option<Vec<f64>> {
    let mut l = a.to_vec();
    for j in 0..n {
        let mut diagonal = l[j * n + j];
        for k in 0..j {
            diagonal -= l[j * n + k] * l[j * n + k];
        }
        if diagonal <= 0.0 || !diagonal.is_finite() {
            return None;
        }
        let diagonal = diagonal.sqrt();
        l[j * n + j] = diagonal;
        for i in j + 1..n {
            let (row_i, row_j) = (&l[i * n..i * n + j], &l[j * n..j * n + j]);
            let value = l[i * n + j] - row_i.iter().zip(row_j).map(|(a, b)| a * b).sum::<f64>();
            l[i * n + j] = value / diagonal;
        }
    }
    let mut x = r.to_vec();
    for c in 0..width {
        for i in 0..n {
            let mut value = x[i * width + c];
            for k in 0..i {
                value -= l[i * n + k] * x[k * width + c];
            }
            x[i * width + c] = value / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut value = x[i * width + c];
            for k in i + 1..n {
                value -= l[k * n + i] * x[k * width + c];
            }
            x[i * width + c] = value / l[i * n + i];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_system_and_refuses_an_indefinite_one() {
        // A = [[4, 2], [2, 3]], X = [[1, 2], [-1, 0]] -> R = A X.
        let a = [4.0, 2.0, 2.0, 3.0];
        let r = [2.0, 8.0, -1.0, 4.0];
        let x = cholesky_solve(&a, &r, 2, 2).unwrap();
        for (got, want) in x.iter().zip([1.0, 2.0, -1.0, 0.0]) {
            assert!((got - want).abs() < 1e-12, "{x:?}");
        }
        assert!(cholesky_solve(&[1.0, 2.0, 2.0, 1.0], &[1.0, 1.0], 2, 1).is_none());
    }
}
