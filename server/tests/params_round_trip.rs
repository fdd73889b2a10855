//! Every run parameter of the table, walked without naming any by hand: a value other
//! than its default reaches the run unchanged through each way in (the command line's
//! option, a `--params` JSON file, `POST /api/runs`, a WebSocket `run` message), and a
//! value out of its range is refused by each, naming the parameter (its option on the
//! command line). The run's echo of its parameters (`summary.json`'s `params`, `meta`'s
//! `params`) is what is compared.

#![cfg(feature = "server")]

mod live_server;

use handwheel::edges::protocol::ServerMessage;
use handwheel::sim::params::{params_json, ParamKind, ParamSpec, PARAMS};
use handwheel::sim::RunParams;
use live_server::{http, next, send, start, ws};
use serde_json::{json, Map, Value};

/// Short runs: the echo, not the physics, is under test.
const DURATION_S: f64 = 0.2;

/// A valid value other than the default.
fn other_value(spec: &ParamSpec, default: &Value) -> Value {
    match spec.kind {
        ParamKind::Number => {
            let r = spec.range.unwrap();
            let d = default.as_f64().unwrap();
            let v = if spec.name == "duration_s" {
                0.3
            } else if spec.name == "reflex_delay_ms" {
                30.0 // a delay is 0 or at least the control interval (10 ms)
            } else if d == 0.0 {
                r.min + 0.01 * (r.max - r.min)
            } else if d * 1.5 <= r.max {
                d * 1.5
            } else {
                0.5 * (r.min + d)
            };
            assert!(v != d && v >= r.min && v <= r.max, "{}: {v}", spec.name);
            json!(v)
        }
        ParamKind::Integer => {
            let r = spec.range.unwrap();
            let d = default.as_u64().unwrap() as f64;
            json!(if d < r.max { d + 1.0 } else { d - 1.0 } as u64)
        }
        ParamKind::Bool => json!(!default.as_bool().unwrap()),
        ParamKind::Choice(names) => json!(names.iter().find(|n| **n != default.as_str().unwrap()).unwrap()),
    }
}

/// A value the parameter refuses: above its range, or no such name.
fn bad_value(spec: &ParamSpec) -> Value {
    match spec.kind {
        ParamKind::Number => {
            let r = spec.range.unwrap();
            json!(r.max + (r.max - r.min).max(1.0))
        }
        ParamKind::Integer => json!(spec.range.unwrap().max as u64 + 1),
        ParamKind::Bool => json!("maybe"),
        ParamKind::Choice(_) => json!("no-such-choice"),
    }
}

/// The value as the command line writes it.
fn cli_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The parameters of one case: the value, and the short duration unless it is the case.
fn case(spec: &ParamSpec, v: &Value) -> Map<String, Value> {
    let mut m = Map::new();
    if spec.name != "duration_s" {
        m.insert("duration_s".into(), json!(DURATION_S));
    }
    m.insert(spec.name.into(), v.clone());
    m
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("handwheel-params-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `handwheel run ARGS --out DIR`: the summary's echo of the parameters.
fn cli_echo(args: &[String], dir: &std::path::Path) -> Map<String, Value> {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_handwheel"))
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    // A run that stops early (status 1) still writes its summary.
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    summary["params"].as_object().unwrap().clone()
}

fn cli_refuses(args: &[String], needle: &str) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_handwheel"))
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(scratch("refused"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
}

#[test]
fn every_parameter_reaches_the_run_through_the_command_line_and_a_json_file() {
    let model = handwheel::model::Model::paper().unwrap();
    let defaults = RunParams::defaults(&model);
    for spec in PARAMS {
        let default = defaults.value(spec.name).unwrap();
        let v = other_value(spec, &default);
        let flag = format!("--{}", spec.flag);
        let mut args = vec![flag.clone(), cli_text(&v)];
        if spec.name != "duration_s" {
            args.extend(["--duration".into(), DURATION_S.to_string()]);
        }
        let echo = cli_echo(&args, &scratch(&format!("cli-{}", spec.name)));
        assert_eq!(echo[spec.name], v, "{flag}");
        assert_eq!(echo.len(), PARAMS.len());

        let dir = scratch(&format!("file-{}", spec.name));
        let file = dir.join("params.json");
        std::fs::write(&file, Value::Object(case(spec, &v)).to_string()).unwrap();
        let echo = cli_echo(&["--params".into(), file.display().to_string()], &dir.join("out"));
        assert_eq!(echo[spec.name], v, "--params with {}", spec.name);

        cli_refuses(&[flag.clone(), cli_text(&bad_value(spec))], &flag);
        std::fs::write(&file, json!({spec.name: bad_value(spec)}).to_string()).unwrap();
        cli_refuses(&["--params".into(), file.display().to_string()], spec.name);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_parameter_reaches_the_run_over_http_and_the_websocket() {
    let server = start("params-round-trip").await;
    let defaults = RunParams::defaults(&server.model);
    let (status, body) = http(&server, "GET", "/api/params", "").await;
    assert_eq!(status, 200);
    let listed: Value = serde_json::from_slice(&body).unwrap();
    let table = params_json(&defaults, handwheel::edges::server::limits::MAX_SERVER_RUN_S);
    assert_eq!(listed, table);
    let names: Vec<&str> = ["numeric", "choices", "booleans"]
        .iter()
        .flat_map(|k| {
            listed[k]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["name"].as_str().unwrap())
        })
        .collect();
    assert_eq!(names.len(), PARAMS.len());
    let mut socket = ws(&server).await;
    for spec in PARAMS {
        assert!(names.contains(&spec.name), "{} not in /api/params", spec.name);
        let v = other_value(spec, &defaults.value(spec.name).unwrap());
        let params = Value::Object(case(spec, &v));

        let (status, body) = http(&server, "POST", "/api/runs", &params.to_string()).await;
        let reply: Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(status, 200, "{}: {reply}", spec.name);
        assert_eq!(
            reply["summary"]["params"][spec.name], v,
            "POST /api/runs {}",
            spec.name
        );

        send(&mut socket, json!({"type": "run", "params": params})).await;
        let ServerMessage::Meta(meta) = next(&mut socket).await else {
            panic!("{}: no meta", spec.name)
        };
        assert_eq!(meta.params[spec.name], v, "ws run {}", spec.name);
        loop {
            match next(&mut socket).await {
                ServerMessage::Done { summary, .. } => {
                    assert_eq!(summary.params[spec.name], v);
                    break;
                }
                ServerMessage::Error { field, message } => panic!("{}: {field}: {message}", spec.name),
                _ => {}
            }
        }

        let bad = json!({spec.name: bad_value(spec)});
        let (status, body) = http(&server, "POST", "/api/runs", &bad.to_string()).await;
        let reply: Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(
            (status, reply["field"].as_str()),
            (400, Some(spec.name)),
            "{reply}"
        );
        send(&mut socket, json!({"type": "run", "params": bad})).await;
        match next(&mut socket).await {
            ServerMessage::Error { field, .. } => assert_eq!(field, spec.name),
            other => panic!("{}: expected an error, got {other:?}", spec.name),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_parameter_table_gives_each_arm_s_defaults() {
    let server = start("params-per-arm").await;
    let default_of = |table: &Value, name: &str| {
        table["numeric"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| n["name"] == name)
            .unwrap()["default"]
            .clone()
    };
    let (status, body) = http(&server, "GET", "/api/params?arm=anatomical", "").await;
    assert_eq!(status, 200);
    let anatomical: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(default_of(&anatomical, "reflex_delay_ms"), json!(25.0));
    let (_, body) = http(&server, "GET", "/api/params?arm=paper", "").await;
    let paper: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(default_of(&paper, "reflex_delay_ms"), json!(0.0));
    let (status, body) = http(&server, "GET", "/api/params?arm=robot", "").await;
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("arm"));
}
