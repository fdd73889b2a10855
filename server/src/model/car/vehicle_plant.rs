//! The high-fidelity car as a plant of the closed loop (`--plant vehicle`): the torque on
//! the steering wheel comes from the tyres through the steering system.

use super::chassis::{
    evaluate, steer_torque_only, straight_running, CarEval, CarState, N_STATE, PSI, R, V, X, Y,
};
use super::CarModel;
use crate::model::plant::{CarPose, Plant, WheelAccel};
use crate::HandwheelError;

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

    pub fn car(&self) -> &CarModel {
        &self.car
    }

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
        let f = |s: &CarState, frac: f64| {
            evaluate(
                &self.car,
                s,
                theta_start + rate * frac * dt,
                rate,
                self.speed_set_m_s,
                self.gravity_m_s2,
            )
            .derivative
        };
        let add =
            |s: &CarState, k: &CarState, h: f64| -> CarState { std::array::from_fn(|i| s[i] + h * k[i]) };
        let s0 = self.state;
        let k1 = f(&s0, 0.0);
        let k2 = f(&add(&s0, &k1, 0.5 * dt), 0.5);
        let k3 = f(&add(&s0, &k2, 0.5 * dt), 0.5);
        let k4 = f(&add(&s0, &k3, dt), 1.0);
        for i in 0..N_STATE {
            self.state[i] = s0[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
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
        let stage = |s: &CarState, th: f64, thd: f64| {
            evaluate(&self.car, s, th, thd, self.speed_set_m_s, self.gravity_m_s2)
        };
        let add =
            |s: &CarState, k: &CarState, f: f64| -> CarState { std::array::from_fn(|i| s[i] + f * k[i]) };
        let s0 = self.state;
        let e1 = stage(&s0, theta, theta_dot);
        let a1 = accel(0.0, theta, theta_dot, e1.steer_torque_nm)?;
        let (th2, v2) = (theta + 0.5 * h * theta_dot, theta_dot + 0.5 * h * a1);
        let s2 = add(&s0, &e1.derivative, 0.5 * h);
        let e2 = stage(&s2, th2, v2);
        let a2 = accel(0.5 * h, th2, v2, e2.steer_torque_nm)?;
        let (th3, v3) = (theta + 0.5 * h * v2, theta_dot + 0.5 * h * a2);
        let s3 = add(&s0, &e2.derivative, 0.5 * h);
        let e3 = stage(&s3, th3, v3);
        let a3 = accel(0.5 * h, th3, v3, e3.steer_torque_nm)?;
        let (th4, v4) = (theta + h * v3, theta_dot + h * a3);
        let s4 = add(&s0, &e3.derivative, h);
        let e4 = stage(&s4, th4, v4);
        let a4 = accel(h, th4, v4, e4.steer_torque_nm)?;
        let (k1, k2, k3, k4) = (&e1.derivative, &e2.derivative, &e3.derivative, &e4.derivative);
        for i in 0..N_STATE {
            self.state[i] = s0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok((
            theta + h / 6.0 * (theta_dot + 2.0 * v2 + 2.0 * v3 + v4),
            theta_dot + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        ))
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
