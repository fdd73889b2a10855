//! The one small interface behind which the quadratic programmes are solved: a convex QP
//! with small, fixed-pattern data, solved by `clarabel` (interior point). The solver is
//! built once per problem shape and its data overwritten in place at every solve.
//!
//! `min 1/2 x^T P x + c^T x  s.t.  A_eq x = b_eq,  A_in x <= b_in`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A QP of fixed size and sparsity pattern, P given by its upper triangle.
pub struct DenseQp {
    n: usize,
    m: usize,
    solver: DefaultSolver<f64>,
    /// Nonzeros of P's upper triangle and of A = [A_eq; A_in], column-major.
    p_values: Vec<f64>,
    a_values: Vec<f64>,
    /// Position in the value arrays of entry (row, col), or usize::MAX off the pattern.
    p_index: Vec<usize>,
    a_index: Vec<usize>,
    c: Vec<f64>,
    b: Vec<f64>,
}

/// clarabel's tolerances.
const CLARABEL: crate::numerics::settings::ClarabelSettings =
    crate::numerics::SolverSettings::DEFAULT.clarabel;

/// Why a QP has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpFailure {
    /// No point satisfies the constraints.
    Infeasible,
    /// The objective has no lower bound on the feasible set.
    Unbounded,
    /// The interior-point iterations stopped before the tolerances were met.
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

/// CSC matrix of `rows x cols` with the entries where `keep(row, col)`, valued
/// `value(row, col)`, and the index of each kept entry.
fn pattern_csc(
    rows: usize,
    cols: usize,
    keep: impl Fn(usize, usize) -> bool,
    value: impl Fn(usize, usize) -> f64,
) -> (CscMatrix<f64>, Vec<usize>) {
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let mut index = vec![usize::MAX; rows * cols];
    colptr.push(0);
    for j in 0..cols {
        for i in 0..rows {
            if keep(i, j) {
                index[j * rows + i] = rowval.len();
                rowval.push(i);
                nzval.push(value(i, j));
            }
        }
        colptr.push(rowval.len());
    }
    (CscMatrix::new(rows, cols, colptr, rowval, nzval), index)
}

impl DenseQp {
    /// A QP with `n` variables, `n_eq` equalities and `n_in` inequalities, all entries of
    /// P's upper triangle and of A in the pattern.
    pub fn new(n: usize, n_eq: usize, n_in: usize) -> Self {
        Self::with_pattern(n, n_eq, n_in, |i, j| i <= j, |_, _| true)
    }

    /// A QP whose P (upper triangle) and A = [A_eq; A_in] hold entries only where the
    /// patterns say; it starts with P = I on its diagonal, A = 1 on its pattern, c = 0, b = 1.
    pub fn with_pattern(
        n: usize,
        n_eq: usize,
        n_in: usize,
        p_pattern: impl Fn(usize, usize) -> bool,
        a_pattern: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let m = n_eq + n_in;
        let (p, p_index) = pattern_csc(
            n,
            n,
            |i, j| i == j || (i < j && p_pattern(i, j)),
            |i, j| if i == j { 1.0 } else { 0.0 },
        );
        let (a, a_index) = pattern_csc(m, n, a_pattern, |_, _| 1.0);
        let c = vec![0.0; n];
        let b = vec![1.0; m];
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            // Tighter than the defaults: see `SolverSettings::DEFAULT`.
            tol_gap_abs: CLARABEL.tol_gap_abs,
            tol_gap_rel: CLARABEL.tol_gap_rel,
            tol_feas: CLARABEL.tol_feas,
            ..DefaultSettings::default()
        };
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if n_in > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_in));
        }
        let solver =
            DefaultSolver::new(&p, &c, &a, &b, &cones, settings).expect("a QP of consistent dimensions");
        Self {
            n,
            m,
            p_values: p.nzval.clone(),
            a_values: a.nzval.clone(),
            p_index,
            a_index,
            solver,
            c,
            b,
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Set P's entry (i, j) (and its symmetric twin). Panics off the pattern.
    pub fn set_p(&mut self, i: usize, j: usize, value: f64) {
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        let k = self.p_index[c * self.n + r];
        assert!(k != usize::MAX, "P({r}, {c}) is not in the pattern");
        self.p_values[k] = value;
    }

    /// Set entry `i` of the linear term c.
    pub fn set_c(&mut self, i: usize, value: f64) {
        self.c[i] = value;
    }

    /// Entry (row, col) of the stacked constraints (equalities first, then
    /// inequalities). Panics off the pattern.
    pub fn set_a(&mut self, row: usize, col: usize, value: f64) {
        let k = self.a_index[col * self.m + row];
        assert!(k != usize::MAX, "A({row}, {col}) is not in the pattern");
        self.a_values[k] = value;
    }

    /// Set entry `row` of the constraints' right-hand side b.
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
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Err(QpFailure::Unbounded),
            _ => Err(QpFailure::NotConverged),
        }
    }
}
