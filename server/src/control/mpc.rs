//! The path-following MPC of paper Eq. 1 on the linear bicycle model of Appendix B.
//!
//! Every interval `dt` (10 ms) choose the steering-wheel moves theta(1..nc) minimising
//!
//! `J = sum_{i=1..np} q (y(i) - y_des(i))^2 + sum_{i=1..nc} r theta(i)^2`
//!
//! with the input held over each interval (zero-order hold) and moves past nc held at the
//! last free move. Predictions are linear, `Y = Phi x0 + Gamma theta`, so the optimum is
//! the closed form `theta = (q Gamma^T Gamma + r I)^-1 q Gamma^T (Y_des - Phi x0)`: the gain
//! matrices are built once, and a solve is two small matrix-vector products.

use nalgebra::DMatrix;

use crate::model::bicycle::{BicycleParams, Vec4};
use crate::HandwheelError;

/// The path-following MPC's settings (Eq. 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcConfig {
    /// Prediction horizon np (intervals; 250 = 2.5 s at 10 ms).
    pub prediction_horizon: usize,
    /// Control horizon nc (free moves; later moves hold the last).
    pub control_horizon: usize,
    /// The control interval (s).
    pub interval_s: f64,
    /// Weight on the lateral position error (1/m^2).
    pub q: f64,
    /// Weight on the steering-wheel angle (1/rad^2).
    pub r: f64,
    /// How many of the nc moves are applied before re-solving (1 or nc).
    pub apply_moves: usize,
}

impl MpcConfig {
    /// The model's MPC (assets/model/control.toml: Eq. 1 weights, horizons, the reading
    /// of the control horizon) at its control interval.
    pub fn from_model(model: &crate::model::Model) -> Self {
        let c = &model.control;
        Self {
            prediction_horizon: c.mpc.prediction_horizon,
            control_horizon: c.mpc.control_horizon,
            interval_s: c.timing.control_interval_s,
            q: c.mpc.q,
            r: c.mpc.r,
            apply_moves: c.mpc.apply_moves,
        }
    }
}

/// The MPC of Eq. 1 on the linear bicycle (Appendix B): its gain is computed once, so a
/// solve is two small matrix-vector products.
pub struct Mpc {
    config: MpcConfig,
    /// Phi (np x 4): free response of y to the initial state.
    phi: DMatrix<f64>,
    /// Gamma (np x nc): response of y to the moves.
    gamma: DMatrix<f64>,
    /// K = (q Gamma^T Gamma + r I)^-1 q Gamma^T (nc x np), row-major for the solve.
    gain: Vec<f64>,
    /// K Phi (nc x 4), row-major.
    gain_state: Vec<f64>,
    preview: Vec<f64>,
    moves: Vec<f64>,
}

impl Mpc {
    /// The MPC for the bicycle `car` (at the run's speed) with `config`.
    pub fn new(car: &BicycleParams, config: MpcConfig) -> Result<Self, HandwheelError> {
        let (np, nc) = (config.prediction_horizon, config.control_horizon);
        if nc == 0 || nc > np {
            return Err(HandwheelError::invalid(
                "control_horizon",
                format!("must be in [1, {np}]"),
            ));
        }
        if !(1..=nc).contains(&config.apply_moves) {
            return Err(HandwheelError::invalid(
                "mpc_apply_moves",
                format!("must be in [1, {nc}]"),
            ));
        }
        let (phi, gamma) = prediction_matrices(car, &config);
        let h = gamma.transpose() * &gamma * config.q + DMatrix::identity(nc, nc) * config.r;
        let h_inv = h
            .try_inverse()
            .ok_or_else(|| HandwheelError::invalid("r", "the MPC's Hessian is singular: use r > 0"))?;
        let k = h_inv * gamma.transpose() * config.q;
        let k_phi = &k * &phi;
        let row_major = |m: &DMatrix<f64>| {
            let mut v = Vec::with_capacity(m.len());
            for i in 0..m.nrows() {
                for j in 0..m.ncols() {
                    v.push(m[(i, j)]);
                }
            }
            v
        };
        Ok(Self {
            config,
            gain: row_major(&k),
            gain_state: row_major(&k_phi),
            phi,
            gamma,
            preview: vec![0.0; np],
            moves: vec![0.0; nc],
        })
    }

    /// What it was built with.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// Phi and Gamma of the prediction `Y = Phi x0 + Gamma theta`.
    pub fn prediction(&self) -> (&DMatrix<f64>, &DMatrix<f64>) {
        (&self.phi, &self.gamma)
    }

    /// The desired lateral positions y_des(1..np) the next solve will use; the caller fills it.
    pub fn preview_mut(&mut self) -> &mut [f64] {
        &mut self.preview
    }

    /// Optimal moves theta(1..nc) (rad) for the bicycle state `x0 = [v, r, y, psi]` and the
    /// preview set in [`Self::preview_mut`].
    pub fn solve(&mut self, x0: &[f64; 4]) -> &[f64] {
        let (np, nc) = (self.config.prediction_horizon, self.config.control_horizon);
        for k in 0..nc {
            let row = &self.gain[k * np..(k + 1) * np];
            let feedforward: f64 = row.iter().zip(&self.preview).map(|(g, y)| g * y).sum();
            let feedback: f64 = (0..4).map(|j| self.gain_state[k * 4 + j] * x0[j]).sum();
            self.moves[k] = feedforward - feedback;
        }
        &self.moves
    }
}

/// Phi (np x 4) and Gamma (np x nc) of the zero-order-hold prediction with move blocking:
/// input `u_i = theta(min(i, nc - 1))`, `x_{i+1} = Ad x_i + Bd u_i`, `y(i) = x_i[2]`.
pub fn prediction_matrices(car: &BicycleParams, config: &MpcConfig) -> (DMatrix<f64>, DMatrix<f64>) {
    let (np, nc) = (config.prediction_horizon, config.control_horizon);
    let (ad, bd) = car.discrete(config.interval_s);
    let mut phi = DMatrix::zeros(np, 4);
    let mut gamma = DMatrix::zeros(np, nc);
    // Propagate the free response (rows of C Ad^i) and each move's response together.
    let mut free = ad; // Ad^i for i = 1
    let mut forced: Vec<Vec4> = vec![Vec4::zeros(); nc]; // state due to a unit move k
    for i in 0..np {
        // State x_{i+1}: inputs u_0..u_i have acted.
        let blk = i.min(nc - 1);
        for (k, x) in forced.iter_mut().enumerate() {
            *x = ad * *x + if k == blk { bd } else { Vec4::zeros() };
        }
        for j in 0..4 {
            phi[(i, j)] = free[(2, j)];
        }
        for k in 0..nc {
            gamma[(i, k)] = forced[k][2];
        }
        free = ad * free;
    }
    (phi, gamma)
}
