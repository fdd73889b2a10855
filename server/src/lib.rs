//! handwheel: a physics-based musculoskeletal driver model.
//!
//! Implements, and goes beyond, Mehrabi, Sharif Razavian and McPhee, "A Physics-Based
//! Musculoskeletal Driver Model to Study Steering Tasks", J. Comput. Nonlinear Dynam.
//! (DOI 10.1115/1.4027333). The modules follow the paper's Fig. 4:
//!
//! - [`model`]: what the body and the car are (arm kinematics and dynamics, muscle
//!   geometry, the wheel, the bicycle model, the plants);
//! - [`control`]: what the driver decides (path-following MPC, Eq. 1; joint-torque
//!   sharing, Eq. 3-5; muscle-force sharing, Eq. 6-8; stretch reflex, Fig. 5);
//! - [`sim`]: how time advances (manoeuvres, run parameters, the closed loop);
//! - [`edges`]: files written for people and other tools (CSV, summary JSON).
//!
//! Units are SI everywhere inside; degrees and millimetres appear only in the asset
//! files and at the command line, converted once.

#![warn(missing_docs)]

pub mod choice;
pub mod control;
pub mod edges;
pub mod error;
pub mod math;
pub mod model;
pub mod numerics;
pub mod sim;

pub use error::HandwheelError;
