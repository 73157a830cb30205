//! The `sinew` command-line program (`cargo run --release -- <command>`); everything lives in
//! the `apps` crate.

fn main() -> std::process::ExitCode {
    apps::main()
}
