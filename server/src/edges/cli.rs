//! The `handwheel` command line (design.md). Bad option values name the option and the
//! allowed range and exit with status 2 before anything runs; a numerical failure keeps
//! what was computed up to it, says when and why, and exits with status 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::edges::run_files::write_run;
use crate::model::Model;
use crate::sim::{run, ParamsPatch, RunOutput, RunParams};
use crate::HandwheelError;

#[derive(Debug, Parser)]
#[command(
    name = "handwheel",
    version,
    about = "Musculoskeletal driver model: arm, muscles, MPC, steering"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

// Parsed once per process: the size of the `Run` variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one simulation and write summary.json and timeseries.csv to --out.
    #[command(allow_negative_numbers = true)]
    Run {
        #[command(flatten)]
        options: RunOptions,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Also write the run as a Rerun recording, DIR/run.rrd.
        #[arg(long)]
        rrd: bool,
    },
    /// Run one simulation and write it as OpenSim 4 files to --out: arm.osim, motion.mot,
    /// external_loads.xml + wheel_force.mot, joint_torques.sto, muscle_forces.sto.
    #[command(name = "export-opensim", allow_negative_numbers = true)]
    ExportOpensim {
        #[command(flatten)]
        options: RunOptions,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Run the paper's cases and write its Figs. 6-11 (PNG) and its claims beside
    /// handwheel's numbers (report.md, report.html, report.json) to --out.
    #[cfg(feature = "report")]
    Report {
        /// Output folder (created if missing).
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Plant: vehicle (the high-fidelity car, default) or internal.
        #[arg(long, default_value = "vehicle")]
        plant: String,
    },
    /// Many runs on every core: a grid (--vary, repeated) or a list (--list FILE.json) of
    /// parameter sets on top of RUN OPTIONS; one CSV row of summary figures per run.
    #[command(
        allow_negative_numbers = true,
        args_conflicts_with_subcommands = true,
        subcommand_negates_reqs = true
    )]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        #[command(flatten)]
        args: crate::edges::sweep_cli::SweepArgs,
    },
    /// handwheel's force sharing on the frames of an export-opensim folder (motion.mot,
    /// joint_torques.sto), timed; writes DIR/handwheel_forces.sto and prints JSON.
    #[command(name = "static-optimization")]
    StaticOptimization {
        /// The export-opensim folder.
        dir: PathBuf,
        /// The export was made with the elbow wrap.
        #[arg(long)]
        elbow_wrap: bool,
        /// active-set (default) or clarabel.
        #[arg(long, default_value = "active-set")]
        solver: String,
        /// The joint torques, relative to DIR (OpenSim's ID: opensim_id/inverse_dynamics.sto).
        #[arg(long, default_value = "joint_torques.sto")]
        torques: String,
        /// Where the forces go, relative to DIR.
        #[arg(long = "forces-out", default_value = "handwheel_forces.sto")]
        forces_out: String,
    },
    /// Start the studio: the sim server on --addr (loopback by default).
    #[cfg(feature = "server")]
    Serve {
        #[arg(long, default_value = "127.0.0.1:8080")]
        addr: std::net::SocketAddr,
        /// Folder of the Rerun recordings.
        #[arg(long, default_value = "recordings")]
        recordings: PathBuf,
        /// The WASM viewer's folder (wasm-bindgen output; `cargo xtask studio` builds it
        /// and passes it). Without it the page has its plots but no 3D view.
        #[arg(long, env = "HANDWHEEL_VIEWER_DIR")]
        viewer_dir: Option<PathBuf>,
    },
    /// Print every run parameter with its default, range and unit (JSON).
    Params,
    /// Print the suspension's kinematic curves (toe, camber, track, roll centre) over
    /// wheel travel, and the steering geometry, as a markdown table.
    Suspension,
    /// Identify the bicycle model's cornering stiffnesses from the high-fidelity car.
    Identify {
        /// Speed (m/s).
        #[arg(long, default_value_t = 10.0)]
        speed: f64,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print the moment arm (mm) of every muscle about every coordinate over +-40 deg
    /// of wheel angle, as a markdown table.
    MomentArms {
        /// Grip angle (deg); default: the model's.
        #[arg(long = "grip-deg", allow_negative_numbers = true)]
        grip_deg: Option<f64>,
        /// With the optional elbow wrap.
        #[arg(long = "elbow-wrap")]
        elbow_wrap: bool,
    },
}

#[derive(Debug, Subcommand)]
pub enum SweepAction {
    /// Join the CSV files of a sweep's shards into one (rows in index order).
    Merge {
        /// The shards' CSV files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The merged CSV file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// RUN OPTIONS of design.md. Units as printed; converted to SI once.
#[derive(Debug, Clone, Default, Args)]
pub struct RunOptions {
    /// Scenario: lane-change or sine.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Plant: internal (the Appendix-B bicycle car with the wheel of Eq. 2).
    #[arg(long)]
    pub plant: Option<String>,
    /// Forward speed (m/s).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Simulated time (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Grip angle on the rim from 12 o'clock, clockwise as the driver sees it (deg).
    #[arg(long = "grip-deg")]
    pub grip_deg: Option<f64>,
    /// Effort index of torque sharing: reaction (Eq. 4) or torque (Eq. 5).
    #[arg(long)]
    pub criterion: Option<String>,
    /// MPC weight on lateral error (Eq. 1).
    #[arg(long)]
    pub q: Option<f64>,
    /// MPC weight on wheel angle (Eq. 1).
    #[arg(long)]
    pub r: Option<f64>,
    /// Torque-sharing weight on tracking (Eq. 3).
    #[arg(long)]
    pub w1: Option<f64>,
    /// Torque-sharing weight on effort (Eq. 3).
    #[arg(long)]
    pub w2: Option<f64>,
    /// Stretch-reflex stiffness (N/mm).
    #[arg(long)]
    pub kp: Option<f64>,
    /// Stretch-reflex damping (N s/mm).
    #[arg(long)]
    pub kd: Option<f64>,
    /// MPC moves applied before re-solving (1 or 2).
    #[arg(long = "mpc-apply-moves")]
    pub mpc_apply_moves: Option<usize>,
    /// Wrap the triceps heads and anconeus over an elbow cylinder (off: straight lines, as the paper).
    #[arg(long = "elbow-wrap")]
    pub elbow_wrap: Option<bool>,
    /// A JSON object with any of the parameters above (snake_case names, e.g. "speed_m_s");
    /// options given on the command line override it.
    #[arg(long)]
    pub params: Option<PathBuf>,
}

/// The command-line option that sets a parameter, for error messages.
pub fn option_for_field(field: &str) -> &str {
    match field {
        "speed_m_s" => "--speed",
        "duration_s" => "--duration",
        "grip_deg" => "--grip-deg",
        "scenario" => "--scenario",
        "plant" => "--plant",
        "criterion" => "--criterion",
        "q" => "--q",
        "r" => "--r",
        "w1" => "--w1",
        "w2" => "--w2",
        "kp" => "--kp",
        "kd" => "--kd",
        "mpc_apply_moves" => "--mpc-apply-moves",
        "elbow_wrap" => "--elbow-wrap",
        "params" => "--params",
        other => other,
    }
}

impl RunOptions {
    /// The parameters: defaults, then the --params file, then the options.
    pub fn to_params(&self, model: &Model) -> Result<RunParams, HandwheelError> {
        RunParams::from_patch(model, &self.to_patch()?)
    }

    /// What the --params file and the options set (nothing else).
    pub fn to_patch(&self) -> Result<ParamsPatch, HandwheelError> {
        let mut patch = match &self.params {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| {
                    HandwheelError::invalid("params", format!("cannot read {}: {e}", path.display()))
                })?;
                serde_json::from_str::<ParamsPatch>(&text)
                    .map_err(|e| HandwheelError::invalid("params", format!("{}: {e}", path.display())))?
            }
            None => ParamsPatch::default(),
        };
        let over = |dst: &mut Option<f64>, src: Option<f64>| {
            if src.is_some() {
                *dst = src;
            }
        };
        if self.scenario.is_some() {
            patch.scenario = self.scenario.clone();
        }
        if self.plant.is_some() {
            patch.plant = self.plant.clone();
        }
        if self.criterion.is_some() {
            patch.criterion = self.criterion.clone();
        }
        over(&mut patch.speed_m_s, self.speed);
        over(&mut patch.duration_s, self.duration);
        over(&mut patch.grip_deg, self.grip_deg);
        over(&mut patch.q, self.q);
        over(&mut patch.r, self.r);
        over(&mut patch.w1, self.w1);
        over(&mut patch.w2, self.w2);
        over(&mut patch.kp, self.kp);
        over(&mut patch.kd, self.kd);
        if self.mpc_apply_moves.is_some() {
            patch.mpc_apply_moves = self.mpc_apply_moves;
        }
        if self.elbow_wrap.is_some() {
            patch.elbow_wrap = self.elbow_wrap;
        }
        Ok(patch)
    }
}

pub fn report_error(e: &HandwheelError) {
    match e {
        HandwheelError::InvalidParameter { field, message } => {
            eprintln!("error: {} ({field}): {message}", option_for_field(field))
        }
        other => eprintln!("error: {other}"),
    }
}

/// Write DIR/run.rrd: the same recording the server writes.
#[cfg(feature = "recording")]
pub fn write_rrd(model: &Model, output: &RunOutput, out: &Path) -> Result<(), HandwheelError> {
    crate::edges::recording::write_run(model, output, out, "run.rrd").map(|_| ())
}

#[cfg(not(feature = "recording"))]
pub fn write_rrd(_: &Model, _: &RunOutput, _: &Path) -> Result<(), HandwheelError> {
    Err(HandwheelError::invalid(
        "rrd",
        "this build has no recording feature",
    ))
}

/// Parse the RUN OPTIONS and run; a bad option or a run that cannot start is reported and
/// gives exit status 2.
fn run_options(model: &Model, options: &RunOptions) -> Result<RunOutput, ExitCode> {
    let report = |e: HandwheelError| {
        report_error(&e);
        ExitCode::from(2)
    };
    let params = options.to_params(model).map_err(report)?;
    run(model, &params).map_err(report)
}

pub fn main_with(cli: Cli) -> ExitCode {
    let model = match Model::paper() {
        Ok(m) => m,
        Err(e) => {
            report_error(&e);
            return ExitCode::from(1);
        }
    };
    match cli.command {
        Command::Params => {
            let defaults = RunParams::defaults(&model);
            let specs: Vec<_> = crate::sim::PARAM_SPECS
                .iter()
                .map(|s| {
                    serde_json::json!({
                        "name": s.name, "unit": s.unit, "min": s.min, "max": s.max,
                        "default": defaults.numeric(s.name), "description": s.description,
                    })
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&specs).expect("plain JSON"));
            ExitCode::SUCCESS
        }
        Command::Suspension => {
            println!("{}", crate::edges::tables::suspension_curves_table(&model));
            ExitCode::SUCCESS
        }
        Command::Identify { speed, json } => match crate::sim::identify::identify(&model, speed) {
            Ok(id) => {
                if json {
                    println!("{}", serde_json::to_string_pretty(&id).expect("plain JSON"));
                } else {
                    println!(
                        "bicycle model identified from the high-fidelity car at {:.1} m/s",
                        id.speed_m_s
                    );
                    println!("  method: {}", id.method);
                    println!("                      identified    Table 4");
                    println!(
                        "  Cf (N/rad, per tyre) {:>10.0} {:>10.0}",
                        id.cf_n_per_rad, id.table4_cf_n_per_rad
                    );
                    println!(
                        "  Cr (N/rad, per tyre) {:>10.0} {:>10.0}",
                        id.cr_n_per_rad, id.table4_cr_n_per_rad
                    );
                    println!(
                        "  default lane change, rms lateral error against the car: {:.3} m (Table 4: {:.3} m)",
                        id.lane_change_rms_error_m, id.lane_change_rms_error_table4_m
                    );
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                report_error(&e);
                ExitCode::from(2)
            }
        },
        Command::MomentArms { grip_deg, elbow_wrap } => {
            let grip = match grip_deg {
                Some(g) => match RunParams::from_patch(
                    &model,
                    &ParamsPatch {
                        grip_deg: Some(g),
                        ..Default::default()
                    },
                ) {
                    Ok(p) => p.grip_rad(),
                    Err(e) => {
                        report_error(&e);
                        return ExitCode::from(2);
                    }
                },
                None => model.wheel.grip_rad,
            };
            match crate::edges::tables::moment_arm_sign_table(&model, grip, elbow_wrap, 40.0, 10.0) {
                Ok(t) => {
                    println!("{t}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    report_error(&e);
                    ExitCode::from(1)
                }
            }
        }
        #[cfg(feature = "server")]
        Command::Serve {
            addr,
            recordings,
            viewer_dir,
        } => {
            let _ = tracing_subscriber::fmt()
                .with_env_filter(
                    tracing_subscriber::EnvFilter::try_from_default_env()
                        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
                )
                .try_init();
            let runtime = match tokio::runtime::Runtime::new() {
                Ok(r) => r,
                Err(e) => {
                    report_error(&HandwheelError::Io(e.to_string()));
                    return ExitCode::from(1);
                }
            };
            match runtime.block_on(crate::edges::server::serve(addr, recordings, viewer_dir)) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    report_error(&e);
                    ExitCode::from(1)
                }
            }
        }
        #[cfg(feature = "report")]
        Command::Report { out, plant } => {
            let Some(plant) = crate::sim::PlantKind::parse(&plant) else {
                report_error(&HandwheelError::invalid(
                    "plant",
                    format!("`{plant}` is not a plant: vehicle or internal"),
                ));
                return ExitCode::from(2);
            };
            match crate::edges::report::write_report(&model, plant, &out) {
                Ok(r) => {
                    for c in &r.claims {
                        println!(
                            "{:<5} {:<12} {}: {}",
                            if c.agrees { "yes" } else { "NO" },
                            c.figure,
                            c.id,
                            c.handwheel
                        );
                    }
                    println!(
                        "{} of {} claims agree -> {}",
                        r.agreeing,
                        r.claims.len(),
                        out.join("report.md").display()
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    report_error(&e);
                    ExitCode::from(1)
                }
            }
        }
        Command::Sweep { action, args } => match action {
            Some(SweepAction::Merge { files, out }) => crate::edges::sweep_cli::merge(&files, &out),
            None => crate::edges::sweep_cli::sweep(&model, &args),
        },
        Command::StaticOptimization {
            dir,
            elbow_wrap,
            solver,
            torques,
            forces_out,
        } => {
            let solver = match solver.as_str() {
                "active-set" => crate::control::SharingSolver::ActiveSet,
                "clarabel" => crate::control::SharingSolver::Clarabel,
                other => {
                    report_error(&HandwheelError::invalid(
                        "solver",
                        format!("`{other}` is not one of: active-set, clarabel"),
                    ));
                    return ExitCode::from(2);
                }
            };
            match crate::edges::opensim::static_optimization::run(
                &model,
                &dir,
                &torques,
                &forces_out,
                elbow_wrap,
                solver,
            ) {
                Ok(t) => {
                    println!("{}", serde_json::to_string_pretty(&t).expect("plain JSON"));
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    report_error(&e);
                    ExitCode::from(2)
                }
            }
        }
        Command::ExportOpensim { options, out } => {
            let output = match run_options(&model, &options) {
                Ok(o) => o,
                Err(code) => return code,
            };
            if let Err(e) = crate::edges::opensim::export(&model, &output, &out) {
                report_error(&e);
                return ExitCode::from(1);
            }
            println!(
                "{} frames of {} / {} / {} written as OpenSim files -> {}",
                output.records.len(),
                output.summary.scenario,
                output.summary.plant,
                output.summary.criterion,
                out.display()
            );
            if let Some(f) = &output.failure {
                report_error(f);
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Command::Run { options, out, rrd } => {
            let output = match run_options(&model, &options) {
                Ok(o) => o,
                Err(code) => return code,
            };
            if let Err(e) = write_run(&model, &output, &out) {
                report_error(&e);
                return ExitCode::from(1);
            }
            if rrd {
                if let Err(e) = write_rrd(&model, &output, &out) {
                    report_error(&e);
                    return ExitCode::from(1);
                }
            }
            let s = &output.summary;
            println!(
                "{} / {} / {}: {} steps, rms lateral error {:.3} m, max wheel angle {:.1} deg, \
                 peak torques elbow {:.2} shoulder_z {:.2} shoulder_y {:.2} N m, peak wrist force {:.1} N, \
                 reserve frames {}, {:.0}x real time -> {}",
                s.scenario,
                s.plant,
                s.criterion,
                s.steps,
                s.rms_lateral_error_m,
                s.max_abs_theta_sw_deg,
                s.peak_tau_nm.elbow,
                s.peak_tau_nm.shoulder_z,
                s.peak_tau_nm.shoulder_y,
                s.peak_wrist_force_n,
                s.reserve_frames,
                s.realtime_factor,
                out.display()
            );
            if let Some(f) = &output.failure {
                report_error(f);
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
    }
}
