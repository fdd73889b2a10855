//! `cargo xtask studio [-- SERVE OPTIONS]`: build the WASM viewer and start the studio.
//! `cargo xtask test [-- CARGO TEST ARGS]`: install what the tests need if missing (Mesa's
//! Vulkan driver, Debian's chromium, the wasm32 target, the wasm-bindgen CLI that matches
//! the pinned crate, the browser test's npm packages, the Python package's private venv),
//! build the viewer, the Python wheel and the FMU library, run every test.
//! `cargo xtask web`: only build the WASM viewer (its folder is printed).
//! `cargo xtask page-latency [N]`: the studio page's latency benchmark (builds and starts
//! the studio as `studio` does, on a free loopback port, then `tools/browser/latency.mjs`
//! in headless chromium, WebGL2 then WebGPU, N runs of each kind; prints its findings).
//!
//! No dependencies: this must build before anything is installed.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

type Result<T> = std::result::Result<T, String>;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (task, rest) = match args.split_first() {
        Some((t, rest)) => (
            t.as_str(),
            rest.iter()
                .skip_while(|a| *a == "--")
                .cloned()
                .collect::<Vec<_>>(),
        ),
        None => ("help", Vec::new()),
    };
    let result = match task {
        "studio" => studio(&rest),
        "test" => test(&rest),
        "web" => web().map(|dir| println!("{}", dir.display())),
        "page-latency" => page_latency(rest.first().map(String::as_str).unwrap_or("15")),
        _ => {
            eprintln!("usage: cargo xtask studio [-- SERVE OPTIONS] | cargo xtask test [-- CARGO TEST ARGS] | cargo xtask web | cargo xtask page-latency [N]");
            return ExitCode::from(if task == "help" { 0 } else { 2 });
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace: from the `CARGO_MANIFEST_DIR` that `cargo run` sets now, not the one
/// this binary was built with (a shared target folder may hold a build from another
/// clone, which cargo reuses while the sources are older than it).
fn root() -> PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) if !d.is_empty() => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                root().join(d)
            }
        }
        _ => root().join("target"),
    }
}

fn cargo_path() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// A cargo command with the environment of a plain shell: without the variables that
/// `cargo run` set for xtask itself (`CARGO_PKG_*`, `CARGO_MANIFEST_*`, ...). Some build
/// scripts (ring's) track those, so with them every crate above such a script was built
/// again between `cargo xtask test` and a plain `cargo clippy` or `cargo build`.
fn cargo() -> Command {
    plain(Command::new(cargo_path()))
}

/// `cmd` without the variables `cargo run` set for xtask (see [`cargo`]): for the tools
/// that run cargo themselves (maturin).
fn plain(mut cmd: Command) -> Command {
    for (name, _) in std::env::vars_os() {
        let name = name.to_string_lossy();
        let set_by_cargo_run = name.starts_with("CARGO_PKG_")
            || name.starts_with("CARGO_MANIFEST_")
            || [
                "CARGO_CRATE_NAME",
                "CARGO_BIN_NAME",
                "CARGO_PRIMARY_PACKAGE",
                "OUT_DIR",
            ]
            .contains(&name.as_ref());
        if set_by_cargo_run {
            cmd.env_remove(name.as_ref());
        }
    }
    cmd
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("xtask: {cmd:?}");
    let status = cmd.status().map_err(|e| format!("{cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed: {status}"))
    }
}

fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The version of `name` in Cargo.lock.
fn locked_version(name: &str) -> Result<String> {
    let lock = std::fs::read_to_string(root().join("Cargo.lock")).map_err(|e| format!("Cargo.lock: {e}"))?;
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line.trim() == format!("name = \"{name}\"") {
            if let Some(v) = lines.next().and_then(|l| l.trim().strip_prefix("version = \"")) {
                return Ok(v.trim_end_matches('"').to_string());
            }
        }
    }
    Err(format!("{name} is not in Cargo.lock"))
}

fn ensure_wasm_target() -> Result<()> {
    let installed =
        output(Command::new("rustup").args(["target", "list", "--installed"])).unwrap_or_default();
    if installed.lines().any(|l| l.trim() == "wasm32-unknown-unknown") {
        return Ok(());
    }
    run(Command::new("rustup").args(["target", "add", "wasm32-unknown-unknown"]))
}

/// The wasm-bindgen CLI must be exactly the crate's version (the two share a schema).
fn ensure_wasm_bindgen() -> Result<PathBuf> {
    let version = locked_version("wasm-bindgen")?;
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")))
        .ok_or("neither CARGO_HOME nor HOME is set")?;
    let bin = home.join("bin").join("wasm-bindgen");
    let have = output(Command::new(&bin).arg("--version")).unwrap_or_default();
    if have.split_whitespace().nth(1) == Some(version.as_str()) {
        return Ok(bin);
    }
    // `--locked` fails for this crate from this registry; the version is pinned exactly.
    // `--force`: cargo's own record may say it is installed while the binary is gone or
    // another version.
    run(cargo().args([
        "install",
        "--force",
        "wasm-bindgen-cli",
        "--version",
        &format!("={version}"),
    ]))?;
    let now = output(Command::new(&bin).arg("--version")).unwrap_or_default();
    if now.split_whitespace().nth(1) != Some(version.as_str()) {
        return Err(format!(
            "{} --version says {now:?} after installing {version}",
            bin.display()
        ));
    }
    Ok(bin)
}

/// Build the viewer for the browser; returns the folder the server serves as /viewer/.
fn web() -> Result<PathBuf> {
    ensure_wasm_target()?;
    let bindgen = ensure_wasm_bindgen()?;
    let target = target_dir();
    run(cargo().current_dir(root()).args([
        "build",
        "--release",
        "--lib",
        "-p",
        "handwheel-viewer",
        "--target",
        "wasm32-unknown-unknown",
    ]))?;
    let wasm = target.join("wasm32-unknown-unknown/release/handwheel_viewer.wasm");
    let out = target.join("viewer-web");
    run(Command::new(bindgen)
        .arg("--target")
        .arg("web")
        .arg("--no-typescript")
        .arg("--out-dir")
        .arg(&out)
        .arg(&wasm))?;
    Ok(out)
}

/// The studio runs the `handwheel` binary of the tests' build. `cargo build --workspace
/// --bins --tests` resolves every crate's features as `cargo test --workspace` does (the
/// viewer's and the dev-dependencies' included) and builds the same units in the same
/// profile (dev, every crate optimised at level 2), so `cargo xtask studio` after `cargo
/// xtask test`, or the other way round, compiles nothing the other has built. (`cargo run
/// -p handwheel` resolves features for one package and recompiled 112 crates after the
/// tests; a release build of its own took 16 minutes more.)
fn studio(serve_args: &[String]) -> Result<()> {
    let (dir, exe) = studio_build()?;
    run(Command::new(exe)
        .current_dir(root())
        .arg("serve")
        .arg("--viewer-dir")
        .arg(&dir)
        .args(serve_args))
}

/// The studio's build (see [`studio`]): the WASM viewer's folder and the `handwheel`
/// binary.
fn studio_build() -> Result<(PathBuf, PathBuf)> {
    let dir = web()?;
    run(cargo()
        .current_dir(root())
        .args(["build", "--workspace", "--bins", "--tests"]))?;
    let exe = target_dir()
        .join("debug")
        .join(format!("handwheel{}", std::env::consts::EXE_SUFFIX));
    Ok((dir, exe))
}

/// The page-latency benchmark: the studio's own build, served on a free loopback port with
/// an empty recordings folder, measured by `tools/browser/latency.mjs` (N default runs and
/// N grip changes per backend). The server is stopped however the script ends.
fn page_latency(n: &str) -> Result<()> {
    let n: u32 = n
        .parse()
        .ok()
        .filter(|k| (1..=200).contains(k))
        .ok_or_else(|| format!("N: `{n}` is not a whole number in [1, 200]"))?;
    ensure_packages()?;
    let tools = ensure_npm()?;
    let (dir, exe) = studio_build()?;
    let recordings = std::env::temp_dir().join(format!("handwheel-page-latency-{}", std::process::id()));
    let mut server = Command::new(exe)
        .current_dir(root())
        .args(["serve", "--addr", "127.0.0.1:0", "--recordings"])
        .arg(&recordings)
        .arg("--viewer-dir")
        .arg(&dir)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("handwheel serve: {e}"))?;
    // Its first line names the address: "handwheel studio on http://127.0.0.1:PORT/ ...".
    let mut line = String::new();
    let mut stdout = std::io::BufReader::new(server.stdout.take().ok_or("handwheel serve: no stdout")?);
    let read = std::io::BufRead::read_line(&mut stdout, &mut line);
    // What it prints later passes through (a closed pipe would fail its writes).
    std::thread::spawn(move || std::io::copy(&mut stdout, &mut std::io::stdout()));
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .map(str::to_string);
    let result = match (read, url) {
        (Ok(_), Some(url)) => ["webgl2", "webgpu"].iter().try_for_each(|mode| {
            run(Command::new("node")
                .current_dir(&tools)
                .arg(tools.join("latency.mjs"))
                .args([url.as_str(), mode, &n.to_string()]))
        }),
        _ => Err(format!("handwheel serve did not say where it listens: {line:?}")),
    };
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&recordings);
    result
}

fn is_root() -> bool {
    output(Command::new("id").arg("-u")).as_deref() == Some("0")
}

/// Debian packages the tests need, installed when their files are missing.
fn ensure_packages() -> Result<()> {
    let lavapipe = [
        "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json",
        "/usr/share/vulkan/icd.d/lvp_icd.json",
    ]
    .iter()
    .any(|p| Path::new(p).exists())
        || std::fs::read_dir("/usr/share/vulkan/icd.d")
            .map(|d| {
                d.flatten()
                    .any(|e| e.file_name().to_string_lossy().starts_with("lvp_icd"))
            })
            .unwrap_or(false);
    let mut missing = Vec::new();
    if !lavapipe {
        missing.extend(["mesa-vulkan-drivers", "libvulkan1"]);
    }
    if !Path::new("/usr/bin/chromium").exists() {
        missing.push("chromium");
    }
    if missing.is_empty() {
        return Ok(());
    }
    let sudo: &[&str] = if is_root() { &[] } else { &["sudo"] };
    let apt = |args: &[&str]| {
        let mut all: Vec<&str> = sudo.to_vec();
        all.push("apt-get");
        all.extend_from_slice(args);
        let mut cmd = Command::new(all[0]);
        cmd.args(&all[1..]).env("DEBIAN_FRONTEND", "noninteractive");
        run(&mut cmd)
    };
    let install: Vec<&str> = ["install", "-y", "--no-install-recommends"]
        .into_iter()
        .chain(missing.iter().copied())
        .collect();
    if apt(&install).is_err() {
        apt(&["update"])?;
        apt(&install)?;
    }
    Ok(())
}

/// playwright-core for the browser test, from the lock file (never a browser download).
fn ensure_npm() -> Result<PathBuf> {
    let dir = root().join("tools/browser");
    if !dir.join("node_modules/playwright-core/package.json").exists() {
        run(Command::new("npm")
            .current_dir(&dir)
            .args(["ci", "--no-audit", "--no-fund"])
            .env("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1"))?;
    }
    Ok(dir)
}

/// The Python package, built and installed for its tests: the private venv
/// (`tools/python/venv.sh`: maturin, pytest, numpy, ...), then maturin builds the wheel from
/// `python/` in the tests' profile and target folder (only `handwheel`'s `sweep` feature:
/// no server, recordings or report) and pip installs it there. Returns the venv's python.
fn python_package() -> Result<PathBuf> {
    let venv_sh = root().join("tools/python/venv.sh");
    let python = output(Command::new("bash").arg(&venv_sh))
        .map(PathBuf::from)
        .ok_or_else(|| format!("{} failed: could not make the Python venv", venv_sh.display()))?;
    let bin = python.parent().ok_or("the venv's python has no folder")?;
    let wheels = target_dir().join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    run(plain(Command::new(bin.join("maturin")))
        .current_dir(root().join("python"))
        .env("CARGO", cargo_path())
        .arg("build")
        .arg("--interpreter")
        .arg(&python)
        .arg("--out")
        .arg(&wheels))?;
    let wheel = std::fs::read_dir(&wheels)
        .map_err(|e| format!("{}: {e}", wheels.display()))?
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .ok_or("maturin wrote no wheel")?;
    run(Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
        .args(["--force-reinstall", "--no-deps"])
        .arg(&wheel))?;
    Ok(python)
}

fn test(cargo_test_args: &[String]) -> Result<()> {
    ensure_packages()?;
    let browser_tools = ensure_npm()?;
    let viewer = web()?;
    let python = python_package()?;
    // The FMU's library, beside the `handwheel` binary that `export-fmu` takes it from
    // (target/debug/), with the features of the wheel's build (nothing is compiled twice).
    run(cargo().current_dir(root()).args(["build", "-p", "handwheel-fmu"]))?;
    // The extension module and the FMU library are tested by pytest and fmpy
    // (tests/python_package.rs), as a user gets them: `cargo test` would only link them
    // again, with every feature of `handwheel`.
    run(cargo()
        .current_dir(root())
        .args([
            "test",
            "--workspace",
            "--exclude",
            "handwheel-python",
            "--exclude",
            "handwheel-fmu",
        ])
        .args(cargo_test_args)
        .env("HANDWHEEL_VIEWER_DIR", &viewer)
        .env("HANDWHEEL_BROWSER_TOOLS", &browser_tools)
        .env("HANDWHEEL_PYTHON_PACKAGE", &python))
}
