//! What kind of value a run parameter holds, and how it reads from JSON and text: one
//! implementation per Rust type, so that the table ([`super::table`]) names only the type.

use serde_json::Value;

use crate::choice::Choice;

/// The kind of a parameter, as `/api/params` and the validator see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    /// A real number; its range is in the spec.
    Number,
    /// A whole number; its range is in the spec.
    Integer,
    /// `true` or `false`.
    Bool,
    /// One of these names.
    Choice(&'static [&'static str]),
}

/// A type that a run parameter may have.
pub trait ParamValue: Copy + Sized {
    /// Its kind.
    const KIND: ParamKind;

    /// From JSON; the error says what was expected (the caller names the field).
    fn from_json(v: &Value) -> Result<Self, String>;

    /// As JSON.
    fn to_json(self) -> Value;

    /// From the text of a `--vary NAME=...` value or a command-line option.
    fn from_text(s: &str) -> Result<Self, String>;

    /// As a number, for range checks and CSV columns (choices and booleans have none).
    fn as_f64(self) -> Option<f64> {
        None
    }
}

impl ParamValue for f64 {
    const KIND: ParamKind = ParamKind::Number;

    fn from_json(v: &Value) -> Result<Self, String> {
        let x = v.as_f64().ok_or_else(|| format!("must be a number, got {v}"))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err("must be a finite number".into())
        }
    }

    fn to_json(self) -> Value {
        Value::from(self)
    }

    fn from_text(s: &str) -> Result<Self, String> {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{s}` is not a number"))
    }

    fn as_f64(self) -> Option<f64> {
        Some(self)
    }
}

impl ParamValue for usize {
    const KIND: ParamKind = ParamKind::Integer;

    fn from_json(v: &Value) -> Result<Self, String> {
        v.as_u64()
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| format!("must be a whole number, got {v}"))
    }

    fn to_json(self) -> Value {
        Value::from(self)
    }

    fn from_text(s: &str) -> Result<Self, String> {
        let t = s.trim();
        // `--vary n=1:2:2` gives 1.0 and 2.0: whole numbers written as reals are taken.
        t.parse::<usize>()
            .ok()
            .or_else(|| {
                t.parse::<f64>()
                    .ok()
                    .filter(|x| x.fract() == 0.0 && *x >= 0.0 && *x <= u32::MAX as f64)
                    .map(|x| x as usize)
            })
            .ok_or_else(|| format!("`{s}` is not a whole number"))
    }

    fn as_f64(self) -> Option<f64> {
        Some(self as f64)
    }
}

impl ParamValue for bool {
    const KIND: ParamKind = ParamKind::Bool;

    fn from_json(v: &Value) -> Result<Self, String> {
        v.as_bool()
            .ok_or_else(|| format!("must be true or false, got {v}"))
    }

    fn to_json(self) -> Value {
        Value::from(self)
    }

    fn from_text(s: &str) -> Result<Self, String> {
        s.trim()
            .parse::<bool>()
            .map_err(|_| format!("`{s}` is not true or false"))
    }
}

/// Every [`Choice`] enum is a parameter type, by its names.
impl<T: Choice> ParamValue for T {
    const KIND: ParamKind = ParamKind::Choice(T::NAMES);

    fn from_json(v: &Value) -> Result<Self, String> {
        let s = v
            .as_str()
            .ok_or_else(|| format!("must be a string, one of: {}; got {v}", T::names_list()))?;
        Self::from_text(s)
    }

    fn to_json(self) -> Value {
        Value::from(self.name())
    }

    fn from_text(s: &str) -> Result<Self, String> {
        T::from_name(s.trim()).ok_or_else(|| format!("`{s}` is not one of: {}", T::names_list()))
    }
}
