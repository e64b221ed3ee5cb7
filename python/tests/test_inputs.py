"""Points in every form a notebook holds them give the same records, and bad input is a
``ValueError`` naming what is wrong: an unknown parameter column, a column that is not numbers,
a NaN (with its row), a plain array without names, an unknown backend or scenario."""

import re

import numpy as np
import pyarrow as pa
import pytest

import fre

KP = [0.6, 1.0, 1.4]
KD = [0.1, 0.2, 0.3]


def reference():
    return fre.evaluate(pa.table({"kp": KP, "kd": KD}), base={"t_end": 1.0})


@pytest.mark.parametrize(
    "points, columns",
    [
        ({"kp": KP, "kd": KD}, None),
        (np.column_stack([KP, KD]), ["kp", "kd"]),
        (np.array(list(zip(KP, KD)), dtype=[("kp", "f8"), ("kd", "f8")]), None),
        ([[a, b] for a, b in zip(KP, KD)], ["kp", "kd"]),
        (pa.RecordBatch.from_pydict({"kp": KP, "kd": KD}), None),
    ],
)
def test_every_form_of_points_gives_the_same_records(points, columns):
    got = fre.evaluate(points, base={"t_end": 1.0}, columns=columns)
    assert got.equals(reference())


def test_a_dataframe_gives_the_same_records():
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"kp": KP, "kd": KD})
    assert fre.evaluate(df, base={"t_end": 1.0}).equals(reference())


def test_integer_columns_are_numbers():
    got = fre.evaluate({"n_chambers": np.array([4, 6]), "kp": [0.8, 0.8]}, base={"t_end": 1.0})
    assert got.column("n_chambers").to_pylist() == [4.0, 6.0]


@pytest.mark.parametrize(
    "points, needles",
    [
        ({"kp": KP, "kq": KD}, ["column `kq`", "not a numeric parameter"]),
        ({"kp": KP, "kd": ["a", "b", "c"]}, ["column `kd`", "not a number"]),
        ({"kp": KP, "kd": [0.1, float("nan"), 0.3]}, ["row 1, column `kd`", "NaN"]),
        (pa.table({"kp": pa.array([0.8, None])}), ["row 1, column `kp`", "null"]),
        ({"n_chambers": [6, 6.5]}, ["row 1, column `n_chambers`", "whole number"]),
        ({"kp": KP, "kd": [0.1, 0.2, -1e9]}, ["row 2, column `kd`"]),
        ({"distribution": [1.0]}, ["column `distribution`"]),
        ({}, ["no parameter column"]),
    ],
)
def test_bad_points_raise_value_error_naming_them(points, needles):
    with pytest.raises(ValueError) as e:
        fre.evaluate(points, base={"t_end": 1.0})
    for n in needles:
        assert n in str(e.value), str(e.value)


def test_a_plain_array_needs_its_column_names():
    with pytest.raises(ValueError, match="columns="):
        fre.evaluate(np.zeros((2, 2)))


def test_bad_arguments_raise_value_error_with_fre_s_message(tmp_path):
    with pytest.raises(ValueError, match="`tpu` is not cpu, gpu or auto"):
        fre.evaluate({"kp": KP}, backend="tpu")
    with pytest.raises(ValueError, match="no-such.json"):
        fre.sweep(tmp_path / "no-such.json")
    from conftest import REPO

    # As fre sweep refuses it: the axis would replace the override at every grid point.
    with pytest.raises(ValueError, match="`kp` is a sweep axis"):
        fre.sweep(REPO / "scenarios" / "gains.json", set={"kp": 1.0})
    with pytest.raises(ValueError, match="kq"):
        fre.run({"kq": 1})
    with pytest.raises(ValueError, match="`kp`"):
        fre.run({"kp": object()})
    # Issue 37: these raised AttributeError and OverflowError.
    with pytest.raises(ValueError, match="a mapping of names to values"):
        fre.evaluate({"kp": KP}, set=[("kd", 0.1)])
    for bad in [-1, 0, 1.5, True]:
        with pytest.raises(ValueError, match="trace_every"):
            fre.run({"kp": 0.8, "t_end": 1.0}, trace=True, trace_every=bad)


def test_a_table_too_large_for_memory_is_refused_before_it_runs(monkeypatch):
    # 10 000 points pass the run's own check (144 bytes each) but not their table's (~6 MB).
    monkeypatch.setenv("FRE_MEMORY_LIMIT", "4M")
    n = 10_000
    with pytest.raises(ValueError, match="10000 instances' records .* would take"):
        fre.evaluate({"kp": np.full(n, 0.8)}, base={"t_end": 1.0})


def test_the_gpu_backend_is_as_near_the_f64_reference_as_the_cpu_s_f32():
    import os

    points = {"kp": [0.6, 0.8, 1.0], "kd": [0.1, 0.15, 0.2]}
    try:
        gpu = fre.evaluate(points, backend="gpu")
    except ValueError as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"no GPU adapter: {e}")
    f32 = fre.evaluate(points, backend="cpu", precision="f32")
    f64 = fre.evaluate(points, backend="cpu")
    assert gpu.column_names == f64.column_names
    assert gpu.column("regime").to_pylist() == f64.column("regime").to_pylist()
    for c in ["e_em_J", "eps_omega_rad_s", "omega_mean_rad_s"]:
        g, s, d = (t.column(c).to_numpy() for t in (gpu, f32, f64))
        # f32 rounding moves the EM pulses' timing over 8000 steps (ε_ω by 1–3 %); the kernel
        # must stay within a few times what the CPU's own f32 does (tests/gpu/ holds every
        # column to its stated tolerance). This test asks that Python reaches the kernel.
        worst_f32 = np.max(np.abs(s - d) / np.abs(d))
        assert np.all(np.abs(g - d) / np.abs(d) <= 4 * worst_f32 + 1e-4), (c, g, s, d)


def test_a_sorted_sampled_or_filtered_dataframe_gives_its_rows_records():
    """Issue 37: a frame whose index is no longer 0..n (sorted, sampled, filtered) was refused
    ("column `__index_level_0__`"), and a named index was taken as a parameter. The index
    labels rows: it is never a column."""
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"kp": [0.6, 1.0, 1.4, 0.9], "kd": [0.1, 0.2, 0.3, 0.15]})
    base = {"t_end": 1.0}
    for frame in [
        df.sort_values("kp"),
        df.sample(3, random_state=1),
        df[df.kp > 0.7].head(2),
        df.set_index("kp", drop=False).rename_axis("kp_label"),
        df.set_index(pd.Index([10, 20, 30, 40], name="kd_label")),
    ]:
        got = fre.evaluate(frame, base=base)
        want = fre.evaluate(
            pa.table({"kp": frame["kp"].to_numpy(), "kd": frame["kd"].to_numpy()}), base=base
        )
        assert got.equals(want), frame


def test_columns_picks_a_named_table_s_columns_by_name_never_by_position():
    """Issue 37: ``columns=`` relabelled a named DataFrame or Table by position, so that
    ``DataFrame({"kd": [0.1], "kp": [0.6]})`` with ``columns=["kp", "kd"]`` ran kp = 0.1."""
    pd = pytest.importorskip("pandas")
    base = {"t_end": 1.0}
    want = fre.evaluate(pa.table({"kp": [0.6], "kd": [0.1]}), base=base)
    for named in [
        pd.DataFrame({"kd": [0.1], "kp": [0.6]}),
        pa.table({"kd": [0.1], "kp": [0.6]}),
        {"kd": [0.1], "kp": [0.6]},
    ]:
        got = fre.evaluate(named, base=base, columns=["kp", "kd"])
        assert got.equals(want), type(named)
    # Only the named columns: the others are left out.
    only_kp = fre.evaluate(pa.table({"kd": [0.1], "kp": [0.6]}), base=base, columns=["kp"])
    assert only_kp.equals(fre.evaluate({"kp": [0.6]}, base=base))
    with pytest.raises(ValueError, match="`ki` is not a column of the points"):
        fre.evaluate(pa.table({"kp": [0.6]}), base=base, columns=["ki"])


def test_series_lists_of_dicts_and_scalars_are_points():
    """Issue 37, item 3's forms: a pandas or polars Series (its name the parameter), a list of
    dicts (Optuna's ``trial.params``, in any key order), and a scalar broadcast over the
    points of a mapping."""
    pd = pytest.importorskip("pandas")
    base = {"t_end": 1.0}
    want = reference()
    assert fre.evaluate([{"kp": a, "kd": b} for a, b in zip(KP, KD)], base=base).equals(want)
    # The columns in the first row's order: the same records.
    other = fre.evaluate([{"kd": b, "kp": a} for a, b in zip(KP, KD)], base=base)
    assert other.column_names[1:3] == ["kd", "kp"]
    assert other.select(want.column_names).equals(want.select(want.column_names))
    one = fre.evaluate({"kp": KP, "kd": 0.2}, base=base)
    assert one.equals(fre.evaluate({"kp": KP, "kd": [0.2] * 3}, base=base))
    only_kp = fre.evaluate({"kp": KP}, base=base)
    assert fre.evaluate(pd.Series(KP, name="kp", index=[7, 3, 5]), base=base).equals(only_kp)
    pl = pytest.importorskip("polars")
    assert fre.evaluate(pl.Series("kp", KP), base=base).equals(only_kp)
    assert fre.evaluate(pl.DataFrame({"kp": KP, "kd": KD}), base=base).equals(want)
    with pytest.raises(ValueError, match="a Series without a name"):
        fre.evaluate(pd.Series(KP), base=base)
    with pytest.raises(ValueError, match="row 1 has no `kd`"):
        fre.evaluate([{"kp": 0.6, "kd": 0.1}, {"kp": 1.0}], base=base)
    with pytest.raises(ValueError, match="columns of different lengths"):
        fre.evaluate({"kp": KP, "kd": KD[:2]}, base=base)


def test_a_mapping_of_series_is_paired_by_index_as_pandas_pairs_it():
    """Issue 37, item 3: a mapping of pandas Series was paired by position where pandas pairs
    by index. Same labels in another order are paired by label; labels without a partner are
    refused, naming the Series."""
    pd = pytest.importorskip("pandas")
    base = {"t_end": 1.0}
    kp = pd.Series(KP, index=[10, 20, 30])
    kd = pd.Series(KD[::-1], index=[30, 20, 10])  # kd at label 10 is KD[0]
    got = fre.evaluate({"kp": kp, "kd": kd}, base=base)
    assert got.equals(reference())
    assert got.equals(fre.evaluate(pd.DataFrame({"kp": kp, "kd": kd}), base=base))
    with pytest.raises(ValueError, match="the Series `kd` and `kp` have different indices"):
        fre.evaluate({"kp": kp, "kd": pd.Series(KD, index=[1, 2, 3])}, base=base)


def test_a_parameter_given_twice_is_refused_naming_it():
    """Issue 37, item 3: a parameter in both ``set=`` and the points silently took the points'
    value; one named twice in the points raised KeyError."""
    pd = pytest.importorskip("pandas")
    with pytest.raises(ValueError, match="set: `kp` is also a column of the points"):
        fre.evaluate({"kp": KP}, base={"t_end": 1.0}, set={"kp": 0.7})
    with pytest.raises(ValueError, match="set: `kd` is also in base"):
        fre.evaluate({"kp": KP}, base={"t_end": 1.0, "kd": 0.1}, set={"kd": 0.2})
    for twice in [
        pd.DataFrame([[0.6, 0.1]], columns=["kp", "kp"]),
        pa.table([pa.array([0.6]), pa.array([0.7])], names=["kp", "kp"]),
        np.zeros(1, dtype=[("kp", "f8")]),
    ]:
        if isinstance(twice, np.ndarray):
            twice, columns = np.zeros((1, 2)), ["kp", "kp"]
        else:
            columns = None
        with pytest.raises(ValueError, match="column `kp` is given twice"):
            fre.evaluate(twice, base={"t_end": 1.0}, columns=columns)
    # A base's parameter varied by the points is what a base is for.
    varied = fre.evaluate({"kp": [0.6]}, base={"t_end": 1.0, "kp": 1.4})
    assert varied.column("kp").to_pylist() == [0.6]


def test_every_bad_input_is_a_value_or_type_error_in_fre_s_words():
    """Issue 37, item 5: KeyError, NotImplementedError, TypeError, AttributeError,
    OverflowError and raw ArrowInvalid came out of bad inputs, and messages named the wrong
    thing. Every one is now a ValueError naming the column, the row or the argument (a
    TypeError for a points object that is no table), and the numeric types numpy holds
    (longdouble, float16, big-endian, sparse) are numbers."""
    pd = pytest.importorskip("pandas")
    base = {"t_end": 1.0}
    kp = fre.evaluate({"kp": [0.6]}, base=base)
    for same in [
        {"kp": np.array([0.6], dtype=np.longdouble)},
        np.array([(0.6,)], dtype=[("kp", ">f8")]),
        pd.DataFrame({"kp": pd.arrays.SparseArray([0.6])}),
        {"kp": np.array([0.6], dtype=">f8")},
    ]:
        assert fre.evaluate(same, base=base).equals(kp), same
    half = fre.evaluate({"kp": np.array([0.5], dtype=np.float16)}, base=base)
    assert half.column("kp").to_pylist() == [0.5]
    for bad, needle in [
        ({"kp": np.array([0.6 + 0j])}, "column `kp`: a complex dtype"),
        ({"kp": [0.6, "x"]}, "row 1, column `kp`: 'x' is not a number"),
        ({"kp": ["0.6", "x"]}, "row 1, column `kp`: 'x' is not a number"),
        ({"kp": [True, False]}, "column `kp`: bool"),
        ({"kp": [0.6, None]}, "row 1, column `kp`: None"),
    ]:
        with pytest.raises(ValueError, match=re.escape(needle)):
            fre.evaluate(bad, base=base)
    with pytest.raises(TypeError, match="a int is not a table of parameter columns"):
        fre.evaluate(5, base=base)
    with pytest.raises(ValueError, match=r"set: `kq` is not a parameter"):
        fre.evaluate({"kp": [0.6]}, set={"kq": 1})
    with pytest.raises(ValueError, match=r"`kdd` is not a parameter \(did you mean `kd`\?\)"):
        fre.evaluate({"kp": [0.6]}, set={"kdd": 1})
    with pytest.raises(ValueError, match="base: `kq` is not a parameter"):
        fre.evaluate({"kp": [0.6]}, base={"kq": 1})
    with pytest.raises(ValueError, match="params: `kq` is not a parameter"):
        fre.run({"kq": 1})
    for out in [None, "unused"]:
        with pytest.raises(ValueError, match="format: `xlsx` is not one of csv, parquet, both"):
            fre.sweep(fre.scenario("gains"), format="xlsx", out=out)
    with pytest.raises(ValueError) as e:
        fre.evaluate({"kp": [0.6]}, base="no-such.json")
    assert str(e.value).count("No such file or directory") == 1, str(e.value)
