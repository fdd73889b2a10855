//! The real server on an ephemeral loopback port, a real WebSocket client
//! (tokio-tungstenite) and plain HTTP/1.1 over TCP: the helpers of the server's tests.

// Each test file uses its own subset of these helpers.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use futures_util::{SinkExt, StreamExt};
use handwheel::edges::protocol::ServerMessage;
use handwheel::edges::server::{router, AppState};
use handwheel::model::Model;
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::Message;

pub struct Server {
    pub addr: std::net::SocketAddr,
    pub dir: PathBuf,
    pub model: Model,
}

pub async fn start(tag: &str) -> Server {
    start_with(tag, |s| s).await
}

/// The server with its state adjusted by `configure` (retention, idle timeout, access).
pub async fn start_with(tag: &str, configure: impl FnOnce(AppState) -> AppState) -> Server {
    let dir = std::env::temp_dir().join(format!("handwheel-server-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let model = Model::paper().unwrap();
    let state = Arc::new(configure(AppState::new(model.clone(), dir.clone())));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move {
        axum::serve(
            listener,
            router(state).into_make_service_with_connect_info::<std::net::SocketAddr>(),
        )
        .await
        .unwrap()
    });
    Server { addr, dir, model }
}

pub type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

pub async fn ws(server: &Server) -> Ws {
    let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", server.addr))
        .await
        .unwrap();
    ws
}

pub async fn send(ws: &mut Ws, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

/// The next WebSocket message, text or binary, within 120 s.
pub async fn next_message(ws: &mut Ws) -> Message {
    tokio::time::timeout(std::time::Duration::from_secs(120), ws.next())
        .await
        .expect("a message within 120 s")
        .expect("the connection stays open")
        .unwrap()
}

/// The next text message, read as the protocol's (binary messages are skipped).
pub async fn next(ws: &mut Ws) -> ServerMessage {
    loop {
        if let Message::Text(t) = next_message(ws).await {
            return serde_json::from_str(&t).unwrap();
        }
    }
}

/// HTTP/1.1 request as the studio's page sends it (JSON); returns (status, body).
pub async fn http(server: &Server, method: &str, path: &str, body: &str) -> (u16, Vec<u8>) {
    let (status, _, body) = http_with(
        server.addr,
        method,
        path,
        &[("Host", "localhost"), ("Content-Type", "application/json")],
        body,
    )
    .await;
    (status, body)
}

/// HTTP/1.1 request with exactly these headers (and Connection, Content-Length);
/// returns (status, response head, body).
pub async fn http_with(
    addr: std::net::SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> (u16, String, Vec<u8>) {
    http_bytes(addr, method, path, headers, body.as_bytes()).await
}

/// [`http_with`] with a body of any bytes (an uploaded recording).
pub async fn http_bytes(
    addr: std::net::SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> (u16, String, Vec<u8>) {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let mut req = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
    let mut bytes = req.into_bytes();
    bytes.extend_from_slice(body);
    // A server may answer (413) and close before it has read a large body.
    let _ = s.write_all(&bytes).await;
    let mut buf = Vec::new();
    let _ = s.read_to_end(&mut buf).await;
    let split = buf.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&buf[..split]).to_string();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut body = buf[split + 4..].to_vec();
    if head.to_lowercase().contains("transfer-encoding: chunked") {
        body = dechunk(&body);
    }
    (status, head, body)
}

/// The peak resident memory of this process so far (bytes), from /proc.
pub fn peak_rss_bytes() -> u64 {
    peak_rss_bytes_of("self")
}

/// The peak resident memory so far of process `pid` (`self` or a number), from /proc.
pub fn peak_rss_bytes_of(pid: &str) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

pub fn dechunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let line = b.windows(2).position(|w| w == b"\r\n").unwrap();
        let n = usize::from_str_radix(std::str::from_utf8(&b[..line]).unwrap().trim(), 16).unwrap();
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&b[line + 2..line + 2 + n]);
        b = &b[line + 4 + n..];
    }
}
