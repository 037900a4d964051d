//! Row-major f32 kernels: a wrapper over the packed product in `gemm.rs` for the batched
//! training passes, and a plain matrix-vector product for the per-frame path (m = 1 is where
//! GEMM's packing overhead would dominate).

use super::gemm::{sgemm, View};

/// `C (m x n) = op(A) (m x k) * op(B) (k x n) + beta * C`, all row-major. `a_t`: A is stored
/// k x m and used transposed; likewise `b_t`.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    a_t: bool,
    b: &[f32],
    b_t: bool,
    beta: f32,
    c: &mut [f32],
) {
    assert!(
        a.len() >= m * k && b.len() >= k * n && c.len() >= m * n,
        "gemm: slice too short"
    );
    let av = if a_t {
        View {
            data: a,
            rs: 1,
            cs: m,
        }
    } else {
        View {
            data: a,
            rs: k,
            cs: 1,
        }
    };
    let bv = if b_t {
        View {
            data: b,
            rs: 1,
            cs: k,
        }
    } else {
        View {
            data: b,
            rs: n,
            cs: 1,
        }
    };
    sgemm(m, k, n, av, bv, beta, c, n);
}

/// `y += x * W` for one row vector `x` (len k) and W stored k x n row-major.
pub fn vec_mat_acc(x: &[f32], w: &[f32], y: &mut [f32]) {
    let n = y.len();
    for (i, &xi) in x.iter().enumerate() {
        if xi == 0.0 {
            continue; // ReLU outputs are often exactly zero
        }
        let row = &w[i * n..(i + 1) * n];
        for (yj, wj) in y.iter_mut().zip(row) {
            *yj += xi * wj;
        }
    }
}

/// Adds `bias` to every row of the m x n matrix `c`.
pub fn add_bias_rows(c: &mut [f32], bias: &[f32]) {
    for row in c.chunks_exact_mut(bias.len()) {
        for (v, b) in row.iter_mut().zip(bias) {
            *v += b;
        }
    }
}

/// `acc += column sums of the m x n matrix c`.
pub fn col_sums_acc(c: &[f32], acc: &mut [f32]) {
    for row in c.chunks_exact(acc.len()) {
        for (a, v) in acc.iter_mut().zip(row) {
            *a += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gemm_matches_naive_in_every_transpose() {
        let (m, k, n) = (3, 4, 5);
        let a: Vec<f32> = (0..m * k).map(|i| i as f32 * 0.1 - 0.3).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.37).sin()).collect();
        let at: Vec<f32> = (0..k * m).map(|i| a[(i % m) * k + i / m]).collect();
        let bt: Vec<f32> = (0..n * k).map(|i| b[(i % k) * n + i / k]).collect();
        let mut want = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                want[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        for (aa, a_t) in [(&a, false), (&at, true)] {
            for (bb, b_t) in [(&b, false), (&bt, true)] {
                let mut c = vec![1.0f32; m * n];
                gemm(m, k, n, aa, a_t, bb, b_t, 1.0, &mut c);
                for (x, w) in c.iter().zip(&want) {
                    assert!((x - (w + 1.0)).abs() < 1e-5);
                }
            }
        }
        let mut y = vec![0.0f32; n];
        vec_mat_acc(&a[..k], &b, &mut y);
        for j in 0..n {
            assert!((y[j] - want[j]).abs() < 1e-5);
        }
    }
}
