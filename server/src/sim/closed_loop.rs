//! The closed loop of paper Fig. 4, one control interval at a time:
//!
//! manoeuvre -> MPC (Eq. 1) -> desired wheel angle -> torque sharing on the internal model
//! (Eq. 3-5) -> joint torques -> force sharing (Eq. 6-8) -> reference muscle forces, plus
//! the stretch reflex (Fig. 5) at every integration stage -> muscle forces -> forward
//! dynamics of arm + wheel + car (RK4) -> state -> record.
//!
//! All model data, solvers and buffers are built in [`Simulation::new`]; a step allocates
//! nothing.

use std::time::Instant;

use super::integrator::rk4_step;
use super::manoeuvre::Manoeuvre;
use super::params::{PlantKind, RunParams};
use super::record::{StepRecord, Summary};
use crate::control::{
    ForceSharing, ForceSharingConfig, Mpc, MpcConfig, ReflexGains, SharingSolver, TorqueSharing,
    TorqueSharingConfig,
};
use crate::model::car::vehicle_plant::VehiclePlant;
use crate::model::closed_chain::{ChainFailure, ChainKinematics, ChainState};
use crate::model::muscle_geometry::MuscleGeometry;
use crate::model::plant::{InternalPlant, Plant};
use crate::model::{Model, N_JOINTS, N_MUSCLES};
use crate::HandwheelError;

pub struct Simulation {
    /// The model, with the plant's steering inertia added to the wheel's.
    model: Model,
    params: RunParams,
    grip_rad: f64,
    control_dt: f64,
    integration_dt: f64,
    substeps: usize,
    n_steps: usize,
    step_index: usize,
    manoeuvre: Manoeuvre,
    mpc: Mpc,
    moves: Vec<f64>,
    next_move: usize,
    torque_sharing: TorqueSharing,
    force_sharing: ForceSharing,
    reflex: ReflexGains,
    fmax_n: [f64; N_MUSCLES],
    plant: Box<dyn Plant>,
    theta: f64,
    theta_dot: f64,
    theta_des: f64,
    theta_des_rate: f64,
    tau_ref_nm: [f64; N_JOINTS],
    forces_ref_n: [f64; N_MUSCLES],
    reserve_nm: [f64; N_JOINTS],
    /// Desired muscle lengths at the start of the interval and their rates (the pose of
    /// the MPC's command, moving at the command's rate).
    length_des_m: [f64; N_MUSCLES],
    velocity_des_m_s: [f64; N_MUSCLES],
}

/// Muscle forces and joint torques acting at one state.
struct Drive {
    forces_n: [f64; N_MUSCLES],
    tau_nm: [f64; N_JOINTS],
    geometry: MuscleGeometry,
}

/// A run's records and summary; `failure` says why it stopped early, if it did (the
/// records then hold everything up to that point).
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub params: RunParams,
    pub records: Vec<StepRecord>,
    pub summary: Summary,
    pub failure: Option<HandwheelError>,
}

impl Simulation {
    pub fn new(model: &Model, params: &RunParams) -> Result<Self, HandwheelError> {
        params.validate()?;
        let c = &model.control;
        let control_dt = c.timing.control_interval_s;
        let substeps = (control_dt / c.timing.integration_step_s).round().max(1.0) as usize;
        let integration_dt = control_dt / substeps as f64;
        let car = model.bicycle.at_speed(params.speed_m_s);
        let mpc = Mpc::new(
            &car,
            MpcConfig {
                q: params.q,
                r: params.r,
                apply_moves: params.mpc_apply_moves,
                ..MpcConfig::from_model(model)
            },
        )?;
        let sw = &c.steering_internal_model;
        let torque_sharing = TorqueSharing::new(TorqueSharingConfig::from_model(
            model,
            params.criterion,
            params.w1,
            params.w2,
        ));
        let fmax_n = model.muscles.fmax();
        let force_sharing = ForceSharing::new(ForceSharingConfig::from_model(model));
        let plant: Box<dyn Plant> = match params.plant {
            PlantKind::Internal => Box::new(InternalPlant::new(
                &car,
                sw.k_sw_nm_per_rad,
                sw.c_sw_nm_s_per_rad,
                integration_dt,
            )),
            PlantKind::Vehicle => Box::new(VehiclePlant::new(
                &model.car,
                params.speed_m_s,
                model.arm.gravity_m_s2,
            )),
        };
        let mut model = model.clone();
        model.wheel.inertia_kg_m2 += plant.steering_inertia_kg_m2();
        let n_steps = (params.duration_s / control_dt).round().max(1.0) as usize;
        let moves = vec![0.0; c.mpc.control_horizon];
        let next_move = moves.len();
        let manoeuvre = Manoeuvre::from_file(params.scenario, &model.manoeuvres);
        Ok(Self {
            model,
            params: *params,
            grip_rad: params.grip_rad(),
            control_dt,
            integration_dt,
            substeps,
            n_steps,
            step_index: 0,
            manoeuvre,
            mpc,
            moves,
            next_move,
            torque_sharing,
            force_sharing,
            reflex: ReflexGains {
                kp_n_per_m: params.kp_n_per_m(),
                kd_n_s_per_m: params.kd_n_s_per_m(),
            },
            fmax_n,
            plant,
            theta: 0.0,
            theta_dot: 0.0,
            theta_des: 0.0,
            theta_des_rate: 0.0,
            tau_ref_nm: [0.0; N_JOINTS],
            forces_ref_n: [0.0; N_MUSCLES],
            reserve_nm: [0.0; N_JOINTS],
            length_des_m: [0.0; N_MUSCLES],
            velocity_des_m_s: [0.0; N_MUSCLES],
        })
    }

    /// The same simulation with another solver for both sharing problems (builder).
    pub fn with_solver(mut self, solver: SharingSolver) -> Self {
        self.torque_sharing = self.torque_sharing.with_solver(solver);
        self.force_sharing = self.force_sharing.with_solver(solver);
        self
    }

    /// Solves that the specialised solvers handed to clarabel (torque, force sharing).
    pub fn solver_fallbacks(&self) -> (usize, usize) {
        (self.torque_sharing.fallbacks, self.force_sharing.fallbacks)
    }

    pub fn params(&self) -> &RunParams {
        &self.params
    }

    pub fn time_s(&self) -> f64 {
        self.step_index as f64 * self.control_dt
    }

    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    pub fn is_done(&self) -> bool {
        self.step_index >= self.n_steps
    }

    fn chain_error(&self, t: f64, theta: f64, e: ChainFailure) -> HandwheelError {
        HandwheelError::numerical(
            t,
            format!(
                "{e} at wheel angle {:.1} deg (grip {:.0} deg)",
                theta.to_degrees(),
                self.params.grip_deg
            ),
        )
    }

    /// Muscle forces (reference + reflex) and the joint torques they and the reserves
    /// give, at `chain`, `dt` after the start of the interval. The desired lengths move
    /// linearly from their value at the start of the interval at the desired rate.
    fn drive(&self, chain: &ChainState, dt: f64) -> Drive {
        let geometry = MuscleGeometry::new(&self.model.muscles, &chain.frames, self.params.elbow_wrap);
        let length_des: [f64; N_MUSCLES] =
            std::array::from_fn(|i| self.length_des_m[i] + self.velocity_des_m_s[i] * dt);
        let mut forces_n = [0.0; N_MUSCLES];
        crate::control::reflex::apply_reflex(
            &self.reflex,
            &self.fmax_n,
            &self.forces_ref_n,
            &geometry.lengths(),
            &length_des,
            &geometry.lengthening_velocities(&chain.qd),
            &self.velocity_des_m_s,
            &mut forces_n,
        );
        let muscle_tau = geometry.joint_torques(&forces_n);
        let tau_nm = std::array::from_fn(|j| muscle_tau[j] + self.reserve_nm[j]);
        Drive {
            forces_n,
            tau_nm,
            geometry,
        }
    }

    /// Desired muscle lengths and rates at the pose of the MPC's command.
    fn update_desired_lengths(&mut self, t: f64) -> Result<(), HandwheelError> {
        let desired = ChainKinematics::new(&self.model, self.grip_rad, self.theta_des, self.theta_des_rate)
            .map_err(|e| self.chain_error(t, self.theta_des, e))?;
        let geometry = MuscleGeometry::new(&self.model.muscles, &desired.frames, self.params.elbow_wrap);
        self.length_des_m = geometry.lengths();
        self.velocity_des_m_s = geometry.lengthening_velocities(&desired.qd);
        Ok(())
    }

    fn chain(&self, t: f64, theta: f64, theta_dot: f64) -> Result<ChainState, HandwheelError> {
        ChainState::new(&self.model, self.grip_rad, theta, theta_dot)
            .map_err(|e| self.chain_error(t, theta, e))
    }

    /// The MPC's command for this interval (re-solving when the applied moves run out).
    fn update_command(&mut self) {
        if self.next_move >= self.params.mpc_apply_moves {
            let x0 = self.plant.mpc_state();
            let x_now = self.plant.pose().x_m;
            let step_m = self.params.speed_m_s * self.control_dt;
            let manoeuvre = self.manoeuvre;
            for (i, y) in self.mpc.preview_mut().iter_mut().enumerate() {
                *y = manoeuvre.y_des(x_now + step_m * (i + 1) as f64);
            }
            let moves = self.mpc.solve(&x0);
            self.moves.copy_from_slice(moves);
            self.next_move = 0;
        }
        let command = self.moves[self.next_move];
        self.next_move += 1;
        self.theta_des_rate = if self.step_index == 0 {
            0.0
        } else {
            (command - self.theta_des) / self.control_dt
        };
        self.theta_des = command;
    }

    /// Advance one control interval; returns the record of its start.
    pub fn step(&mut self) -> Result<StepRecord, HandwheelError> {
        let t = self.time_s();
        self.update_command();
        self.update_desired_lengths(t)?;

        // Torque sharing on the internal model, then force sharing.
        let chain = self.chain(t, self.theta, self.theta_dot)?;
        let plan = self
            .torque_sharing
            .solve(&chain, self.theta_des, self.theta_des_rate)
            .map_err(|e| HandwheelError::numerical(t, format!("torque sharing: {e}")))?;
        self.tau_ref_nm = plan.tau_nm;
        let geometry = MuscleGeometry::new(&self.model.muscles, &chain.frames, self.params.elbow_wrap);
        let share = self
            .force_sharing
            .solve(&geometry, &plan.tau_nm)
            .map_err(|e| HandwheelError::numerical(t, format!("force sharing: {e}")))?;
        self.forces_ref_n = share.forces_n;
        self.reserve_nm = share.reserve_nm;

        let record = self.record(t, &chain)?;

        // Forward dynamics over the interval.
        for k in 0..self.substeps {
            let dt0 = k as f64 * self.integration_dt;
            let (theta0, theta_dot0) = (self.theta, self.theta_dot);
            let (theta1, theta_dot1) = rk4_step(theta0, theta_dot0, self.integration_dt, |dt, th, thd| {
                let tt = t + dt0 + dt;
                let chain = self.chain(tt, th, thd)?;
                let drive = self.drive(&chain, dt0 + dt);
                Ok::<f64, HandwheelError>(
                    chain.theta_ddot(&drive.tau_nm, self.plant.steer_torque_nm(th, thd)),
                )
            })?;
            if !(theta1.is_finite() && theta_dot1.is_finite()) {
                return Err(HandwheelError::numerical(
                    t + dt0,
                    "the wheel's motion diverged (non-finite angle)",
                ));
            }
            self.plant.advance(self.integration_dt, theta0, theta1);
            self.theta = theta1;
            self.theta_dot = theta_dot1;
        }
        self.step_index += 1;
        if !record.is_finite() {
            return Err(HandwheelError::numerical(t, "a signal became non-finite"));
        }
        Ok(record)
    }

    fn record(&self, t: f64, chain: &ChainState) -> Result<StepRecord, HandwheelError> {
        let drive = self.drive(chain, 0.0);
        let steer_torque_nm = self.plant.steer_torque_nm(self.theta, self.theta_dot);
        let theta_ddot = chain.theta_ddot(&drive.tau_nm, steer_torque_nm);
        let force = chain.wrist_force(&drive.tau_nm, theta_ddot);
        let dirs = self.model.wheel.grip_directions(self.grip_rad, self.theta);
        let pose = self.plant.pose();
        let (mut anti, mut ago) = (0.0, 0.0);
        for j in 0..N_JOINTS {
            let net: f64 = (0..N_MUSCLES)
                .map(|i| drive.geometry.moment_arms[j][i] * drive.forces_n[i])
                .sum();
            for i in 0..N_MUSCLES {
                let c = drive.geometry.moment_arms[j][i] * drive.forces_n[i];
                if c * net >= 0.0 {
                    ago += c.abs();
                } else {
                    anti += c.abs();
                }
            }
        }
        Ok(StepRecord {
            t_s: t,
            x_m: pose.x_m,
            y_des_m: self.manoeuvre.y_des(pose.x_m),
            y_m: pose.y_m,
            yaw_rad: pose.yaw_rad,
            theta_des_rad: self.theta_des,
            theta_rad: self.theta,
            theta_dot_rad_s: self.theta_dot,
            q_rad: chain.q,
            qd_rad_s: chain.qd,
            qdd_rad_s2: chain.qdd(theta_ddot).into(),
            theta_ddot_rad_s2: theta_ddot,
            tau_nm: drive.tau_nm,
            tau_ref_nm: self.tau_ref_nm,
            wrist_force_n: [force.dot(&dirs[0]), force.dot(&dirs[1]), force.dot(&dirs[2])],
            wrist_force_torso_n: force.into(),
            wrist_position_m: chain.frames.wrist.into(),
            forces_n: drive.forces_n,
            forces_ref_n: self.forces_ref_n,
            reserve_nm: self.reserve_nm,
            steer_torque_nm,
            antagonist_moment_nm: anti,
            agonist_moment_nm: ago,
        })
    }
}

/// Run a whole simulation. A numerical failure stops the run; what was done before it
/// is kept in the output, and `failure` says when and why.
pub fn run(model: &Model, params: &RunParams) -> Result<RunOutput, HandwheelError> {
    run_with_solver(model, params, SharingSolver::ActiveSet)
}

/// [`run`] with a chosen solver for the sharing problems (clarabel: the reference).
pub fn run_with_solver(
    model: &Model,
    params: &RunParams,
    solver: SharingSolver,
) -> Result<RunOutput, HandwheelError> {
    let started = Instant::now();
    let mut sim = Simulation::new(model, params)?.with_solver(solver);
    let mut records = Vec::with_capacity(sim.n_steps());
    let mut failure = None;
    while !sim.is_done() {
        match sim.step() {
            Ok(r) => records.push(r),
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    let wall_s = started.elapsed().as_secs_f64();
    let summary = Summary::new(
        model,
        params,
        &records,
        wall_s,
        model.control.force_sharing.reserve_report_threshold_nm,
    );
    Ok(RunOutput {
        params: *params,
        records,
        summary,
        failure,
    })
}
