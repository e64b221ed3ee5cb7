//! `fre`: a thin entry point. The work lives in the library (`fre::cli`); errors are printed
//! once, here, with their causes, and turn into exit status 1.

use std::process::ExitCode;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so that printing to a closed pipe (`fre run | head`) is an error,
    // which println! turns into a panic. A command-line tool ends quietly there instead.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match fre::cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fre: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
