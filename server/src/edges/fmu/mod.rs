//! `handwheel export-fmu`: the driver (or driver and car) as an FMI 2.0 co-simulation FMU
//! for linux64, the standard that vehicle simulators import (Modelica Association, FMI 2.0.4,
//! sec. 4). The archive holds
//!
//! - `modelDescription.xml` ([`model_description`]): parameters, inputs and outputs
//!   ([`variables`]), with units and ranges;
//! - `binaries/linux64/MODEL_IDENTIFIER.so`: the library of the `handwheel-fmu` crate
//!   (`fmu/`), which exports the `fmi2` functions and runs [`instance::FmuInstance`];
//! - `resources/handwheel.json` (the mode, the export's parameters, the GUID) and
//!   `resources/model/` (the model data files the library embeds; it refuses others).
//!
//! `canGetAndSetFMUstate` is false: the FMU cannot roll back, and says so.

pub mod instance;
pub mod model_description;
pub mod variables;
pub mod zip;

use std::path::Path;

pub use instance::{FmuInstance, Resources};
pub use model_description::model_description;
pub use variables::{variables, FmuMode, Role, VarType, Variable};

use crate::model::Model;
use crate::sim::RunParams;
use crate::HandwheelError;

/// The archive's entries, in order: the FMU of `mode` for `params`, with `library` (the
/// bytes of the `handwheel-fmu` shared library).
pub fn fmu_entries(
    model: &Model,
    params: &RunParams,
    mode: FmuMode,
    library: &[u8],
) -> Vec<(String, Vec<u8>)> {
    let arm_model = model.for_arm(params.arm).unwrap_or(model);
    let (xml, guid) = model_description(arm_model, params, mode);
    let resources = Resources {
        mode,
        guid,
        params: *params,
    };
    let json = serde_json::to_string_pretty(&resources.to_json()).unwrap_or_default();
    let mut entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (
            format!("binaries/linux64/{}.so", mode.model_identifier()),
            library.to_vec(),
        ),
        ("resources/handwheel.json".to_string(), json.into_bytes()),
    ];
    for (name, text) in crate::model::assets::embedded_files() {
        entries.push((format!("resources/model/{name}"), text.as_bytes().to_vec()));
    }
    entries
}

/// Write the FMU to `out` (atomically).
pub fn write_fmu(
    model: &Model,
    params: &RunParams,
    mode: FmuMode,
    library: &[u8],
    out: &Path,
) -> Result<(), HandwheelError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| HandwheelError::Io(format!("{}: {e}", dir.display())))?;
    }
    let entries = fmu_entries(model, params, mode, library);
    if entries.iter().map(|(_, d)| d.len() as u64).sum::<u64>() >= u64::from(u32::MAX) {
        return Err(HandwheelError::invalid(
            "library",
            "the FMU would exceed the 4 GiB of a zip without zip64",
        ));
    }
    let bytes = zip::zip_stored(&entries);
    crate::edges::files::write_atomic(out, &bytes)
}
