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
        Self {
            f_tol: 1e-15,
            x_tol: 1e-15,
            fd_step: 1e-7,
            min_derivative: 1e-300,
            max_iterations: 50,
        }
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
