//! The workspace's shape, as `cargo metadata` resolves it: each crate depends only on the
//! crates below it (docs/architecture.md draws the layers), and no crate below the binary
//! depends on clap, at any depth: the command line is the binary's alone.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;

/// The workspace's crates, each with the fre crates it may depend on (directly or not): the
/// architecture, bottom to top.
const LAYERS: &[(&str, &[&str])] = &[
    // The derive macros of the core tables, below everything (a proc-macro crate).
    ("fre-derive", &[]),
    ("fre-model", &["fre-derive"]),
    ("fre-cpu", &["fre-derive", "fre-model"]),
    ("fre-gpu", &["fre-derive", "fre-model"]),
    (
        "fre-explore",
        &["fre-derive", "fre-model", "fre-cpu", "fre-gpu"],
    ),
    (
        "fre-paper",
        &[
            "fre-derive",
            "fre-model",
            "fre-cpu",
            "fre-gpu",
            "fre-explore",
        ],
    ),
    // The store: what fre keeps on disk, on the explorer's types; beside the paper, never on
    // it, and with no plotting library (`the_store_draws_nothing_and_knows_no_claim`).
    (
        "fre-store",
        &[
            "fre-derive",
            "fre-model",
            "fre-cpu",
            "fre-gpu",
            "fre-explore",
        ],
    ),
    (
        "fre-report",
        &[
            "fre-derive",
            "fre-model",
            "fre-cpu",
            "fre-gpu",
            "fre-explore",
            "fre-paper",
            "fre-store",
        ],
    ),
    // The Python package's extension module, above the binary's package, whose command line
    // and settings it runs.
    (
        "fre-python",
        &[
            "fre-derive",
            "fre-model",
            "fre-cpu",
            "fre-gpu",
            "fre-explore",
            "fre-paper",
            "fre-store",
            "fre-report",
            "fre",
        ],
    ),
];

/// The crates the binary's package sits on: every one of [`LAYERS`] but those above it.
const ABOVE_THE_BINARY: &[&str] = &["fre-python"];

/// Each package's normal (not dev, not build) dependencies, by package name: `cargo metadata`
/// run once for both tests.
fn dependency_graph() -> &'static BTreeMap<String, BTreeSet<String>> {
    static GRAPH: OnceLock<BTreeMap<String, BTreeSet<String>>> = OnceLock::new();
    GRAPH.get_or_init(read_dependency_graph)
}

fn read_dependency_graph() -> BTreeMap<String, BTreeSet<String>> {
    // This machine's packages only: another platform's would have to be downloaded.
    let rustc = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_string()))
        .arg("-vV")
        .output()
        .expect("rustc -vV runs");
    let host = String::from_utf8_lossy(&rustc.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .expect("rustc -vV names the host");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--offline"])
        .args(["--filter-platform", &host])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata's JSON");
    let name_of: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let mut graph = BTreeMap::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve.nodes") {
        let deps = node["deps"]
            .as_array()
            .expect("deps")
            .iter()
            .filter(|d| {
                d["dep_kinds"]
                    .as_array()
                    .is_some_and(|k| k.iter().any(|k| k["kind"].is_null()))
            })
            .map(|d| name_of[d["pkg"].as_str().unwrap()].to_string())
            .collect();
        graph.insert(name_of[node["id"].as_str().unwrap()].to_string(), deps);
    }
    graph
}

/// Every package `root` depends on, at any depth.
fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, root: &str) -> BTreeSet<String> {
    let (mut seen, mut todo) = (BTreeSet::new(), vec![root.to_string()]);
    while let Some(p) = todo.pop() {
        for d in graph.get(&p).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn no_crate_below_the_binary_depends_on_clap() {
    let graph = dependency_graph();
    for (krate, _) in LAYERS.iter().filter(|(k, _)| !ABOVE_THE_BINARY.contains(k)) {
        assert!(
            graph.contains_key(*krate),
            "{krate} is not in the workspace"
        );
        let clap: Vec<_> = reachable(graph, krate)
            .into_iter()
            .filter(|d| d.starts_with("clap"))
            .collect();
        assert!(clap.is_empty(), "{krate} depends on {clap:?}");
    }
    // The check can fail: the binary's own package does reach clap.
    assert!(reachable(graph, "fre").contains("clap"));
}

/// The store keeps files: it draws nothing (no plotting library, at any depth) and knows no
/// claim of the paper; the report, which draws, does reach plotters (the check can fail).
#[test]
fn the_store_draws_nothing_and_knows_no_claim() {
    let graph = dependency_graph();
    let store = reachable(graph, "fre-store");
    for banned in ["plotters", "fre-paper", "fre-report"] {
        assert!(!store.contains(banned), "fre-store depends on {banned}");
    }
    assert!(reachable(graph, "fre-report").contains("plotters"));
}

#[test]
fn each_crate_depends_only_on_the_crates_below_it() {
    let graph = dependency_graph();
    let workspace: BTreeSet<&str> = LAYERS.iter().map(|(k, _)| *k).collect();
    for (krate, below) in LAYERS {
        let fre_deps: BTreeSet<String> = reachable(graph, krate)
            .into_iter()
            .filter(|d| workspace.contains(d.as_str()) || d == "fre")
            .collect();
        let allowed: BTreeSet<String> = below.iter().map(|s| s.to_string()).collect();
        assert!(
            fre_deps.is_subset(&allowed),
            "{krate} depends on {:?}, above it",
            fre_deps.difference(&allowed).collect::<Vec<_>>()
        );
    }
    // Every crate of the workspace is in the table, and the binary's package sits on them all.
    let members: BTreeSet<&str> = graph
        .keys()
        .map(String::as_str)
        .filter(|k| k.starts_with("fre-"))
        .collect();
    assert_eq!(members, workspace, "LAYERS lists the workspace's crates");
    let below_the_binary: BTreeSet<String> = workspace
        .iter()
        .filter(|k| !ABOVE_THE_BINARY.contains(k))
        .map(|s| s.to_string())
        .collect();
    assert!(reachable(graph, "fre").is_superset(&below_the_binary));
}

/// `graph` with each module's imports kept to the graph's own modules.
fn within_itself(
    mut graph: BTreeMap<String, BTreeSet<String>>,
) -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeSet<String> = graph.keys().cloned().collect();
    for deps in graph.values_mut() {
        deps.retain(|d| modules.contains(d));
    }
    graph
}

/// A source file's code as the import readers see it: the `#[cfg(test)]` tail and comments
/// left out.
fn code_of(path: &std::path::Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.split("#[cfg(test)]")
        .next()
        .unwrap()
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The module names `code` follows `prefix` (`crate::`, `super::`) with, where the prefix starts a
/// path (not the tail of another name).
fn modules_after(code: &str, prefix: &str) -> Vec<String> {
    code.match_indices(prefix)
        .filter(|(i, _)| !code[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_'))
        .map(|(i, _)| {
            code[i + prefix.len()..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect()
        })
        .collect()
}

/// The module a path names from `dir` (a folder of `src`, `src` itself for `crate::`): the
/// deepest file or folder module of `src` its leading segments reach, as `a` for `a.rs` or
/// `a/mod.rs`, and `a/b` for `a/b.rs`. None where its first segment is no module of `dir`.
fn module_of(src: &std::path::Path, dir: &[String], segments: &[String]) -> Option<String> {
    let mut at: Vec<String> = dir.to_vec();
    for (n, seg) in segments.iter().enumerate() {
        let base = at.iter().fold(src.to_path_buf(), |p, s| p.join(s));
        if base.join(seg).join("mod.rs").exists() {
            at.push(seg.clone());
        } else if base.join(format!("{seg}.rs")).exists() {
            at.push(seg.clone());
            return Some(at.join("/"));
        } else {
            return (n > 0).then(|| at.join("/"));
        }
    }
    (!at.is_empty()).then(|| at.join("/"))
}

/// The paths `code` follows `prefix` (`crate::`, `super::`) with, as their module segments,
/// where the prefix starts a path (not the tail of another name).
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    code.match_indices(prefix)
        .filter(|(i, _)| !code[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_'))
        .map(|(i, _)| {
            let tail: String = code[i + prefix.len()..]
                .chars()
                .take_while(|c| {
                    c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_' || *c == ':'
                })
                .collect();
            tail.split("::")
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        })
        .collect()
}

/// The modules of a crate that each imports, file by file: a top-level file `a` (`a.rs`), a
/// folder module `a` (its `mod.rs`, which reaches every file it declares) and each file of a
/// folder (`a/b`), read off its source: `crate::` paths anywhere, `super::` paths from the
/// file's parent. A path is resolved to the file it reaches (`crate::decision::spec::X` is
/// `decision/spec`, `crate::decision::X` the folder's `mod.rs`), so a folder is never one
/// lump: a file outside it may use one of its files while another of its files uses that
/// file. Comments and the `#[cfg(test)]` tail are left out.
fn module_imports(src: &std::path::Path) -> BTreeMap<String, BTreeSet<String>> {
    fn files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut all = Vec::new();
    files(src, &mut all);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for path in all {
        let rel = path.strip_prefix(src).unwrap();
        let mut parts: Vec<String> = rel
            .with_extension("")
            .iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        if parts == ["lib"] || parts == ["main"] {
            continue;
        }
        let is_mod = parts.last().is_some_and(|p| p == "mod");
        if is_mod {
            parts.pop();
        }
        let node = parts.join("/");
        // `super` is the folder a file sits in; for a folder's `mod.rs`, the folder's parent.
        let parent = &parts[..parts.len() - 1];
        let code = code_of(&path);
        let mut deps: BTreeSet<String> = paths_after(&code, "crate::")
            .iter()
            .filter_map(|p| module_of(src, &[], p))
            .collect();
        // A file's use of its own folder's `mod.rs` (a helper the folder shares, as `simd`'s
        // `run`) stays inside the folder: `folder_imports` holds the folder's own files.
        let own_folder = (!is_mod && !parent.is_empty()).then(|| parent.join("/"));
        deps.extend(
            paths_after(&code, "super::")
                .iter()
                .filter_map(|p| module_of(src, parent, p))
                .filter(|m| Some(m) != own_folder.as_ref()),
        );
        if is_mod {
            // A folder's `mod.rs` declares and re-exports its files.
            for e in std::fs::read_dir(path.parent().unwrap()).unwrap().flatten() {
                let p = e.path();
                if let Some(stem) = p.file_stem().map(|s| s.to_string_lossy().into_owned()) {
                    if stem != "mod"
                        && (p.extension().is_some_and(|x| x == "rs") || p.join("mod.rs").exists())
                    {
                        deps.insert(format!("{node}/{stem}"));
                    }
                }
            }
        }
        deps.remove(&node);
        graph.entry(node).or_default().extend(deps);
    }
    within_itself(graph)
}

/// The files of a folder module (`dir`, with its `mod.rs`) that each imports among its
/// siblings, read off `super::m` (the folder's `mod.rs` is the parent, not a sibling).
fn folder_imports(dir: &std::path::Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        let Some(name) = p.file_stem().map(|n| n.to_string_lossy().into_owned()) else {
            continue;
        };
        if p.extension().is_none_or(|x| x != "rs") || name == "mod" {
            continue;
        }
        let deps: BTreeSet<String> = modules_after(&code_of(&p), "super::")
            .into_iter()
            .filter(|d| *d != name)
            .collect();
        graph.insert(name, deps);
    }
    within_itself(graph)
}

/// Panics naming the first module of `graph` that reaches itself.
fn assert_no_circle(what: &str, graph: &BTreeMap<String, BTreeSet<String>>) {
    for start in graph.keys() {
        // Every module `start` reaches: it must not reach itself.
        let reached = reachable(graph, start);
        assert!(
            !reached.contains(start),
            "{what}: `{start}` imports itself through {:?}",
            graph[start]
                .iter()
                .filter(|d| reachable(graph, d).contains(start))
                .collect::<Vec<_>>()
        );
    }
}

/// Every folder module (a folder with a `mod.rs`) under `src`.
fn folder_modules(src: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(src).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.join("mod.rs").exists() {
                out.push(p.clone());
            }
            out.extend(folder_modules(&p));
        }
    }
    out
}

#[test]
fn no_package_s_modules_import_each_other_in_a_circle() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // Every package: the crates (the extension module above the binary is two files, one
    // importing the other) and the root, whose command-line files (`src/cli/`) are its modules.
    let mut sources: Vec<(String, std::path::PathBuf)> = LAYERS
        .iter()
        .filter(|(k, _)| !ABOVE_THE_BINARY.contains(k))
        .map(|(k, _)| {
            let dir = root
                .join("crates")
                .join(k.trim_start_matches("fre-"))
                .join("src");
            (k.to_string(), dir)
        })
        .collect();
    sources.push(("fre".into(), root.join("src")));
    let mut folders = 0;
    for (krate, src) in &sources {
        let graph = module_imports(src);
        assert!(!graph.is_empty(), "{krate}: its modules were read");
        assert_no_circle(krate, &graph);
        for dir in folder_modules(src) {
            let graph = folder_imports(&dir);
            assert_no_circle(&format!("{krate} {}", dir.display()), &graph);
            folders += 1;
        }
    }
    let cli = folder_imports(&root.join("src/cli"));
    assert!(
        cli.len() > 10 && cli["sweep"].contains("sweep_output"),
        "{cli:?}"
    );
    assert!(folders >= 2, "the folder modules were read");
    // The check can fail: a made-up circle is found.
    let circle: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "a")]
        .into_iter()
        .map(|(m, d)| (m.to_string(), BTreeSet::from([d.to_string()])))
        .collect();
    assert!(reachable(&circle, "a").contains("a"));
}

/// The paper's study and the report run engines only through the explorer's backend interface
/// (`Backend::run`, `Backend::trace`): neither names a backend crate itself.
#[test]
fn the_study_and_the_report_reach_the_backends_through_the_explorer() {
    let graph = dependency_graph();
    for krate in ["fre-paper", "fre-report"] {
        let direct = &graph[krate];
        assert!(direct.contains("fre-explore"), "{krate}: {direct:?}");
        for backend in ["fre-cpu", "fre-gpu"] {
            assert!(
                !direct.contains(backend),
                "{krate} depends on {backend} directly"
            );
        }
    }
    // The check can fail: the explorer itself does depend on both.
    assert!(graph["fre-explore"].contains("fre-cpu") && graph["fre-explore"].contains("fre-gpu"));
}

/// docs/architecture.md names every source file of each package in that package's section
/// (`### \`crates/cpu/src/\`` …), by its path below the section's folder: a file added without
/// its job written down fails here.
#[test]
fn the_architecture_names_every_source_file_in_its_package_s_section() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    let sections: Vec<(&str, &str)> = doc
        .split("\n### ")
        .skip(1)
        .map(|s| s.split_once('\n').unwrap_or((s, "")))
        .map(|(heading, body)| (heading, body.split("\n## ").next().unwrap()))
        .collect();
    fn files(dir: &std::path::Path, base: &std::path::Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                files(&p, base, out);
            } else if p
                .extension()
                .is_some_and(|x| ["rs", "wgsl", "js", "html"].contains(&x.to_str().unwrap()))
            {
                out.push(p.strip_prefix(base).unwrap().display().to_string());
            }
        }
    }
    // (the section's folder in its heading, the folder whose files it names, their prefix)
    let mut packages: Vec<(String, std::path::PathBuf, &str)> = LAYERS
        .iter()
        .filter(|(k, _)| !ABOVE_THE_BINARY.contains(k))
        .map(|(k, _)| {
            let dir = format!("crates/{}/src/", k.trim_start_matches("fre-"));
            (dir.clone(), root.join(&dir), "")
        })
        .collect();
    packages.push(("src/".into(), root.join("src"), ""));
    packages.push(("python/".into(), root.join("python/src"), "src/"));
    packages.push(("crates/gpu/src/".into(), root.join("shaders"), "shaders/"));
    let mut named = 0;
    for (folder, dir, prefix) in &packages {
        let heading = format!("`{folder}`");
        let Some((_, body)) = sections.iter().find(|(h, _)| h.contains(&heading)) else {
            panic!("docs/architecture.md has no section for {folder}");
        };
        let mut all = Vec::new();
        files(dir, dir, &mut all);
        for f in all {
            let name = format!("`{prefix}{f}`");
            assert!(
                body.contains(&name)
                    || (prefix.is_empty() && doc.contains(&format!("`{folder}{f}`"))),
                "docs/architecture.md's section {folder} does not name {name}"
            );
            named += 1;
        }
    }
    assert!(named > 100, "the sources were read ({named} files)");
}

/// Every committed sweep's folder under results/ holds its products and only them, each listed
/// in its summary.json's `files` (the registry test on what the README shows; the one-axis
/// sweeps' curves among them). design_space's `explorer.png` is the page's screenshot, which
/// scripts/regenerate-results.sh takes beside the products; the files `.gitignore` leaves out
/// of the repository (too large) may be missing from a clone.
#[test]
fn every_committed_sweep_lists_the_products_its_folder_holds() {
    // (folder, file) of each `/results/FOLDER/FILE` line.
    let ignored: Vec<(String, String)> = std::fs::read_to_string(common::repo_path(".gitignore"))
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("/results/"))
        .filter_map(|l| l.split_once('/'))
        .filter(|(folder, file)| !folder.contains('*') && !file.contains(['*', '/']))
        .map(|(folder, file)| (folder.to_string(), file.to_string()))
        .collect();
    assert!(
        ignored.contains(&("design_space".into(), "records.csv".into())),
        "{ignored:?}"
    );
    let mut checked = 0;
    for entry in std::fs::read_dir(common::repo_path("results")).unwrap() {
        let dir = entry.unwrap().path();
        let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
            continue;
        };
        let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
        if summary.get("files").is_none() {
            continue;
        }
        let folder = dir.file_name().unwrap().to_string_lossy().into_owned();
        let absent: Vec<String> = ignored
            .iter()
            .filter(|(f, _)| *f == folder)
            .map(|(_, file)| file.clone())
            .collect();
        common::assert_products_listed_beside(&dir, &["explorer.png"], &absent);
        checked += 1;
    }
    assert!(checked >= 5, "{checked} sweeps under results/");
}
