//! Newton's method on a scalar equation `g(x) = target` with a central-difference
//! derivative: `x <- x - (g(x) - target) / g'(x)`, `g'(x) ~ (g(x + h) - g(x - h)) / 2h`,
//! until the residual or the step is below its tolerance ([`NewtonSettings`]). It never
//! returns an unconverged answer: it says why it stopped instead.

use super::settings::NewtonSettings;

/// Why Newton's method stopped without a root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NewtonFailure {
    /// The iteration limit was reached; `x` and `residual` are the last iterate's.
    NotConverged {
        /// The last iterate.
        x: f64,
        /// `f(x)` there.
        residual: f64,
    },
    /// The derivative vanished (or was not finite) at `x`: no step could be taken.
    FlatOrNotFinite {
        /// The iterate.
        x: f64,
    },
}

impl std::fmt::Display for NewtonFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NewtonFailure::NotConverged { x, residual } => {
                write!(f, "Newton's method did not converge: f({x}) = {residual:e}")
            }
            NewtonFailure::FlatOrNotFinite { x } => {
                write!(
                    f,
                    "Newton's method stopped at x = {x}: the derivative is zero or not finite"
                )
            }
        }
    }
}

/// An `x` where `g(x) = target`, from `x0`.
pub fn newton(
    x0: f64,
    target: f64,
    settings: &NewtonSettings,
    g: impl Fn(f64) -> f64,
) -> Result<f64, NewtonFailure> {
    let mut x = x0;
    for _ in 0..settings.max_iterations {
        let fx = g(x) - target;
        if fx.abs() < settings.f_tol {
            return Ok(x);
        }
        let h = settings.fd_step;
        let d = (g(x + h) - g(x - h)) / (2.0 * h);
        if !d.is_finite() || !fx.is_finite() || d.abs() < settings.min_derivative {
            return Err(NewtonFailure::FlatOrNotFinite { x });
        }
        let step = fx / d;
        x -= step;
        if step.abs() < settings.x_tol {
            return Ok(x);
        }
    }
    Err(NewtonFailure::NotConverged {
        x,
        residual: g(x) - target,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_square_root_of_two_is_found_to_machine_precision() {
        let x = newton(1.0, 2.0, &NewtonSettings::default(), |x| x * x).unwrap();
        assert!((x - std::f64::consts::SQRT_2).abs() <= f64::EPSILON * 2.0);
    }

    #[test]
    fn an_equation_without_a_root_is_reported_not_returned() {
        let e = newton(0.5, -1.0, &NewtonSettings::default(), |x| x * x).unwrap_err();
        assert!(matches!(
            e,
            NewtonFailure::NotConverged { .. } | NewtonFailure::FlatOrNotFinite { .. }
        ));
        // A flat function: no step.
        let e = newton(0.0, 0.0, &NewtonSettings::default(), |_| 1.0).unwrap_err();
        assert_eq!(e, NewtonFailure::FlatOrNotFinite { x: 0.0 });
        assert!(e.to_string().contains("derivative"));
    }
}
