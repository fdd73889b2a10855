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
use crate::model::{Model, JOINT_NAMES, N_JOINTS};
use crate::HandwheelError;

/// Timing of the solves.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StaticOptimizationTiming {
    pub frames: usize,
    pub solver: &'static str,
    /// Geometry (moment arms) and force sharing per frame, median over `repeats` passes.
    pub per_frame_s: f64,
    pub total_s: f64,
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
    let qs: Vec<[f64; N_JOINTS]> = motion
        .rows
        .iter()
        .map(|r| std::array::from_fn(|j| r[cols[j]] * to_rad))
        .collect();
    let taus: Vec<[f64; N_JOINTS]> = torques
        .rows
        .iter()
        .map(|r| std::array::from_fn(|j| r[tcols[j]]))
        .collect();
    let config = ForceSharingConfig::from_model(model);
    let mut forces = vec![[0.0; crate::model::N_MUSCLES]; qs.len()];
    let mut reserves = vec![[0.0; N_JOINTS]; qs.len()];
    let repeats = 21;
    let mut passes = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let mut sharing = ForceSharing::new(config).with_solver(solver);
        let start = Instant::now();
        for (k, (q, tau)) in qs.iter().zip(&taus).enumerate() {
            let g = MuscleGeometry::new(&model.muscles, &ArmFrames::new(&model.arm, *q), elbow_wrap);
            let share = sharing
                .solve(&g, tau)
                .map_err(|e| HandwheelError::numerical(motion.times_s[k], format!("force sharing: {e}")))?;
            forces[k] = share.forces_n;
            reserves[k] = share.reserve_nm;
        }
        passes.push(start.elapsed().as_secs_f64());
    }
    passes.sort_by(f64::total_cmp);
    let total = passes[repeats / 2];
    let names = model.muscles.names();
    // Muscle forces (N), then the reserves (N m), named as OpenSim names its reserves.
    let mut labels: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    labels.extend(JOINT_NAMES.iter().map(|c| format!("{c}_reserve")));
    let table = Storage {
        name: "handwheel_forces",
        in_degrees: false,
        labels,
        times_s: motion.times_s.clone(),
        rows: forces
            .iter()
            .zip(&reserves)
            .map(|(f, r)| [f.as_slice(), r.as_slice()].concat())
            .collect(),
    };
    write_atomic(&dir.join(out_file), table.to_text().as_bytes())?;
    Ok(StaticOptimizationTiming {
        frames: qs.len(),
        solver: match solver {
            SharingSolver::ActiveSet => "active-set",
            SharingSolver::Clarabel => "clarabel",
        },
        per_frame_s: total / qs.len().max(1) as f64,
        total_s: total,
        repeats,
    })
}
