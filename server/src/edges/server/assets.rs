//! The page's static files besides index.html: the WASM viewer that `cargo xtask studio`
//! builds (`/viewer/FILE`, from the folder given by `--viewer-dir`) and the vendored
//! plotting library (`/vendor/FILE`, uPlot 1.6.32, MIT, compiled into the binary).

use std::sync::Arc;

use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::http::error_response;
use super::AppState;
use crate::HandwheelError;

/// The wasm-bindgen output the page loads (`--target web`).
pub const VIEWER_FILES: [(&str, &str); 2] = [
    ("handwheel_viewer.js", "text/javascript; charset=utf-8"),
    ("handwheel_viewer_bg.wasm", "application/wasm"),
];

const VENDOR_FILES: [(&str, &str, &str); 3] = [
    (
        "uPlot.iife.min.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../../assets/web/vendor/uPlot.iife.min.js"),
    ),
    (
        "uPlot.min.css",
        "text/css; charset=utf-8",
        include_str!("../../../../assets/web/vendor/uPlot.min.css"),
    ),
    (
        "uPlot-LICENSE.txt",
        "text/plain; charset=utf-8",
        include_str!("../../../../assets/web/vendor/uPlot-LICENSE.txt"),
    ),
];

/// `GET /vendor/NAME`: a vendored file, or 404 if there is none of that name.
pub async fn vendor(Path(name): Path<String>) -> Response {
    match VENDOR_FILES.iter().find(|(n, _, _)| *n == name) {
        Some((_, mime, body)) => ([(header::CONTENT_TYPE, *mime)], *body).into_response(),
        None => error_response(
            404,
            &HandwheelError::invalid("file", format!("no vendored file {name}")),
        ),
    }
}

/// `GET /viewer/NAME`: a file of the WASM viewer from `--viewer-dir`, or 404 if it is not
/// one, is missing, or the server has no viewer folder.
pub async fn viewer(State(state): State<Arc<AppState>>, Path(name): Path<String>) -> Response {
    let Some((_, mime)) = VIEWER_FILES.iter().find(|(n, _)| *n == name) else {
        return error_response(
            404,
            &HandwheelError::invalid("file", format!("no viewer file {name}")),
        );
    };
    let Some(dir) = &state.viewer_dir else {
        return error_response(
            404,
            &HandwheelError::invalid(
                "viewer",
                "this server was started without --viewer-dir: start the studio with `cargo xtask studio`",
            ),
        );
    };
    match tokio::fs::read(dir.join(&name)).await {
        Ok(bytes) => (
            [(header::CONTENT_TYPE, *mime), (header::CACHE_CONTROL, "no-cache")],
            bytes,
        )
            .into_response(),
        Err(e) => error_response(
            404,
            &HandwheelError::invalid(
                "viewer",
                format!(
                    "{}: {e} (build it with `cargo xtask web`)",
                    dir.join(&name).display()
                ),
            ),
        ),
    }
}
