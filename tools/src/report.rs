//! The single place where a tool turns an error into a message and an exit status.
//!
//! Every program's `main` is `report::run("name", || { ... })`: errors print as
//! `name: message` (with each `caused by` on its own line) and exit with status 1.

use std::process::ExitCode;

/// Runs a tool's body and reports its error, RADIANCE-style, on stderr.
pub fn run(program: &str, body: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("{program}: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("{program}:   caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

/// Prints a non-fatal warning the way RADIANCE tools do.
pub fn warn(program: &str, message: impl std::fmt::Display) {
    eprintln!("{program}: warning - {message}");
}

/// A reader that stops early (`pvalue | head`) is not an error, as with RADIANCE: a body's
/// broken-pipe error becomes success.
pub fn quiet_broken_pipe(r: anyhow::Result<()>) -> anyhow::Result<()> {
    match r {
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            Ok(())
        }
        r => r,
    }
}
