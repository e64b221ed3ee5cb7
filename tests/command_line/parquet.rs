//! `fre sweep --format both` writes `records.parquet` with the rows of `records.csv`, read back
//! by an independent reader: pyarrow (from PyPI; `.ci/run` installs it). The two have the same
//! columns, in one order, each name once (`store::records_layout`). Every value equals the
//! CSV's (the CSV prints f64 in the shortest form that round-trips), the columns are typed
//! (u64 index, f64 values, boolean predicates, a dictionary-encoded string regime), each chunk
//! is a row group, and the metadata carries the provenance and the units. Without python3 and
//! pyarrow the test says it is skipped, except in CI, where it must run.

use crate::common;

use std::path::PathBuf;
use std::process::Command;

use common::repo_path;

/// The check, in Python: reads both files, compares them value by value, and prints one line
/// of facts for the Rust side to assert on.
const CHECK: &str = r#"
import csv, glob, json, sys
import pyarrow as pa
import pyarrow.parquet as pq
# argv: the folder with records.csv, then the Parquet files (one, or a folder of shard parts
# read as one table).
folder, files = sys.argv[1], sys.argv[2:]
f = pq.ParquetFile(files[0])
t = pa.concat_tables([pq.read_table(x) for x in files]).sort_by("index")
with open(folder + "/records.csv") as h:
    rows = list(csv.reader(h))
header, rows = rows[0], rows[1:]
assert t.num_rows == len(rows), (t.num_rows, len(rows))
names = t.schema.names
# The CSV's columns, in its order, each once.
assert names == header, (names, header)
assert len(set(header)) == len(header), header
for at, name in enumerate(names):
    column = t.column(name).to_pylist()
    for row, value in zip(rows, column):
        text = row[at]
        if name == "regime":
            ok = value == text
        elif isinstance(value, bool):
            ok = value == (text == "1")
        elif name == "index":
            ok = value == int(text)
        else:
            ok = value == float(text) or (value != value and text == "NaN")
        assert ok, (name, value, text)
md = f.schema_arrow.metadata
if len(files) > 1:
    # A shard's part names its place in the sweep.
    for i, x in enumerate(files):
        shard = json.loads(pq.ParquetFile(x).metadata.metadata[b"fre.shard"])
        assert shard["shard"] == {"index": i, "count": len(files)}, shard
prov = json.loads(md[b"fre.provenance"])
units = json.loads(md[b"fre.units"])
regime = f.metadata.row_group(0).column(len(names) - 1)
print(json.dumps({
    "types": {n: str(t.schema.field(n).type) for n in ["index", names[1], "e_th_J", "stalled", "regime"]},
    "row_groups": f.metadata.num_row_groups,
    "regime_encodings": list(regime.encodings),
    "overrides": prov["overrides"],
    "kp": prov["params"]["kp"],
    "unit_e_th": units["e_th_J"],
}))
"#;

fn python_with_pyarrow() -> Option<&'static str> {
    let ok = Command::new("python3")
        .args(["-c", "import pyarrow"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        common::skip_unless_ci("python3 with pyarrow is missing", ".ci/run installs it");
        return None;
    }
    Some("python3")
}

/// Runs `fre sweep` on the tiny gain grid (0.5 s) with `--format format` into a fresh scratch
/// folder; returns the output folder, after asserting success.
fn sweep_into(name: &str, format: &str) -> PathBuf {
    let work: PathBuf =
        std::env::temp_dir().join(format!("fre-parquet-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let out = work.join("out");
    let run = common::fre_command(&work)
        .args([
            "sweep",
            repo_path("tests/scenarios/tiny_gains.json")
                .to_str()
                .unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--format",
            format,
            "--set",
            "t_end=0.5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

#[test]
fn records_parquet_holds_the_csv_rows_typed_for_an_independent_reader() {
    let Some(python) = python_with_pyarrow() else {
        return;
    };
    let out = sweep_into("both", "both");
    let check = Command::new(python)
        .args(["-c", CHECK])
        .arg(&out)
        .arg(out.join("records.parquet"))
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "the pyarrow check failed: {}",
        String::from_utf8_lossy(&check.stderr)
    );
    let facts: serde_json::Value =
        serde_json::from_slice(&check.stdout).expect("the check prints JSON");
    let types = &facts["types"];
    assert_eq!(types["index"], "uint64");
    assert_eq!(types["kp"], "double");
    assert_eq!(types["e_th_J"], "double");
    assert_eq!(types["stalled"], "bool");
    assert_eq!(types["regime"], "string");
    assert!(
        facts["regime_encodings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e == "RLE_DICTIONARY"),
        "{facts}"
    );
    assert!(facts["row_groups"].as_u64().unwrap() >= 1);
    assert_eq!(facts["overrides"], serde_json::json!(["t_end=0.5"]));
    assert_eq!(facts["unit_e_th"], "J");
    // The manifest lists the file, so a later run may replace it.
    let manifest = std::fs::read_to_string(out.join(".fre-files")).unwrap();
    assert!(
        manifest.lines().any(|l| l == "records.parquet"),
        "{manifest}"
    );
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

#[test]
fn parquet_alone_writes_no_csv() {
    let out = sweep_into("only", "parquet");
    assert!(out.join("records.parquet").is_file());
    assert!(!out.join("records.csv").exists());
    let bad = common::fre_command(out.parent().unwrap())
        .args(["sweep", "x.json", "--format", "feather"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--format"));
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

/// The Parquet parts of a sharded sweep (`fre sweep --shard I/N --format parquet`) read as one
/// table by pyarrow hold the rows of the merged `records.csv`.
#[test]
fn the_shards_parquet_parts_read_as_one_table_equal_to_the_merged_records() {
    let Some(python) = python_with_pyarrow() else {
        return;
    };
    let work = std::env::temp_dir().join(format!("fre-parquet-{}-shards", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let grid = repo_path("tests/scenarios/shard_grid.json");
    let fre = |args: &[&str]| {
        let o = common::fre_command(&common::repo_path(""))
            .args(args)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let dir = work.display().to_string();
    for i in 0..3 {
        let shard = format!("{i}/3");
        fre(&[
            "sweep",
            grid.to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--format",
            "parquet",
            "--shard",
            &shard,
            "--out",
            &dir,
        ]);
    }
    fre(&["merge", &dir, "--backend", "cpu", "--quiet"]);
    let mut parts: Vec<PathBuf> = std::fs::read_dir(&work)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
    assert_eq!(parts.len(), 3, "one Parquet part per shard");
    let check = Command::new(python)
        .args(["-c", CHECK])
        .arg(work.join("merged"))
        .args(&parts)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "the pyarrow check of the parts failed: {}",
        String::from_utf8_lossy(&check.stderr)
    );
    let _ = std::fs::remove_dir_all(&work);
}
