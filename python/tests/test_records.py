"""The package's records are the command's: ``fre.sweep`` of the gains scenario equals
``records.csv`` value for value (floats to the bit: the CSV writes the shortest text that
round-trips); with ``out`` it writes the files ``fre sweep`` writes; ``fre.evaluate`` of the
grid's points equals the sweep's records; ``fre.run`` equals ``fre run``'s summary and trace."""

import json
import re

import numpy as np
import pyarrow.csv

import fre
from conftest import REPO, fre_cli

GAINS = REPO / "scenarios" / "gains.json"


def assert_tables_equal(table, csv_table, skip=()):
    assert table.column_names == csv_table.column_names
    for name in table.column_names:
        if name in skip:
            continue
        a = table.column(name).to_pylist()
        b = csv_table.column(name).to_pylist()
        if isinstance(a[0], bool):
            b = [bool(x) for x in b]
        if isinstance(a[0], float):
            assert np.array_equal(np.array(a), np.array(b, dtype=float), equal_nan=True), name
        else:
            assert a == b, name


def test_sweep_equals_records_csv(tmp_path):
    fre_cli("sweep", GAINS, "--backend", "cpu", "--quiet", "--out", tmp_path / "cli")
    csv_table = pyarrow.csv.read_csv(tmp_path / "cli" / "records.csv")
    table = fre.sweep(GAINS)
    assert table.num_rows == 72
    assert table.schema.field("e_em_J").metadata[b"unit"] == b"J"
    assert_tables_equal(table, csv_table)


def test_sweep_with_out_writes_the_command_s_files(tmp_path):
    fre_cli("sweep", GAINS, "--backend", "cpu", "--quiet", "--out", tmp_path / "cli")
    table = fre.sweep(GAINS, out=tmp_path / "py")
    names = lambda d: sorted(p.name for p in d.iterdir())
    assert names(tmp_path / "py") == names(tmp_path / "cli")
    for f in ["records.csv", "pareto.csv"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert_tables_equal(table, pyarrow.csv.read_csv(tmp_path / "py" / "records.csv"))


def test_evaluate_of_the_grid_s_points_equals_the_sweep(tmp_path):
    swept = fre.sweep(GAINS)
    points = swept.select(["kp", "kd"])
    # On the gains scenario (its base), in reverse order: row k is the sweep's row n − 1 − k.
    evaluated = fre.evaluate(points.take(np.arange(71, -1, -1)), base=GAINS)
    assert evaluated.column_names == swept.column_names
    back = evaluated.take(np.arange(71, -1, -1))
    for name in swept.column_names:
        if name != "index":
            assert back.column(name).equals(swept.column(name)), name
    assert evaluated.column("index").to_pylist() == list(range(72))


def test_run_equals_fre_run_s_summary_and_trace(tmp_path):
    fre_cli(
        "run", "--backend", "cpu", "--set", "kp=1.2", "--set", "distribution=proportional",
        "--trace-every", "50", "--out", tmp_path / "run",
    )
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    record, trace = fre.run(
        {"kp": 1.2, "distribution": "proportional"}, trace=True, trace_every=50
    )
    schema = fre.sweep(GAINS).schema
    compared = 0
    for field in schema:
        column = (field.metadata or {}).get(b"column")
        if column is None:
            continue
        name = column.decode()
        window = re.fullmatch(r"(.*)_w(\d)", name)
        if name in summary["record"]:
            want = summary["record"][name]
        elif window and window[1] + "_window" in summary["record"]:
            want = summary["record"][window[1] + "_window"][int(window[2])]
        else:
            continue  # a derived column: summary.json gives it under metrics
        assert record[field.name] == want, field.name
        compared += 1
    assert compared >= 40
    assert record["regime"] == summary["metrics"]["regime"]
    cli_trace = pyarrow.csv.read_csv(tmp_path / "run" / "trace.csv")
    assert trace.equals(cli_trace)


def test_the_governor_s_sample_period_is_a_parameter_like_any_other(tmp_path):
    """``t_s`` (MODEL.md, the governor as a sampled controller) through Python: as a points
    column it gives the records ``fre eval`` gives; t_s = dt is the paper governor's record,
    bit for bit; a t_s off dt's grid is a ValueError naming ``t_s``."""
    points = tmp_path / "points.csv"
    points.write_text("kp,t_s\n0.8,0.001\n0.8,0.004\n1.2,0.002\n")
    fre_cli("eval", points, "--set", "t_end=2", "--backend", "cpu", "--quiet",
            "--out", tmp_path / "cli")
    cli = pyarrow.csv.read_csv(tmp_path / "cli" / "records.csv")
    table = fre.evaluate(pyarrow.csv.read_csv(points), set={"t_end": 2.0})
    assert_tables_equal(table, cli)
    paper = fre.evaluate({"kp": [0.8]}, set={"t_end": 2.0})
    for name in paper.column_names:  # every column but t_s, which paper lacks
        assert table.column(name)[0].as_py() == paper.column(name)[0].as_py(), name
    assert table.column("e_em_J")[1].as_py() != table.column("e_em_J")[0].as_py()
    try:
        fre.evaluate({"t_s": [0.0015]}, set={"t_end": 2.0})
    except ValueError as e:
        assert "t_s" in str(e), e
    else:
        raise AssertionError("t_s = 0.0015 with dt = 1 ms must be refused")
