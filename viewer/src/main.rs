//! `handwheel-viewer snapshot`: any time of a recording rendered to a PNG, natively and
//! without a display (Vulkan; Mesa's lavapipe where there is no GPU).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    cli::main()
}

/// The browser build is the library (`web`); this binary is native only.
#[cfg(target_arch = "wasm32")]
fn main() {}

#[cfg(not(target_arch = "wasm32"))]
mod cli {
    use std::path::PathBuf;
    use std::process::ExitCode;

    use clap::{Parser, Subcommand, ValueEnum};
    use handwheel_viewer::offscreen::{headless_context, parse_size, write_png, Canvas};
    use handwheel_viewer::viewer::{View, Viewer};
    use handwheel_viewer::{recording, ViewerError};

    #[derive(Parser)]
    #[command(name = "handwheel-viewer", version, about = "handwheel's viewer, offscreen")]
    struct Cli {
        #[command(subcommand)]
        command: Command,
    }

    #[derive(Clone, Copy, ValueEnum)]
    enum ViewArg {
        Arm,
        Road,
        Split,
    }

    #[derive(Subcommand)]
    enum Command {
        /// Render one time of a recording to a PNG.
        Snapshot {
            /// A recording written by `handwheel run` or the studio (.rrd).
            #[arg(long)]
            recording: PathBuf,
            /// Simulated time (s), within the recording; the nearest frame is drawn.
            #[arg(long = "t", default_value_t = 0.0)]
            t_s: f64,
            /// arm (orbit camera), road (behind the car) or split (both).
            #[arg(long, value_enum, default_value = "arm")]
            view: ViewArg,
            /// WIDTHxHEIGHT in pixels, each 16-8192.
            #[arg(long, default_value = "1280x720")]
            size: String,
            /// The PNG to write.
            #[arg(long)]
            out: PathBuf,
        },
    }

    pub fn main() -> ExitCode {
        match run(Cli::parse()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("handwheel-viewer: {e}");
                ExitCode::from(2)
            }
        }
    }

    fn run(cli: Cli) -> Result<(), ViewerError> {
        let Command::Snapshot {
            recording,
            t_s,
            view,
            size,
            out,
        } = cli.command;
        let (width, height) = parse_size(&size)?;
        if !t_s.is_finite() {
            return Err(ViewerError::invalid("t", "must be a finite time in seconds"));
        }
        let (meta, frames) = recording::load(&recording)?;
        // The time is checked before a device is opened.
        let (first, last) = (frames[0].t, frames[frames.len() - 1].t);
        if !(first - 1e-9..=last + 1e-9).contains(&t_s) {
            return Err(ViewerError::invalid(
                "t",
                format!("{t_s} s is outside the recording's {first:.3}-{last:.3} s"),
            ));
        }
        let (ctx, adapter) = headless_context()?;
        let mut viewer = Viewer::new(ctx);
        viewer.view = match view {
            ViewArg::Arm => View::Arm,
            ViewArg::Road => View::Road,
            ViewArg::Split => View::Split,
        };
        viewer.set_meta(meta);
        for f in frames {
            viewer.push_frame(f)?;
        }
        let index = viewer.show_time(t_s)?;
        let canvas = Canvas::new(&viewer.ctx, width, height);
        let mut rgba = Vec::new();
        canvas.render(&mut viewer, &mut rgba)?;
        write_png(&out, width, height, &rgba)?;
        println!(
            "{}: frame {index} (t = {t_s} s), {width}x{height}, on {adapter}",
            out.display()
        );
        Ok(())
    }
}
