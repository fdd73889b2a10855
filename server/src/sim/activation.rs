//! The Hill-type muscles' activations over time (the anatomical arm): first-order
//! activation dynamics (De Groote et al. 2016, Eq. 1-2; [`crate::model::hill`]) driven by
//! an excitation held constant over each control interval, as OpenSim's computed muscle
//! control holds it.
//!
//! At the start of an interval of length `dt` each muscle's activation `a0` can reach, by
//! its end, exactly the interval `[a(dt; e = 0), a(dt; e = 1)]`: activation dynamics is
//! monotone in the excitation. Force sharing chooses its target activation in that box
//! ([`Self::reachable`]); the excitation that reaches the target is then found by the
//! Illinois variant of regula falsi on `a(dt; e) - target` ([`Self::drive_to`]), and the
//! activation's path over the interval is kept at `N_NODES + 1` evenly spaced instants for
//! the integrator's stages (linear in between). The first interval starts from the
//! activation the target asks (the driver already holds the wheel at t = 0).

// Index loops mirror the per-muscle arrays (target, path, excitation).
#![allow(clippy::needless_range_loop)]

use crate::control::ActivationBox;
use crate::model::hill::ActivationDynamics;
use crate::model::MAX_MUSCLES;

/// Instants of the activation's path kept per interval, less one.
pub const N_NODES: usize = 4;
/// RK4 steps of the activation dynamics per node.
const STEPS_PER_NODE: usize = 1;
/// The excitation search stops when the end activation is this close to the target.
const TOLERANCE: f64 = 1e-9;
const MAX_ITERATIONS: usize = 40;

/// Every muscle's activation and its path over the current interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Activations {
    dynamics: ActivationDynamics,
    n: usize,
    /// The activation at the start of the current interval.
    now: [f64; MAX_MUSCLES],
    /// The excitation of the current interval.
    pub excitation: [f64; MAX_MUSCLES],
    /// The path over the current interval: `path[k][i]` at `k dt / N_NODES`.
    path: [[f64; MAX_MUSCLES]; N_NODES + 1],
    /// The ends of the interval's reachable box (`e = 0`, `e = 1`), once computed.
    ends: ActivationBox,
    dt: f64,
    started: bool,
}

impl Activations {
    /// `n` muscles of activation dynamics `dynamics`, intervals of `dt` (s).
    pub fn new(dynamics: ActivationDynamics, n: usize, dt: f64) -> Self {
        Self {
            dynamics,
            n,
            now: [0.0; MAX_MUSCLES],
            excitation: [0.0; MAX_MUSCLES],
            path: [[0.0; MAX_MUSCLES]; N_NODES + 1],
            ends: ActivationBox::UNIT,
            dt,
            started: false,
        }
    }

    fn end(&self, e: f64, a0: f64) -> f64 {
        self.dynamics.advance(e, a0, self.dt, N_NODES * STEPS_PER_NODE)
    }

    /// The activations reachable by the end of the interval (the whole unit box before
    /// the first).
    pub fn reachable(&mut self) -> ActivationBox {
        let mut b = ActivationBox::UNIT;
        if self.started {
            for i in 0..self.n {
                b.lower[i] = self.end(0.0, self.now[i]);
                b.upper[i] = self.end(1.0, self.now[i]);
            }
        }
        self.ends = b;
        b
    }

    /// Choose each muscle's excitation so that its activation reaches `target` by the
    /// interval's end, and keep the path. `target` must lie in the box [`Self::reachable`]
    /// last returned.
    pub fn drive_to(&mut self, target: &[f64; MAX_MUSCLES]) {
        if !self.started {
            self.now = *target;
            self.started = true;
            for i in 0..self.n {
                self.ends.lower[i] = self.end(0.0, self.now[i]);
                self.ends.upper[i] = self.end(1.0, self.now[i]);
            }
        }
        let h = self.dt / N_NODES as f64;
        for i in 0..self.n {
            let a0 = self.now[i];
            let e = self.excitation_for(a0, target[i], self.ends.lower[i], self.ends.upper[i]);
            self.excitation[i] = e;
            let mut a = a0;
            self.path[0][i] = a;
            for k in 1..=N_NODES {
                a = self.dynamics.advance(e, a, h, STEPS_PER_NODE);
                self.path[k][i] = a;
            }
        }
    }

    /// The excitation in [0, 1] whose activation goes from `a0` to `target` in `dt`:
    /// Newton's method with the RK4 steps' own tangent, kept inside the bracket that the
    /// box's ends start (a bisection step where Newton's would leave it).
    fn excitation_for(&self, a0: f64, target: f64, end_lo: f64, end_hi: f64) -> f64 {
        if end_lo - target >= -TOLERANCE {
            return 0.0;
        }
        if end_hi - target <= TOLERANCE {
            return 1.0;
        }
        let (mut e_lo, mut e_hi) = (0.0, 1.0);
        let mut e = target.clamp(0.0, 1.0);
        for _ in 0..MAX_ITERATIONS {
            let (a, slope) = self
                .dynamics
                .advance_with_sensitivity(e, a0, self.dt, N_NODES * STEPS_PER_NODE);
            let f = a - target;
            if f.abs() <= TOLERANCE {
                return e;
            }
            if f < 0.0 {
                e_lo = e;
            } else {
                e_hi = e;
            }
            let newton = e - f / slope;
            e = if slope > 0.0 && newton > e_lo && newton < e_hi {
                newton
            } else {
                0.5 * (e_lo + e_hi)
            };
        }
        e
    }

    /// Muscle `i`'s activation `t` (s) into the interval.
    pub fn at(&self, i: usize, t: f64) -> f64 {
        let x = (t / self.dt * N_NODES as f64).clamp(0.0, N_NODES as f64);
        let k = (x.floor() as usize).min(N_NODES - 1);
        let w = x - k as f64;
        self.path[k][i] * (1.0 - w) + self.path[k + 1][i] * w
    }

    /// Move to the next interval: its start is this one's end.
    pub fn advance_interval(&mut self) {
        self.now = self.path[N_NODES];
    }

    /// The activations at the start of the current interval.
    pub fn now(&self) -> &[f64; MAX_MUSCLES] {
        &self.now
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_excitation_found_brings_every_reachable_target_exactly() {
        let mut acts = Activations::new(ActivationDynamics::default(), 3, 0.01);
        acts.reachable();
        acts.drive_to(&[0.2; MAX_MUSCLES]);
        acts.advance_interval();
        let b = acts.reachable();
        assert!(b.lower[0] < 0.2 && b.upper[0] > 0.2);
        let targets = [b.lower[0], 0.5 * (b.lower[1] + b.upper[1]), b.upper[2]];
        let mut t = [0.0; MAX_MUSCLES];
        t[..3].copy_from_slice(&targets);
        acts.drive_to(&t);
        for i in 0..3 {
            assert!((acts.at(i, 0.01) - targets[i]).abs() < 2e-9, "muscle {i}");
            assert!((acts.at(i, 0.0) - 0.2).abs() < 1e-15);
        }
        assert_eq!(acts.excitation[0], 0.0);
        assert_eq!(acts.excitation[2], 1.0);
    }
}
