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
