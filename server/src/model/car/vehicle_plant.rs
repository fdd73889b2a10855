//! The high-fidelity car as a plant of the closed loop (`--plant vehicle`): the torque on
//! the steering wheel comes from the tyres through the steering system.

use super::chassis::{
    evaluate, steer_torque_only, straight_running, CarEval, CarState, N_STATE, PSI, R, V, X, Y,
};
use super::CarModel;
use crate::model::plant::{CarPose, Plant};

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
