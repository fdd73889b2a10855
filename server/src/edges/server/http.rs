//! The HTTP endpoints. Errors are JSON `{"field": ..., "message": ...}` with a 4xx/5xx
//! status; the server keeps serving.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::Json;
use serde_json::json;

use super::limits::MAX_SERVER_RUN_S;
use super::{recording_path, runner, AppState};
use crate::edges::protocol::Playback;
use crate::sim::params::params_json;
use crate::sim::{ParamsPatch, RunParams};
use crate::HandwheelError;

/// The studio page (`assets/web/index.html`), compiled into the binary.
pub const INDEX_HTML: &str = include_str!("../../../../assets/web/index.html");

/// A JSON error response.
pub fn error_response(status: u16, e: &HandwheelError) -> Response {
    let (field, message) = match e {
        HandwheelError::InvalidParameter { field, message } => (field.clone(), message.clone()),
        HandwheelError::Numerical { .. } => ("simulation".to_string(), e.to_string()),
        other => ("server".to_string(), other.to_string()),
    };
    let status = StatusCode::from_u16(status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    (status, Json(json!({ "field": field, "message": message }))).into_response()
}

/// `GET /`: the studio page.
pub async fn index() -> Html<&'static str> {
    Html(INDEX_HTML)
}

/// `GET /healthz`: `ok` while the server is up.
pub async fn healthz() -> &'static str {
    "ok"
}

/// Every parameter: default, range, unit, description, from the validator's own table.
pub async fn params(State(state): State<Arc<AppState>>) -> Json<serde_json::Value> {
    Json(params_json(&RunParams::defaults(&state.model), MAX_SERVER_RUN_S))
}

/// Validate a parameter object against the library's table and the server's limits.
pub fn validate_params(state: &AppState, value: &serde_json::Value) -> Result<RunParams, HandwheelError> {
    let patch = ParamsPatch::from_json(value)?;
    let params = RunParams::from_patch(&state.model, &patch)?;
    if params.duration_s > MAX_SERVER_RUN_S {
        return Err(HandwheelError::invalid(
            "duration_s",
            format!(
                "{} s is longer than the server's limit of {MAX_SERVER_RUN_S} s",
                params.duration_s
            ),
        ));
    }
    Ok(params)
}

/// `POST /api/runs`: run to completion, return the summary and the recording's name.
pub async fn post_run(State(state): State<Arc<AppState>>, body: Bytes) -> Response {
    let value: serde_json::Value = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => return error_response(400, &HandwheelError::invalid("body", format!("not JSON: {e}"))),
    };
    let params = match validate_params(&state, &value) {
        Ok(p) => p,
        Err(e) => return error_response(400, &e),
    };
    with_run_slot(&state, "runs", move |worker| {
        runner::run(worker, &params, Playback::Max, &AtomicBool::new(false), |_| true)
            .map(|(summary, recording)| json!({ "summary": summary, "recording": recording }))
    })
    .await
}

/// Take one of the run slots (503 naming `field` if none is free), do `work` on the
/// blocking pool, answer its JSON or its error.
pub async fn with_run_slot<F>(state: &Arc<AppState>, field: &str, work: F) -> Response
where
    F: FnOnce(&AppState) -> Result<serde_json::Value, HandwheelError> + Send + 'static,
{
    let Ok(permit) = state.run_slots.clone().try_acquire_owned() else {
        return error_response(
            503,
            &HandwheelError::invalid(field, "too many concurrent runs; try again shortly"),
        );
    };
    let worker = state.clone();
    let result = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        work(&worker)
    })
    .await;
    match result {
        Ok(Ok(value)) => Json(value).into_response(),
        Ok(Err(e)) => error_response(500, &e),
        Err(e) => error_response(500, &HandwheelError::Io(format!("{field} task failed: {e}"))),
    }
}

/// `GET /api/recordings`: the stored recordings' names and sizes (bytes), by name.
pub async fn list_recordings(State(state): State<Arc<AppState>>) -> Response {
    let mut list = Vec::new();
    if let Ok(dir) = std::fs::read_dir(&state.recordings_dir) {
        for entry in dir.flatten() {
            let name = entry.file_name().to_string_lossy().to_string();
            if super::valid_recording_name(&name) {
                let bytes = entry.metadata().map_or(0, |m| m.len());
                list.push(json!({ "name": name, "bytes": bytes }));
            }
        }
    }
    list.sort_by(|a, b| a["name"].as_str().cmp(&b["name"].as_str()));
    Json(json!({ "recordings": list })).into_response()
}

/// `GET /api/recordings/NAME.rrd` (the file) or `NAME.csv` (its signals as the run's
/// timeseries.csv, rebuilt from the recording).
pub async fn download_recording(State(state): State<Arc<AppState>>, Path(name): Path<String>) -> Response {
    let csv = name.strip_suffix(".csv").map(|stem| format!("{stem}.rrd"));
    let rrd_name = csv.clone().unwrap_or_else(|| name.clone());
    let path = match recording_path(&state, &rrd_name) {
        Ok(p) => p,
        Err((status, e)) => return error_response(status, &e),
    };
    let attachment = |mime: &str, body: Vec<u8>| {
        (
            [
                (header::CONTENT_TYPE, mime.to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{name}\""),
                ),
            ],
            body,
        )
            .into_response()
    };
    if csv.is_some() {
        let worker = state.clone();
        let built = tokio::task::spawn_blocking(move || {
            let model = &worker.model;
            let names = crate::edges::protocol::signal_names(model);
            crate::edges::recording::read_recording(&path, &names)
                .map(|run| crate::edges::csv::rows_to_csv(model, &run.rows))
        })
        .await;
        return match built {
            Ok(Ok(text)) => attachment("text/csv; charset=utf-8", text.into_bytes()),
            Ok(Err(e)) => error_response(500, &e),
            Err(e) => error_response(500, &HandwheelError::Io(format!("csv task failed: {e}"))),
        };
    }
    match tokio::fs::read(&path).await {
        Ok(bytes) => attachment("application/octet-stream", bytes),
        Err(e) => error_response(500, &HandwheelError::Io(e.to_string())),
    }
}
