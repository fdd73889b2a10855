//! `handwheel report`: the paper's cases run, its Figs. 6-11 drawn, and every claim of its
//! Sec. 5 put beside handwheel's numbers (`report.md`, `report.html`, `report.json`),
//! with each case's `summary.json` and `timeseries.csv` under `cases/`.

pub mod cases;
pub mod claims;
pub(crate) mod document;
pub mod figures;
pub(crate) mod measures;
pub(crate) mod plots;

use std::path::Path;

use serde::Serialize;

use crate::edges::files::write_atomic;
use crate::model::Model;
use crate::sim::{PlantKind, RunOutput, Summary};
use crate::HandwheelError;
use cases::Cases;
use claims::Claim;
use document::Block;

/// What `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The plant every case ran with (`vehicle` or `internal`).
    pub plant: String,
    /// Every claim of Sec. 5, beside handwheel's numbers.
    pub claims: Vec<Claim>,
    /// How many of the claims agree.
    pub agreeing: usize,
    /// Case name -> its summary.
    pub cases: Vec<(String, Summary)>,
    /// The grip study (Fig. 11): one row per grip.
    pub grip_study: Vec<GripRow>,
    /// File names of the figures (PNG), in order.
    pub figures: Vec<String>,
}

/// One grip of the grip study (Fig. 11).
#[derive(Debug, Clone, Serialize)]
pub struct GripRow {
    /// Grip angle on the rim from 12 o'clock (deg).
    pub grip_deg: f64,
    /// Height of the grip point above the wheel centre with the wheel straight (mm).
    pub height_mm: f64,
    /// Peak absolute joint torques of the sinusoidal task at this grip (N m).
    pub peak_tau_nm: crate::sim::record::PeakTorques,
}

fn case_list(cases: &Cases) -> Vec<(String, &RunOutput)> {
    let mut v = vec![
        ("lane-change-reaction".to_string(), &cases.lane_reaction),
        ("lane-change-torque".to_string(), &cases.lane_torque),
    ];
    if let Some(w) = &cases.lane_reaction_wrapped {
        v.push(("lane-change-reaction-elbow-wrap".to_string(), w));
    }
    for g in &cases.grips {
        v.push((format!("sine-grip-{:.0}", g.grip_deg), &g.output));
    }
    v
}

/// The report as blocks: the title, then one section per part.
fn document(report: &Report) -> Vec<Block> {
    let mut b = vec![
        Block::Heading(1, "handwheel: the paper's results, reproduced and checked".into()),
        Block::Para(format!(
            "Mehrabi, Sharif Razavian and McPhee, Sec. 5, against handwheel with the `{}` plant. \
             {} of {} claims agree. Written by `handwheel report`; every number below is \
             recomputable from the CSV files under `cases/`.",
            report.plant,
            report.agreeing,
            report.claims.len()
        )),
        Block::Heading(2, "Claims of Sec. 5".into()),
    ];
    b.extend(claims_section(report));
    b.extend(cases_section(report));
    b.extend(grip_section(report));
    b.extend(figures_section());
    b
}

/// Each claim beside handwheel's figure, then why handwheel disagrees where it does.
fn claims_section(report: &Report) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Table {
        header: [
            "figure",
            "the paper says",
            "handwheel measures",
            "handwheel gets",
            "agrees",
        ]
        .map(String::from)
        .to_vec(),
        rows: report
            .claims
            .iter()
            .map(|c| {
                vec![
                    c.figure.to_string(),
                    c.paper.to_string(),
                    c.measure.to_string(),
                    c.handwheel.clone(),
                    if c.agrees { "yes" } else { "**no**" }.to_string(),
                ]
            })
            .collect(),
    });
    let notes: Vec<Block> = report
        .claims
        .iter()
        .filter_map(|c| {
            c.note
                .as_ref()
                .map(|n| Block::Para(format!("`{}` ({}): {n}", c.id, c.figure)))
        })
        .collect();
    if !notes.is_empty() {
        b.push(Block::Heading(2, "Why handwheel disagrees".into()));
        b.extend(notes);
    }
    b
}

/// Every case's summary figures.
fn cases_section(report: &Report) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading(2, "Cases".into()));
    b.push(Block::Table {
        header: [
            "case",
            "rms lateral error (m)",
            "max wheel angle (deg)",
            "peak tau elbow / shoulder_z / shoulder_y (N m)",
            "peak wrist force (N)",
            "reserve frames",
            "co-contraction index",
        ]
        .map(String::from)
        .to_vec(),
        rows: report
            .cases
            .iter()
            .map(|(name, s)| {
                vec![
                    format!("`{name}`"),
                    format!("{:.3}", s.rms_lateral_error_m),
                    format!("{:.1}", s.max_abs_theta_sw_deg),
                    format!(
                        "{:.2} / {:.2} / {:.2}",
                        s.peak_tau_nm.elbow, s.peak_tau_nm.shoulder_z, s.peak_tau_nm.shoulder_y
                    ),
                    format!("{:.1}", s.peak_wrist_force_n),
                    format!("{} of {}", s.reserve_frames, s.steps),
                    format!("{:.3}", s.co_contraction_index),
                ]
            })
            .collect(),
    });
    b
}

/// The grip study of Fig. 11 and its answer.
fn grip_section(report: &Report) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading(2, "Grip study (Fig. 11)".into()));
    b.push(Block::Para(
        "Sinusoidal steering at each grip; the grip angle is measured on the rim from 12 o'clock, \
         the height is the grip point's above the wheel centre with the wheel straight."
            .into(),
    ));
    b.push(Block::Table {
        header: [
            "grip (deg)",
            "height (mm)",
            "peak shoulder_z (N m)",
            "peak shoulder_y (N m)",
            "peak elbow (N m)",
        ]
        .map(String::from)
        .to_vec(),
        rows: report
            .grip_study
            .iter()
            .map(|g| {
                vec![
                    format!("{:.0}", g.grip_deg),
                    format!("{:.0}", g.height_mm),
                    format!("{:.2}", g.peak_tau_nm.shoulder_z),
                    format!("{:.2}", g.peak_tau_nm.shoulder_y),
                    format!("{:.2}", g.peak_tau_nm.elbow),
                ]
            })
            .collect(),
    });
    let transfer = report.claims.iter().find(|c| c.id == "grip_load_transfer");
    if let Some(c) = transfer {
        b.push(Block::Para(format!(
            "Does a higher grip move load from the vertical shoulder rotator (shoulder_y) to the \
             horizontal one (shoulder_z)? {}: {}.",
            if c.agrees { "Yes" } else { "No" },
            c.handwheel
        )));
    }
    b
}

/// Every figure with its caption.
fn figures_section() -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading(2, "Figures".into()));
    for (file, caption) in figures::FIGURES {
        b.push(Block::Para(caption.to_string()));
        b.push(Block::Image {
            alt: caption.to_string(),
            file: file.to_string(),
        });
    }
    b
}

/// Run the cases and write the whole report to `out`. Files already written stay if a
/// later step fails.
pub fn write_report(model: &Model, plant: PlantKind, out: &Path) -> Result<Report, HandwheelError> {
    std::fs::create_dir_all(out).map_err(|e| HandwheelError::Io(format!("{}: {e}", out.display())))?;
    let cases = Cases::run(model, plant)?;
    for (name, output) in case_list(&cases) {
        crate::edges::write_run(model, output, &out.join("cases").join(name))?;
    }
    figures::draw_all(model, &cases, out)?;
    let claims = claims::evaluate(model, &cases);
    let report = Report {
        plant: plant.as_str().into(),
        agreeing: claims.iter().filter(|c| c.agrees).count(),
        claims,
        cases: case_list(&cases)
            .into_iter()
            .map(|(n, o)| (n, o.summary.clone()))
            .collect(),
        grip_study: cases
            .grips
            .iter()
            .map(|g| GripRow {
                grip_deg: g.grip_deg,
                height_mm: g.height_m * 1e3,
                peak_tau_nm: g.output.summary.peak_tau_nm.clone(),
            })
            .collect(),
        figures: figures::FIGURES.iter().map(|(f, _)| f.to_string()).collect(),
    };
    let blocks = document(&report);
    write_atomic(&out.join("report.md"), document::to_markdown(&blocks).as_bytes())?;
    write_atomic(
        &out.join("report.html"),
        document::to_html("handwheel report", &blocks).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| HandwheelError::Io(e.to_string()))?;
    write_atomic(&out.join("report.json"), json.as_bytes())?;
    Ok(report)
}
