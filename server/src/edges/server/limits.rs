//! Every limit of the server, named once (the README lists them).

/// Runs (WebSocket or POST /api/runs) simulating at the same time.
pub const MAX_CONCURRENT_RUNS: usize = 24;
/// Open WebSocket connections.
pub const MAX_WS_CLIENTS: usize = 64;
/// Largest client message or request body (bytes).
pub const MAX_MESSAGE_BYTES: usize = 16 * 1024;
/// Longest run the server simulates (s of simulated time).
pub const MAX_SERVER_RUN_S: f64 = 60.0;
/// Frames buffered per connection before its own simulation waits (back-pressure).
pub const FRAME_BUFFER: usize = 128;
/// Range of the paced playback factor (x real time).
pub const MIN_PLAYBACK_FACTOR: f64 = 0.01;
/// Largest paced playback factor (x real time).
pub const MAX_PLAYBACK_FACTOR: f64 = 1000.0;
/// Runs in one sweep started from the studio (`POST /api/sweeps`).
pub const MAX_SWEEP_RUNS: usize = 64;
/// Longest recording name (bytes).
pub const MAX_RECORDING_NAME: usize = 128;
/// How long a shutdown waits for runs to finish their recordings.
pub const SHUTDOWN_GRACE: std::time::Duration = std::time::Duration::from_secs(10);
