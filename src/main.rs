//! `fre`: a thin entry point. The work lives in the library (`fre::cli`), which also prints the
//! error with its causes and gives the exit status (`fre::cli::command_line`).

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(fre::cli::command_line(std::env::args_os()))
}
