//! The numerical methods every layer shares, each written once: the classical fourth-order
//! Runge-Kutta step over a fixed-size state ([`rk4`]), Newton's method on a scalar equation
//! that reports when it does not converge ([`newton`]), which bound of a box a variable
//! sits on ([`Bound`]), and the tolerances and iteration limits of the solvers, each
//! documented with its default and unit ([`settings`]); and the deterministic generator
//! of the tests and benchmarks ([`Lcg`]).

mod bound;
mod lcg;
pub mod newton;
mod rk4;
pub mod settings;

pub use bound::Bound;
pub use lcg::Lcg;
pub use newton::{newton, NewtonFailure};
pub use rk4::rk4;
pub use settings::{NewtonSettings, SolverSettings};
