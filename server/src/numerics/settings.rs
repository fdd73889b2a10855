//! The solvers' tolerances and iteration limits, each with its default and unit, in the
//! manner of rapier's `IntegrationParameters` and MuJoCo's `mjOption`: no solver constant
//! is an inline literal.

/// Newton's method on a scalar equation `f(x) = 0` ([`super::newton`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Converged when `|f(x)| < f_tol` (the unit of `f`).
    pub f_tol: f64,
    /// Converged when the last step was shorter than `x_tol` (the unit of `x`; 0: never).
    pub x_tol: f64,
    /// Step of the central difference that estimates `f'(x)` (the unit of `x`).
    pub fd_step: f64,
    /// A derivative smaller than this in magnitude is taken as zero: no step is possible.
    pub min_derivative: f64,
    /// Iterations before giving up (each costs three evaluations of `f`).
    pub max_iterations: usize,
}

impl Default for NewtonSettings {
    /// Machine precision for a length in metres or an angle in radians: `f_tol` = 1e-15,
    /// `x_tol` = 1e-15, `fd_step` = 1e-7 (the square root of f64's epsilon, times ~0.7, for
    /// a central difference of a smooth function of order one), `min_derivative` = 1e-300,
    /// `max_iterations` = 50 (quadratic convergence needs fewer than ten from a start
    /// inside the basin).
    fn default() -> Self {
        SolverSettings::DEFAULT.newton
    }
}

impl NewtonSettings {
    /// The suspension's outer solve, for the wheel centre's height (m) over the lower
    /// arm's angle (rad): `f_tol` = 1e-14 m (the inner closures' residuals, ~1e-16 m each,
    /// add up through the corner's chain), no step criterion.
    pub fn wheel_height() -> Self {
        Self {
            f_tol: 1e-14,
            x_tol: 0.0,
            ..Self::default()
        }
    }
}

/// The active-set solver of force sharing's dual (`control/active_set.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveSetSettings {
    /// Newton steps before giving up (the caller then falls back to clarabel).
    pub max_iterations: usize,
    /// Converged when the dual gradient's norm is below this times `1 + max |T_j|`
    /// (relative to the torques' scale, N m).
    pub gradient_tol: f64,
    /// Steps of iterative refinement on the final active set.
    pub refinement_steps: usize,
}

/// The 3-variable box QP of torque sharing (`control/box_qp.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxQpSettings {
    /// Relative tolerance of the bound and sign tests of the KKT conditions.
    pub kkt_tol: f64,
}

/// Force sharing's use of clarabel, the reference solver (`control/force_sharing.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSharingSettings {
    /// Reserves above this (N m) trigger the second, well-scaled solve.
    pub refine_above_nm: f64,
    /// Passes that correct the active set read from the interior point.
    pub polish_passes: usize,
    /// Steps of iterative refinement of each pass's 3 x 3 solve.
    pub refinement_steps: usize,
}

/// clarabel's interior-point tolerances (`control/qp.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelSettings {
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
}

/// Every solver's tolerances and limits: the one place they are set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Newton's method on scalar equations (the suspension).
    pub newton: NewtonSettings,
    /// The active-set solver of force sharing.
    pub active_set: ActiveSetSettings,
    /// The box QP of torque sharing.
    pub box_qp: BoxQpSettings,
    /// Force sharing's refinement of clarabel's answer.
    pub force_sharing: ForceSharingSettings,
    /// clarabel.
    pub clarabel: ClarabelSettings,
}

impl SolverSettings {
    /// The defaults, usable in constants:
    /// - active set: 100 iterations (one or two when warm-started), gradient below
    ///   1e-14 of the torques' scale (machine precision), 3 refinement steps, 30 halvings,
    ///   Armijo 1e-4 (Nocedal and Wright, *Numerical Optimization*, Sec. 3.1);
    /// - box QP: 1e-12 relative;
    /// - force sharing: refine above 1e-6 N m of reserve, 10 polish passes of 2
    ///   refinement steps each;
    /// - clarabel: 1e-10 on gap and feasibility, tighter than its 1e-8 because reserve
    ///   actuators make objectives of 1e9 beside muscle costs of order 1, and both must
    ///   come out right.
    pub const DEFAULT: SolverSettings = SolverSettings {
        newton: NewtonSettings {
            f_tol: 1e-15,
            x_tol: 1e-15,
            fd_step: 1e-7,
            min_derivative: 1e-300,
            max_iterations: 50,
        },
        active_set: ActiveSetSettings {
            max_iterations: 100,
            gradient_tol: 1e-14,
            refinement_steps: 3,
        },
        box_qp: BoxQpSettings { kkt_tol: 1e-12 },
        force_sharing: ForceSharingSettings {
            refine_above_nm: 1e-6,
            polish_passes: 10,
            refinement_steps: 2,
        },
        clarabel: ClarabelSettings {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
        },
    };
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}
