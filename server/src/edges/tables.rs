//! Generated tables for people: the moment arm of every muscle about every coordinate
//! over the steering range (docs/model-notes.md: "tabulate every moment arm's sign over the poses
//! the steering range reaches"), and the suspension's kinematic curves.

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

/// A markdown table of the suspension's kinematic curves (left corners) over wheel travel
/// from -80 to +80 mm: toe, camber, half-track change and roll-centre height, front and rear.
pub fn suspension_curves_table(model: &Model) -> String {
    let car = &model.car;
    let mut s = String::from(
        "| travel (mm) | front toe (deg) | front camber (deg) | front half track (mm) | front roll centre (mm) \
         | rear toe (deg) | rear camber (deg) | rear half track (mm) | rear roll centre (mm) |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for k in -8..=8 {
        let z = 0.01 * k as f64;
        let f = car.front_table.at(z, 0.0);
        let r = car.rear_table.at(z, 0.0);
        let _ = writeln!(
            s,
            "| {:+.0} | {:+.3} | {:+.3} | {:.1} | {:.1} | {:+.3} | {:+.3} | {:.1} | {:.1} |",
            z * 1e3,
            f.steer_rad.to_degrees(),
            f.camber_rad.to_degrees(),
            f.contact_y_m * 1e3,
            f.roll_centre_height_m * 1e3,
            r.steer_rad.to_degrees(),
            r.camber_rad.to_degrees(),
            r.contact_y_m * 1e3,
            r.roll_centre_height_m * 1e3
        );
    }
    let k = car.front_table.at(0.0, 0.0);
    let axis = crate::math::Vec3::from(k.kingpin_axis);
    let _ = writeln!(
        s,
        "\nkingpin inclination {:.1} deg, caster {:.1} deg, mechanical trail {:.1} mm, scrub radius {:.1} mm; \
         overall steering ratio at centre {:.2}; largest closure residual {:.1e} m",
        (-axis.y).atan2(axis.z).to_degrees(),
        (-axis.x).atan2(axis.z).to_degrees(),
        (k.kingpin_ground[0] - k.contact[0]) * 1e3,
        (k.contact[1] - k.kingpin_ground[1]) * 1e3,
        car.steering_ratio_at_centre(),
        car.front_table.max_closure_residual_m().max(car.rear_table.max_closure_residual_m().abs()),
    );
    s
}
