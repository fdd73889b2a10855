//! `GET /ws`: one connection runs one simulation (or replay) at a time and may start
//! another when it is done. Client messages: `run`, `replay`, `stop` (edges::protocol);
//! every bad message is answered with an `error` naming its field, and the connection
//! stays open.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::mpsc;

use super::limits::{FRAME_BUFFER, MAX_MESSAGE_BYTES, MAX_PLAYBACK_FACTOR, MIN_PLAYBACK_FACTOR};
use super::{http::validate_params, recording_path, runner, AppState};
use crate::edges::protocol::{Playback, ServerMessage};
use crate::HandwheelError;

pub async fn upgrade(ws: WebSocketUpgrade, State(state): State<Arc<AppState>>) -> Response {
    // Frames larger than the limit still arrive (up to 1 MiB), so that they can be
    // answered with an error instead of a dropped connection.
    ws.max_message_size(1 << 20)
        .on_upgrade(move |socket| connection(socket, state))
}

fn error(field: &str, message: impl Into<String>) -> ServerMessage {
    ServerMessage::Error {
        field: field.into(),
        message: message.into(),
    }
}

fn from_error(e: &HandwheelError) -> ServerMessage {
    match e {
        HandwheelError::InvalidParameter { field, message } => error(field, message.clone()),
        other => error("server", other.to_string()),
    }
}

fn parse_playback(v: Option<&serde_json::Value>) -> Result<Playback, ServerMessage> {
    let Some(v) = v else { return Ok(Playback::Max) };
    let playback: Playback = serde_json::from_value(v.clone()).map_err(|e| {
        error(
            "playback",
            format!("{{\"mode\": \"max\"}} or {{\"mode\": \"paced\", \"factor\": F}}: {e}"),
        )
    })?;
    if let Playback::Paced { factor } = playback {
        if !(MIN_PLAYBACK_FACTOR..=MAX_PLAYBACK_FACTOR).contains(&factor) {
            return Err(error(
                "playback.factor",
                format!("{factor} is outside [{MIN_PLAYBACK_FACTOR}, {MAX_PLAYBACK_FACTOR}] x real time"),
            ));
        }
    }
    Ok(playback)
}

async fn send(ws: &mut futures_util::stream::SplitSink<WebSocket, Message>, msg: &ServerMessage) -> bool {
    feed(ws, msg).await && ws.flush().await.is_ok()
}

/// Queue a message without flushing (see [`MAX_MESSAGES_PER_FLUSH`]).
async fn feed(ws: &mut futures_util::stream::SplitSink<WebSocket, Message>, msg: &ServerMessage) -> bool {
    match serde_json::to_string(msg) {
        Ok(text) => ws.feed(Message::Text(text.into())).await.is_ok(),
        Err(_) => false,
    }
}

/// Messages a run has already queued are written together, up to this many per flush:
/// one write for a burst instead of one per frame (each message stays its own WebSocket
/// message; a client sees no difference but the speed).
const MAX_MESSAGES_PER_FLUSH: usize = 64;

async fn connection(socket: WebSocket, state: Arc<AppState>) {
    let (mut out, mut incoming) = socket.split();
    let Ok(_client_permit) = state.ws_slots.clone().try_acquire_owned() else {
        send(
            &mut out,
            &error("connection", "too many clients connected; try again shortly"),
        )
        .await;
        let _ = out.close().await;
        return;
    };
    let (tx, mut rx) = mpsc::channel::<ServerMessage>(FRAME_BUFFER);
    let running = Arc::new(AtomicBool::new(false));
    let mut stop = Arc::new(AtomicBool::new(false));
    loop {
        tokio::select! {
            message = incoming.next() => {
                let text = match message {
                    Some(Ok(Message::Text(t))) => t.to_string(),
                    Some(Ok(Message::Binary(_))) => {
                        if !send(&mut out, &error("message", "send JSON text messages")).await { break; }
                        continue;
                    }
                    Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                    Some(Ok(_)) => continue,
                };
                if let Some(reply) = handle(&state, &text, &tx, &running, &mut stop) {
                    if !send(&mut out, &reply).await { break; }
                }
            }
            Some(msg) = rx.recv() => {
                let mut next = Some(msg);
                let mut queued = 0;
                let mut ok = true;
                while let Some(msg) = next.take() {
                    if matches!(msg, ServerMessage::Done { .. }) {
                        running.store(false, Ordering::Relaxed);
                    }
                    ok = feed(&mut out, &msg).await;
                    queued += 1;
                    if ok && queued < MAX_MESSAGES_PER_FLUSH {
                        next = rx.try_recv().ok();
                    }
                }
                if !(ok && out.flush().await.is_ok()) { break; }
            }
        }
        if state.shutting_down() && !running.load(Ordering::Relaxed) {
            // Deliver what the finished run left (its `done`), then close.
            while let Ok(msg) = rx.try_recv() {
                if !send(&mut out, &msg).await {
                    break;
                }
            }
            let _ = out.close().await;
            break;
        }
    }
    stop.store(true, Ordering::Relaxed);
}

/// Act on one client message; returns an immediate reply (an error) if any.
fn handle(
    state: &Arc<AppState>,
    text: &str,
    tx: &mpsc::Sender<ServerMessage>,
    running: &Arc<AtomicBool>,
    stop: &mut Arc<AtomicBool>,
) -> Option<ServerMessage> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Some(error(
            "message",
            format!("{} bytes is over the limit of {MAX_MESSAGE_BYTES}", text.len()),
        ));
    }
    let value: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => return Some(error("message", format!("not JSON: {e}"))),
    };
    let Some(kind) = value.get("type").and_then(|t| t.as_str()) else {
        return Some(error("type", "missing; one of: run, replay, stop"));
    };
    if let Some(obj) = value.as_object() {
        let allowed: &[&str] = match kind {
            "run" => &["type", "params", "playback"],
            "replay" => &["type", "recording", "playback"],
            _ => &["type"],
        };
        if let Some(k) = obj.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Some(error(k, format!("unknown field for a `{kind}` message")));
        }
    }
    match kind {
        "stop" => {
            stop.store(true, Ordering::Relaxed);
            None
        }
        "run" | "replay" => {
            if running.load(Ordering::Relaxed) {
                return Some(error(
                    "type",
                    "a run is already streaming on this connection; send stop first",
                ));
            }
            let playback = match parse_playback(value.get("playback")) {
                Ok(p) => p,
                Err(e) => return Some(e),
            };
            enum Job {
                Run(crate::sim::RunParams),
                Replay(std::path::PathBuf, String),
            }
            let job = if kind == "run" {
                let params = value
                    .get("params")
                    .cloned()
                    .unwrap_or_else(|| serde_json::json!({}));
                match validate_params(state, &params) {
                    Ok(p) => Job::Run(p),
                    Err(e) => return Some(from_error(&e)),
                }
            } else {
                let Some(name) = value.get("recording").and_then(|r| r.as_str()) else {
                    return Some(error("recording", "missing: the name of a stored recording"));
                };
                match recording_path(state, name) {
                    Ok(p) => Job::Replay(p, name.to_string()),
                    Err((_, e)) => return Some(from_error(&e)),
                }
            };
            let Ok(permit) = state.run_slots.clone().try_acquire_owned() else {
                return Some(error("runs", "too many concurrent runs; try again shortly"));
            };
            *stop = Arc::new(AtomicBool::new(false));
            running.store(true, Ordering::Relaxed);
            let (state, tx, running, stop) = (state.clone(), tx.clone(), running.clone(), stop.clone());
            tokio::task::spawn_blocking(move || {
                let _permit = permit;
                let sink = |m: ServerMessage| tx.blocking_send(m).is_ok();
                let result = match job {
                    Job::Run(params) => runner::run(&state, &params, playback, &stop, sink).map(|_| ()),
                    Job::Replay(path, name) => runner::replay(&state, &path, &name, playback, &stop, sink),
                };
                if let Err(e) = result {
                    tracing::warn!(error = %e, "run failed");
                    let _ = tx.blocking_send(from_error(&e));
                }
                running.store(false, Ordering::Relaxed);
            });
            None
        }
        other => Some(error(
            "type",
            format!("`{other}` is not one of: run, replay, stop"),
        )),
    }
}
