//! An external vehicle: the car simulated by another tool (a vehicle simulator coupling
//! the driver FMU), seen through what the driver perceives of it. Between two updates
//! ([`Plant::perceive`]) its state is held (zero-order hold, the co-simulation's usual
//! assumption), and the torque it puts on the steering wheel is the held input, whatever
//! the wheel does within the communication step.
//!
//! Frames: the road's, as everywhere in handwheel: `x` along the road, `y` across it
//! (positive to the left), yaw positive counter-clockwise seen from above; the lateral
//! velocity and yaw rate are those of the Appendix-B bicycle's state `[v, r, y, psi]`.

use super::plant::{rk4_wheel, CarPose, Plant, WheelAccel};
use crate::HandwheelError;

/// What the driver perceives of the vehicle, and the torque its steering system applies
/// to the wheel: the driver FMU's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleInputs {
    /// Position along the road (m).
    pub x_m: f64,
    /// Lateral position (m).
    pub y_m: f64,
    /// Heading relative to the road (rad).
    pub yaw_rad: f64,
    /// Lateral velocity in the car's frame (m/s).
    pub lateral_velocity_m_s: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate_rad_s: f64,
    /// Forward speed (m/s).
    pub speed_m_s: f64,
    /// Torque the steering system applies to the wheel (N m), positive towards a positive
    /// wheel angle.
    pub steer_torque_nm: f64,
}

impl VehicleInputs {
    /// The inputs by name (the FMU's variable names), for error messages and tables.
    pub const NAMES: [&'static str; 7] = [
        "vehicle_x",
        "vehicle_y",
        "vehicle_yaw",
        "vehicle_lateral_velocity",
        "vehicle_yaw_rate",
        "vehicle_speed",
        "steering_torque",
    ];

    /// Each value, in [`Self::NAMES`]' order.
    pub fn values(&self) -> [f64; 7] {
        [
            self.x_m,
            self.y_m,
            self.yaw_rad,
            self.lateral_velocity_m_s,
            self.yaw_rate_rad_s,
            self.speed_m_s,
            self.steer_torque_nm,
        ]
    }

    /// The value of the input `NAMES[i]`, to set it (`i` past the end: the last).
    pub fn value_mut(&mut self, i: usize) -> &mut f64 {
        match i {
            0 => &mut self.x_m,
            1 => &mut self.y_m,
            2 => &mut self.yaw_rad,
            3 => &mut self.lateral_velocity_m_s,
            4 => &mut self.yaw_rate_rad_s,
            5 => &mut self.speed_m_s,
            _ => &mut self.steer_torque_nm,
        }
    }

    /// Every value finite, and the speed positive; the error names the input.
    pub fn validate(&self) -> Result<(), HandwheelError> {
        for (name, v) in Self::NAMES.iter().zip(self.values()) {
            if !v.is_finite() {
                return Err(HandwheelError::invalid(
                    name,
                    format!("must be a finite number, got {v}"),
                ));
            }
        }
        if self.speed_m_s < 0.0 {
            return Err(HandwheelError::invalid(
                "vehicle_speed",
                format!("must be at least 0 m/s, got {}", self.speed_m_s),
            ));
        }
        Ok(())
    }
}

/// The plant of the driver FMU: an external vehicle's last perceived state.
#[derive(Debug, Clone, Default)]
pub struct ExternalPlant {
    inputs: VehicleInputs,
}

impl ExternalPlant {
    /// An external vehicle at rest at the origin until its first inputs arrive.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Plant for ExternalPlant {
    fn steer_torque_nm(&self, _theta: f64, _theta_dot: f64) -> f64 {
        self.inputs.steer_torque_nm
    }

    fn advance(&mut self, _dt: f64, _theta_start: f64, _theta_end: f64) {}

    /// RK4 on the wheel against the held steering torque; the vehicle moves elsewhere.
    fn step_with_wheel(
        &mut self,
        h: f64,
        theta: f64,
        theta_dot: f64,
        accel: &mut WheelAccel<'_>,
    ) -> Result<(f64, f64), HandwheelError> {
        let torque = self.inputs.steer_torque_nm;
        rk4_wheel(h, theta, theta_dot, accel, |_, _| torque)
    }

    fn mpc_state(&self) -> [f64; 4] {
        let i = &self.inputs;
        [i.lateral_velocity_m_s, i.yaw_rate_rad_s, i.y_m, i.yaw_rad]
    }

    fn pose(&self) -> CarPose {
        CarPose {
            x_m: self.inputs.x_m,
            y_m: self.inputs.y_m,
            yaw_rad: self.inputs.yaw_rad,
        }
    }

    fn name(&self) -> &'static str {
        "external"
    }

    fn measured_speed_m_s(&self) -> Option<f64> {
        Some(self.inputs.speed_m_s)
    }

    fn perceive(&mut self, inputs: &VehicleInputs) -> Result<(), HandwheelError> {
        inputs.validate()?;
        self.inputs = *inputs;
        Ok(())
    }
}
