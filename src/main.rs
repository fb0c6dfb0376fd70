use std::process::ExitCode;

/// A user's error reads as one `error: …` line (its causes joined), never a backtrace, even
/// with `RUST_BACKTRACE` set; a bug still panics with the usual report.
fn main() -> ExitCode {
    match evshadow::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", evshadow::cli::error_chain(&e));
            ExitCode::FAILURE
        }
    }
}
