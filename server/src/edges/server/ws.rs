//! `GET /ws`: one connection runs one simulation (or replay) at a time and may start
//! another when it is done. Client messages: `run`, `replay`, `stop` (edges::protocol; a
//! `run` or `replay` with `"encoding": "binary"` gets its frames as binary messages);
//! every bad message is answered with an `error` naming its field, and the connection
//! stays open. A run that finds every slot taken waits in the queue (`queued`, with its
//! place) or, beyond it, is refused (`busy`, with when to retry). A connection idle for
//! [`super::limits::WS_IDLE_TIMEOUT`] is closed with code [`WS_CLOSE_IDLE`] and the reason; one idle the
//! longest gives its slot to a new client when they are all taken ([`WS_CLOSE_EVICTED`]);
//! one whose socket stops taking writes for [`WS_WRITE_TIMEOUT`] is dropped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::mpsc;

use super::limits::{
    BINARY_BATCH_BYTES, BINARY_BATCH_WAIT, FRAME_BUFFER, MAX_MESSAGE_BYTES, MAX_PLAYBACK_FACTOR,
    MIN_PLAYBACK_FACTOR, WS_CLOSE_EVICTED, WS_CLOSE_IDLE, WS_EVICT_IDLE_AFTER, WS_WRITE_TIMEOUT,
};
use super::slots::{Admission, RateLimit, BUSY_RETRY_AFTER_S};
use super::{http::validate_params, recording_path, runner, AppState};
use crate::edges::protocol::{ClientMessage, Encoding, Playback, ServerMessage};
use crate::HandwheelError;

/// `GET /ws`: upgrade to a WebSocket and serve the connection.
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

/// A playback mode whose factor is within the server's limits.
fn check_playback(playback: Playback) -> Result<(), ServerMessage> {
    if let Playback::Paced { factor } = playback {
        if !(MIN_PLAYBACK_FACTOR..=MAX_PLAYBACK_FACTOR).contains(&factor) {
            return Err(error(
                "playback.factor",
                format!("{factor} is outside [{MIN_PLAYBACK_FACTOR}, {MAX_PLAYBACK_FACTOR}] x real time"),
            ));
        }
    }
    Ok(())
}

/// The field that a serde error of [`ClientMessage`] names (`unknown field `x``,
/// `missing field `x``), if it names one.
fn field_of(e: &serde_json::Error) -> Option<String> {
    let text = e.to_string();
    let rest = text
        .strip_prefix("unknown field `")
        .or_else(|| text.strip_prefix("missing field `"))?;
    rest.split('`').next().map(str::to_string)
}

/// One client message as the protocol's type, or the error that names what is wrong:
/// `message` (not JSON, too long), `type`, `playback`, `playback.factor`, or the unknown
/// or missing field. Parameters are checked later, by the parameter table.
pub fn parse_message(text: &str) -> Result<ClientMessage, ServerMessage> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Err(error(
            "message",
            format!("{} bytes is over the limit of {MAX_MESSAGE_BYTES}", text.len()),
        ));
    }
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| error("message", format!("not JSON: {e}")))?;
    const TYPES: &str = "one of: run, replay, stop";
    match value.get("type").and_then(|t| t.as_str()) {
        None => return Err(error("type", format!("missing; {TYPES}"))),
        Some("run" | "replay" | "stop") => {}
        Some(other) => return Err(error("type", format!("`{other}` is not {TYPES}"))),
    }
    // serde's type errors inside a tagged enum do not name their field: the one field
    // with a type of its own is checked here.
    if value.get("recording").is_some_and(|r| !r.is_string()) {
        return Err(error(
            "recording",
            "must be a string: the name of a stored recording",
        ));
    }
    if let Some(p) = value.get("playback") {
        serde_json::from_value::<Playback>(p.clone()).map_err(|e| {
            error(
                "playback",
                format!("{{\"mode\": \"max\"}} or {{\"mode\": \"paced\", \"factor\": F}}: {e}"),
            )
        })?;
    }
    if let Some(e) = value.get("encoding") {
        serde_json::from_value::<Encoding>(e.clone())
            .map_err(|_| error("encoding", format!("{e} is not \"json\" or \"binary\"")))?;
    }
    let message: ClientMessage = serde_json::from_value(value).map_err(|e| {
        let field = field_of(&e).unwrap_or_else(|| "message".into());
        error(&field, e.to_string())
    })?;
    match message {
        ClientMessage::Run { playback, .. } | ClientMessage::Replay { playback, .. } => {
            check_playback(playback)?;
        }
        ClientMessage::Stop {} => {}
    }
    Ok(message)
}

type Sink = futures_util::stream::SplitSink<WebSocket, Message>;

async fn send(ws: &mut Sink, msg: &ServerMessage) -> bool {
    feed(ws, msg).await && flush(ws).await
}

/// Flush, giving up on a peer that has not taken the bytes in [`WS_WRITE_TIMEOUT`].
async fn flush(ws: &mut Sink) -> bool {
    matches!(
        tokio::time::timeout(WS_WRITE_TIMEOUT, ws.flush()).await,
        Ok(Ok(()))
    )
}

/// Queue a message as JSON text without flushing (see [`MAX_MESSAGES_PER_FLUSH`]).
async fn feed(ws: &mut Sink, msg: &ServerMessage) -> bool {
    match encode(msg, Encoding::Json) {
        Some(m) => feed_encoded(ws, m).await,
        None => false,
    }
}

/// Queue an encoded message without flushing.
async fn feed_encoded(ws: &mut Sink, msg: Message) -> bool {
    matches!(
        tokio::time::timeout(WS_WRITE_TIMEOUT, ws.feed(msg)).await,
        Ok(Ok(()))
    )
}

/// A server message as a WebSocket message: a frame as the job's `encoding` says
/// (edges::protocol's binary frame, or JSON text), any other message as JSON text.
/// Encoded on the job's own thread, so that a connection's task only writes.
fn encode(msg: &ServerMessage, encoding: Encoding) -> Option<Message> {
    match (msg, encoding) {
        (ServerMessage::Frame(frame), Encoding::Binary) => Some(Message::Binary(frame.to_binary().into())),
        _ => serde_json::to_string(msg)
            .ok()
            .map(|text| Message::Text(text.into())),
    }
}

/// Binary frames of a run streamed as fast as possible, gathered into one binary message
/// of back-to-back frames: up to [`BINARY_BATCH_BYTES`], or what [`BINARY_BATCH_WAIT`]
/// gathered. A browser pays per message (about 0.1 ms each in headless chromium here, more
/// than a frame's decoding), and so does each write. A paced run's frames, and JSON
/// frames, go one by one, when they are due.
struct FrameBatch {
    on: bool,
    bytes: Vec<u8>,
    since: std::time::Instant,
    /// Frames the run will send (its `meta` says), and those taken in so far: the last
    /// one goes at once.
    n_frames: usize,
    taken: usize,
}

impl FrameBatch {
    fn new(encoding: Encoding, playback: Playback) -> Self {
        Self {
            on: encoding == Encoding::Binary && playback == Playback::Max,
            bytes: Vec::new(),
            since: std::time::Instant::now(),
            n_frames: usize::MAX,
            taken: 0,
        }
    }

    /// The run's `meta`: how many frames it will send.
    fn meta(&mut self, meta: &crate::edges::protocol::Meta) {
        self.n_frames = meta.n_frames;
    }

    /// Take in a frame. `None`: not batched (send it as any message). `Some(None)`: kept
    /// for later. `Some(Some(bytes))`: the batch is full, send it.
    fn push(&mut self, frame: &crate::edges::protocol::Frame) -> Option<Option<Vec<u8>>> {
        if !self.on {
            return None;
        }
        if self.bytes.is_empty() {
            self.since = std::time::Instant::now();
        }
        frame.write_binary(&mut self.bytes);
        self.taken += 1;
        let full = self.bytes.len() >= BINARY_BATCH_BYTES
            || self.since.elapsed() >= BINARY_BATCH_WAIT
            || self.taken >= self.n_frames;
        Some(full.then(|| std::mem::take(&mut self.bytes)))
    }

    /// The frames kept, if any.
    fn take(&mut self) -> Option<Vec<u8>> {
        (!self.bytes.is_empty()).then(|| std::mem::take(&mut self.bytes))
    }
}

/// Close with a code and a reason (best effort: the peer may be gone).
async fn close(ws: &mut Sink, code: u16, reason: &str) {
    let frame = CloseFrame {
        code,
        reason: reason.to_string().into(),
    };
    let _ = tokio::time::timeout(WS_WRITE_TIMEOUT, ws.send(Message::Close(Some(frame)))).await;
}

/// Messages a run has already queued are written together, up to this many per flush:
/// one write for a burst instead of one per frame (each message stays its own WebSocket
/// message; a client sees no difference but the speed).
const MAX_MESSAGES_PER_FLUSH: usize = 64;

/// What a run's task sends its connection. A job's last message (`done`, or the error it
/// ended with: `Last`) frees the connection for the next job as it is forwarded, so that
/// a client that answers it at once is not told a run is still streaming; `Finished`
/// follows every job, whatever it ended with (a stop while queued, a panic), and frees
/// the connection only if no newer job has started since (the job's number).
enum Out {
    /// An encoded message, and whether it is the job's `done`.
    Message(Message, bool),
    Last(Message),
    Finished(u64),
}

impl Out {
    /// A job's last message (the error it ended with), as JSON text.
    fn last(msg: &ServerMessage) -> Option<Out> {
        encode(msg, Encoding::Json).map(Out::Last)
    }
}

async fn connection(socket: WebSocket, state: Arc<AppState>) {
    let (mut out, mut incoming) = socket.split();
    let Some(slot) = state.clients.join().await else {
        send(
            &mut out,
            &error(
                "connection",
                "too many clients connected and none idle; try again shortly",
            ),
        )
        .await;
        let _ = out.close().await;
        return;
    };
    let (tx, mut rx) = mpsc::channel::<Out>(FRAME_BUFFER);
    let running = Arc::new(AtomicBool::new(false));
    let mut stop = Arc::new(AtomicBool::new(false));
    let mut rate = RateLimit::default();
    let mut idle_since = tokio::time::Instant::now();
    // The number of the newest job this connection started.
    let mut job = 0u64;
    loop {
        let busy = running.load(Ordering::Relaxed);
        let idle_deadline = idle_since + state.ws_idle_timeout;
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
                idle_since = tokio::time::Instant::now();
                let reply = handle(&state, &text, &tx, &running, &mut stop, &mut rate, &mut job);
                slot.touch(running.load(Ordering::Relaxed));
                if let Some(reply) = reply {
                    if !send(&mut out, &reply).await { break; }
                }
            }
            Some(msg) = rx.recv() => {
                let mut next = Some(msg);
                let mut queued = 0;
                let mut ok = true;
                while let Some(item) = next.take() {
                    let (message, over) = match item {
                        Out::Message(m, done) => (Some(m), done),
                        Out::Last(m) => (Some(m), true),
                        Out::Finished(id) => (None, id == job),
                    };
                    if over {
                        running.store(false, Ordering::Relaxed);
                        idle_since = tokio::time::Instant::now();
                        slot.touch(false);
                    }
                    if let Some(m) = message {
                        ok = feed_encoded(&mut out, m).await;
                    }
                    queued += 1;
                    if ok && queued < MAX_MESSAGES_PER_FLUSH {
                        next = rx.try_recv().ok();
                    }
                }
                if !(ok && flush(&mut out).await) { break; }
            }
            _ = tokio::time::sleep_until(idle_deadline), if !busy => {
                let reason = format!("idle for {} s: reconnect to run again", state.ws_idle_timeout.as_secs_f64());
                close(&mut out, WS_CLOSE_IDLE, &reason).await;
                break;
            }
            _ = slot.evict.notified(), if !busy => {
                // Asked while it was busy, or active again since: it keeps its slot.
                if idle_since.elapsed() < WS_EVICT_IDLE_AFTER {
                    continue;
                }
                close(&mut out, WS_CLOSE_EVICTED, "the server is full and this connection was the longest idle").await;
                break;
            }
        }
        if state.shutting_down() && !running.load(Ordering::Relaxed) {
            // Deliver what the finished run left (its `done`), then close.
            while let Ok(item) = rx.try_recv() {
                let (Out::Message(msg, _) | Out::Last(msg)) = item else {
                    continue;
                };
                if !(feed_encoded(&mut out, msg).await && flush(&mut out).await) {
                    break;
                }
            }
            let _ = out.close().await;
            break;
        }
    }
    stop.store(true, Ordering::Relaxed);
}

/// What a `run` or `replay` message asks for, checked.
enum Job {
    Run(crate::sim::RunParams),
    Replay(std::path::PathBuf, String),
}

/// The job of a `run` or `replay` message, with its playback and its frames' encoding,
/// or the error naming what is wrong with it.
fn job_of(
    state: &AppState,
    message: &ClientMessage,
) -> Result<Option<(Job, Playback, Encoding)>, HandwheelError> {
    Ok(Some(match message {
        ClientMessage::Stop {} => return Ok(None),
        ClientMessage::Run {
            params,
            playback,
            encoding,
        } => (Job::Run(validate_params(state, params)?), *playback, *encoding),
        ClientMessage::Replay {
            recording,
            playback,
            encoding,
        } => (
            Job::Replay(
                recording_path(state, recording).map_err(|(_, e)| e)?,
                recording.clone(),
            ),
            *playback,
            *encoding,
        ),
    }))
}

/// Act on one client message; returns an immediate reply (an error) if any.
fn handle(
    state: &Arc<AppState>,
    text: &str,
    tx: &mpsc::Sender<Out>,
    running: &Arc<AtomicBool>,
    stop: &mut Arc<AtomicBool>,
    rate: &mut RateLimit,
    job_number: &mut u64,
) -> Option<ServerMessage> {
    let message = match parse_message(text) {
        Ok(m) => m,
        Err(reply) => return Some(reply),
    };
    if matches!(message, ClientMessage::Stop {}) {
        stop.store(true, Ordering::Relaxed);
        return None;
    }
    if running.load(Ordering::Relaxed) {
        return Some(error(
            "type",
            "a run is already streaming on this connection; send stop first",
        ));
    }
    let (job, playback, encoding) = match job_of(state, &message) {
        Ok(Some(j)) => j,
        Ok(None) => return None,
        Err(e) => return Some(from_error(&e)),
    };
    if let Err(wait) = rate.take(std::time::Instant::now()) {
        return Some(ServerMessage::Busy {
            retry_after_s: wait,
            message: "this connection starts runs too often; slow down".into(),
        });
    }
    let admission = state.runs.admit();
    let place = match admission {
        Admission::Busy => {
            return Some(ServerMessage::Busy {
                retry_after_s: BUSY_RETRY_AFTER_S,
                message: "every run slot and the whole queue are taken; try again shortly".into(),
            })
        }
        Admission::Now(permit) => Ok(permit),
        Admission::Queued(place) => Err(place),
    };
    *stop = Arc::new(AtomicBool::new(false));
    running.store(true, Ordering::Relaxed);
    *job_number += 1;
    let this_job = *job_number;
    let (state, tx, stop) = (state.clone(), tx.clone(), stop.clone());
    let reply = place
        .as_ref()
        .err()
        .map(|p| ServerMessage::Queued { position: p.position });
    tokio::spawn(async move {
        let permit = match place {
            Ok(p) => p,
            Err(place) => place.wait().await,
        };
        // Stopped, disconnected or shut down while it waited: it runs no more (and
        // stores no empty recording).
        if stop.load(Ordering::Relaxed) || tx.is_closed() || state.shutting_down() {
            drop(permit);
            let why = error("runs", "stopped while it waited for a run slot: nothing ran");
            if let Some(last) = Out::last(&why) {
                let _ = tx.send(last).await;
            }
            let _ = tx.send(Out::Finished(this_job)).await;
            return;
        }
        let worker = tx.clone();
        let done = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let mut batch = FrameBatch::new(encoding, playback);
            let sink = |m: ServerMessage| {
                let send = |m: Message, done: bool| worker.blocking_send(Out::Message(m, done)).is_ok();
                match &m {
                    ServerMessage::Frame(frame) => {
                        if let Some(full) = batch.push(frame) {
                            return full.is_none_or(|b| send(Message::Binary(b.into()), false));
                        }
                    }
                    ServerMessage::Meta(meta) => batch.meta(meta),
                    _ => {}
                }
                // Any other message: the frames batched so far go first.
                if let Some(b) = batch.take() {
                    if !send(Message::Binary(b.into()), false) {
                        return false;
                    }
                }
                // A message that cannot be encoded ends the run, as a closed peer does.
                let done = matches!(m, ServerMessage::Done { .. });
                encode(&m, encoding).is_some_and(|m| send(m, done))
            };
            let result = match job {
                Job::Run(params) => runner::run(&state, &params, playback, &stop, sink).map(|_| ()),
                Job::Replay(path, name) => runner::replay(&state, &path, &name, playback, &stop, sink),
            };
            if let Err(e) = result {
                tracing::warn!(error = %e, "run failed");
                if let Some(last) = Out::last(&from_error(&e)) {
                    let _ = worker.blocking_send(last);
                }
            }
        })
        .await;
        if let Err(e) = done {
            let failed = error("server", format!("the run's task failed: {e}"));
            if let Some(last) = Out::last(&failed) {
                let _ = tx.send(last).await;
            }
        }
        // The job is over, whatever it ended with: only the connection clears `running`.
        let _ = tx.send(Out::Finished(this_job)).await;
    });
    reply
}
