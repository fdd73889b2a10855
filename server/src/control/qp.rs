//! The one small interface behind which the quadratic programmes are solved: a convex QP
//! with dense, fixed-pattern data, solved by `clarabel` (interior point). The solver is
//! built once per problem shape and its data overwritten in place at every solve.
//!
//! `min 1/2 x^T P x + c^T x  s.t.  A_eq x = b_eq,  A_in x <= b_in`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A dense QP of fixed size, P given by its upper triangle.
pub struct DenseQp {
    n: usize,
    n_eq: usize,
    n_in: usize,
    solver: DefaultSolver<f64>,
    /// Nonzeros of P's upper triangle, column-major (column j holds rows 0..=j).
    p_values: Vec<f64>,
    /// Nonzeros of A = [A_eq; A_in], column-major.
    a_values: Vec<f64>,
    c: Vec<f64>,
    b: Vec<f64>,
}

/// Why a QP has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpFailure {
    Infeasible,
    Unbounded,
    NotConverged,
}

impl std::fmt::Display for QpFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            QpFailure::Infeasible => "the constraints cannot all hold (primal infeasible)",
            QpFailure::Unbounded => "the objective is unbounded (dual infeasible)",
            QpFailure::NotConverged => "the solver did not converge",
        })
    }
}

fn dense_upper_csc(n: usize, values: &[f64]) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, values.to_vec())
}

fn dense_csc(m: usize, n: usize, values: &[f64]) -> CscMatrix<f64> {
    let colptr = (0..=n).map(|j| j * m).collect();
    let rowval = (0..n).flat_map(|_| 0..m).collect();
    CscMatrix::new(m, n, colptr, rowval, values.to_vec())
}

impl DenseQp {
    /// A QP with `n` variables, `n_eq` equalities and `n_in` inequalities, initialised
    /// with a positive-definite placeholder (every entry of P's and A's pattern is kept,
    /// so later data fit it).
    pub fn new(n: usize, n_eq: usize, n_in: usize) -> Self {
        let m = n_eq + n_in;
        let mut p_values = vec![0.0; n * (n + 1) / 2];
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                p_values[k] = if i == j { 1.0 } else { 0.0 };
                k += 1;
            }
        }
        let a_values = vec![1.0; m * n];
        let c = vec![0.0; n];
        let b = vec![1.0; m];
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            // Tighter than the defaults (1e-8): reserve actuators make objectives of 1e9
            // beside muscle costs of order 1, and both must come out right.
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            ..DefaultSettings::default()
        };
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if n_in > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_in));
        }
        let solver = DefaultSolver::new(
            &dense_upper_csc(n, &p_values),
            &c,
            &dense_csc(m, n, &a_values),
            &b,
            &cones,
            settings,
        )
        .expect("a dense QP of consistent dimensions");
        Self {
            n,
            n_eq,
            n_in,
            solver,
            p_values,
            a_values,
            c,
            b,
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Set P's entry (i, j) (and its symmetric twin).
    pub fn set_p(&mut self, i: usize, j: usize, value: f64) {
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        self.p_values[c * (c + 1) / 2 + r] = value;
    }

    pub fn set_c(&mut self, i: usize, value: f64) {
        self.c[i] = value;
    }

    /// Row `row` of the stacked constraints (equalities first, then inequalities).
    pub fn set_a(&mut self, row: usize, col: usize, value: f64) {
        self.a_values[col * (self.n_eq + self.n_in) + row] = value;
    }

    pub fn set_b(&mut self, row: usize, value: f64) {
        self.b[row] = value;
    }

    /// The primal solution and multipliers of the last successful solve.
    pub fn last_solution(&self) -> (&[f64], &[f64]) {
        (&self.solver.solution.x, &self.solver.solution.z)
    }

    /// Solve with the data set so far. On success returns the primal solution `x` and the
    /// multipliers `z` of the stacked constraints (KKT: `P x + c + A^T z = 0`).
    pub fn solve(&mut self) -> Result<(&[f64], &[f64]), QpFailure> {
        self.solver
            .update_data(&self.p_values, &self.c, &self.a_values, &self.b)
            .expect("data of the pattern the solver was built with");
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                Ok((&self.solver.solution.x, &self.solver.solution.z))
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(QpFailure::Infeasible)
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Err(QpFailure::Unbounded)
            }
            _ => Err(QpFailure::NotConverged),
        }
    }
}
