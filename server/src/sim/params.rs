//! Run parameters: their defaults (from assets/model/), ranges, units and descriptions in
//! one table, [`PARAM_SPECS`], which the validator, the command line and the server's
//! `/api/params` all read. Degrees and N/mm appear here, at the edge, and are converted
//! once by the accessors.

use serde::{Deserialize, Serialize};

use super::manoeuvre::Scenario;
use crate::control::Criterion;
use crate::model::Model;
use crate::HandwheelError;

/// What the steering wheel steers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The high-fidelity car: suspension, rack-and-pinion steering, Fiala tyres.
    Vehicle,
    /// The Appendix-B bicycle car, the wheel resisting as Eq. 2.
    Internal,
}

impl PlantKind {
    pub const ALL: [PlantKind; 2] = [PlantKind::Vehicle, PlantKind::Internal];

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.as_str() == s)
    }

    pub fn as_str(self) -> &'static str {
        match self {
            PlantKind::Vehicle => "vehicle",
            PlantKind::Internal => "internal",
        }
    }
}

/// Everything one run needs beyond the model data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    pub scenario: Scenario,
    pub plant: PlantKind,
    pub criterion: Criterion,
    pub speed_m_s: f64,
    pub duration_s: f64,
    /// Grip angle on the rim from 12 o'clock, clockwise as the driver sees it (deg).
    pub grip_deg: f64,
    pub q: f64,
    pub r: f64,
    pub w1: f64,
    pub w2: f64,
    /// Reflex stiffness (N/mm, Table 3's unit).
    pub kp: f64,
    /// Reflex damping (N s/mm, Table 3's unit).
    pub kd: f64,
    pub mpc_apply_moves: usize,
    pub elbow_wrap: bool,
}

/// A numeric parameter's definition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParamSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub description: &'static str,
}

/// Every numeric run parameter. Ranges are what the model is built for: speeds where the
/// linear bicycle is a fair internal model, runs short enough to keep in memory, gains
/// and weights from zero (off) to far past any sensible value.
pub const PARAM_SPECS: [ParamSpec; 10] = [
    ParamSpec {
        name: "speed_m_s",
        unit: "m/s",
        min: 2.0,
        max: 40.0,
        description: "Constant forward speed of the car",
    },
    ParamSpec {
        name: "duration_s",
        unit: "s",
        min: 0.1,
        max: 120.0,
        description: "Simulated time",
    },
    ParamSpec {
        name: "grip_deg",
        unit: "deg",
        min: 0.0,
        max: 180.0,
        description:
            "Grip angle on the rim from 12 o'clock, clockwise as the driver sees it (90 = 3 o'clock)",
    },
    ParamSpec {
        name: "q",
        unit: "1/m^2",
        min: 1e-6,
        max: 1e6,
        description: "MPC weight on lateral position error (Eq. 1)",
    },
    ParamSpec {
        name: "r",
        unit: "1/rad^2",
        min: 1e-6,
        max: 1e6,
        description: "MPC weight on steering-wheel angle (Eq. 1)",
    },
    ParamSpec {
        name: "w1",
        unit: "1/mrad^2",
        min: 1e-6,
        max: 1e6,
        description: "Torque sharing: weight on the predicted wheel-angle error (Eq. 3)",
    },
    ParamSpec {
        name: "w2",
        unit: "1/N^2 or 1/(N m)^2",
        min: 0.0,
        max: 1e6,
        description: "Torque sharing: weight on the effort index, wrist reaction or joint torques (Eq. 3-5)",
    },
    ParamSpec {
        name: "kp",
        unit: "N/mm",
        min: 0.0,
        max: 100.0,
        description: "Stretch-reflex stiffness per muscle (Table 3)",
    },
    ParamSpec {
        name: "kd",
        unit: "N s/mm",
        min: 0.0,
        max: 100.0,
        description: "Stretch-reflex damping per muscle (Table 3)",
    },
    ParamSpec {
        name: "mpc_apply_moves",
        unit: "moves",
        min: 1.0,
        max: 2.0,
        description: "MPC moves applied before re-solving: 1 (receding horizon) or 2 (both moves of nc = 2)",
    },
];

/// A partial set of parameters (a JSON file, the command line, a server request):
/// unknown fields are refused.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsPatch {
    pub scenario: Option<String>,
    pub plant: Option<String>,
    pub criterion: Option<String>,
    pub speed_m_s: Option<f64>,
    pub duration_s: Option<f64>,
    pub grip_deg: Option<f64>,
    pub q: Option<f64>,
    pub r: Option<f64>,
    pub w1: Option<f64>,
    pub w2: Option<f64>,
    pub kp: Option<f64>,
    pub kd: Option<f64>,
    pub mpc_apply_moves: Option<usize>,
    pub elbow_wrap: Option<bool>,
}

impl RunParams {
    /// The paper's defaults (Tables 3 and 4, the default manoeuvre) from the model data.
    pub fn defaults(model: &Model) -> Self {
        let c = &model.control;
        let scenario = Scenario::LaneChange;
        Self {
            scenario,
            plant: PlantKind::Vehicle,
            criterion: Criterion::parse(&c.torque_sharing.criterion).unwrap_or(Criterion::Reaction),
            speed_m_s: model.manoeuvres.lane_change.speed_m_s,
            duration_s: model.manoeuvres.lane_change.duration_s,
            grip_deg: model.wheel.grip_rad.to_degrees(),
            q: c.mpc.q,
            r: c.mpc.r,
            w1: c.torque_sharing.w1,
            w2: c.torque_sharing.w2,
            kp: c.reflex.kp_n_per_mm,
            kd: c.reflex.kd_n_s_per_mm,
            mpc_apply_moves: c.mpc.apply_moves,
            elbow_wrap: model.muscles.elbow_wrap_default,
        }
    }

    /// Defaults with `patch` applied and everything validated. A scenario given without
    /// a speed or duration takes that scenario's own.
    pub fn from_patch(model: &Model, patch: &ParamsPatch) -> Result<Self, HandwheelError> {
        let mut p = Self::defaults(model);
        if let Some(s) = &patch.scenario {
            p.scenario = Scenario::parse(s).ok_or_else(|| {
                HandwheelError::invalid("scenario", format!("`{s}` is not one of: lane-change, sine"))
            })?;
            if p.scenario == Scenario::Sine {
                p.speed_m_s = model.manoeuvres.sine.speed_m_s;
                p.duration_s = model.manoeuvres.sine.duration_s;
            }
        }
        if let Some(s) = &patch.plant {
            p.plant = PlantKind::parse(s).ok_or_else(|| {
                HandwheelError::invalid("plant", format!("`{s}` is not one of: vehicle, internal"))
            })?;
        }
        if let Some(s) = &patch.criterion {
            p.criterion = Criterion::parse(s).ok_or_else(|| {
                HandwheelError::invalid("criterion", format!("`{s}` is not one of: reaction, torque"))
            })?;
        }
        let set = |field: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *field = v;
            }
        };
        set(&mut p.speed_m_s, patch.speed_m_s);
        set(&mut p.duration_s, patch.duration_s);
        set(&mut p.grip_deg, patch.grip_deg);
        set(&mut p.q, patch.q);
        set(&mut p.r, patch.r);
        set(&mut p.w1, patch.w1);
        set(&mut p.w2, patch.w2);
        set(&mut p.kp, patch.kp);
        set(&mut p.kd, patch.kd);
        if let Some(m) = patch.mpc_apply_moves {
            p.mpc_apply_moves = m;
        }
        if let Some(w) = patch.elbow_wrap {
            p.elbow_wrap = w;
        }
        p.validate()?;
        Ok(p)
    }

    /// The value of a numeric parameter by its spec name.
    pub fn numeric(&self, name: &str) -> Option<f64> {
        Some(match name {
            "speed_m_s" => self.speed_m_s,
            "duration_s" => self.duration_s,
            "grip_deg" => self.grip_deg,
            "q" => self.q,
            "r" => self.r,
            "w1" => self.w1,
            "w2" => self.w2,
            "kp" => self.kp,
            "kd" => self.kd,
            "mpc_apply_moves" => self.mpc_apply_moves as f64,
            _ => return None,
        })
    }

    /// Every numeric parameter finite and in its range.
    pub fn validate(&self) -> Result<(), HandwheelError> {
        for spec in &PARAM_SPECS {
            let v = self.numeric(spec.name).expect("every spec names a parameter");
            if !v.is_finite() {
                return Err(HandwheelError::invalid(
                    spec.name,
                    format!("must be a finite number, got {v}"),
                ));
            }
            if v < spec.min || v > spec.max {
                return Err(HandwheelError::invalid(
                    spec.name,
                    format!(
                        "{v} is outside the allowed range [{}, {}] {}",
                        spec.min, spec.max, spec.unit
                    ),
                ));
            }
        }
        Ok(())
    }

    pub fn grip_rad(&self) -> f64 {
        self.grip_deg.to_radians()
    }

    pub fn kp_n_per_m(&self) -> f64 {
        self.kp * 1e3
    }

    pub fn kd_n_s_per_m(&self) -> f64 {
        self.kd * 1e3
    }
}

impl ParamsPatch {
    /// This patch with every field that `other` sets taken from `other`.
    pub fn overlay(&self, other: &ParamsPatch) -> ParamsPatch {
        fn pick<T: Clone>(a: &Option<T>, b: &Option<T>) -> Option<T> {
            b.clone().or_else(|| a.clone())
        }
        ParamsPatch {
            scenario: pick(&self.scenario, &other.scenario),
            plant: pick(&self.plant, &other.plant),
            criterion: pick(&self.criterion, &other.criterion),
            speed_m_s: pick(&self.speed_m_s, &other.speed_m_s),
            duration_s: pick(&self.duration_s, &other.duration_s),
            grip_deg: pick(&self.grip_deg, &other.grip_deg),
            q: pick(&self.q, &other.q),
            r: pick(&self.r, &other.r),
            w1: pick(&self.w1, &other.w1),
            w2: pick(&self.w2, &other.w2),
            kp: pick(&self.kp, &other.kp),
            kd: pick(&self.kd, &other.kd),
            mpc_apply_moves: pick(&self.mpc_apply_moves, &other.mpc_apply_moves),
            elbow_wrap: pick(&self.elbow_wrap, &other.elbow_wrap),
        }
    }

    /// A patch from a JSON value, checked field by field so that every error names its
    /// field: unknown fields, wrong types and non-finite numbers are refused here; ranges
    /// are checked by [`RunParams::from_patch`].
    pub fn from_json(value: &serde_json::Value) -> Result<Self, HandwheelError> {
        let obj = value
            .as_object()
            .ok_or_else(|| HandwheelError::invalid("params", "must be a JSON object"))?;
        let mut p = Self::default();
        for (key, v) in obj {
            let number = || -> Result<Option<f64>, HandwheelError> {
                let x = v
                    .as_f64()
                    .ok_or_else(|| HandwheelError::invalid(key, format!("must be a number, got {v}")))?;
                if !x.is_finite() {
                    return Err(HandwheelError::invalid(key, "must be a finite number"));
                }
                Ok(Some(x))
            };
            let text = || -> Result<Option<String>, HandwheelError> {
                v.as_str()
                    .map(|s| Some(s.to_string()))
                    .ok_or_else(|| HandwheelError::invalid(key, format!("must be a string, got {v}")))
            };
            match key.as_str() {
                "scenario" => p.scenario = text()?,
                "plant" => p.plant = text()?,
                "criterion" => p.criterion = text()?,
                "speed_m_s" => p.speed_m_s = number()?,
                "duration_s" => p.duration_s = number()?,
                "grip_deg" => p.grip_deg = number()?,
                "q" => p.q = number()?,
                "r" => p.r = number()?,
                "w1" => p.w1 = number()?,
                "w2" => p.w2 = number()?,
                "kp" => p.kp = number()?,
                "kd" => p.kd = number()?,
                "mpc_apply_moves" => {
                    let n = v.as_u64().ok_or_else(|| {
                        HandwheelError::invalid(key, format!("must be a whole number (1 or 2), got {v}"))
                    })?;
                    p.mpc_apply_moves = Some(n as usize);
                }
                "elbow_wrap" => {
                    p.elbow_wrap = Some(v.as_bool().ok_or_else(|| {
                        HandwheelError::invalid(key, format!("must be true or false, got {v}"))
                    })?)
                }
                other => {
                    return Err(HandwheelError::invalid(
                        other,
                        "unknown parameter (see GET /api/params for the list)",
                    ))
                }
            }
        }
        Ok(p)
    }
}
