//! The scene's input: the fields of the server's `Meta` and `Frame` messages (design.md,
//! `server/src/edges/protocol.rs`) that the viewer draws. Both builds read them from the
//! same JSON: the page passes the WebSocket's text, the native snapshot serialises the
//! frames it rebuilds from a recording. Unknown fields are ignored.

use serde::Deserialize;

use crate::ViewerError;

/// Once per run. Positions in the torso frame (m): origin at the right shoulder, X
/// forward, Y left, Z up.
#[derive(Debug, Clone, Deserialize)]
pub struct SceneMeta {
    pub muscle_names: Vec<String>,
    pub wheel_radius_m: f64,
    pub wheel_centre_m: [f64; 3],
    /// Unit vector of the column, pointing back toward the driver and up.
    pub wheel_axis: [f64; 3],
    pub lane_width_m: f64,
    /// The desired path (x, y) on the road (m).
    pub desired_path: Vec<[f64; 2]>,
    pub frame_interval_s: f64,
}

/// One frame (every 10 ms of simulated time).
#[derive(Debug, Clone, Deserialize)]
pub struct SceneFrame {
    pub t: f64,
    pub shoulder: [f64; 3],
    pub elbow: [f64; 3],
    pub wrist: [f64; 3],
    /// Origin, wrap tangent points if any, insertion.
    pub muscle_paths: Vec<Vec<[f64; 3]>>,
    /// f / Fmax of each muscle.
    pub activations: Vec<f64>,
    pub wheel_angle_rad: f64,
    /// x, y (m), yaw (rad) on the road.
    pub car: [f64; 3],
}

/// A message of the protocol: `{"type": "meta", ...}` or `{"type": "frame", ...}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum Message {
    Meta(SceneMeta),
    Frame(SceneFrame),
}

fn parse<T: serde::de::DeserializeOwned>(what: &str, json: &str) -> Result<T, ViewerError> {
    serde_json::from_str(json).map_err(|e| ViewerError::invalid(what, format!("not a {what} message: {e}")))
}

impl SceneMeta {
    /// From a `meta` message, with or without its `type` tag.
    pub fn from_json(json: &str) -> Result<Self, ViewerError> {
        match parse::<Message>("meta", json) {
            Ok(Message::Meta(m)) => Ok(m),
            Ok(Message::Frame(_)) => Err(ViewerError::invalid("meta", "got a frame message")),
            Err(_) => parse("meta", json),
        }
    }
}

impl SceneFrame {
    /// From a `frame` message, with or without its `type` tag (its values are checked
    /// when the viewer takes it, `Viewer::push_frame`).
    pub fn from_json(json: &str) -> Result<Self, ViewerError> {
        match parse::<Message>("frame", json) {
            Ok(Message::Frame(f)) => Ok(f),
            Ok(Message::Meta(_)) => Err(ViewerError::invalid("frame", "got a meta message")),
            Err(_) => parse("frame", json),
        }
    }

    /// Every number finite, one activation per muscle path.
    pub fn check(&self) -> Result<(), ViewerError> {
        let finite = self.t.is_finite()
            && self.wheel_angle_rad.is_finite()
            && [self.shoulder, self.elbow, self.wrist]
                .iter()
                .flatten()
                .chain(self.car.iter())
                .chain(self.activations.iter())
                .all(|v| v.is_finite())
            && self
                .muscle_paths
                .iter()
                .flatten()
                .flatten()
                .all(|v| v.is_finite());
        if !finite {
            return Err(ViewerError::invalid(
                "frame",
                format!("a value at t = {} s is not finite", self.t),
            ));
        }
        if self.muscle_paths.len() != self.activations.len() {
            return Err(ViewerError::invalid(
                "frame.activations",
                format!(
                    "{} activations for {} muscle paths",
                    self.activations.len(),
                    self.muscle_paths.len()
                ),
            ));
        }
        Ok(())
    }
}
