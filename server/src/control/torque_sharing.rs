//! Joint-torque distribution, paper Eq. 3-5.
//!
//! `T = argmin w1 (e / e_unit)^2 + w2 J / J_unit^2`, with J either the wrist reaction
//! squared (Eq. 4) or the joint torques squared (Eq. 5), subject to the arm's strength
//! `|T_j| <= T_max_j`.
//!
//! The tracking error `e` is that of a forward-dynamics prediction on the driver's
//! internal model (arm + wheel, the wheel resisting as Eq. 2): the wheel angle after the
//! horizon `h` at the acceleration the torques give now, against the MPC's command
//! extrapolated at its own rate,
//!
//! `e = theta + h thetadot + h^2/2 thetadd(T) - (theta_des + h thetadot_des)`.
//!
//! Both `thetadd(T)` and the wrist reaction `F(T)` are affine in T
//! ([`crate::model::closed_chain`]), so the problem is a 3-variable QP.

use super::box_qp::solve_box_qp3;
use super::force_sharing::SharingSolver;
use super::qp::{DenseQp, QpFailure};
use crate::math::{Mat3, Vec3};
use crate::model::closed_chain::ChainState;
use crate::model::{Model, N_JOINTS};

crate::choice_enum! {
    /// The effort index of Eq. 3.
    pub enum Criterion {
        /// Eq. 4: the wrist reaction force squared.
        Reaction = "reaction",
        /// Eq. 5: the joint torques squared.
        Torque = "torque",
    }
}

/// What torque sharing (Eq. 3-5) needs: the criterion, the weights, their units, the
/// horizon, the arm's strength and the internal model's wheel (Eq. 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueSharingConfig {
    /// The effort index: wrist reaction (Eq. 4) or joint torques (Eq. 5).
    pub criterion: Criterion,
    /// Weight on the predicted tracking error (Eq. 3), per `tracking_unit_rad` squared.
    pub w1: f64,
    /// Weight on the effort index (Eq. 3), per unit of effort squared.
    pub w2: f64,
    /// The unit the tracking error is measured in (rad; 1e-3: the weights are per mrad^2).
    pub tracking_unit_rad: f64,
    /// The unit of the wrist reaction in Eq. 4 (N).
    pub reaction_unit_n: f64,
    /// The unit of the joint torques in Eq. 5 (N m).
    pub torque_unit_nm: f64,
    /// The forward-dynamics prediction's horizon h (s).
    pub horizon_s: f64,
    /// The arm's strength |T_j| <= T_max_j (N m): shoulder_z, shoulder_y, elbow.
    pub torque_limits_nm: [f64; N_JOINTS],
    /// Eq. 2 of the internal model.
    pub k_sw_nm_per_rad: f64,
    /// Damping of Eq. 2 (N m s/rad).
    pub c_sw_nm_s_per_rad: f64,
}

impl TorqueSharingConfig {
    /// The model's settings (assets/model/control.toml) with a run's criterion and weights.
    pub fn from_model(model: &Model, criterion: Criterion, w1: f64, w2: f64) -> Self {
        let ts = &model.control.torque_sharing;
        let sw = &model.control.steering_internal_model;
        Self {
            criterion,
            w1,
            w2,
            tracking_unit_rad: ts.tracking_unit_rad,
            reaction_unit_n: ts.reaction_unit_n,
            torque_unit_nm: ts.torque_unit_nm,
            horizon_s: ts.prediction_horizon_s,
            torque_limits_nm: [
                ts.torque_limit_shoulder_z_nm,
                ts.torque_limit_shoulder_y_nm,
                ts.torque_limit_elbow_nm,
            ],
            k_sw_nm_per_rad: sw.k_sw_nm_per_rad,
            c_sw_nm_s_per_rad: sw.c_sw_nm_s_per_rad,
        }
    }
}

/// The torques chosen and what the internal model predicts they do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorquePlan {
    /// The joint torques (N m): shoulder_z, shoulder_y, elbow.
    pub tau_nm: [f64; N_JOINTS],
    /// The wheel's acceleration the internal model predicts (rad/s^2).
    pub theta_ddot: f64,
    /// The wheel's force on the forearm at the wrist the internal model predicts (N, torso frame).
    pub wrist_force_n: Vec3,
    /// Predicted tracking error at the horizon (rad).
    pub tracking_error_rad: f64,
}

/// Torque sharing (Eq. 3-5): a 3-variable box QP per control interval, built once per run.
pub struct TorqueSharing {
    config: TorqueSharingConfig,
    qp: DenseQp,
    solver: SharingSolver,
    /// Solves the specialised solver handed to clarabel.
    pub fallbacks: usize,
}

impl TorqueSharing {
    /// The solver for `config`, with the specialised box QP.
    pub fn new(config: TorqueSharingConfig) -> Self {
        // |T_j| <= limit_j as T_j <= limit_j and -T_j <= limit_j.
        let mut qp = DenseQp::with_pattern(
            N_JOINTS,
            0,
            2 * N_JOINTS,
            |_, _| true,
            |row, col| row % N_JOINTS == col,
        );
        for j in 0..N_JOINTS {
            qp.set_a(j, j, 1.0);
            qp.set_a(N_JOINTS + j, j, -1.0);
            qp.set_b(j, config.torque_limits_nm[j]);
            qp.set_b(N_JOINTS + j, config.torque_limits_nm[j]);
        }
        Self {
            config,
            qp,
            solver: SharingSolver::ActiveSet,
            fallbacks: 0,
        }
    }

    /// The same sharing with another solver (builder).
    pub fn with_solver(mut self, solver: SharingSolver) -> Self {
        self.solver = solver;
        self
    }

    /// What it was built with.
    pub fn config(&self) -> &TorqueSharingConfig {
        &self.config
    }

    /// The internal model's resisting torque on the wheel (Eq. 2), as a torque on it.
    pub fn internal_wheel_torque_nm(&self, theta: f64, theta_dot: f64) -> f64 {
        -(self.config.k_sw_nm_per_rad * theta + self.config.c_sw_nm_s_per_rad * theta_dot)
    }

    /// Choose the joint torques at `chain` for the MPC's command `theta_des` (rad) moving
    /// at `theta_des_rate` (rad/s).
    pub fn solve(
        &mut self,
        chain: &ChainState,
        theta_des: f64,
        theta_des_rate: f64,
    ) -> Result<TorquePlan, QpFailure> {
        let c = &self.config;
        let h = c.horizon_s;
        let t_ext = self.internal_wheel_torque_nm(chain.theta, chain.theta_dot);
        // thetadd(T) = g_a . T + a0
        let g_a = chain.g / chain.m_eff;
        let a0 = (t_ext - chain.bias_nm) / chain.m_eff;
        // e(T) = e_t . T + e0
        let e_t = g_a * (0.5 * h * h);
        let e0 = chain.theta + h * chain.theta_dot + 0.5 * h * h * a0 - (theta_des + h * theta_des_rate);
        // F(T) = W T + w0
        let jinv_t = chain.jacobian_inv.transpose();
        let w = jinv_t * (chain.m_g * g_a.transpose() - Mat3::identity());
        let w0 = jinv_t * (chain.m_g * a0 + chain.c0);
        let kt = 2.0 * c.w1 / (c.tracking_unit_rad * c.tracking_unit_rad);
        let (effort_p, effort_c) = match c.criterion {
            Criterion::Reaction => {
                let k = 2.0 * c.w2 / (c.reaction_unit_n * c.reaction_unit_n);
                (w.transpose() * w * k, w.transpose() * w0 * k)
            }
            Criterion::Torque => {
                let k = 2.0 * c.w2 / (c.torque_unit_nm * c.torque_unit_nm);
                (Mat3::identity() * k, Vec3::zeros())
            }
        };
        let p = e_t * e_t.transpose() * kt + effort_p;
        let p = (p + p.transpose()) * 0.5;
        let lin = e_t * (kt * e0) + effort_c;
        let fast = match self.solver {
            SharingSolver::ActiveSet => solve_box_qp3(&p, &lin, &Vec3::from(c.torque_limits_nm)),
            SharingSolver::Clarabel => None,
        };
        let tau = match fast {
            Some(s) => s.x,
            None => {
                if self.solver == SharingSolver::ActiveSet {
                    self.fallbacks += 1;
                }
                for i in 0..N_JOINTS {
                    for j in i..N_JOINTS {
                        self.qp.set_p(i, j, p[(i, j)]);
                    }
                    self.qp.set_c(i, lin[i]);
                }
                let (x, _) = self.qp.solve()?;
                Vec3::new(x[0], x[1], x[2])
            }
        };
        let theta_ddot = g_a.dot(&tau) + a0;
        Ok(TorquePlan {
            tau_nm: tau.into(),
            theta_ddot,
            wrist_force_n: w * tau + w0,
            tracking_error_rad: e_t.dot(&tau) + e0,
        })
    }
}
