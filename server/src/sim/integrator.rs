//! Classical fourth-order Runge-Kutta for the one-DoF chain `thetadd = a(t, theta, thetadot)`.

/// One RK4 step of size `h` from `(theta, theta_dot)`; `accel(dt_from_start, theta,
/// theta_dot)` may fail, and its error is passed on.
pub fn rk4_step<E>(
    theta: f64,
    theta_dot: f64,
    h: f64,
    mut accel: impl FnMut(f64, f64, f64) -> Result<f64, E>,
) -> Result<(f64, f64), E> {
    let a1 = accel(0.0, theta, theta_dot)?;
    let (th2, v2) = (theta + 0.5 * h * theta_dot, theta_dot + 0.5 * h * a1);
    let a2 = accel(0.5 * h, th2, v2)?;
    let (th3, v3) = (theta + 0.5 * h * v2, theta_dot + 0.5 * h * a2);
    let a3 = accel(0.5 * h, th3, v3)?;
    let (th4, v4) = (theta + h * v3, theta_dot + h * a3);
    let a4 = accel(h, th4, v4)?;
    Ok((
        theta + h / 6.0 * (theta_dot + 2.0 * v2 + 2.0 * v3 + v4),
        theta_dot + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
    ))
}
