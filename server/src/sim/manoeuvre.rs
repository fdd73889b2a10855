//! Manoeuvres: the desired path y_des(x) on a straight road (paper Sec. 5: the step-like
//! lane change of Fig. 6 and the sinusoidal task of Fig. 11). Data in
//! assets/model/manoeuvres.toml.

use crate::model::assets::ManoeuvresFile;

crate::choice_enum! {
    /// Which manoeuvre the driver follows.
    pub enum Scenario {
        /// The step-like lane change of Fig. 6.
        LaneChange = "lane-change",
        /// The sinusoidal task of Fig. 11.
        Sine = "sine",
    }
}

/// The desired path of one scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Manoeuvre {
    /// The lane change of Fig. 6.
    LaneChange(LaneChangePath),
    /// The sinusoidal task of Fig. 11.
    Sine(SinePath),
}

/// A step of `offset_m` at `start_m`, smoothed by a half cosine over `transition_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneChangePath {
    /// Distance along the road where the lane change starts (m).
    pub start_m: f64,
    /// Length of road over which the path moves to the new lane (m).
    pub transition_m: f64,
    /// Lateral offset of the new lane (m).
    pub offset_m: f64,
}

/// `amplitude sin(2 pi (x - start) / wavelength)` after `start_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinePath {
    /// Distance along the road where the sine starts (m).
    pub start_m: f64,
    /// Wavelength along the road (m).
    pub wavelength_m: f64,
    /// Lateral amplitude (m).
    pub amplitude_m: f64,
}

impl Manoeuvre {
    /// The desired path of `scenario`, from the manoeuvres data file.
    pub fn from_file(scenario: Scenario, f: &ManoeuvresFile) -> Self {
        match scenario {
            Scenario::LaneChange => Manoeuvre::LaneChange(LaneChangePath {
                start_m: f.lane_change.start_m,
                transition_m: f.lane_change.transition_m,
                offset_m: f.lane_change.offset_m,
            }),
            Scenario::Sine => Manoeuvre::Sine(SinePath {
                start_m: f.sine.start_m,
                wavelength_m: f.sine.wavelength_m,
                amplitude_m: f.sine.amplitude_m,
            }),
        }
    }

    /// Desired lateral position (m) at distance `x_m` along the road.
    pub fn y_des(&self, x_m: f64) -> f64 {
        match self {
            Manoeuvre::LaneChange(p) => p.y_des(x_m),
            Manoeuvre::Sine(p) => p.y_des(x_m),
        }
    }

    /// `y_des` at the evenly spaced distances `x_first_m + k step_m`, k = 0 .. out.len():
    /// the MPC's preview. The same values as [`Self::y_des`] to rounding (1e-13 m over
    /// a few hundred points): the cosine and sine along the grid come from one
    /// `sin_cos` and a rotation per point, not a library call per point.
    pub fn fill_preview(&self, x_first_m: f64, step_m: f64, out: &mut [f64]) {
        match self {
            Manoeuvre::LaneChange(p) => p.fill_preview(x_first_m, step_m, out),
            Manoeuvre::Sine(p) => p.fill_preview(x_first_m, step_m, out),
        }
    }
}

impl LaneChangePath {
    fn y_des(&self, x_m: f64) -> f64 {
        let s = ((x_m - self.start_m) / self.transition_m).clamp(0.0, 1.0);
        self.offset_m * 0.5 * (1.0 - (std::f64::consts::PI * s).cos())
    }

    fn fill_preview(&self, x_first_m: f64, step_m: f64, out: &mut [f64]) {
        let pi = std::f64::consts::PI;
        let s = |k: usize| (x_first_m + step_m * k as f64 - self.start_m) / self.transition_m;
        let mut rotor: Option<Rotor> = None;
        for (k, y) in out.iter_mut().enumerate() {
            let sk = s(k);
            *y = if sk <= 0.0 {
                0.0
            } else if sk >= 1.0 {
                self.offset_m
            } else {
                let r = rotor.get_or_insert_with(|| Rotor::new(pi * sk, pi * step_m / self.transition_m));
                let (_, c) = r.next();
                self.offset_m * 0.5 * (1.0 - c)
            };
        }
    }
}

impl SinePath {
    fn y_des(&self, x_m: f64) -> f64 {
        if x_m <= self.start_m {
            0.0
        } else {
            self.amplitude_m * (std::f64::consts::TAU * (x_m - self.start_m) / self.wavelength_m).sin()
        }
    }

    fn fill_preview(&self, x_first_m: f64, step_m: f64, out: &mut [f64]) {
        let tau = std::f64::consts::TAU;
        let mut rotor: Option<Rotor> = None;
        for (k, y) in out.iter_mut().enumerate() {
            let x = x_first_m + step_m * k as f64;
            *y = if x <= self.start_m {
                0.0
            } else {
                let r = rotor.get_or_insert_with(|| {
                    Rotor::new(
                        tau * (x - self.start_m) / self.wavelength_m,
                        tau * step_m / self.wavelength_m,
                    )
                });
                self.amplitude_m * r.next().0
            };
        }
    }
}

/// `(sin, cos)` of `phase0 + k dphase` for k = 0, 1, ... by rotation.
struct Rotor {
    sin_cos: (f64, f64),
    step: (f64, f64),
}

impl Rotor {
    fn new(phase0: f64, dphase: f64) -> Self {
        Self {
            sin_cos: phase0.sin_cos(),
            step: dphase.sin_cos(),
        }
    }

    fn next(&mut self) -> (f64, f64) {
        let out = self.sin_cos;
        let ((s, c), (ds, dc)) = (self.sin_cos, self.step);
        self.sin_cos = (s * dc + c * ds, c * dc - s * ds);
        out
    }
}
