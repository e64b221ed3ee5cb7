//! Bad scenarios through the real `fre` binary: a non-zero exit, a message that names the field
//! (or the file and position), and nothing written.

use crate::common;

use std::path::{Path, PathBuf};

use common::repo_path;

struct Outcome {
    code: Option<i32>,
    stderr: String,
    out_dir: PathBuf,
}

/// Runs `fre run <scenario> --out <fresh dir> <extra…>` from a scratch directory.
fn fre_run(name: &str, scenario: Option<&str>, extra: &[&str]) -> Outcome {
    let work = std::env::temp_dir().join(format!("fre-bad-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let out_dir = work.join("out");
    let mut cmd = common::fre_command(&work);
    cmd.arg("run");
    if let Some(s) = scenario {
        let path = work.join("scenario.json");
        std::fs::write(&path, s).unwrap();
        cmd.arg(&path);
    }
    cmd.arg("--out").arg(&out_dir).args(extra);
    let output = cmd.output().expect("fre runs");
    Outcome {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        out_dir,
    }
}

/// A scenario that extends the shipped baseline with `base` overrides.
fn variant(base: &str) -> String {
    let baseline = repo_path("scenarios/baseline.json");
    format!(
        r#"{{ "name": "bad", "extends": {:?}, "base": {{ {base} }} }}"#,
        baseline.display().to_string()
    )
}

fn assert_rejected(o: &Outcome, needles: &[&str]) {
    assert_ne!(o.code, Some(0), "must fail: {}", o.stderr);
    assert!(o.code.is_some(), "must exit, not crash: {}", o.stderr);
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "stderr should mention {n:?}: {}",
            o.stderr
        );
    }
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(
        !o.out_dir.exists(),
        "nothing may be written: {}",
        o.out_dir.display()
    );
    let leftovers: Vec<_> = std::fs::read_dir(o.out_dir.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "no staging folder may be left behind");
}

#[test]
fn unknown_field_is_named() {
    let o = fre_run("unknown", Some(&variant(r#""k_pee": 1.0"#)), &[]);
    assert_rejected(&o, &["k_pee", "unknown field"]);
}

#[test]
fn missing_required_value_is_named() {
    let s = r#"{ "name": "bad", "base": { "v_ch": 1e-3 } }"#;
    let o = fre_run("missing", Some(s), &[]);
    assert_rejected(&o, &["a_vane", "missing field"]);
}

#[test]
fn nan_from_the_command_line_is_named() {
    let o = fre_run("nan-set", None, &["--set", "kp=NaN"]);
    assert_rejected(&o, &["kp", "must be finite"]);
}

/// The integral gain: negative (in the file and from the command line), NaN and infinite are
/// each refused naming `ki`.
#[test]
fn a_bad_integral_gain_is_named() {
    let o = fre_run("ki-file", Some(&variant(r#""ki": -0.5"#)), &[]);
    assert_rejected(&o, &["ki", "must be ≥ 0"]);
    for (name, value, reason) in [
        ("ki-negative", "ki=-1", "must be ≥ 0"),
        ("ki-nan", "ki=NaN", "must be finite"),
        ("ki-inf", "ki=inf", "must be finite"),
        ("ki-minus-inf", "ki=-inf", "must be finite"),
    ] {
        let o = fre_run(name, None, &["--set", value]);
        assert_rejected(&o, &["ki", reason]);
        assert_eq!(o.code, Some(1), "{value}");
    }
}

#[test]
fn nan_in_the_file_points_at_the_line() {
    let s = "{\n  \"name\": \"bad\",\n  \"base\": {\n    \"kp\": NaN\n  }\n}\n";
    let o = fre_run("nan-file", Some(s), &[]);
    assert_rejected(&o, &["scenario.json:4:", "\"kp\": NaN", "no NaN"]);
}

#[test]
fn negative_inertia_is_named() {
    let o = fre_run("inertia", Some(&variant(r#""inertia": -0.8"#)), &[]);
    assert_rejected(&o, &["inertia", "-0.8", "must be > 0"]);
}

#[test]
fn a_dt_that_cannot_be_stable_is_refused() {
    // dt = 0.1 s: dt·(k_input + N·k_cw)/c_core ≈ 0.2, but the walls: 0.1·(18 + 0.3 + 8.4)/40 ≈ 0.07;
    // shrink c_wall so that the walls' explicit update is unstable.
    let o = fre_run("dt", Some(&variant(r#""dt": 0.01, "c_wall": 0.1"#)), &[]);
    assert_rejected(&o, &["dt", "unstable", "c_wall"]);
}

#[test]
fn dt_longer_than_the_horizon_is_refused() {
    let o = fre_run("dt-horizon", Some(&variant(r#""dt": 10.0"#)), &[]);
    assert_rejected(&o, &["dt", "t_end"]);
}

#[test]
fn too_many_chambers_is_refused() {
    let o = fre_run("chambers", Some(&variant(r#""n_chambers": 33"#)), &[]);
    assert_rejected(&o, &["n_chambers", "33", "1..=32"]);
}

#[test]
fn wrong_type_is_named() {
    let o = fre_run("type", Some(&variant(r#""kd": "fast""#)), &[]);
    assert_rejected(&o, &["base.kd", "invalid type"]);
}

#[test]
fn missing_file_names_the_path() {
    let o = fre_run("nofile", None, &["/nonexistent/fre/scenario.json"]);
    // `run` takes one positional scenario; pass it through the extra args.
    assert_rejected(&o, &["/nonexistent/fre/scenario.json", "cannot read"]);
}

#[test]
fn malformed_json_gives_path_and_position() {
    let s = "{\n  \"name\": \"bad\",\n  \"base\": { \"kp\": 0.8,, }\n}\n";
    let o = fre_run("malformed", Some(s), &[]);
    assert_rejected(&o, &["scenario.json:3:", "malformed JSON"]);
}

#[test]
fn a_good_scenario_writes_every_file() {
    let o = fre_run("good", None, &["--set", "t_end=1"]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    for f in ["summary.json", "trace.csv", "traces.png"] {
        let path: &Path = &o.out_dir.join(f);
        assert!(
            path.metadata().map(|m| m.len() > 100).unwrap_or(false),
            "{f} missing or empty"
        );
    }
}

fn fre_sweep(name: &str, scenario: &str) -> Outcome {
    fre_sweep_with(name, scenario, &[])
}

fn fre_sweep_with(name: &str, scenario: &str, extra: &[&str]) -> Outcome {
    let work = common::scratch("bad", &format!("sweep-{name}"));
    let path = work.join("scenario.json");
    std::fs::write(&path, scenario).unwrap();
    let mut args = vec!["sweep", path.to_str().unwrap(), "--quiet"];
    args.extend(extra);
    fre_out(&work, &args, &[])
}

/// Runs `fre <args…> --out <work>/out` with the environment `env` added.
fn fre_out(work: &Path, args: &[&str], env: &[(&str, &str)]) -> Outcome {
    let out_dir = work.join("out");
    let output = common::fre_command(&common::repo_path(""))
        .args(args)
        .arg("--out")
        .arg(&out_dir)
        .envs(env.iter().copied())
        .output()
        .expect("fre runs");
    Outcome {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        out_dir,
    }
}

fn sweep_variant(sweep: &str) -> String {
    let baseline = repo_path("scenarios/baseline.json");
    format!(
        r#"{{ "name": "bad", "extends": {:?}, "base": {{}}, "sweep": {sweep} }}"#,
        baseline.display().to_string()
    )
}

#[test]
fn a_sweep_over_an_unknown_parameter_is_named() {
    let o = fre_sweep(
        "unknown-axis",
        &sweep_variant(r#"{ "axes": [ { "param": "k_pee", "values": [1, 2] } ] }"#),
    );
    assert_rejected(&o, &["k_pee", "axis 0"]);
}

#[test]
fn a_sweep_axis_needs_exactly_one_range() {
    let o = fre_sweep(
        "two-ranges",
        &sweep_variant(
            r#"{ "axes": [ { "param": "kp", "values": [1], "log": { "from": 1, "to": 2, "count": 3 } } ] }"#,
        ),
    );
    assert_rejected(&o, &["kp", "exactly one"]);
}

#[test]
fn a_sweep_reaching_an_invalid_point_names_it() {
    let o = fre_sweep(
        "bad-point",
        &sweep_variant(
            r#"{ "axes": [ { "param": "inertia", "linear": { "from": -0.4, "to": 0.8, "step": 0.4 } } ] }"#,
        ),
    );
    assert_rejected(&o, &["inertia = -0.4", "must be > 0"]);
}

#[test]
fn a_whole_number_axis_given_a_fraction_past_its_first_value_is_named() {
    let o = fre_sweep(
        "fraction-chambers",
        &sweep_variant(r#"{ "axes": [ { "param": "n_chambers", "values": [4, 4.5] } ] }"#),
    );
    assert_rejected(&o, &["n_chambers", "axis 0", "4.5"]);
}

const TWO_AXES: &str =
    r#""axes": [ { "param": "kp", "values": [0.4, 0.8] }, { "param": "tau0", "values": [1, 2] } ]"#;

#[test]
fn an_unknown_feasible_regime_is_named() {
    let o = fre_sweep(
        "feasible-name",
        &sweep_variant(&format!(
            r#"{{ {TWO_AXES}, "feasible": ["steady", "stedy"] }}"#
        )),
    );
    assert_rejected(&o, &["feasible", "`stedy` is not a regime", "transient"]);
    let o = fre_sweep(
        "feasible-empty",
        &sweep_variant(&format!(r#"{{ {TWO_AXES}, "feasible": [] }}"#)),
    );
    assert_rejected(&o, &["feasible", "at least one regime"]);
    let o = fre_sweep_with(
        "feasible-flag",
        &sweep_variant(&format!("{{ {TWO_AXES} }}")),
        &["--feasible", "steady,wobbly"],
    );
    assert_rejected(&o, &["--feasible", "`wobbly` is not a regime"]);
}

#[test]
fn bad_condition_axes_are_named() {
    let o = fre_sweep(
        "conditions-unknown",
        &sweep_variant(&format!(r#"{{ {TWO_AXES}, "conditions": ["t_source"] }}"#)),
    );
    assert_rejected(&o, &["conditions", "`t_source` is not a sweep axis"]);
    let o = fre_sweep(
        "conditions-all",
        &sweep_variant(&format!(
            r#"{{ {TWO_AXES}, "conditions": ["kp", "tau0"] }}"#
        )),
    );
    assert_rejected(&o, &["conditions", "at least one must be a design axis"]);
    let o = fre_sweep(
        "share-tolerance",
        &sweep_variant(&format!(
            r#"{{ {TWO_AXES}, "conditions": ["tau0"], "robust_share_tolerance": 1.5 }}"#
        )),
    );
    assert_rejected(&o, &["robust_share_tolerance", "must lie in [0, 1]"]);
}

#[test]
fn an_axis_too_long_to_make_is_refused_before_it_is_made() {
    // 1e12 values: materialised, 8 TB; the check comes first and names the axis.
    let o = fre_sweep(
        "huge-axis",
        &sweep_variant(
            r#"{ "axes": [ { "param": "tau0", "linear": { "from": 5, "to": 1e9, "step": 0.001 } } ] }"#,
        ),
    );
    assert_rejected(
        &o,
        &[
            "sweep axis 0 (`tau0`)",
            "1.0000e12 values",
            "at most 10000000",
        ],
    );
}

#[test]
fn a_grid_beyond_the_memory_limit_is_named_with_its_size_and_the_limit() {
    // 5e9 points of ~144 bytes each: beyond any machine's default limit.
    let o = fre_sweep(
        "huge-grid",
        &sweep_variant(
            r#"{ "axes": [ { "param": "tau0", "linear": { "from": 5, "to": 10, "count": 5000000 } },
                           { "param": "kp", "linear": { "from": 0.1, "to": 2, "count": 1000 } } ] }"#,
        ),
    );
    assert_rejected(
        &o,
        &[
            "tau0 × 5000000, kp × 1000",
            "5.0000e9 points",
            "FRE_MEMORY_LIMIT",
        ],
    );
}

/// `fre sweep` on a four-point grid with `FRE_MEMORY_LIMIT` set to `limit`.
fn tiny_sweep_with_limit(name: &str, limit: &str) -> Outcome {
    let scenario = repo_path("tests/scenarios/tiny_gains.json");
    fre_out(
        &common::scratch("bad", &format!("limit-{name}")),
        &["sweep", scenario.to_str().unwrap(), "--quiet"],
        &[("FRE_MEMORY_LIMIT", limit)],
    )
}

#[test]
fn the_memory_limit_comes_from_the_environment_and_a_bad_value_is_named() {
    let o = tiny_sweep_with_limit("bad", "lots");
    assert_rejected(&o, &["FRE_MEMORY_LIMIT=lots", "not a size"]);
    // 100 bytes: less than four points need.
    let o = tiny_sweep_with_limit("small", "100");
    assert_rejected(&o, &["4.0000e0 points", "FRE_MEMORY_LIMIT=100"]);
}

#[test]
fn a_bench_size_beyond_memory_or_of_zero_is_refused_before_any_work() {
    for (size, needle) in [
        ("10000000000", "--sizes: 10000000000 instances hold"),
        ("0", "--sizes: 0 instances"),
    ] {
        let o = fre_out(
            &common::scratch("bad", &format!("bench-{size}")),
            &["bench", "--gpu", "no", "--sizes", size],
            &[],
        );
        assert_rejected(&o, &[needle]);
    }
}

/// The bench's new flags and variables: a bad SIMD path, a scaling size the grid cannot have,
/// a bad workgroup size, and a --write-grid file that exists (the user's, never overwritten).
#[test]
fn bad_bench_flags_are_refused_with_the_flag_named() {
    let work = common::scratch("bad", "bench-flags");
    let kept = work.join("mine.json");
    std::fs::write(&kept, "not fre's").unwrap();
    let kept_arg = kept.to_str().unwrap();
    for (args, env, needle) in [
        (
            vec!["--simd", "avx9"],
            vec![],
            "--simd=avx9: not a SIMD path",
        ),
        (
            vec!["--scaling", "150"],
            vec![],
            "--scaling 150: give a multiple of 100",
        ),
        (vec!["--write-grid", kept_arg], vec![], "--write-grid"),
        (vec!["--set", "n_chambers=0"], vec![], "n_chambers"),
        (vec!["--cpu"], vec![], "nothing to time"),
        (
            vec!["--gpu", "yes"],
            vec![("FRE_GPU_WORKGROUP", "48")],
            "48",
        ),
    ] {
        let mut all = vec!["bench", "--sizes", "16"];
        if !args.contains(&"--cpu") {
            all.extend(["--cpu", "f64"]);
        }
        if !args.contains(&"--gpu") {
            all.extend(["--gpu", "no"]);
        }
        all.extend(args.iter().copied());
        let o = fre_out(&work, &all, &env);
        if env.is_empty() || !o.stderr.contains("no GPU adapter") {
            assert_rejected(&o, &[needle]);
        }
    }
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "not fre's");
}

/// `--adapter-index` past the adapters present is an error that lists them (or says there is
/// no adapter); it never panics.
#[test]
fn an_adapter_index_past_the_adapters_is_refused() {
    let o = fre_run(
        "adapter-index",
        None,
        &[
            "--backend",
            "gpu",
            "--adapter-index",
            "99",
            "--set",
            "t_end=0.01",
        ],
    );
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(
        o.stderr.contains("\"#99\"") || o.stderr.contains("no GPU adapter"),
        "{}",
        o.stderr
    );
    assert!(!o.stderr.contains("panicked"));
    let both = fre_run(
        "adapter-both",
        None,
        &[
            "--backend",
            "gpu",
            "--adapter",
            "llvmpipe",
            "--adapter-index",
            "0",
        ],
    );
    assert_eq!(both.code, Some(1), "{}", both.stderr);
    assert!(both.stderr.contains("--adapter-index"), "{}", both.stderr);
}
