//! Random scenario files with random sweep sections: every one ends in a result or a clear
//! error, never a panic or an abort. 10⁴ documents go through the whole `fre sweep` command
//! line in process (parsing, checks, the run and its products: `Ok` is exit status 0, `Err`
//! is 1), and 300 more through the real binary, whose exit status must be 0 or 1 (an abort
//! would end the process with another). Then random states of the folders around an output
//! folder (symlinks, fre's debris from killed runs, hostile `.fre-files`, the user's files)
//! under random commands: none of the user's files changes.

use std::path::{Path, PathBuf};
// Its own test binary: it drives whole command lines in this process (`cli::run_args`), which
// set process-wide settings (the memory limit, the SIMD path) no other suite should share.
mod common;

use fre::model::Scenario;

/// xorshift64*: reproducible draws without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    /// A value near `typical` (×0.8..1.2) three times in four, else a wild one.
    fn near(&mut self, typical: f64) -> String {
        if self.below(10) == 0 {
            return self.value();
        }
        if typical.fract() == 0.0 && typical >= 1.0 {
            // An integer parameter (n_chambers) or a whole-valued one.
            return format!("{}", typical as u64 + self.below(3) as u64);
        }
        let f = 0.8 + 0.4 * (self.next() % 1000) as f64 / 1000.0;
        format!("{:e}", typical * f)
    }
    /// A JSON value a field might be given: mostly numbers across many scales, sometimes the
    /// wrong type.
    fn value(&mut self) -> String {
        match self.below(12) {
            0 => "null".into(),
            1 => "\"x\"".into(),
            2 => "[1, 2]".into(),
            3 => "true".into(),
            4 => "{}".into(),
            5 => "1e400".into(),
            6 => "-0.0".into(),
            _ => {
                let mantissa = (self.next() % 2000) as f64 / 100.0 - 5.0;
                let exp = self.below(25) as i32 - 12;
                format!("{:e}", mantissa * 10f64.powi(exp))
            }
        }
    }
}

/// One random scenario document: a base with random overrides of real (and unknown) fields,
/// and usually a sweep with random axes (linear, values, log, misspelt), conditions, feasible
/// regimes and slices.
fn document(rng: &mut Rng, fields: &[(&str, f64)]) -> String {
    let names: Vec<&str> = fields.iter().map(|f| f.0).collect();
    let names = names.as_slice();
    let mut base = Vec::new();
    for _ in 0..rng.below(6) {
        let &(name, typical) = rng.pick(fields);
        let name = if rng.below(10) == 0 {
            "no_such_param"
        } else {
            name
        };
        base.push(format!("\"{name}\": {}", rng.near(typical)));
    }
    // Most extend the shipped baseline, so that their grids can be valid.
    let extends = if rng.below(10) == 0 {
        String::new()
    } else {
        format!(
            "\"extends\": {:?}, ",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/baseline.json")
        )
    };
    let mut doc = format!(
        "{{{extends}\"name\": \"{}\", \"base\": {{{}}}",
        if rng.below(20) == 0 {
            rng.pick(&["", "bad name", "a/b"])
        } else {
            "fuzz"
        },
        base.join(", ")
    );
    if rng.below(5) != 0 {
        let mut axes = Vec::new();
        for _ in 0..rng.below(4) + usize::from(rng.below(8) != 0) {
            let &(param, typical) = rng.pick(fields);
            let param = if rng.below(8) == 0 { "nope" } else { param };
            let spec = match rng.below(9) {
                6..=8 => format!("\"values\": [{}, {}]", rng.near(typical), rng.near(typical)),
                5 => format!("\"values\": [{}, {}]", rng.near(typical), rng.near(typical)),
                0 => format!(
                    "\"linear\": {{\"from\": {}, \"to\": {}, \"step\": {}}}",
                    rng.value(),
                    rng.value(),
                    rng.value()
                ),
                1 => format!("\"values\": [{}, {}]", rng.value(), rng.value()),
                2 => "\"values\": []".into(),
                3 => format!(
                    "\"log\": {{\"from\": {}, \"to\": {}, \"count\": {}}}",
                    rng.value(),
                    rng.value(),
                    rng.value()
                ),
                _ => format!(
                    "\"linear\": {{\"from\": 1, \"to\": {}, \"step\": 1}}",
                    rng.value()
                ),
            };
            axes.push(format!("{{\"param\": \"{param}\", {spec}}}"));
        }
        let mut sweep = vec![format!("\"axes\": [{}]", axes.join(", "))];
        if rng.below(3) == 0 {
            sweep.push(format!(
                "\"feasible\": [\"{}\"]",
                rng.pick(&["steady", "oscillatory", "bogus"])
            ));
        }
        if rng.below(4) == 0 {
            sweep.push(format!("\"conditions\": [\"{}\"]", rng.pick(names)));
        }
        if rng.below(4) == 0 {
            let &(name, typical) = rng.pick(fields);
            sweep.push(format!("\"slice\": {{\"{name}\": {}}}", rng.near(typical)));
        }
        doc += &format!(", \"sweep\": {{{}}}", sweep.join(", "));
    }
    doc + "}"
}

/// Every numeric parameter with its baseline value.
fn names() -> Vec<(&'static str, f64)> {
    Scenario::builtin_baseline(&[])
        .unwrap()
        .params
        .numeric_fields()
}

/// `n` documents from `make` (given their number), each written to `file` in a scratch folder
/// and given to the whole command line `fre COMMAND FILE` in process (`cli::run_args`, a
/// short horizon, a small memory limit): a panic fails the test, naming the document; returns
/// how many ran (`Ok`, exit status 0) and how many were refused (`Err`, 1).
fn in_process(
    tag: &str,
    file: &str,
    command: &str,
    n: usize,
    mut make: impl FnMut(usize) -> String,
) -> (usize, usize) {
    let (mut ok, mut refused) = (0, 0);
    let work = std::env::temp_dir().join(format!("fre-fuzz-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let path = work.join(file);
    let out = work.join("out");
    // A small memory limit keeps every accepted run quick (this test binary's own variable).
    std::env::set_var("FRE_MEMORY_LIMIT", "64M");
    for i in 0..n {
        let doc = make(i);
        std::fs::write(&path, &doc).unwrap();
        let args = [
            "fre",
            command,
            path.to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--set",
            "t_end=0.02",
            "--out",
            out.to_str().unwrap(),
        ];
        match std::panic::catch_unwind(|| fre::cli::run_args(args)) {
            Err(_) => panic!("document {i} panicked: {doc}"),
            Ok(Ok(())) => ok += 1,
            Ok(Err(_)) => refused += 1,
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    let _ = std::fs::remove_dir_all(&work);
    (ok, refused)
}

/// 10⁴ random scenario files through the whole `fre sweep` command line in process
/// (`cli::run_args`: `Ok` is exit status 0, `Err` is 1): each ends in a result or an error,
/// never a panic.
#[test]
fn ten_thousand_random_scenario_files_end_in_a_result_or_an_error() {
    let names = names();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (ok, refused) = in_process("lib", "s.json", "sweep", 10_000, |_| {
        document(&mut rng, &names)
    });
    // Both ends are reached: some documents make sweeps, most are refused.
    eprintln!("{ok} of 10000 documents ran as sweeps, {refused} were refused");
    assert!(ok > 100 && refused > 1000, "ran {ok}, refused {refused}");
}

/// A random points file for `fre eval`: parameter names (sometimes junk, repeated or empty) and
/// rows of numbers near each parameter's value (sometimes wild, text, empty or missing).
fn points_file(rng: &mut Rng, names: &[(&'static str, f64)]) -> String {
    let columns: Vec<(&str, f64)> = (0..1 + rng.below(4))
        .map(|_| match rng.below(12) {
            0 => ("kq", 1.0),
            1 => ("", 1.0),
            _ => *rng.pick(names),
        })
        .collect();
    let mut text = columns.iter().map(|c| c.0).collect::<Vec<_>>().join(",") + "\n";
    for _ in 0..rng.below(6) {
        let n = if rng.below(15) == 0 {
            rng.below(5)
        } else {
            columns.len()
        };
        let cells: Vec<String> = (0..n)
            .map(|k| match rng.below(20) {
                0 => "NaN".into(),
                1 => "x".into(),
                2 => String::new(),
                3 => "1e400".into(),
                _ => rng.near(columns[k.min(columns.len() - 1)].1),
            })
            .collect();
        text += &(cells.join(",") + "\n");
    }
    text
}

/// 2000 random points files through the whole `fre eval` command line in process: each ends in
/// records or an error, never a panic.
#[test]
fn random_points_files_end_in_records_or_an_error() {
    let names = names();
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let (ok, refused) = in_process("eval", "p.csv", "eval", 2000, |_| {
        points_file(&mut rng, &names)
    });
    eprintln!("{ok} of 2000 points files ran, {refused} were refused");
    assert!(ok > 100 && refused > 100, "ran {ok}, refused {refused}");
}

#[test]
fn random_scenario_files_through_the_binary_exit_with_0_or_1() {
    let names = names();
    let mut rng = Rng(0xd1b5_4a32_d192_ed03);
    let work = std::env::temp_dir().join(format!("fre-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let mut statuses = [0usize; 2];
    for i in 0..300 {
        let doc = document(&mut rng, &names);
        let path = work.join("s.json");
        std::fs::write(&path, &doc).unwrap();
        // A short horizon and a small memory limit keep every accepted grid quick.
        let o = common::fre_command(&work)
            .args([
                "sweep",
                "s.json",
                "--backend",
                "cpu",
                "--quiet",
                "--set",
                "t_end=0.02",
            ])
            .args(["--out", "out"])
            .env("FRE_MEMORY_LIMIT", "64M")
            .env_remove("SLURM_ARRAY_TASK_ID")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0) | Some(1)) && !err.contains("panicked"),
            "document {i} ended with {code:?}: {err}\n{doc}"
        );
        statuses[code.unwrap() as usize] += 1;
        let _ = std::fs::remove_dir_all(work.join("out"));
    }
    eprintln!("exit status 0: {}, 1: {}", statuses[0], statuses[1]);
    assert!(
        statuses[0] > 0 && statuses[1] > 0,
        "both ends reached: {statuses:?}"
    );
    let _ = std::fs::remove_dir_all(&work);
}

/// The contents of a file the random folder states give the user: every such file must be
/// there, byte for byte, after any command.
const USER: &str = "USER: ";

/// One random state of the folders around an output folder `out` in `w`: what `out` is (absent,
/// empty, a folder fre wrote, one with the user's files, a symlink to a folder, to a file or to
/// nothing, a file), its `.fre-files` (fre's own, or naming files outside it, subfolders,
/// symlinks, `.`), fre's debris from killed runs beside it (staging folders of dead and live
/// processes, of this machine and another, journals, with and without a chunk), a journal that
/// is a symlink, and the user's files everywhere.
fn folder_state(rng: &mut Rng, w: &Path, dead_tag: &str) {
    let user = |path: &Path, what: &str| {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, format!("{USER}{what}")).unwrap();
    };
    user(&w.join("victim.txt"), "outside");
    user(&w.join("keep/inner.txt"), "in a folder of the user's");
    let real = w.join("real");
    match rng.below(9) {
        0 => {}
        1 => std::fs::create_dir_all(w.join("out")).unwrap(),
        2 | 3 => {
            // A folder fre wrote (or one that says so).
            let dir = w.join("out");
            std::fs::create_dir_all(&dir).unwrap();
            let mut listed = vec!["summary.json", "records.csv", "pareto.png"];
            listed.truncate(1 + rng.below(3));
            for f in &listed {
                std::fs::write(dir.join(f), "fre's").unwrap();
            }
            let hostile = [
                "../victim.txt",
                "/etc/hostname",
                "keep",
                "sub/x",
                ".",
                "..",
                "alias",
                "subdir",
            ];
            let mut manifest = listed.join("\n");
            if rng.below(2) == 0 {
                manifest = format!("{manifest}\n{}", rng.pick(&hostile));
                std::os::unix::fs::symlink("../victim.txt", dir.join("alias")).unwrap();
                std::fs::create_dir_all(dir.join("subdir")).unwrap();
                user(&dir.join("subdir/x"), "in a subfolder");
            }
            std::fs::write(dir.join(".fre-files"), manifest + "\n").unwrap();
            if rng.below(2) == 0 {
                user(&dir.join("notes.txt"), "beside fre's files");
            }
            if rng.below(3) == 0 {
                // A user's file under a name fre writes, not in the list.
                user(&dir.join("pareto.csv"), "named like a product");
            }
        }
        4 => {
            std::fs::create_dir_all(w.join("out")).unwrap();
            user(&w.join("out/notes.txt"), "in a folder fre did not write");
        }
        5 => {
            std::fs::create_dir_all(&real).unwrap();
            if rng.below(2) == 0 {
                user(&real.join("notes.txt"), "behind a symlink");
            }
            std::os::unix::fs::symlink("real", w.join("out")).unwrap();
        }
        6 => std::os::unix::fs::symlink("victim.txt", w.join("out")).unwrap(),
        7 => std::os::unix::fs::symlink("nowhere", w.join("out")).unwrap(),
        _ => user(&w.join("out"), "a file where the folder would be"),
    }
    // Debris beside it.
    if rng.below(2) == 0 {
        let tag = rng.pick(&[dead_tag, "0bad0bad-1"]).to_string();
        let d = w.join(format!(".out.partial-{tag}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("records.csv"), "half").unwrap();
    }
    match rng.below(5) {
        0 => {
            let j = w.join("out.journal");
            std::fs::create_dir_all(&j).unwrap();
            std::fs::write(j.join("journal.json"), "{}").unwrap();
            std::fs::write(j.join("chunk-0000000.jsonl"), "{}\n").unwrap();
        }
        1 => {
            std::fs::create_dir_all(w.join("jt")).unwrap();
            user(&w.join("jt/mine.txt"), "behind a journal symlink");
            std::os::unix::fs::symlink("jt", w.join("out.journal")).unwrap();
        }
        2 => {
            let j = w.join("out.journal");
            std::fs::create_dir_all(&j).unwrap();
            user(&j.join("mine.jsonl"), "in a journal folder");
        }
        _ => {}
    }
}

/// The user's files and every symlink under `w`, with their contents.
fn users_files(w: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![w.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.file_type().is_symlink() {
                out.push((
                    p.clone(),
                    std::fs::read_link(&p)
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes(),
                ));
            } else if m.is_dir() {
                stack.push(p);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                if bytes.starts_with(USER.as_bytes()) {
                    out.push((p, bytes));
                }
            }
        }
    }
    out.sort();
    out
}

/// Random output-folder states × random commands (sweep, resume, run, a shard, merge), in
/// process: every command ends with exit status 0 or 1 (`Ok` or `Err`), never a panic, and
/// every file of the user's and every symlink is there afterwards, byte for byte.
#[test]
fn random_output_folder_states_never_lose_a_user_s_file() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let root = std::env::temp_dir().join(format!("fre-fuzz-folders-{}", std::process::id()));
    let tag = fre::store::debris::owner_tag();
    let dead_tag = format!("{}-4194305", tag.split_once('-').unwrap().0);
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenarios/tiny_gains.json"
    );
    let (mut ok, mut refused) = (0, 0);
    for i in 0..400 {
        let w = root.join(format!("s{i}"));
        let _ = std::fs::remove_dir_all(&w);
        std::fs::create_dir_all(&w).unwrap();
        folder_state(&mut rng, &w, &dead_tag);
        let before = users_files(&w);
        let out = w.join("out").display().to_string();
        let mut args: Vec<String> = ["fre", "sweep", scenario, "--backend", "cpu", "--quiet"]
            .map(String::from)
            .to_vec();
        match rng.below(6) {
            0 => args.extend(["--resume".into()]),
            1 => {
                args = ["fre", "run", "--backend", "cpu", "--set", "t_end=0.05"]
                    .map(String::from)
                    .to_vec()
            }
            2 => args.extend(["--shard".into(), format!("{}/2", rng.below(2))]),
            3 => {
                args = ["fre", "merge", "--quiet", "--backend", "cpu", &out]
                    .map(String::from)
                    .to_vec()
            }
            _ => {}
        }
        if args[1] != "merge" {
            args.extend(["--out".into(), out.clone()]);
        }
        let result = std::panic::catch_unwind(|| fre::cli::run_args(&args));
        match result {
            Err(_) => panic!("state {i}: {args:?} panicked"),
            Ok(Ok(())) => ok += 1,
            Ok(Err(_)) => refused += 1,
        }
        assert_eq!(
            users_files(&w),
            before,
            "state {i}: {args:?} changed a user's file"
        );
        let _ = std::fs::remove_dir_all(&w);
    }
    let _ = std::fs::remove_dir_all(&root);
    eprintln!("{ok} commands ran, {refused} were refused");
    assert!(ok > 40 && refused > 40, "ran {ok}, refused {refused}");
}
