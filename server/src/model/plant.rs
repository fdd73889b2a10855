//! What the steering wheel steers. Every plant offers the same interface to the closed
//! loop: the torque the car puts on the wheel, the state the MPC measures, the car's pose,
//! and a step forward in time.
//!
//! The `internal` plant is the paper's internal model turned into the real world: the
//! Appendix-B bicycle car ([`super::bicycle`]) with the wheel resisting as Eq. 2 says,
//! `T_sw = K_sw theta + C_sw thetadot`. The high-fidelity car plugs in the same way.

use super::bicycle::{BicycleParams, Mat4, Vec4};
use crate::numerics::rk4;
use crate::HandwheelError;

/// The wheel's acceleration at a stage of a step: `accel(dt_from_step_start, theta,
/// theta_dot, steer_torque_nm)`, with the plant's torque on the wheel at that stage.
pub type WheelAccel<'a> = dyn FnMut(f64, f64, f64, f64) -> Result<f64, HandwheelError> + 'a;

/// Position and heading of the car on the road (m, m, rad), x along the road.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CarPose {
    /// Distance along the road (m).
    pub x_m: f64,
    /// Lateral position on the road (m).
    pub y_m: f64,
    /// Heading relative to the road (rad).
    pub yaw_rad: f64,
}

/// What the steering wheel steers: the interface the closed loop drives.
pub trait Plant: Send {
    /// Torque on the steering wheel from the car (N m), positive in the direction of a
    /// positive wheel angle, for the wheel at `theta` (rad) turning at `theta_dot`.
    fn steer_torque_nm(&self, theta: f64, theta_dot: f64) -> f64;
    /// Advance by `dt` with the wheel moving from `theta_start` to `theta_end`.
    fn advance(&mut self, dt: f64, theta_start: f64, theta_end: f64);
    /// One step `h` of the wheel and the plant together from the wheel's `(theta,
    /// theta_dot)`, the wheel obeying `accel`; returns the wheel's new angle and rate.
    fn step_with_wheel(
        &mut self,
        h: f64,
        theta: f64,
        theta_dot: f64,
        accel: &mut WheelAccel<'_>,
    ) -> Result<(f64, f64), HandwheelError>;
    /// The bicycle-model state the MPC measures: `[v, r, y, psi]`.
    fn mpc_state(&self) -> [f64; 4];
    /// The car's pose on the road.
    fn pose(&self) -> CarPose;
    /// The plant's name, as `--plant` spells it.
    fn name(&self) -> &'static str;
    /// Inertia the plant adds to the steering wheel's axis (column, pinion, rack), kg m^2.
    fn steering_inertia_kg_m2(&self) -> f64 {
        0.0
    }
    /// The car's forward speed as measured (m/s), where an external vehicle reports it;
    /// `None`: the run's constant `speed_m_s`.
    fn measured_speed_m_s(&self) -> Option<f64> {
        None
    }
    /// Take what the driver perceives of an external vehicle (the driver FMU's inputs). A
    /// plant simulated here refuses: it has its own state.
    fn perceive(&mut self, _inputs: &VehicleInputs) -> Result<(), HandwheelError> {
        Err(HandwheelError::invalid(
            "plant",
            format!(
                "the {} plant is simulated here; only an external vehicle takes inputs",
                self.name()
            ),
        ))
    }
}

pub use super::external_plant::{ExternalPlant, VehicleInputs};

/// One RK4 step `h` of the wheel alone from `(theta, theta_dot)`, obeying `accel`, against
/// the plant's torque `torque(theta, theta_dot)` at each stage: for plants whose car does
/// not move the wheel within the step. Returns the wheel's new angle and rate.
pub(crate) fn rk4_wheel(
    h: f64,
    theta: f64,
    theta_dot: f64,
    accel: &mut WheelAccel<'_>,
    torque: impl Fn(f64, f64) -> f64,
) -> Result<(f64, f64), HandwheelError> {
    let [theta1, theta_dot1] = rk4(&[theta, theta_dot], h, |dt, y| {
        Ok::<_, HandwheelError>([y[1], accel(dt, y[0], y[1], torque(y[0], y[1]))?])
    })?;
    Ok((theta1, theta_dot1))
}

/// The `internal` plant: bicycle car + Eq. 2 wheel.
#[derive(Debug, Clone)]
pub struct InternalPlant {
    car: BicycleParams,
    ad: Mat4,
    bd: Vec4,
    dt: f64,
    state: Vec4,
    x_m: f64,
    speed_m_s: f64,
    k_sw: f64,
    c_sw: f64,
}

impl InternalPlant {
    /// `dt` is the step `advance` will be called with (the discretisation is exact there).
    pub fn new(car: &BicycleParams, k_sw_nm_per_rad: f64, c_sw_nm_s_per_rad: f64, dt: f64) -> Self {
        let (ad, bd) = car.discrete(dt);
        Self {
            car: *car,
            ad,
            bd,
            dt,
            state: Vec4::zeros(),
            x_m: 0.0,
            speed_m_s: car.speed_m_s,
            k_sw: k_sw_nm_per_rad,
            c_sw: c_sw_nm_s_per_rad,
        }
    }
}

impl Plant for InternalPlant {
    fn steer_torque_nm(&self, theta: f64, theta_dot: f64) -> f64 {
        -(self.k_sw * theta + self.c_sw * theta_dot)
    }

    fn advance(&mut self, dt: f64, theta_start: f64, theta_end: f64) {
        // The wheel angle's mean over the step, held: exact for a linear ramp to O(dt^2).
        let u = 0.5 * (theta_start + theta_end);
        if dt == self.dt {
            self.state = self.ad * self.state + self.bd * u;
        } else {
            // A step of another length (the last of a partial interval): its own exact
            // discretisation.
            let (ad, bd) = self.car.discrete(dt);
            self.state = ad * self.state + bd * u;
        }
        self.x_m += self.speed_m_s * dt;
    }

    /// RK4 on the wheel against Eq. 2's torque, then the car's exact step with the wheel
    /// angle's mean held: the car does not act back on the wheel beyond Eq. 2.
    fn step_with_wheel(
        &mut self,
        h: f64,
        theta: f64,
        theta_dot: f64,
        accel: &mut WheelAccel<'_>,
    ) -> Result<(f64, f64), HandwheelError> {
        let (k, c) = (self.k_sw, self.c_sw);
        let (theta1, theta_dot1) = rk4_wheel(h, theta, theta_dot, accel, |th, thd| -(k * th + c * thd))?;
        self.advance(h, theta, theta1);
        Ok((theta1, theta_dot1))
    }

    fn mpc_state(&self) -> [f64; 4] {
        self.state.into()
    }

    fn pose(&self) -> CarPose {
        CarPose {
            x_m: self.x_m,
            y_m: self.state[2],
            yaw_rad: self.state[3],
        }
    }

    fn name(&self) -> &'static str {
        "internal"
    }
}
