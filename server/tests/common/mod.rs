//! Helpers shared by the test files.

pub use handwheel::numerics::Lcg;

use handwheel::control::qp::DenseQp;
use handwheel::model::MAX_MUSCLES;

/// The least shortfall of muscle forces in `[lower_n, upper_n]` (N) at moment arms
/// `moment_arms` (first `n` muscles): the reserves `tau - R f` of least norm, by an
/// independent QP in forces (clarabel) that minimises only `|tau_res|^2`.
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn least_shortfall(
    moment_arms: &[[f64; MAX_MUSCLES]; 3],
    n: usize,
    lower_n: &[f64],
    upper_n: &[f64],
    tau: &[f64; 3],
) -> [f64; 3] {
    let mut qp = DenseQp::new(n + 3, 3, 2 * n);
    for row in 0..3 + 2 * n {
        for col in 0..n + 3 {
            qp.set_a(row, col, 0.0);
        }
    }
    for i in 0..n {
        qp.set_p(i, i, 0.0);
        qp.set_a(3 + i, i, -1.0);
        qp.set_b(3 + i, -lower_n[i]);
        qp.set_a(3 + n + i, i, 1.0);
        qp.set_b(3 + n + i, upper_n[i]);
        for j in 0..3 {
            qp.set_a(j, i, moment_arms[j][i]);
        }
    }
    for j in 0..3 {
        qp.set_a(j, n + j, 1.0);
        qp.set_b(j, tau[j]);
    }
    let (x, _) = qp.solve().unwrap();
    [x[n], x[n + 1], x[n + 2]]
}
