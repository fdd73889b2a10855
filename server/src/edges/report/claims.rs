//! Each claim of the paper's Sec. 5, the figure handwheel gets for it, and whether the two
//! agree. Every definition is stated with the claim, so a reader can recompute it from the
//! runs' CSV files.

use serde::Serialize;

use super::cases::Cases;
use crate::model::kinematics::ArmFrames;
use crate::model::muscle_geometry::{Body, MuscleGeometry};
use crate::model::{Model, ELBOW, SHOULDER_Y, SHOULDER_Z};
use crate::sim::{RunOutput, StepRecord};

#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    pub id: &'static str,
    pub figure: &'static str,
    /// What the paper says.
    pub paper: &'static str,
    /// How handwheel measures it.
    pub measure: &'static str,
    /// handwheel's numbers.
    pub handwheel: String,
    pub agrees: bool,
    /// Why, where handwheel disagrees and the model data explain it.
    pub note: Option<String>,
}

fn peak(records: &[StepRecord], f: impl Fn(&StepRecord) -> f64) -> f64 {
    records.iter().map(f).fold(0.0, |m, v| m.max(v.abs()))
}

fn wrist_force_norm(r: &StepRecord) -> f64 {
    r.wrist_force_n.iter().map(|f| f * f).sum::<f64>().sqrt()
}

fn joint_torque_norm(r: &StepRecord) -> f64 {
    r.tau_nm.iter().map(|t| t * t).sum::<f64>().sqrt()
}

fn rms(records: &[StepRecord], f: impl Fn(&StepRecord) -> f64) -> f64 {
    (records.iter().map(|r| f(r).powi(2)).sum::<f64>() / records.len().max(1) as f64).sqrt()
}

/// Share of a muscle's moment about joint `j` that opposes the net muscle moment there,
/// weighted by the moment's size over the run (0: pure agonist, 1: pure antagonist).
pub fn antagonist_share(model: &Model, out: &RunOutput, muscle: usize, j: usize) -> f64 {
    let (mut anti, mut all) = (0.0, 0.0);
    for r in &out.records {
        let g = MuscleGeometry::new(
            &model.muscles,
            &ArmFrames::new(&model.arm, r.q_rad),
            out.params.elbow_wrap,
        );
        let net: f64 = (0..r.forces_n.len())
            .map(|i| g.moment_arms[j][i] * r.forces_n[i])
            .sum();
        let c = g.moment_arms[j][muscle] * r.forces_n[muscle];
        all += c.abs();
        if c * net < 0.0 {
            anti += c.abs();
        }
    }
    if all > 0.0 {
        anti / all
    } else {
        0.0
    }
}

/// Peak activation (f / Fmax) of a muscle over the frames that needed no reserve.
pub fn peak_activation_without_reserves(model: &Model, out: &RunOutput, muscle: usize) -> (f64, usize) {
    let threshold = model.control.force_sharing.reserve_report_threshold_nm;
    let fmax = model.muscles.muscles[muscle].fmax_n;
    let clean: Vec<&StepRecord> = out
        .records
        .iter()
        .filter(|r| r.reserve_nm.iter().all(|t| t.abs() <= threshold))
        .collect();
    (
        clean
            .iter()
            .map(|r| r.forces_n[muscle] / fmax)
            .fold(0.0, f64::max),
        clean.len(),
    )
}

/// Smallest and largest moment arm (m) of a muscle about joint `j` over a run.
pub fn moment_arm_range(model: &Model, out: &RunOutput, muscle: usize, j: usize) -> (f64, f64) {
    out.records
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            let g = MuscleGeometry::new(
                &model.muscles,
                &ArmFrames::new(&model.arm, r.q_rad),
                out.params.elbow_wrap,
            );
            (lo.min(g.moment_arms[j][muscle]), hi.max(g.moment_arms[j][muscle]))
        })
}

/// The muscle with the largest mean moment arm about joint `j` over a run.
pub fn largest_moment_arm(model: &Model, out: &RunOutput, j: usize) -> usize {
    let mut sums = vec![0.0; model.muscles.muscles.len()];
    for r in &out.records {
        let g = MuscleGeometry::new(
            &model.muscles,
            &ArmFrames::new(&model.arm, r.q_rad),
            out.params.elbow_wrap,
        );
        for (i, s) in sums.iter_mut().enumerate() {
            *s += g.moment_arms[j][i];
        }
    }
    (0..sums.len())
        .max_by(|&a, &b| sums[a].total_cmp(&sums[b]))
        .unwrap_or(0)
}

/// Peak activation (f / Fmax) of a muscle over every frame.
pub fn peak_activation_all(model: &Model, out: &RunOutput, muscle: usize) -> (f64, usize) {
    let fmax = model.muscles.muscles[muscle].fmax_n;
    (
        out.records
            .iter()
            .map(|r| r.forces_n[muscle] / fmax)
            .fold(0.0, f64::max),
        out.records.len(),
    )
}

fn idx(model: &Model, name: &str) -> usize {
    model.muscles.index_of(name).expect("a muscle of Table 1")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        0.0
    } else if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    }
}

pub fn evaluate(model: &Model, cases: &Cases) -> Vec<Claim> {
    let react = &cases.lane_reaction;
    let torque = &cases.lane_torque;
    let rr = &react.records;
    let mut claims = Vec::new();

    // Fig. 6(a): the car follows the lane change.
    let y_end = rr.last().map_or(0.0, |r| r.y_m);
    let y_goal = rr.last().map_or(0.0, |r| r.y_des_m);
    let rms_lat = react.summary.rms_lateral_error_m;
    claims.push(Claim {
        id: "path",
        figure: "Fig. 6(a)",
        paper: "The MPC steers the car along the step-like lane change at 10 m/s.",
        measure: "rms lateral error over the run; lateral offset at the end against the target",
        handwheel: format!(
            "rms {:.3} m; end {:.3} m for {:.3} m (reaction criterion)",
            rms_lat, y_end, y_goal
        ),
        note: None,
        agrees: rms_lat < 0.15 && (y_end - y_goal).abs() < 0.1,
    });

    // Fig. 8: wrist forces smaller with the reaction criterion.
    let f_r = peak(rr, wrist_force_norm);
    let f_t = peak(&torque.records, wrist_force_norm);
    let f_rms = (rms(rr, wrist_force_norm), rms(&torque.records, wrist_force_norm));
    claims.push(Claim {
        id: "wrist_force",
        figure: "Fig. 8(b, d)",
        paper: "Wrist reaction forces found with Eq. 4 (reaction) are significantly smaller than with Eq. 5 (torque).",
        measure: "peak and rms of |F_wrist|; agrees when the peak ratio is below 0.8",
        handwheel: format!(
            "peak {:.1} N vs {:.1} N (ratio {:.2}); rms {:.1} N vs {:.1} N",
            f_r,
            f_t,
            f_r / f_t,
            f_rms.0,
            f_rms.1
        ),
        note: None,
        agrees: f_r / f_t < 0.8,
    });

    // Fig. 8: joint torques smaller with the torque criterion.
    let t_r = peak(rr, joint_torque_norm);
    let t_t = peak(&torque.records, joint_torque_norm);
    let t_rms = (
        rms(rr, joint_torque_norm),
        rms(&torque.records, joint_torque_norm),
    );
    claims.push(Claim {
        id: "joint_torque",
        figure: "Fig. 8(a, c)",
        paper: "Conversely, the joint torques are smaller with the torque criterion.",
        measure: "peak and rms of |tau| (all three joints); agrees when both are smaller with Eq. 5",
        handwheel: format!(
            "peak {:.2} N m (torque) vs {:.2} N m (reaction); rms {:.2} vs {:.2} N m",
            t_t, t_r, t_rms.1, t_rms.0
        ),
        note: None,
        agrees: t_t < t_r && t_rms.1 < t_rms.0,
    });

    // Figs. 9-10: little co-contraction.
    let cci = react.summary.co_contraction_index;
    claims.push(Claim {
        id: "co_contraction",
        figure: "Figs. 9-10",
        paper: "Little agonist/antagonist co-contraction: a motion with minimum effort.",
        measure: "co-contraction index: antagonist over agonist joint moments, summed over joints and time; agrees below 0.25",
        handwheel: format!("{cci:.3}"),
        note: None,
        agrees: cci < 0.25,
    });

    // Fig. 10: infraspinatus and trapezius inactive.
    for (name, full) in [("INFRA", "Infraspinatus"), ("TRA", "Trapezius")] {
        let (a, clean) = peak_activation_without_reserves(model, react, idx(model, name));
        let (a_all, _) = peak_activation_all(model, react, idx(model, name));
        claims.push(Claim {
            id: if name == "INFRA" { "infraspinatus_inactive" } else { "trapezius_inactive" },
            figure: "Fig. 10",
            paper: if name == "INFRA" {
                "Infraspinatus is inactive or insignificantly active."
            } else {
                "Trapezius is inactive or insignificantly active."
            },
            measure: "peak activation f/Fmax in the frames that needed no reserve actuator; agrees below 0.05",
            handwheel: format!("{full}: {a:.3} over {clean} frames without reserves ({a_all:.3} over all frames)"),
            note: (a >= 0.05).then(|| {
                let (lo, hi) = moment_arm_range(model, react, idx(model, name), SHOULDER_Z);
                format!(
                    "Table 1's straight {name} line has a shoulder_z moment arm of {:.0} to {:.0} mm over the run{}; \
                     static optimisation uses it whenever the shoulder_z torque is positive.",
                    lo * 1e3,
                    hi * 1e3,
                    if largest_moment_arm(model, react, SHOULDER_Z) == idx(model, name) {
                        ", the largest of all 14 muscles"
                    } else {
                        ""
                    }
                )
            }),
            agrees: a < 0.05,
        });
    }

    // Figs. 9-10: deltoid and TRIlong are the antagonists.
    let delt = idx(model, "DELT");
    let trilong = idx(model, "TRIlong");
    let delt_y = antagonist_share(model, react, delt, SHOULDER_Y);
    let delt_z = antagonist_share(model, react, delt, SHOULDER_Z);
    let tri = antagonist_share(model, react, trilong, ELBOW);
    let share_measure = "share of the muscle's moment that opposes the net muscle moment at the joint, over the run; agrees above 0.5";
    claims.push(Claim {
        id: "deltoid_antagonist",
        figure: "Fig. 10",
        paper: "The deltoid is the antagonist at the shoulder.",
        measure: share_measure,
        handwheel: format!("DELT {delt_z:.2} about shoulder_z, {delt_y:.2} about shoulder_y"),
        note: None,
        agrees: delt_y.max(delt_z) > 0.5,
    });
    claims.push(Claim {
        id: "triceps_antagonist",
        figure: "Fig. 9",
        paper: "The long head of triceps is the antagonist at the elbow.",
        measure: share_measure,
        handwheel: format!("TRIlong {tri:.2} about the elbow"),
        note: (tri <= 0.5).then(|| {
            let (lo, hi) = moment_arm_range(model, react, trilong, ELBOW);
            let wrapped = cases
                .lane_reaction_wrapped
                .as_ref()
                .map(|w| {
                    let (wlo, whi) = moment_arm_range(model, w, trilong, ELBOW);
                    format!(
                        " With `--elbow-wrap true` its moment arm is {:.1} to {:.1} mm (an extensor) and its share {:.2}: \
                         it then works as an agonist, when the elbow needs extension.",
                        wlo * 1e3,
                        whi * 1e3,
                        antagonist_share(model, w, trilong, ELBOW)
                    )
                })
                .unwrap_or_default();
            format!(
                "With Table 1's straight lines TRIlong's elbow moment arm is {:.1} to {:.1} mm over the run \
                 (positive: flexion), so it cannot extend the elbow.{wrapped}",
                lo * 1e3,
                hi * 1e3
            )
        }),
        agrees: tri > 0.5,
    });

    // Fig. 10: deltoid force smaller than the other agonists.
    let shoulder_muscles: Vec<usize> = model
        .muscles
        .muscles
        .iter()
        .enumerate()
        .filter(|(i, m)| m.origin_body == Body::Torso && *i != delt)
        .map(|(i, _)| i)
        .collect();
    let peaks: Vec<f64> = shoulder_muscles
        .iter()
        .map(|&i| {
            react.summary.peak_muscle_force_n[&model.muscles.muscles[i].name]
                .as_f64()
                .unwrap_or(0.0)
        })
        .collect();
    let delt_peak = peak(rr, |r| r.forces_n[delt]);
    let med = median(peaks.clone());
    claims.push(Claim {
        id: "deltoid_small",
        figure: "Fig. 10",
        paper: "The deltoid force is smaller than the other agonist muscle forces (gravity helps).",
        measure: "deltoid's peak force against the median peak of the other muscles from the torso; agrees below it",
        handwheel: format!("DELT {delt_peak:.0} N; median of the other shoulder muscles {med:.0} N"),
        note: (delt_peak >= med).then(|| {
            let (lo, hi) = moment_arm_range(model, react, delt, SHOULDER_Y);
            format!(
                "Table 1's DELT runs from behind the joint: its shoulder_y moment arm is {:.1} to {:.1} mm \
                 (negative: extension), the main shoulder extensor of the set, so it carries the extension moments.",
                lo * 1e3,
                hi * 1e3
            )
        }),
        agrees: delt_peak < med,
    });

    // Fig. 6(a): the muscle-driven forward dynamics follows the reference motion.
    let wheel_err = rms(rr, |r| r.theta_rad - r.theta_des_rad).to_degrees();
    claims.push(Claim {
        id: "forward_dynamics",
        figure: "Fig. 6(a)",
        paper: "Driven by the optimal muscle forces (and the reflex), the forward dynamics follows the path.",
        measure: "rms of wheel angle minus the MPC's command over the run; agrees below 1 deg",
        handwheel: format!("{wheel_err:.3} deg"),
        note: None,
        agrees: wheel_err < 1.0,
    });

    // Fig. 11: grip effects.
    let peaks_of = |j: usize| -> Vec<f64> {
        cases
            .grips
            .iter()
            .map(|g| peak(&g.output.records, |r| r.tau_nm[j]))
            .collect()
    };
    let span = |v: &[f64]| {
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let (pz, py, pe) = (peaks_of(SHOULDER_Z), peaks_of(SHOULDER_Y), peaks_of(ELBOW));
    claims.push(Claim {
        id: "grip_shoulder_vs_elbow",
        figure: "Fig. 11(b)",
        paper: "The grip position has a greater effect on the shoulder torques than on the elbow torque.",
        measure: "spread (max - min) over the grips of each joint's peak |tau|; agrees when a shoulder spread exceeds the elbow's",
        handwheel: format!(
            "spread shoulder_z {:.2}, shoulder_y {:.2}, elbow {:.2} N m",
            span(&pz),
            span(&py),
            span(&pe)
        ),
        note: None,
        agrees: span(&pz).max(span(&py)) > span(&pe),
    });
    let (hi, lo) = (0, cases.grips.len() - 1);
    claims.push(Claim {
        id: "grip_load_transfer",
        figure: "Fig. 11(b)",
        paper: "Holding the wheel higher moves load from the shoulder's vertical rotator to its horizontal rotator.",
        measure: "peak |tau| of shoulder_y (vertical-plane rotator) and shoulder_z (horizontal) at the highest against the lowest grip",
        handwheel: format!(
            "grip {:.0} -> {:.0} deg: shoulder_y {:.2} -> {:.2}, shoulder_z {:.2} -> {:.2} N m",
            cases.grips[lo].grip_deg,
            cases.grips[hi].grip_deg,
            py[lo],
            py[hi],
            pz[lo],
            pz[hi]
        ),
        note: None,
        agrees: py[hi] < py[lo] && pz[hi] > pz[lo],
    });
    debug_assert!(claims.iter().all(|c| !c.handwheel.contains("NaN")));
    claims
}
