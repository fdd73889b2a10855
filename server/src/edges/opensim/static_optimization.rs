//! `handwheel static-optimization DIR`: handwheel's force sharing (Eq. 6-8) on the frames of
//! an export (`motion.mot` and `joint_torques.sto`, or OpenSim's own inverse dynamics),
//! timed, its forces written in OpenSim's StaticOptimization layout, so that
//! `tools/opensim/compare_static_optimization.py` can put it beside OpenSim's.

use std::path::Path;
use std::time::Instant;

use super::storage::{Storage, StorageTable};
use crate::control::{ForceSharing, ForceSharingConfig, SharingSolver};
use crate::edges::files::write_atomic;
use crate::model::kinematics::ArmFrames;
use crate::model::muscle_geometry::MuscleGeometry;
use crate::model::{Model, JOINT_NAMES, MAX_MUSCLES, N_JOINTS};
use crate::HandwheelError;

/// Timing of the solves.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StaticOptimizationTiming {
    /// Frames solved (rows of `motion.mot`).
    pub frames: usize,
    /// The force-sharing solver used: `active-set` or `clarabel`.
    pub solver: &'static str,
    /// Geometry (moment arms) and force sharing per frame, median over `repeats` passes.
    pub per_frame_s: f64,
    /// One pass over every frame, median over `repeats` passes (s).
    pub total_s: f64,
    /// Passes over every frame that were timed.
    pub repeats: usize,
}

fn read(dir: &Path, file: &str) -> Result<StorageTable, HandwheelError> {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| HandwheelError::invalid("export", format!("cannot read {}: {e}", path.display())))?;
    StorageTable::parse(file, &text)
}

/// `torques`: the joint-torque file, relative to `dir` (default `joint_torques.sto`; e.g.
/// OpenSim's own inverse dynamics, `opensim_id/inverse_dynamics.sto`). The forces go to
/// `out_file` in `dir`.
pub fn run(
    model: &Model,
    dir: &Path,
    torques: &str,
    out_file: &str,
    elbow_wrap: bool,
    solver: SharingSolver,
) -> Result<StaticOptimizationTiming, HandwheelError> {
    let frames = read_frames(dir, torques)?;
    let repeats = 21;
    let mut passes = Vec::with_capacity(repeats);
    let mut shared = Vec::with_capacity(frames.q_rad.len());
    for _ in 0..repeats {
        let mut sharing = ForceSharing::new(ForceSharingConfig::from_model(model)).with_solver(solver);
        let start = Instant::now();
        share_every_frame(model, &mut sharing, &frames, elbow_wrap, &mut shared)?;
        passes.push(start.elapsed().as_secs_f64());
    }
    passes.sort_by(f64::total_cmp);
    let total = passes[repeats / 2];
    // Muscle forces (N), then the reserves (N m), named as OpenSim names its reserves.
    let mut labels: Vec<String> = model.muscles.names().iter().map(|n| n.to_string()).collect();
    labels.extend(JOINT_NAMES.iter().map(|c| format!("{c}_reserve")));
    let table = Storage {
        name: "handwheel_forces",
        in_degrees: false,
        labels,
        times_s: frames.times_s.clone(),
        rows: shared
            .iter()
            .map(|(f, r)| [&f[..model.muscles.len()], r.as_slice()].concat())
            .collect(),
    };
    write_atomic(&dir.join(out_file), table.to_text().as_bytes())?;
    Ok(StaticOptimizationTiming {
        frames: frames.q_rad.len(),
        solver: solver.as_str(),
        per_frame_s: total / frames.q_rad.len().max(1) as f64,
        total_s: total,
        repeats,
    })
}

/// The frames of an export: times, coordinates and joint torques.
struct Frames {
    times_s: Vec<f64>,
    q_rad: Vec<[f64; N_JOINTS]>,
    tau_nm: Vec<[f64; N_JOINTS]>,
}

/// motion.mot and the torque file `torques` of the export in `dir`, checked to have the
/// coordinates' columns and as many rows.
fn read_frames(dir: &Path, torques: &str) -> Result<Frames, HandwheelError> {
    let motion = read(dir, "motion.mot")?;
    let torques = read(dir, torques)?;
    let cols: Vec<usize> = JOINT_NAMES
        .iter()
        .map(|c| {
            motion
                .column(c)
                .ok_or_else(|| HandwheelError::invalid("export", format!("motion.mot has no `{c}`")))
        })
        .collect::<Result<_, _>>()?;
    let tcols: Vec<usize> = JOINT_NAMES
        .iter()
        .map(|c| {
            torques.column(&format!("{c}_moment")).ok_or_else(|| {
                HandwheelError::invalid("export", format!("the torque file has no `{c}_moment`"))
            })
        })
        .collect::<Result<_, _>>()?;
    if motion.rows.len() != torques.rows.len() {
        return Err(HandwheelError::invalid(
            "export",
            "the motion and the torques differ in length",
        ));
    }
    let to_rad = if motion.in_degrees {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    Ok(Frames {
        q_rad: motion
            .rows
            .iter()
            .map(|r| std::array::from_fn(|j| r[cols[j]] * to_rad))
            .collect(),
        tau_nm: torques
            .rows
            .iter()
            .map(|r| std::array::from_fn(|j| r[tcols[j]]))
            .collect(),
        times_s: motion.times_s,
    })
}

/// Force sharing on every frame with `sharing`: each frame's muscle forces (N) and
/// reserves (N m), into `out` (cleared first; no allocation once it has the capacity).
fn share_every_frame(
    model: &Model,
    sharing: &mut ForceSharing,
    frames: &Frames,
    elbow_wrap: bool,
    out: &mut Vec<([f64; MAX_MUSCLES], [f64; N_JOINTS])>,
) -> Result<(), HandwheelError> {
    out.clear();
    for (k, (q, tau)) in frames.q_rad.iter().zip(&frames.tau_nm).enumerate() {
        let g = MuscleGeometry::new(&model.muscles, &ArmFrames::new(&model.arm, *q), elbow_wrap);
        let share = sharing
            .solve(&g, tau)
            .map_err(|e| HandwheelError::numerical(frames.times_s[k], format!("force sharing: {e}")))?;
        out.push((share.forces_n, share.reserve_nm));
    }
    Ok(())
}
