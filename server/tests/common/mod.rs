//! Helpers shared by the test files.

pub use handwheel::numerics::Lcg;
