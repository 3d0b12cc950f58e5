//! Command-line shell over the library. Exit status: 0 on success, 2 on any error (bad
//! arguments, unreadable or invalid input), with a message on stderr.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod detect;
mod dictionaries;
mod generate;
mod preprocess;
mod report;
mod simulate;

// The batch machinery behind `seamark detect` (issue 6).
pub mod atomic;
pub mod batch;
#[cfg(test)]
mod batch_tests;
pub mod inputs;
pub mod output;
pub mod pipeline;
pub mod progress;
pub mod shard;
pub mod summary;
#[cfg(test)]
mod testutil;

/// seamark: fiducial-marker detection for underwater robots (ArUco, AprilTag and inverted 3D
/// binary markers), bit-for-bit with OpenCV 4.14.
#[derive(Parser, Debug)]
#[command(name = "seamark", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Detect markers (and their poses) in images, directories and y4m video streams; one JSON
    /// line (or CSV rows) per image or frame.
    Detect(Box<detect::Args>),
    /// List the predefined dictionaries (OpenCV name, short name, marker size, markers,
    /// correction bits), or print one dictionary's markers.
    Dictionaries(dictionaries::Args),
    /// Run one pre-processing operation (byte-identical to OpenCV 4.14) on an image and write the
    /// result as an 8-bit gray PNG: seamark preprocess OP [OPTIONS] INPUT OUTPUT.
    Preprocess(preprocess::Args),
    /// Render a seeded set of underwater images (flat and 3D binary markers, turbidity,
    /// backscatter, spotlight, fouling, blur, snow, noise, compression) with ground truth:
    /// seamark simulate --seed N --count K [OPTIONS] OUT_DIR.
    Simulate(simulate::Args),
    /// Tables, figures and an HTML page from `seamark detect` records: detection percentage per
    /// marker, dataset, method and range, time per method, the rig pose over the frames:
    /// seamark report [--truth FILE] [--frames FILE] --out DIR INPUT.jsonl...
    Report(report::Args),
    /// Make markers from the same dictionaries: seamark generate marker | board | sheet |
    /// enclosure (images and boards identical to OpenCV's, print sheets at true size, the 3D
    /// marker as STL/3MF).
    Generate(generate::Args),
}

/// A failure the CLI reports on stderr before exiting with status 2.
#[derive(Debug)]
pub enum CliError {
    /// A message for the user.
    Message(String),
    /// stdout was closed by the reader (`seamark ... | head`): stop quietly.
    BrokenPipe,
}

impl From<&str> for CliError {
    fn from(e: &str) -> Self {
        CliError::Message(e.to_owned())
    }
}

impl From<String> for CliError {
    fn from(e: String) -> Self {
        CliError::Message(e)
    }
}

impl From<seamark::Error> for CliError {
    fn from(e: seamark::Error) -> Self {
        CliError::Message(e.to_string())
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::Message(e.to_string())
        }
    }
}

pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Detect(args) => detect::run(*args),
        Command::Dictionaries(args) => dictionaries::run(args),
        Command::Preprocess(args) => preprocess::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Report(args) => report::run(args),
        Command::Generate(args) => generate::run(args),
    };
    match result {
        Ok(code) => code,
        Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(CliError::Message(msg)) => {
            eprintln!("seamark: error: {msg}");
            ExitCode::from(2)
        }
    }
}
