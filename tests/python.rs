//! The Python package (python/) through its own tests (python/tests, pytest): `fre.sweep`,
//! `fre.evaluate` and `fre.run` against this build's `fre` binary, every form of points and
//! every bad input, the GIL and Ctrl-C, `fre.Problem` under pymoo, and the examples (pymoo,
//! Optuna, SALib) against their committed results. `.ci/run` installs the package
//! (`pip install ./python`) and its test dependencies first; without them this test says it is
//! skipped, and fails under `CI`.

mod common;

use std::process::Command;

#[test]
fn the_python_package_passes_its_tests() {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import fre, pytest, pymoo, optuna, SALib, pathlib; print(pathlib.Path(fre.__file__).parent)",
        ])
        .current_dir(std::env::temp_dir())
        .output();
    let installed = match probe {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        _ => {
            common::skip_unless_ci(
                "the fre Python package or its test dependencies are not installed",
                ".ci/run installs them: pip install ./python -r python/requirements-ci.txt",
            );
            return;
        }
    };
    // The installed package's files are this tree's (every file of python/fre/, the
    // scenarios through its link): a stale install would test old code.
    let package = common::repo_path("python/fre");
    let mut files: Vec<String> = Vec::new();
    for entry in std::fs::read_dir(&package).unwrap().map(Result::unwrap) {
        let name = entry.file_name().to_string_lossy().to_string();
        if name == "__pycache__" {
            continue;
        }
        if entry.path().is_dir() {
            for inner in std::fs::read_dir(entry.path()).unwrap().map(Result::unwrap) {
                files.push(format!("{name}/{}", inner.file_name().to_string_lossy()));
            }
        } else {
            files.push(name);
        }
    }
    assert!(
        files.iter().any(|f| f == "__init__.py")
            && files.iter().any(|f| f.starts_with("scenarios/"))
    );
    for file in &files {
        let here = std::fs::read(package.join(file)).unwrap();
        let there = std::fs::read(std::path::Path::new(&installed).join(file)).unwrap_or_default();
        assert!(
            here == there,
            "the installed fre package ({installed}) is not this tree's (python/fre/{file} \
             differs): reinstall it with pip install ./python"
        );
    }
    let status = Command::new("python3")
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(common::repo_path(""))
        .env("FRE_BIN", env!("CARGO_BIN_EXE_fre"))
        .status()
        .expect("python3 runs");
    assert!(
        status.success(),
        "the Python package's tests failed (output above)"
    );
}
