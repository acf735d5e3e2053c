//! The `sharedgrasp` command line; the library's [`sharedgrasp::run_command_line`] is all of it.

fn main() -> std::process::ExitCode {
    sharedgrasp::run_command_line()
}
