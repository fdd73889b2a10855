//! The wire protocol between the sim server and the viewer (design.md: JSON text messages
//! over `/ws`). Plain serde types with no heavy dependencies, so that the WASM viewer can
//! use them with the library's network and recording features off.

use serde::{Deserialize, Serialize};

use crate::model::kinematics::ArmFrames;
use crate::model::muscle_geometry::{MuscleGeometry, N_MUSCLES};
use crate::model::{Model, ELBOW, N_JOINTS, SHOULDER_Y, SHOULDER_Z};
use crate::sim::{Manoeuvre, ParamsPatch, RunParams, StepRecord, Summary};

/// How fast frames are sent: at simulated time x `factor`, or as fast as possible.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase", tag = "mode")]
pub enum Playback {
    /// Real time times `factor` (1 = real time, 10 = ten times faster).
    Paced { factor: f64 },
    /// As fast as the simulation and the client allow.
    #[default]
    Max,
}

/// Client to server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ClientMessage {
    Run {
        #[serde(default)]
        params: Box<ParamsPatch>,
        #[serde(default)]
        playback: Playback,
    },
    Replay {
        recording: String,
        #[serde(default)]
        playback: Playback,
    },
    Stop,
}

/// Server to client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ServerMessage {
    Meta(Box<Meta>),
    Frame(Box<Frame>),
    Done {
        summary: Box<Summary>,
        recording: String,
    },
    Error {
        field: String,
        message: String,
    },
}

/// Once per run: what does not change from frame to frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub params: RunParams,
    pub upper_arm_length_m: f64,
    pub forearm_length_m: f64,
    pub muscle_names: Vec<String>,
    pub fmax_n: Vec<f64>,
    pub wheel_radius_m: f64,
    pub wheel_centre_m: [f64; 3],
    pub wheel_axis: [f64; 3],
    pub grip_rad: f64,
    /// Lane width (m) and the desired path (x, y) along the road, every metre.
    pub lane_width_m: f64,
    pub desired_path: Vec<[f64; 2]>,
    /// Names of `Frame::signals`, in order (the CSV's columns, then `car_x`, `car_yaw`).
    pub signal_names: Vec<String>,
    pub frame_interval_s: f64,
    pub n_frames: usize,
}

/// One frame (every 10 ms of simulated time). Positions in the torso frame (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub t: f64,
    pub shoulder: [f64; 3],
    pub elbow: [f64; 3],
    pub wrist: [f64; 3],
    /// Each muscle's path: origin, wrap tangent points if any, insertion.
    pub muscle_paths: Vec<Vec<[f64; 3]>>,
    pub muscle_forces_n: Vec<f64>,
    pub activations: Vec<f64>,
    pub wheel_angle_rad: f64,
    /// Car pose on the road: x, y (m), yaw (rad).
    pub car: [f64; 3],
    pub signals: Vec<f64>,
}

/// Lane width drawn on the road (m): the lane change's offset.
pub fn lane_width_m(model: &Model) -> f64 {
    model.manoeuvres.lane_change.offset_m
}

/// The signals of one record: the CSV row, then the car's x and yaw.
pub fn signals_of(record: &StepRecord) -> Vec<f64> {
    let mut s = crate::edges::csv::row(record);
    s.push(record.x_m);
    s.push(record.yaw_rad);
    s
}

pub fn signal_names(model: &Model) -> Vec<String> {
    let mut names = crate::edges::csv::header(model);
    names.push("car_x".into());
    names.push("car_yaw".into());
    names
}

pub fn meta(model: &Model, params: &RunParams, n_frames: usize) -> Meta {
    let manoeuvre = Manoeuvre::from_file(params.scenario, &model.manoeuvres);
    let length = params.speed_m_s * params.duration_s + 40.0;
    let desired_path = (0..=length.ceil() as usize)
        .map(|x| [x as f64, manoeuvre.y_des(x as f64)])
        .collect();
    Meta {
        params: *params,
        upper_arm_length_m: model.arm.upper_length_m(),
        forearm_length_m: model.arm.forearm_length_m(),
        muscle_names: model.muscles.names().iter().map(|s| s.to_string()).collect(),
        fmax_n: model.muscles.fmax().to_vec(),
        wheel_radius_m: model.wheel.radius_m,
        wheel_centre_m: model.wheel.centre_m.into(),
        wheel_axis: model.wheel.axis().into(),
        grip_rad: params.grip_rad(),
        lane_width_m: lane_width_m(model),
        desired_path,
        signal_names: signal_names(model),
        frame_interval_s: model.control.timing.control_interval_s,
        n_frames,
    }
}

/// A frame from its signals alone (as a live run has them and as a recording stores
/// them), so that a replay rebuilds exactly the frames of the run.
pub fn frame_from_signals(model: &Model, params: &RunParams, signals: &[f64]) -> Frame {
    let names = signal_names(model);
    let col = |name: &str| -> usize { names.iter().position(|n| n == name).expect("a known signal") };
    let q: [f64; N_JOINTS] = {
        let mut q = [0.0; N_JOINTS];
        q[SHOULDER_Z] = signals[col("q_shoulder_z")];
        q[SHOULDER_Y] = signals[col("q_shoulder_y")];
        q[ELBOW] = signals[col("q_elbow")];
        q
    };
    let frames = ArmFrames::new(&model.arm, q);
    let geometry = MuscleGeometry::new(&model.muscles, &frames, params.elbow_wrap);
    let first_force = col(&format!("f_{}", model.muscles.muscles[0].name));
    let forces: Vec<f64> = signals[first_force..first_force + N_MUSCLES].to_vec();
    let fmax = model.muscles.fmax();
    Frame {
        t: signals[col("t")],
        shoulder: [0.0; 3],
        elbow: frames.elbow.into(),
        wrist: frames.wrist.into(),
        muscle_paths: geometry
            .paths
            .iter()
            .map(|p| p.points[..p.n_points].iter().map(|v| [v.x, v.y, v.z]).collect())
            .collect(),
        activations: forces.iter().zip(fmax.iter()).map(|(f, m)| f / m).collect(),
        muscle_forces_n: forces,
        wheel_angle_rad: signals[col("theta_sw")],
        car: [signals[col("car_x")], signals[col("y")], signals[col("car_yaw")]],
        signals: signals.to_vec(),
    }
}
