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

/// The `type` tag of a protocol message (`{"type": "meta", ...}`, `{"type": "frame",
/// ...}`), read without keeping anything else: a message is then parsed once, straight
/// into its struct (serde's tagged enums buffer the whole message first, which cost the
/// page more than the frame's drawing).
#[derive(Deserialize)]
struct TypeTag<'a> {
    #[serde(rename = "type", borrow, default)]
    kind: Option<std::borrow::Cow<'a, str>>,
}

/// `json` as a `what` message: its tag, if it has one, must say so.
fn parse<T: serde::de::DeserializeOwned>(what: &str, json: &str) -> Result<T, ViewerError> {
    let bad = |e: serde_json::Error| ViewerError::invalid(what, format!("not a {what} message: {e}"));
    let tag: TypeTag = serde_json::from_str(json).map_err(bad)?;
    if let Some(kind) = tag.kind.filter(|k| k != what) {
        return Err(ViewerError::invalid(what, format!("got a {kind} message")));
    }
    serde_json::from_str(json).map_err(bad)
}

impl SceneMeta {
    /// From a `meta` message, with or without its `type` tag.
    pub fn from_json(json: &str) -> Result<Self, ViewerError> {
        parse("meta", json)
    }
}

impl SceneFrame {
    /// From a `frame` message, with or without its `type` tag (its values are checked
    /// when the viewer takes it, `Viewer::push_frame`).
    pub fn from_json(json: &str) -> Result<Self, ViewerError> {
        parse("frame", json)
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

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: &str = r#""t":0.5,"shoulder":[0,0,0],"elbow":[0.1,0,0],"wrist":[0.2,0,0],
        "muscle_paths":[[[0,0,0],[0.1,0,0]]],"activations":[0.25],"wheel_angle_rad":0.1,
        "car":[1,2,0.01],"signals":[1,2,3]"#;

    #[test]
    fn a_frame_parses_with_its_tag_without_it_and_with_an_escaped_tag() {
        for json in [
            format!(r#"{{"type":"frame",{FRAME}}}"#),
            format!("{{{FRAME}}}"),
            format!(r#"{{{FRAME},"type":"fr\u0061me"}}"#),
        ] {
            let f = SceneFrame::from_json(&json).unwrap();
            assert_eq!(
                (f.t, f.activations.as_slice(), f.car),
                (0.5, &[0.25][..], [1.0, 2.0, 0.01])
            );
        }
    }

    #[test]
    fn a_message_of_another_type_is_refused_by_name() {
        let e = SceneFrame::from_json(&format!(r#"{{"type":"meta",{FRAME}}}"#)).unwrap_err();
        assert!(e.to_string().contains("got a meta message"), "{e}");
        let e = SceneFrame::from_json(r#"{"type":"frame","t":1}"#).unwrap_err();
        assert!(e.to_string().contains("missing field"), "{e}");
    }
}
