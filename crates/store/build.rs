//! Records the git commit fre is built from (`FRE_GIT_COMMIT`), for the provenance of every
//! summary. Outside a git checkout (a crates.io tarball, cargo-mutants' copy) there is none.

use std::path::PathBuf;
use std::process::Command;

/// `git ARGS`'s output, trimmed; `None` outside a checkout or without git.
fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

fn main() {
    // Rebuild when the checked-out commit moves: HEAD, and the branch file it points to. The
    // repository's git folder is found from this crate's folder, wherever the workspace is.
    if let Some(git_dir) = git(&["rev-parse", "--absolute-git-dir"]).map(PathBuf::from) {
        let head = git_dir.join("HEAD");
        println!("cargo:rerun-if-changed={}", head.display());
        if let Ok(text) = std::fs::read_to_string(&head) {
            if let Some(reference) = text.trim().strip_prefix("ref: ") {
                let path = git_dir.join(reference);
                if path.exists() {
                    println!("cargo:rerun-if-changed={}", path.display());
                }
            }
        }
    }
    if let Some(commit) = git(&["rev-parse", "--short=12", "HEAD"]) {
        println!("cargo:rustc-env=FRE_GIT_COMMIT={commit}");
    }
}
