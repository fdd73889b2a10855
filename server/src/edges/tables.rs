//! Generated tables for people: the moment arm of every muscle about every coordinate
//! over the steering range (model-notes: "tabulate every moment arm's sign over the poses
//! the steering range reaches").

use std::fmt::Write;

use crate::model::closed_chain::ChainKinematics;
use crate::model::muscle_geometry::MuscleGeometry;
use crate::model::{Model, JOINT_NAMES, N_JOINTS};
use crate::HandwheelError;

/// A markdown table: rows = muscle x coordinate, columns = wheel angle from `-range_deg`
/// to `+range_deg` in steps of `step_deg`; entries are moment arms in mm (positive:
/// the muscle's pull turns the coordinate positive: shoulder_z adduction, shoulder_y
/// flexion, elbow flexion).
pub fn moment_arm_sign_table(
    model: &Model,
    grip_rad: f64,
    elbow_wrap: bool,
    range_deg: f64,
    step_deg: f64,
) -> Result<String, HandwheelError> {
    let n = (range_deg / step_deg).round() as i64;
    let thetas: Vec<f64> = (-n..=n).map(|k| k as f64 * step_deg).collect();
    let mut arms = Vec::with_capacity(thetas.len());
    for &deg in &thetas {
        let k = ChainKinematics::new(model, grip_rad, deg.to_radians(), 0.0)
            .map_err(|e| HandwheelError::numerical(0.0, format!("{e} at wheel angle {deg} deg")))?;
        arms.push(MuscleGeometry::new(&model.muscles, &k.frames, elbow_wrap).moment_arms);
    }
    let mut s = String::new();
    let _ = write!(s, "| muscle | coordinate |");
    for deg in &thetas {
        let _ = write!(s, " {deg:+.0} deg |");
    }
    s.push('\n');
    s.push_str("|---|---|");
    s.push_str(&"---:|".repeat(thetas.len()));
    s.push('\n');
    for (i, mu) in model.muscles.muscles.iter().enumerate() {
        for (j, joint) in JOINT_NAMES.iter().enumerate().take(N_JOINTS) {
            if arms.iter().all(|a| a[j][i].abs() < 1e-12) {
                continue; // the muscle does not cross this joint
            }
            let _ = write!(s, "| {} | {joint} |", mu.name);
            for a in &arms {
                let _ = write!(s, " {:+.1} |", a[j][i] * 1e3);
            }
            s.push('\n');
        }
    }
    Ok(s)
}
