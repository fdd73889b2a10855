//! Every limit of the server, named once (the README lists them).

use std::time::Duration;

/// Runs (WebSocket or POST /api/runs) simulating at the same time.
pub const MAX_CONCURRENT_RUNS: usize = 24;
/// Runs waiting for a slot beyond those; a run beyond the queue is refused as `busy`.
pub const MAX_QUEUED_RUNS: usize = 64;
/// Runs a client may start at once (WebSocket: per connection; HTTP: per address) ...
pub const CLIENT_RUN_BURST: f64 = 60.0;
/// ... and then per second.
pub const CLIENT_RUN_RATE_PER_S: f64 = 10.0;
/// Open WebSocket connections. When they are all taken, a new client takes the slot of
/// the connection idle the longest, if that one has been idle [`WS_EVICT_IDLE_AFTER`].
pub const MAX_WS_CLIENTS: usize = 64;
/// A connection idle this long may give its slot to a new client.
pub const WS_EVICT_IDLE_AFTER: Duration = Duration::from_secs(2);
/// A connection that sends nothing and streams nothing this long is closed (close code
/// [`WS_CLOSE_IDLE`], with the reason).
pub const WS_IDLE_TIMEOUT: Duration = Duration::from_secs(60);
/// A connection whose socket takes this long to accept a write is closed: its peer is gone.
pub const WS_WRITE_TIMEOUT: Duration = Duration::from_secs(30);
/// Close code of a connection closed for being idle.
pub const WS_CLOSE_IDLE: u16 = 4000;
/// Close code of a connection closed to make room for a new client.
pub const WS_CLOSE_EVICTED: u16 = 4001;
/// Largest client message or request body (bytes).
pub const MAX_MESSAGE_BYTES: usize = 16 * 1024;
/// Longest run the server simulates (s of simulated time).
pub const MAX_SERVER_RUN_S: f64 = 60.0;
/// Frames buffered per connection before its own simulation waits (back-pressure).
pub const FRAME_BUFFER: usize = 128;
/// A run streamed as fast as possible in binary sends its frames back to back in one
/// message of at most this many bytes (a frame of the anatomical arm is about 3 KB) ...
pub const BINARY_BATCH_BYTES: usize = 64 * 1024;
/// ... or of what it gathered in this long.
pub const BINARY_BATCH_WAIT: Duration = Duration::from_millis(4);
/// Frames a run hands its recorder's thread before it waits for the recording: 10 s of
/// frames, so that the default run streams without waiting for it.
pub const RECORDER_BUFFER_FRAMES: usize = 1024;
/// Range of the paced playback factor (x real time).
pub const MIN_PLAYBACK_FACTOR: f64 = 0.01;
/// Largest paced playback factor (x real time).
pub const MAX_PLAYBACK_FACTOR: f64 = 1000.0;
/// Runs in one sweep started from the studio (`POST /api/sweeps`).
pub const MAX_SWEEP_RUNS: usize = 64;
/// Largest recording a client may upload (`POST /api/recordings`, bytes): a 60 s run
/// (the longest the server simulates) records about 15 MB.
pub const MAX_UPLOAD_BYTES: usize = 48 * 1024 * 1024;
/// Longest recording name (bytes).
pub const MAX_RECORDING_NAME: usize = 128;
/// How often a recording is written out, and how long it waits for rerun's SDK: defined
/// with the recording (the library writes recordings without the server too).
pub use crate::edges::recording::{RECORDING_CHUNK_FRAMES, RECORDING_FLUSH_TIMEOUT};
/// Default bound on the recordings folder (`--max-recordings-bytes`).
pub const DEFAULT_MAX_RECORDINGS_BYTES: u64 = 2_000_000_000;
/// Default bound on the number of recordings kept (`--keep-recordings`).
pub const DEFAULT_KEEP_RECORDINGS: usize = 1000;
/// How long a shutdown waits for runs to finish their recordings.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);
