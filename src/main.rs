//! The `seamark` command line: argument parsing and wiring only; every algorithm is in the
//! library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
