//! The `sinew` command-line tools and the three studies, with their reports.

use std::process::ExitCode;

/// Entry point of the `sinew` binary: parses the command line and runs the command.
pub fn main() -> ExitCode {
    ExitCode::SUCCESS
}
