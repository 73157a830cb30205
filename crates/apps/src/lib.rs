//! The `sinew` command-line tools and the three studies, with their reports.

pub mod eye;
pub mod report;

use std::process::ExitCode;

pub mod cli;
pub mod error;
pub mod ik;
pub mod loads;
pub mod manipulator;
pub mod neuromuscular;
pub mod so;
pub mod studies;
pub mod tensions;
pub mod tools;

/// Entry point of the `sinew` binary: parses the command line and runs the command.
pub fn main() -> ExitCode {
    cli::main()
}
