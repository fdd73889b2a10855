//! A specialised solver for torque sharing (Eq. 3-5): a strictly convex QP in the three
//! joint torques with box limits,
//!
//! `min 1/2 x^T P x + c^T x  s.t.  -L <= x <= L`.
//!
//! The unconstrained minimiser `x = -P^-1 c` is tried first (the limits of 70-90 N m are
//! far from the torques of steering); if it leaves the box, every active set (each
//! variable free, at its lower or at its upper limit: 27) is solved and the one meeting
//! the KKT conditions, unique for a strictly convex problem, is returned.

use crate::math::{Mat3, Vec3};
use crate::numerics::{Bound, SolverSettings};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxQpSolution {
    pub x: Vec3,
    /// Multipliers of `x <= L` (positive at the upper limit) and `-x <= L` (at the lower).
    pub upper: Vec3,
    pub lower: Vec3,
}

/// `None` if P is not positive definite (the caller falls back to the reference solver).
pub fn solve_box_qp3(p: &Mat3, c: &Vec3, limits: &Vec3) -> Option<BoxQpSolution> {
    let chol = p.cholesky()?;
    let x = chol.solve(&(-c));
    let tol = SolverSettings::DEFAULT.box_qp.kkt_tol;
    if (0..3).all(|j| x[j].abs() <= limits[j] * (1.0 + tol)) {
        return Some(BoxQpSolution {
            x,
            upper: Vec3::zeros(),
            lower: Vec3::zeros(),
        });
    }
    // Every active set, the free ones first: Upper is x_j = +L_j, Lower is x_j = -L_j.
    for code in 0..27usize {
        let state = [code % 3, (code / 3) % 3, code / 9].map(|k| Bound::ALL[k]);
        let mut x = Vec3::zeros();
        for j in 0..3 {
            x[j] = match state[j] {
                Bound::Upper => limits[j],
                Bound::Lower => -limits[j],
                Bound::Free => 0.0,
            };
        }
        if state.contains(&Bound::Free) {
            // Rows of free variables: (P x + c)_i = 0; rows of bound ones: x_j = bound.
            let mut m = Mat3::zeros();
            let mut rhs = Vec3::zeros();
            for i in 0..3 {
                if state[i] == Bound::Free {
                    for k in 0..3 {
                        m[(i, k)] = p[(i, k)];
                    }
                    rhs[i] = -c[i];
                } else {
                    m[(i, i)] = 1.0;
                    rhs[i] = x[i];
                }
            }
            x = m.lu().solve(&rhs)?;
        }
        let grad = p * x + c;
        let mut ok = true;
        let (mut upper, mut lower) = (Vec3::zeros(), Vec3::zeros());
        for j in 0..3 {
            match state[j] {
                Bound::Free => ok &= x[j].abs() <= limits[j] * (1.0 + tol),
                // At +L the gradient must point inward: grad_j <= 0, multiplier -grad_j.
                Bound::Upper => {
                    upper[j] = -grad[j];
                    ok &= grad[j] <= tol * (1.0 + grad[j].abs());
                }
                Bound::Lower => {
                    lower[j] = grad[j];
                    ok &= grad[j] >= -tol * (1.0 + grad[j].abs());
                }
            }
        }
        if ok {
            return Some(BoxQpSolution { x, upper, lower });
        }
    }
    None
}
