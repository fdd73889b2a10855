//! The one error type of the library: bad input names the field and its allowed range;
//! numerical failure names the simulated time and the cause.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum HandwheelError {
    /// A parameter outside its allowed range, of the wrong type, or unknown.
    #[error("invalid value for `{field}`: {message}")]
    InvalidParameter { field: String, message: String },
    /// A model data file that does not parse or holds an impossible value.
    #[error("model data `{file}`: {message}")]
    Asset { file: String, message: String },
    /// Divergence, an unreachable pose or an optimisation that failed, at time `t_s`.
    #[error("numerical failure at t = {t_s:.3} s: {cause}")]
    Numerical { t_s: f64, cause: String },
    /// Reading or writing files.
    #[error("i/o: {0}")]
    Io(String),
}

impl HandwheelError {
    pub fn invalid(field: &str, message: impl Into<String>) -> Self {
        Self::InvalidParameter {
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub fn numerical(t_s: f64, cause: impl Into<String>) -> Self {
        Self::Numerical {
            t_s,
            cause: cause.into(),
        }
    }
}

impl From<std::io::Error> for HandwheelError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e.to_string())
    }
}
