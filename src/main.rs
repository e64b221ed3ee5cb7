//! `fre`: a thin entry point. The work lives in the library (`fre::cli`); errors are printed
//! once, here, with their causes, and turn into exit status 1.

use std::process::ExitCode;

fn main() -> ExitCode {
    match fre::cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fre: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
