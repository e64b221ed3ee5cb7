//! Records the git commit fre is built from (`FRE_GIT_COMMIT`), for the provenance of every
//! summary. Outside a git checkout (a crates.io tarball, cargo-mutants' copy) there is none.

use std::path::Path;
use std::process::Command;

fn main() {
    // Rebuild when the checked-out commit moves: HEAD, and the branch file it points to.
    println!("cargo:rerun-if-changed=.git/HEAD");
    if let Ok(head) = std::fs::read_to_string(".git/HEAD") {
        if let Some(reference) = head.trim().strip_prefix("ref: ") {
            let path = Path::new(".git").join(reference);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty());
    if let Some(commit) = commit {
        println!("cargo:rustc-env=FRE_GIT_COMMIT={commit}");
    }
}
