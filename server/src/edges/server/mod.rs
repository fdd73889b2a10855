//! `handwheel serve`: the studio's back end (docs/design.md). An axum + tokio server on
//! loopback by default: the studio page, the parameter table, runs to completion over
//! HTTP, every run streamed over `/ws` and recorded as a Rerun `.rrd`, stored recordings
//! listed, downloaded and replayed. Limits: [`limits`].

pub mod assets;
pub mod http;
pub mod limits;
pub mod report;
pub mod runner;
pub mod sweep;
pub mod ws;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Router;
use tokio::sync::Semaphore;

use crate::model::Model;
use crate::HandwheelError;

/// What every handler shares.
pub struct AppState {
    /// The model every run uses.
    pub model: Model,
    /// Folder of the Rerun recordings (`.rrd`).
    pub recordings_dir: PathBuf,
    /// One permit per run simulating at once ([`limits::MAX_CONCURRENT_RUNS`]).
    pub run_slots: Arc<Semaphore>,
    /// One permit per open WebSocket connection ([`limits::MAX_WS_CLIENTS`]).
    pub ws_slots: Arc<Semaphore>,
    /// The WASM viewer built by `cargo xtask web` (served as /viewer/FILE), if any.
    pub viewer_dir: Option<PathBuf>,
    shutdown: AtomicBool,
}

impl AppState {
    /// The state for `model`, with the recordings in `recordings_dir` and no viewer.
    pub fn new(model: Model, recordings_dir: PathBuf) -> Self {
        Self {
            model,
            recordings_dir,
            run_slots: Arc::new(Semaphore::new(limits::MAX_CONCURRENT_RUNS)),
            ws_slots: Arc::new(Semaphore::new(limits::MAX_WS_CLIENTS)),
            viewer_dir: None,
            shutdown: AtomicBool::new(false),
        }
    }

    /// Serve the WASM viewer from `dir` (the wasm-bindgen output).
    pub fn with_viewer_dir(mut self, dir: Option<PathBuf>) -> Self {
        self.viewer_dir = dir;
        self
    }

    /// Whether [`Self::begin_shutdown`] has been called.
    pub fn shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::Relaxed)
    }

    /// Ask every run to finish now (their recordings are completed, shorter).
    pub fn begin_shutdown(&self) {
        self.shutdown.store(true, Ordering::Relaxed);
    }
}

/// The router with every endpoint of docs/design.md.
pub fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/", get(http::index))
        .route("/healthz", get(http::healthz))
        .route("/api/params", get(http::params))
        .route("/api/runs", post(http::post_run))
        .route("/api/recordings", get(http::list_recordings))
        .route("/api/report", post(report::post_report))
        .route("/api/sweeps", post(sweep::post_sweep))
        .route("/report/{name}", get(report::get_report_file))
        .route("/api/recordings/{name}", get(http::download_recording))
        .route("/viewer/{name}", get(assets::viewer))
        .route("/vendor/{name}", get(assets::vendor))
        .route("/ws", get(ws::upgrade))
        .layer(DefaultBodyLimit::max(limits::MAX_MESSAGE_BYTES))
        .with_state(state)
}

/// The listener with TCP_NODELAY on every connection: a frame is a small WebSocket
/// message, and Nagle's algorithm against the browser's delayed ACK held each one back
/// about 40 ms (1000 frames took 40 s to reach the page).
pub fn without_nagle(listener: tokio::net::TcpListener) -> NoDelayListener {
    use axum::serve::ListenerExt;
    listener.tap_io(set_nodelay as fn(&mut tokio::net::TcpStream))
}

/// What [`without_nagle`] returns.
pub type NoDelayListener = axum::serve::TapIo<tokio::net::TcpListener, fn(&mut tokio::net::TcpStream)>;

fn set_nodelay(tcp: &mut tokio::net::TcpStream) {
    if let Err(e) = tcp.set_nodelay(true) {
        tracing::warn!("TCP_NODELAY: {e}");
    }
}

/// Bind and serve until SIGINT or SIGTERM; then let runs finish their recordings.
pub async fn serve(
    addr: SocketAddr,
    recordings_dir: PathBuf,
    viewer_dir: Option<PathBuf>,
) -> Result<(), HandwheelError> {
    std::fs::create_dir_all(&recordings_dir)?;
    if let Some(dir) = &viewer_dir {
        let js = dir.join(assets::VIEWER_FILES[0].0);
        if !js.is_file() {
            return Err(HandwheelError::invalid(
                "viewer-dir",
                format!(
                    "{} is not there: build the viewer with `cargo xtask web`",
                    js.display()
                ),
            ));
        }
    }
    let model = Model::paper()?;
    let state = Arc::new(AppState::new(model, recordings_dir.clone()).with_viewer_dir(viewer_dir));
    let listener = tokio::net::TcpListener::bind(addr).await?;
    let local = listener.local_addr()?;
    tracing::info!(%local, recordings = %recordings_dir.display(), "handwheel studio listening");
    println!(
        "handwheel studio on http://{local}/ (recordings in {})",
        recordings_dir.display()
    );
    let for_signal = state.clone();
    axum::serve(without_nagle(listener), router(state.clone()))
        .with_graceful_shutdown(async move {
            shutdown_signal().await;
            tracing::info!("shutting down: finishing in-flight recordings");
            for_signal.begin_shutdown();
        })
        .await?;
    // Upgraded WebSocket connections are not waited for by axum: wait until every run has
    // finished its recording (each holds a run slot) and the connections said `done`.
    let all = limits::MAX_CONCURRENT_RUNS as u32;
    let drained = tokio::time::timeout(limits::SHUTDOWN_GRACE, state.run_slots.acquire_many(all)).await;
    if drained.is_err() {
        tracing::warn!("runs still in flight after the grace period; their partial files stay as .tmp");
    }
    tokio::time::sleep(std::time::Duration::from_millis(200)).await;
    tracing::info!("stopped");
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

/// A recording name is safe when it is a plain file name ending `.rrd`.
pub fn valid_recording_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= limits::MAX_RECORDING_NAME
        && name.ends_with(".rrd")
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !name.contains("..")
}

/// The path of a stored recording, or an error naming the field `recording`.
pub fn recording_path(state: &AppState, name: &str) -> Result<PathBuf, (u16, HandwheelError)> {
    if !valid_recording_name(name) {
        return Err((
            400,
            HandwheelError::invalid(
                "recording",
                "must be a file name of letters, digits, '-', '_', '.' ending in .rrd, inside the recordings folder",
            ),
        ));
    }
    let path = state.recordings_dir.join(name);
    if !path.is_file() {
        return Err((
            404,
            HandwheelError::invalid("recording", format!("no recording named {name}")),
        ));
    }
    Ok(path)
}
