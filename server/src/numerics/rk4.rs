//! The classical fourth-order Runge-Kutta step (Kutta 1901; Hairer, Norsett and Wanner,
//! *Solving Ordinary Differential Equations I*, Sec. II.1):
//!
//! `k1 = f(0, y)`, `k2 = f(h/2, y + h/2 k1)`, `k3 = f(h/2, y + h/2 k2)`, `k4 = f(h, y + h k3)`,
//! `y(h) = y + h/6 (k1 + 2 k2 + 2 k3 + k4)`,
//!
//! over a state of fixed size `N`, on the stack: no allocation in the simulation's inner loop.

/// One RK4 step of size `h` from `y`. `f(dt, y)` is the derivative at `dt` after the start
/// of the step; it may fail, and its first error ends the step.
pub fn rk4<const N: usize, E>(
    y: &[f64; N],
    h: f64,
    mut f: impl FnMut(f64, &[f64; N]) -> Result<[f64; N], E>,
) -> Result<[f64; N], E> {
    let along = |k: &[f64; N], s: f64| -> [f64; N] { std::array::from_fn(|i| y[i] + s * k[i]) };
    let k1 = f(0.0, y)?;
    let k2 = f(0.5 * h, &along(&k1, 0.5 * h))?;
    let k3 = f(0.5 * h, &along(&k2, 0.5 * h))?;
    let k4 = f(h, &along(&k3, h))?;
    Ok(std::array::from_fn(|i| {
        y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_harmonic_oscillator_converges_at_fourth_order() {
        // y'' = -y from (1, 0): exact (cos t, -sin t).
        let error = |n: usize| {
            let h = 1.0 / n as f64;
            let mut y = [1.0, 0.0];
            for _ in 0..n {
                y = rk4(&y, h, |_, y| Ok::<_, ()>([y[1], -y[0]])).unwrap();
            }
            (y[0] - 1f64.cos()).abs().max((y[1] + 1f64.sin()).abs())
        };
        let ratio = error(10) / error(20);
        assert!(
            (14.0..18.0).contains(&ratio),
            "error ratio {ratio}, 16 for order four"
        );
    }

    #[test]
    fn a_derivative_cubic_in_time_is_integrated_exactly() {
        // For y' = g(t) the step is Simpson's rule, exact for cubics: y' = 4 t^3, y = t^4.
        let y = rk4(&[0.0], 0.5, |t, _| Ok::<_, ()>([4.0 * t * t * t])).unwrap();
        assert!((y[0] - 0.5f64.powi(4)).abs() < 1e-16);
    }

    #[test]
    fn the_first_error_of_the_derivative_ends_the_step() {
        let mut calls = 0;
        let r = rk4(&[0.0], 0.1, |t, _| {
            calls += 1;
            if t > 0.0 {
                Err("diverged")
            } else {
                Ok([1.0])
            }
        });
        assert_eq!((r, calls), (Err("diverged"), 2));
    }
}
