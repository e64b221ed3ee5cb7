//! The names of fre's own temporary folders (staging folders, journals), how they are told
//! apart from a user's files wherever they appear, and when one is debris a killed run left.
//!
//! A staging folder is `.{NAME}.partial-{HOST}-{PID}`: the target's name, then the writing
//! process as an 8-hex-digit hash of its host's name and its process id. fre removes such a
//! folder only when the host is this one and `/proc` no longer lists the process: on a folder
//! that several nodes of a cluster share, another node's live run looks the same as a dead
//! one from here, so it is left alone. Names longer than a file name may be (255 bytes on
//! Linux) are shortened with a hash of the whole name ([`fitted`]), so that any `--out` name
//! the file system allows works.

use fre_explore::fingerprint::{fnv1a_update, FNV_OFFSET};
use std::path::Path;

/// The longest file name fre writes, in bytes (Linux's NAME_MAX).
const NAME_MAX: usize = 255;

/// The writing process: `HOST-PID` (module docs).
pub fn owner_tag() -> String {
    format!("{}-{}", host_hash(), std::process::id())
}

/// 8 hex digits of FNV-1a over the host's name (`/proc/sys/kernel/hostname`; "localhost"
/// where it cannot be read).
fn host_hash() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "localhost".into());
    let h = fnv1a_update(FNV_OFFSET, name.as_bytes());
    format!("{:08x}", h as u32)
}

/// Whether `tag` (`HOST-PID`) names a process of this host that no longer runs. `false` for
/// another host's process, for a malformed tag, and where there is no `/proc` to ask.
pub fn is_dead(tag: &str) -> bool {
    let Some((host, pid)) = parse_tag(tag) else {
        return false;
    };
    host == host_hash()
        && pid != std::process::id()
        && Path::new("/proc/self").exists()
        && !Path::new(&format!("/proc/{pid}")).exists()
}

/// Whether `tag` names another process of this host that still runs.
pub fn runs_here(tag: &str) -> bool {
    parse_tag(tag).is_some_and(|(host, pid)| {
        host == host_hash()
            && pid != std::process::id()
            && Path::new(&format!("/proc/{pid}")).exists()
    })
}

/// Whether `tag` names this very process.
pub fn is_self(tag: &str) -> bool {
    tag == owner_tag()
}

/// (host hash, pid) of a well-formed tag.
fn parse_tag(tag: &str) -> Option<(String, u32)> {
    let (host, pid) = tag.split_once('-')?;
    (host.len() == 8 && host.bytes().all(|b| b.is_ascii_hexdigit()))
        .then_some(())
        .and_then(|_| pid.parse().ok().map(|pid| (host.to_string(), pid)))
}

/// `name` as it may appear inside a longer file name of `extra` more bytes: itself where the
/// whole fits in `NAME_MAX`, else a prefix and `~` and a 16-hex-digit hash of the whole
/// name, so that different long names stay different.
pub fn fitted(name: &str, extra: usize) -> String {
    if name.len() + extra <= NAME_MAX {
        return name.to_string();
    }
    let hash = fnv1a_update(FNV_OFFSET, name.as_bytes());
    let keep = NAME_MAX.saturating_sub(extra + 17);
    let mut cut = keep.min(name.len());
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{}~{hash:016x}", &name[..cut])
}

/// The staging folder's name for a target named `name`, written by this process.
pub fn staging_name(name: &str) -> String {
    let tag = owner_tag();
    let suffix = format!(".partial-{tag}");
    format!(".{}{suffix}", fitted(name, 1 + suffix.len()))
}

/// Where a staging folder's name ends and its owner's tag begins.
const PARTIAL: &str = ".partial-";

/// The (target name as fitted, owner tag) of a name shaped as a staging folder of fre's.
pub fn parse_staging(file: &str) -> Option<(&str, &str)> {
    let rest = file.strip_prefix('.')?;
    let at = rest.rfind(PARTIAL)?;
    let (name, tag) = (&rest[..at], &rest[at + PARTIAL.len()..]);
    parse_tag(tag).map(|_| (name, tag))
}

/// Whether `file` is the staging folder of a target named `name` (by any process).
pub fn is_staging_of(file: &str, name: &str) -> bool {
    parse_staging(file).is_some_and(|(n, tag)| {
        let suffix_len = PARTIAL.len() + tag.len();
        n == fitted(name, 1 + suffix_len)
    })
}

/// The journal folder's name for an output folder named `name`.
pub fn journal_name(name: &str) -> String {
    format!("{}.journal", fitted(name, ".journal".len()))
}

/// Removes, in `dir`, each staging folder whose name `matches` and whose owner is dead
/// ([`is_dead`]). Errors are ignored: debris that cannot be removed harms nothing.
pub fn remove_dead_staging(dir: &Path, matches: impl Fn(&str) -> bool) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some((_, tag)) = parse_staging(&file) else {
            continue;
        };
        if matches(&file) && is_dead(tag) {
            let path = e.path();
            // A symlink named like a staging folder is not fre's: never followed.
            if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
                let _ = std::fs::remove_dir_all(path);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staging_names_parse_back_and_fit_any_legal_name() {
        let s = staging_name("out");
        let (name, tag) = parse_staging(&s).unwrap();
        assert_eq!(name, "out");
        assert!(is_self(tag) && !is_dead(tag));
        assert!(is_staging_of(&s, "out") && !is_staging_of(&s, "ou"));
        // A 250-byte name: every name fre derives stays within 255 bytes and is told apart.
        let long = "x".repeat(250);
        let other = format!("{}y", "x".repeat(249));
        for n in [&long, &other] {
            assert!(staging_name(n).len() <= NAME_MAX);
            assert!(journal_name(n).len() <= NAME_MAX);
            assert!(is_staging_of(&staging_name(n), n));
        }
        assert_ne!(journal_name(&long), journal_name(&other));
        assert!(!is_staging_of(&staging_name(&long), &other));
        // Not fre's: no tag, a malformed tag, no leading dot.
        for f in [
            ".out.partial-",
            ".out.partial-123",
            "out.partial-0badf00d-1",
            ".x",
        ] {
            assert!(parse_staging(f).is_none(), "{f}");
        }
        // Multi-byte characters are cut on a boundary.
        let wide = "é".repeat(127);
        assert!(staging_name(&wide).len() <= NAME_MAX);
    }

    #[test]
    fn only_a_dead_process_of_this_host_is_dead() {
        let me = owner_tag();
        let host = me.split_once('-').unwrap().0;
        // Process ids above the kernel's maximum (2^22) are never alive.
        assert!(is_dead(&format!("{host}-4194305")));
        let other = if host == "00000000" {
            "11111111"
        } else {
            "00000000"
        };
        assert!(!is_dead(&format!("{other}-4194305")));
        assert!(!is_dead(&me));
        assert!(!is_dead("nonsense"));
    }
}
