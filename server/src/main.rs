use clap::Parser;

fn main() -> std::process::ExitCode {
    handwheel::edges::cli::main_with(handwheel::edges::cli::Cli::parse())
}
