//! Streaming speed of the real server on loopback (a measured script, run by
//! `cargo bench --bench server_stream`): time from `run` to the first frame, and frames
//! per second to one client and to twenty at once (playback as fast as possible).

use std::sync::Arc;
use std::time::Instant;

use futures_util::{SinkExt, StreamExt};
use handwheel::edges::server::{router, AppState};
use handwheel::model::Model;
use tokio_tungstenite::tungstenite::Message;

async fn one_client(addr: std::net::SocketAddr, duration_s: f64) -> (f64, usize, f64) {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap();
    let msg = serde_json::json!({"type": "run", "params": {"duration_s": duration_s}});
    let start = Instant::now();
    ws.send(Message::Text(msg.to_string().into())).await.unwrap();
    let (mut first, mut frames) = (None, 0usize);
    while let Some(Ok(m)) = ws.next().await {
        let Message::Text(t) = m else { continue };
        if t.contains("\"type\":\"frame\"") {
            frames += 1;
            first.get_or_insert_with(|| start.elapsed().as_secs_f64());
        } else if t.contains("\"type\":\"done\"") || t.contains("\"type\":\"error\"") {
            break;
        }
    }
    (first.unwrap_or(f64::NAN), frames, start.elapsed().as_secs_f64())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let dir = std::env::temp_dir().join(format!("handwheel-bench-{}", std::process::id()));
        let state = Arc::new(AppState::new(Model::paper().unwrap(), dir.clone()));
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        tokio::spawn(async move { axum::serve(listener, router(state)).await.unwrap() });
        let mut first = Vec::new();
        let mut fps = Vec::new();
        for _ in 0..7 {
            let (f, n, total) = one_client(addr, 10.0).await;
            first.push(f * 1e3);
            fps.push(n as f64 / total);
        }
        println!("one client, 10 s lane change: time to first frame median {:.1} ms, {:.0} frames/s (median of 7)", median(first), median(fps));
        for _ in 0..3 {
            let start = Instant::now();
            let tasks: Vec<_> = (0..20).map(|_| tokio::spawn(one_client(addr, 10.0))).collect();
            let mut frames = 0;
            let mut firsts = Vec::new();
            for t in tasks {
                let (f, n, _) = t.await.unwrap();
                frames += n;
                firsts.push(f * 1e3);
            }
            let total = start.elapsed().as_secs_f64();
            println!(
                "20 clients at once: {frames} frames in {total:.2} s = {:.0} frames/s in all ({:.0} per client), first frame median {:.1} ms",
                frames as f64 / total,
                frames as f64 / total / 20.0,
                median(firsts)
            );
        }
        let _ = std::fs::remove_dir_all(dir);
    });
}
