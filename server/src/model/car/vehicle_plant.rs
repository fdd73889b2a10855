//! The high-fidelity car as a plant of the closed loop (`--plant vehicle`): the torque on
//! the steering wheel comes from the tyres through the steering system.

use super::chassis::{
    evaluate, steer_torque_only, straight_running, CarEval, CarState, N_STATE, PSI, R, V, X, Y,
};
use super::CarModel;
use crate::model::plant::{CarPose, Plant, WheelAccel};
use crate::numerics::rk4;
use crate::HandwheelError;

/// The high-fidelity car as a [`Plant`]: its state, held at a set speed by its speed
/// control.
#[derive(Debug, Clone)]
pub struct VehiclePlant {
    car: CarModel,
    state: CarState,
    speed_set_m_s: f64,
    gravity_m_s2: f64,
}

impl VehiclePlant {
    /// The car driving straight at `speed_m_s`, which its speed control then holds.
    pub fn new(car: &CarModel, speed_m_s: f64, gravity_m_s2: f64) -> Self {
        Self {
            car: car.clone(),
            state: straight_running(car, speed_m_s),
            speed_set_m_s: speed_m_s,
            gravity_m_s2,
        }
    }

    /// The car model being simulated.
    pub fn car(&self) -> &CarModel {
        &self.car
    }

    /// The car's current state (layout in [`super::chassis`]).
    pub fn state(&self) -> &CarState {
        &self.state
    }

    /// The equations at the current state with the wheel at `theta`, turning at `theta_dot`.
    pub fn evaluate(&self, theta: f64, theta_dot: f64) -> CarEval {
        evaluate(
            &self.car,
            &self.state,
            theta,
            theta_dot,
            self.speed_set_m_s,
            self.gravity_m_s2,
        )
    }

    /// One RK4 step with the steering wheel moving linearly from `theta_start` to `theta_end`.
    pub fn step(&mut self, dt: f64, theta_start: f64, theta_end: f64) {
        let rate = (theta_end - theta_start) / dt;
        let derivative = |t: f64, s: &CarState| {
            Ok::<_, std::convert::Infallible>(
                evaluate(
                    &self.car,
                    s,
                    theta_start + rate * t,
                    rate,
                    self.speed_set_m_s,
                    self.gravity_m_s2,
                )
                .derivative,
            )
        };
        let Ok(next) = rk4(&self.state, dt, derivative);
        self.state = next;
    }
}

impl Plant for VehiclePlant {
    fn steer_torque_nm(&self, theta: f64, theta_dot: f64) -> f64 {
        steer_torque_only(&self.car, &self.state, theta, theta_dot, self.gravity_m_s2)
    }

    fn advance(&mut self, dt: f64, theta_start: f64, theta_end: f64) {
        self.step(dt, theta_start, theta_end);
    }

    /// Classical RK4 on the car's 25 states and the wheel's two together: at each stage the
    /// car's equations give the torque on the wheel at that stage's car state and wheel
    /// motion, and the wheel's acceleration moves the rack of the next stage. One method of
    /// order four for the coupled system, so the step can be as long as the fastest mode
    /// allows (the wheel spin's, |lambda| ~ 240 1/s) rather than as short as a sequential
    /// (first-order) coupling of the two needs.
    fn step_with_wheel(
        &mut self,
        h: f64,
        theta: f64,
        theta_dot: f64,
        accel: &mut WheelAccel<'_>,
    ) -> Result<(f64, f64), HandwheelError> {
        // The coupled state: the car's, then the wheel's angle and rate.
        let mut y = [0.0; N_STATE + 2];
        y[..N_STATE].copy_from_slice(&self.state);
        (y[N_STATE], y[N_STATE + 1]) = (theta, theta_dot);
        let derivative = |t: f64, y: &[f64; N_STATE + 2]| {
            let car: &CarState = y[..N_STATE].try_into().expect("the car's part");
            let (th, thd) = (y[N_STATE], y[N_STATE + 1]);
            let e = evaluate(&self.car, car, th, thd, self.speed_set_m_s, self.gravity_m_s2);
            let mut d = [0.0; N_STATE + 2];
            d[..N_STATE].copy_from_slice(&e.derivative);
            (d[N_STATE], d[N_STATE + 1]) = (thd, accel(t, th, thd, e.steer_torque_nm)?);
            Ok::<_, HandwheelError>(d)
        };
        let y = rk4(&y, h, derivative)?;
        self.state.copy_from_slice(&y[..N_STATE]);
        Ok((y[N_STATE], y[N_STATE + 1]))
    }

    fn mpc_state(&self) -> [f64; 4] {
        [self.state[V], self.state[R], self.state[Y], self.state[PSI]]
    }

    fn pose(&self) -> CarPose {
        CarPose {
            x_m: self.state[X],
            y_m: self.state[Y],
            yaw_rad: self.state[PSI],
        }
    }

    fn name(&self) -> &'static str {
        "vehicle"
    }

    fn steering_inertia_kg_m2(&self) -> f64 {
        self.car.steering.column_inertia_kg_m2
    }
}
