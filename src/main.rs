//! The `seamark` command line: argument parsing and wiring only; every algorithm is in the library.

fn main() {
    std::process::exit(seamark_cli::run());
}

mod seamark_cli {
    pub fn run() -> i32 {
        0
    }
}
