//! Sweeps: many runs of the closed loop over a grid or a list of parameter sets, on every
//! core (rayon), one row of summary figures per run.
//!
//! The runs are numbered in a fixed order (the grid's first axis varies slowest), so that
//! `--shard K/N` (runs whose index is K-1 modulo N) splits a sweep deterministically over
//! the tasks of a batch engine (a Slurm job array, a Kubernetes Indexed Job), and
//! [`merge`] joins the shards' CSV files back into the whole sweep's.

use std::fmt::Write;

use rayon::prelude::*;
use serde_json::{Map, Value};

use super::params::{param_names, ParamSpec, ParamsPatch, RunParams};
use super::record::Summary;
use super::run::run;
use crate::model::Model;
use crate::HandwheelError;

/// One swept parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// The parameter's name.
    pub name: String,
    /// Its values, each of the parameter's kind.
    pub values: Vec<Value>,
}

impl SweepAxis {
    /// `NAME=V1,V2,...` or `NAME=START:STOP:COUNT` (COUNT evenly spaced numbers, ends
    /// included). NAME is a run parameter's (the table, [`super::params::PARAMS`]), and
    /// each value is read as that parameter's kind; a bad one is refused naming NAME.
    pub fn parse(text: &str) -> Result<Self, HandwheelError> {
        let (name, values) = text.split_once('=').ok_or_else(|| {
            HandwheelError::invalid(
                "vary",
                format!("`{text}`: expected NAME=V1,V2,... or NAME=START:STOP:COUNT"),
            )
        })?;
        let name = name.trim().to_string();
        if ParamSpec::find(&name).is_none() {
            return Err(HandwheelError::invalid(
                "vary",
                format!("`{name}`: unknown parameter; one of: {}", param_names()),
            ));
        }
        let parts: Vec<&str> = values.split(':').collect();
        let texts: Vec<String> = if parts.len() == 3 {
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| HandwheelError::invalid(&name, format!("`{s}` in `{text}` is not a number")))
            };
            let (a, b) = (num(parts[0])?, num(parts[1])?);
            let n: usize = parts[2].trim().parse().map_err(|_| {
                HandwheelError::invalid(&name, format!("`{}` in `{text}` is not a whole count", parts[2]))
            })?;
            if !(1..=100_000).contains(&n) {
                return Err(HandwheelError::invalid(
                    &name,
                    format!("count {n} is outside [1, 100000]"),
                ));
            }
            (0..n)
                .map(|i| {
                    let x = if n == 1 {
                        a
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    };
                    x.to_string()
                })
                .collect()
        } else {
            values.split(',').map(|v| v.trim().to_string()).collect()
        };
        let mut patch = ParamsPatch::default();
        let values = texts
            .iter()
            .map(|t| patch.set_text(&name, t))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { name, values })
    }
}

/// Which slice of a sweep this process runs: the runs whose index is `k - 1` modulo `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This slice, 1 to `n`.
    pub k: usize,
    /// Number of slices.
    pub n: usize,
}

impl Shard {
    /// The whole sweep, `1/1`.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// `K/N` with 1 <= K <= N.
    pub fn parse(text: &str) -> Result<Self, HandwheelError> {
        let bad = || HandwheelError::invalid("shard", format!("`{text}`: expected K/N with 1 <= K <= N"));
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// Whether run `index` is in this slice.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// A sweep: a base set of parameters, and either a grid of axes or an explicit list.
#[derive(Debug, Clone, Default)]
pub struct SweepSpec {
    /// The parameters every run shares; each run's values go on top.
    pub base: ParamsPatch,
    /// The grid's axes, the first varying slowest (unused when `list` is not empty).
    pub axes: Vec<SweepAxis>,
    /// Parameter sets, one run each (instead of `axes`).
    pub list: Vec<Map<String, Value>>,
}

/// One run of a sweep, ready to go.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// The run's index in the whole sweep.
    pub index: usize,
    /// The swept parameters' values, by name.
    pub values: Map<String, Value>,
    /// The run's parameters, validated.
    pub params: RunParams,
}

impl SweepSpec {
    /// Names of the swept parameters, in column order.
    pub fn columns(&self) -> Vec<String> {
        if self.list.is_empty() {
            return self.axes.iter().map(|a| a.name.clone()).collect();
        }
        let mut names: Vec<String> = Vec::new();
        for m in &self.list {
            for k in m.keys() {
                if !names.contains(k) {
                    names.push(k.clone());
                }
            }
        }
        names
    }

    /// Number of runs in the whole sweep.
    pub fn len(&self) -> usize {
        if self.list.is_empty() {
            self.axes.iter().map(|a| a.values.len()).product()
        } else {
            self.list.len()
        }
    }

    /// Whether the sweep has no runs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn values_at(&self, index: usize) -> Map<String, Value> {
        if !self.list.is_empty() {
            return self.list[index].clone();
        }
        let mut m = Map::new();
        let mut rest = index;
        let sizes: Vec<usize> = self.axes.iter().map(|a| a.values.len()).collect();
        for (i, axis) in self.axes.iter().enumerate() {
            let stride: usize = sizes[i + 1..].iter().product();
            m.insert(axis.name.clone(), axis.values[rest / stride].clone());
            rest %= stride;
        }
        m
    }

    /// The runs of `shard`, every one validated before any runs: the first bad value is
    /// refused with its field, its range and the run's index.
    pub fn points(&self, model: &Model, shard: Shard) -> Result<Vec<SweepPoint>, HandwheelError> {
        let mut points = Vec::new();
        for index in (0..self.len()).filter(|i| shard.contains(*i)) {
            let values = self.values_at(index);
            let point =
                ParamsPatch::from_json(&Value::Object(values.clone())).map_err(|e| at_run(e, index))?;
            let params =
                RunParams::from_patch(model, &self.base.overlay(&point)).map_err(|e| at_run(e, index))?;
            points.push(SweepPoint {
                index,
                values,
                params,
            });
        }
        Ok(points)
    }
}

fn at_run(e: HandwheelError, index: usize) -> HandwheelError {
    match e {
        HandwheelError::InvalidParameter { field, message } => {
            HandwheelError::invalid(&field, format!("{message} (sweep run {index})"))
        }
        other => other,
    }
}

/// What one run of a sweep gave.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// The run's index in the whole sweep.
    pub index: usize,
    /// The swept parameters' values, by name.
    pub values: Map<String, Value>,
    /// The run's summary.
    pub summary: Summary,
    /// Why the run stopped early, if it did (its figures cover what ran).
    pub failure: Option<String>,
    /// The run's records and summary, if `keep_outputs` kept them.
    pub output: Option<super::RunOutput>,
}

/// Run `points` on every core; `keep_outputs` keeps each run's records (for its files).
/// `progress` is called once per finished run, from any thread.
pub fn run_points(
    model: &Model,
    points: &[SweepPoint],
    keep_outputs: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRow>, HandwheelError> {
    let rows: Result<Vec<SweepRow>, HandwheelError> = points
        .par_iter()
        .map(|p| {
            let out = run(model, &p.params)?;
            progress();
            Ok(SweepRow {
                index: p.index,
                values: p.values.clone(),
                summary: out.summary.clone(),
                failure: out.failure.as_ref().map(|f| f.to_string()),
                output: keep_outputs.then_some(out),
            })
        })
        .collect();
    let mut rows = rows?;
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

/// A summary figure: its column name and its value.
pub type Figure = (&'static str, fn(&Summary) -> f64);

/// The summary figures of a row, in column order.
pub const FIGURES: [Figure; 11] = [
    ("rms_lateral_error_m", |s| s.rms_lateral_error_m),
    ("max_abs_theta_sw_deg", |s| s.max_abs_theta_sw_deg),
    ("peak_tau_elbow_nm", |s| s.peak_tau_nm.elbow),
    ("peak_tau_shoulder_z_nm", |s| s.peak_tau_nm.shoulder_z),
    ("peak_tau_shoulder_y_nm", |s| s.peak_tau_nm.shoulder_y),
    ("peak_wrist_force_n", |s| s.peak_wrist_force_n),
    ("reserve_frames", |s| s.reserve_frames as f64),
    ("co_contraction_index", |s| s.co_contraction_index),
    ("steps", |s| s.steps as f64),
    ("realtime_factor", |s| s.realtime_factor),
    ("wall_s", |s| s.wall_s),
];

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn value_text(v: Option<&Value>) -> String {
    match v {
        Some(Value::String(s)) => csv_field(s),
        Some(Value::Null) | None => String::new(),
        Some(other) => other.to_string(),
    }
}

/// The header of a sweep CSV with these swept columns.
pub fn header(columns: &[String]) -> String {
    let mut h = vec!["index".to_string()];
    h.extend(columns.iter().cloned());
    h.extend(FIGURES.iter().map(|(name, _)| name.to_string()));
    h.push("failure".into());
    h.join(",")
}

/// One CSV: the header, then a row per run in index order.
pub fn to_csv(columns: &[String], rows: &[SweepRow]) -> String {
    let mut s = header(columns);
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{}", r.index);
        for c in columns {
            let _ = write!(s, ",{}", value_text(r.values.get(c)));
        }
        for (_, figure) in FIGURES {
            let v = figure(&r.summary);
            let _ = write!(s, ",{v}");
        }
        let _ = writeln!(s, ",{}", r.failure.as_deref().map(csv_field).unwrap_or_default());
    }
    s
}

/// Join the CSV files of a sweep's shards: same header, no index twice; rows in index
/// order. Returns the merged text and the indices missing below the largest one.
pub fn merge(files: &[(String, String)]) -> Result<(String, Vec<usize>), HandwheelError> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for (name, text) in files {
        let mut lines = text.lines();
        let h = lines
            .next()
            .ok_or_else(|| HandwheelError::invalid("merge", format!("{name} is empty")))?;
        match &header {
            None => header = Some(h.to_string()),
            Some(first) if first != h => {
                return Err(HandwheelError::invalid(
                    "merge",
                    format!("{name} has another header than the first file: not the same sweep"),
                ))
            }
            _ => {}
        }
        for line in lines.filter(|l| !l.is_empty()) {
            let index: usize = line
                .split(',')
                .next()
                .and_then(|i| i.parse().ok())
                .ok_or_else(|| {
                    HandwheelError::invalid("merge", format!("{name}: a row without an index: `{line}`"))
                })?;
            rows.push((index, line.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    for w in rows.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(HandwheelError::invalid(
                "merge",
                format!("run {} appears twice", w[0].0),
            ));
        }
    }
    let top = rows.last().map_or(0, |r| r.0);
    let have: std::collections::HashSet<usize> = rows.iter().map(|r| r.0).collect();
    let missing: Vec<usize> = (0..top).filter(|i| !have.contains(i)).collect();
    let mut out = header.unwrap_or_default();
    out.push('\n');
    for (_, line) in rows {
        out.push_str(&line);
        out.push('\n');
    }
    Ok((out, missing))
}
