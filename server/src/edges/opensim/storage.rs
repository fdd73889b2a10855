//! OpenSim's tab-separated storage files (`.mot`, `.sto`): a short header ending in
//! `endheader`, a row of column labels starting with `time`, then one row per time.

use std::fmt::Write;

/// A table of columns over time, written in OpenSim's storage format.
pub struct Storage<'a> {
    /// The first header line (OpenSim shows it as the table's name).
    pub name: &'a str,
    /// `inDegrees=yes`: rotational coordinates are in degrees (motion files); everything
    /// else in SI units.
    pub in_degrees: bool,
    pub labels: Vec<String>,
    pub times_s: Vec<f64>,
    /// One row per time, in label order.
    pub rows: Vec<Vec<f64>>,
}

impl Storage<'_> {
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.name);
        let _ = writeln!(s, "version=1");
        let _ = writeln!(s, "nRows={}", self.times_s.len());
        let _ = writeln!(s, "nColumns={}", self.labels.len() + 1);
        let _ = writeln!(s, "inDegrees={}", if self.in_degrees { "yes" } else { "no" });
        let _ = writeln!(s, "endheader");
        s.push_str("time");
        for l in &self.labels {
            s.push('\t');
            s.push_str(l);
        }
        s.push('\n');
        for (t, row) in self.times_s.iter().zip(&self.rows) {
            let _ = write!(s, "{t}");
            for v in row {
                let _ = write!(s, "\t{v:.17e}");
            }
            s.push('\n');
        }
        s
    }
}

/// A storage file read back: its `inDegrees` flag, column labels (after `time`), times and
/// rows.
#[derive(Debug, Clone, PartialEq)]
pub struct StorageTable {
    pub in_degrees: bool,
    pub labels: Vec<String>,
    pub times_s: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl StorageTable {
    pub fn parse(name: &str, text: &str) -> Result<Self, crate::HandwheelError> {
        let bad = |m: String| crate::HandwheelError::invalid("storage", format!("{name}: {m}"));
        let mut lines = text.lines();
        let mut in_degrees = false;
        loop {
            let line = lines
                .next()
                .ok_or_else(|| bad("no `endheader` line".into()))?
                .trim();
            if line == "endheader" {
                break;
            }
            if let Some(v) = line.strip_prefix("inDegrees=") {
                in_degrees = v.trim() == "yes";
            }
        }
        let labels: Vec<String> = lines
            .next()
            .ok_or_else(|| bad("no column labels".into()))?
            .split_whitespace()
            .map(String::from)
            .collect();
        if labels.first().map(String::as_str) != Some("time") {
            return Err(bad("the first column must be `time`".into()));
        }
        let (mut times_s, mut rows) = (Vec::new(), Vec::new());
        for (k, line) in lines.filter(|l| !l.trim().is_empty()).enumerate() {
            let values: Vec<f64> = line
                .split_whitespace()
                .map(|v| {
                    v.parse::<f64>()
                        .map_err(|_| bad(format!("row {k}: `{v}` is not a number")))
                })
                .collect::<Result<_, _>>()?;
            if values.len() != labels.len() || !values.iter().all(|v| v.is_finite()) {
                return Err(bad(format!(
                    "row {k}: {} finite values for {} columns",
                    values.len(),
                    labels.len()
                )));
            }
            times_s.push(values[0]);
            rows.push(values[1..].to_vec());
        }
        Ok(Self {
            in_degrees,
            labels: labels[1..].to_vec(),
            times_s,
            rows,
        })
    }

    pub fn column(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }
}
