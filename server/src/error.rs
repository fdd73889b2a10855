//! The one error type of the library: bad input names the field and its allowed range;
//! numerical failure names the simulated time and the cause.

use thiserror::Error;

/// Every error of the library.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HandwheelError {
    /// A parameter outside its allowed range, of the wrong type, or unknown.
    #[error("invalid value for `{field}`: {message}")]
    InvalidParameter {
        /// The parameter, option or input that is bad.
        field: String,
        /// What is wrong with it, with the allowed range where there is one.
        message: String,
    },
    /// A model data file that does not parse or holds an impossible value.
    #[error("model data `{file}`: {message}")]
    Asset {
        /// The data file (e.g. `arm.toml`).
        file: String,
        /// What is wrong with it.
        message: String,
    },
    /// Divergence, an unreachable pose or an optimisation that failed, at time `t_s`.
    #[error("numerical failure at t = {t_s:.3} s: {cause}")]
    Numerical {
        /// Simulated time of the failure (s).
        t_s: f64,
        /// What failed, and why.
        cause: String,
    },
    /// Reading or writing files.
    #[error("i/o: {0}")]
    Io(String),
}

impl HandwheelError {
    /// A bad value for `field`: [`Self::InvalidParameter`].
    pub fn invalid(field: &str, message: impl Into<String>) -> Self {
        Self::InvalidParameter {
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// The text the command line prints after `error: `, and the Python package's
    /// `ValueError` carries: for a bad parameter, its option, its name and what is wrong
    /// (`--grip-deg (grip_deg): 200 is outside the allowed range [0, 180] deg`).
    pub fn user_message(&self) -> String {
        match self {
            Self::InvalidParameter { field, message } => {
                format!("{} ({field}): {message}", option_for_field(field))
            }
            other => other.to_string(),
        }
    }

    /// A numerical failure at simulated time `t_s` (s): [`Self::Numerical`].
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

/// The command-line option of an error's field: a run parameter's flag, or the field.
pub fn option_for_field(field: &str) -> String {
    match crate::sim::ParamSpec::find(field) {
        Some(spec) => format!("--{}", spec.flag),
        None if field == "params" => "--params".into(),
        None if field == "posture" => "--posture".into(),
        None => field.to_string(),
    }
}
