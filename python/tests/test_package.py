"""The package as ``pip install ./python`` leaves it (issue 37, items 7 to 9): the shipped
scenarios and the built-in baseline from any working folder, the ``fre`` command, provenance
and integer types in every table, output that Python code can capture, progress, types that
mypy reads, a complete METADATA and a stripped module."""

import contextlib
import importlib.metadata
import io
import json
import logging
import os
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest

import fre
from conftest import REPO, fre_cli

BASE = {"t_end": 1.0}


def test_shipped_scenarios_are_reachable_from_any_folder(tmp_path, monkeypatch):
    """Item 7: every snippet needed the repository as the working folder."""
    want = fre.sweep(REPO / "scenarios" / "gains.json", set={"t_end": 0.5})
    monkeypatch.chdir(tmp_path)
    assert set(fre.scenarios()) == {p.stem for p in (REPO / "scenarios").glob("*.json")}
    path = fre.scenario("gains")
    assert path.read_bytes() == (REPO / "scenarios" / "gains.json").read_bytes()
    assert fre.scenario("gains.json") == path
    assert fre.sweep(path, set={"t_end": 0.5}).equals(want)
    with pytest.raises(ValueError, match="`nope` is not a shipped scenario"):
        fre.scenario("nope")
    with pytest.raises(ValueError, match="is not a shipped scenario"):
        fre.scenario("../scenarios/gains")


def test_base_none_is_the_built_in_baseline_whatever_the_folder_holds(tmp_path, monkeypatch):
    """Item 7: ``base=None`` silently took a ``scenarios/baseline.json`` from the working
    folder."""
    want = fre.evaluate({"kp": [0.8]}, base=BASE)
    (tmp_path / "scenarios").mkdir()
    theirs = json.loads((REPO / "scenarios" / "baseline.json").read_text())
    theirs["base"]["tau0"] = 7.5
    (tmp_path / "scenarios" / "baseline.json").write_text(json.dumps(theirs))
    monkeypatch.chdir(tmp_path)
    assert fre.evaluate({"kp": [0.8]}, base=BASE).equals(want)
    assert fre.base()["tau0"] != 7.5
    assert fre.run({"kp": 0.8, "t_end": 1.0})["e_em_J"] == want.column("e_em_J")[0].as_py()


def fre_script() -> Path:
    """The console script pip installed for this interpreter: in its scripts folder, or else
    the `fre` on the PATH that is this package's (a distribution's own scheme may differ)."""
    import shutil

    for candidate in [Path(sysconfig.get_path("scripts")) / "fre", shutil.which("fre")]:
        if candidate and Path(candidate).is_file() and b"fre._cli" in Path(candidate).read_bytes():
            return Path(candidate)
    entry = [e for e in importlib.metadata.entry_points(group="console_scripts") if e.name == "fre"]
    raise AssertionError(f"no fre console script found; the package declares {entry}")


def test_the_package_installs_the_fre_command(tmp_path):
    """Item 7: ``pip install`` gave no ``fre`` command though the README's next line uses it.
    The console script is the command: the same output, files and exit status as the binary."""
    script = fre_script()
    for exe, name in [(script, "py"), (Path(os.environ.get("FRE_BIN", "")), "bin")]:
        if name == "bin" and not exe.is_file():
            continue
        p = subprocess.run(
            [exe, "run", "--set", "t_end=0.5", "--out", tmp_path / name],
            capture_output=True,
            text=True,
        )
        assert p.returncode == 0, p.stderr
    if (tmp_path / "bin").exists():
        assert (tmp_path / "py" / "trace.csv").read_bytes() == (tmp_path / "bin" / "trace.csv").read_bytes()
        record = lambda d: json.loads((tmp_path / d / "summary.json").read_text())["record"]
        assert record("py") == record("bin")
    bad = subprocess.run([script, "run", "--set", "kq=1"], capture_output=True, text=True)
    assert bad.returncode == 1 and "kq" in bad.stderr, (bad.returncode, bad.stderr)
    usage = subprocess.run([script, "--no-such-flag"], capture_output=True, text=True)
    assert usage.returncode == 1 and "--no-such-flag" in usage.stderr
    version = subprocess.run([script, "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and fre.__version__ in version.stdout


def test_every_table_carries_its_provenance_and_integers_as_integers(tmp_path):
    """Item 8: the schema metadata was empty, and counts and whole-number parameters came back
    as float64."""
    import pyarrow as pa

    table = fre.evaluate({"kp": [0.6, 0.8], "n_chambers": [4, 6]}, base=BASE)
    info = fre.provenance(table)
    assert info["backend"] == "cpu-f64" and info["precision"] == "f64"
    assert info["cpu_simd"] in {"avx512", "avx2", "sse2", "neon", "scalar"}
    assert info["fre_version"] == fre.__version__
    assert info["scenario_file"].startswith("built-in")
    assert info["params"]["t_end"] == 1.0 and isinstance(info["seconds"], float)
    assert info["started_utc"] <= info["finished_utc"]
    assert len(info["grid_hash"]) == 16
    other = fre.provenance(fre.evaluate({"kp": [0.6, 0.9], "n_chambers": [4, 6]}, base=BASE))
    assert other["grid_hash"] != info["grid_hash"]
    f32 = fre.provenance(fre.evaluate({"kp": [0.6]}, base=BASE, precision="f32"))
    assert (f32["backend"], f32["precision"]) == ("cpu-f32", "f32")
    for name in ["steps_run", "omega_clamp_steps", "n_chambers"]:
        assert table.schema.field(name).type == pa.int64(), name
    assert table.column("steps_run").to_pylist() == [1000, 1000]
    assert table.column("n_chambers").to_pylist() == [4, 6]
    assert table.schema.field("e_em_J").type == pa.float64()
    swept = fre.sweep(fre.scenario("gains"), set={"t_end": 0.5}, out=tmp_path / "g")
    assert fre.provenance(swept)["overrides"] == ["t_end=0.5"]
    assert fre.provenance(fre.sweep(fre.scenario("gains"), set={"t_end": 0.5}))["backend"]


def test_quiet_is_honoured_and_the_output_reaches_python(tmp_path, capfd, caplog):
    """Item 8: ``fre.sweep(out=…)`` wrote its summary to the process's standard output even
    with quiet, where ``redirect_stdout`` could not catch it."""
    gains = fre.scenario("gains")
    fre.sweep(gains, set={"t_end": 0.5}, out=tmp_path / "quiet")
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out, err)
    buf = io.StringIO()
    with caplog.at_level(logging.INFO, logger="fre"), contextlib.redirect_stdout(buf):
        fre.sweep(gains, set={"t_end": 0.5}, out=tmp_path / "told", quiet=False)
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out, err)
    assert "gains: 72 instances" in buf.getvalue() and "wrote " in buf.getvalue()
    assert any("fre: sweep gains (72 instances" in r.getMessage() for r in caplog.records)


def test_progress_is_reported_and_can_stop_the_run():
    """Item 8: a progress callback on long calls."""
    seen = []
    n = 3 * 4096 + 5
    fre.evaluate({"kp": np.full(n, 0.8)}, base={"t_end": 0.5}, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (n, n)
    assert all(t == n for d, t in seen if t) and [d for d, _ in seen] == sorted(d for d, _ in seen)
    grid = []
    fre.sweep(fre.scenario("gains"), set={"t_end": 0.5}, progress=lambda d, t: grid.append((d, t)))
    assert grid[-1] == (72, 72)

    class Enough(Exception):
        pass

    def stop(done, total):
        if done:
            raise Enough

    with pytest.raises(Enough):
        fre.evaluate({"kp": np.full(64 * 4096, 0.8)}, base={"t_end": 20.0}, progress=stop)


def test_the_public_functions_are_typed_for_mypy_strict(tmp_path):
    """Item 9: no ``py.typed`` and no stubs (mypy: "missing library stubs"; every result
    ``Any``). A snippet using every public function passes ``mypy --strict``, and a wrong use
    of a result's type is caught."""
    pytest.importorskip("mypy")
    good = tmp_path / "good.py"
    good.write_text(
        textwrap.dedent(
            """
            import numpy as np
            import fre

            record = fre.run({"kp": 1.2, "t_end": 1.0})
            e: float = record["e_em_J"]
            row, trace = fre.run({"kp": 1.2, "t_end": 1.0}, True)
            names: list[str] = fre.scenarios()
            table = fre.sweep(fre.scenario("gains"), set={"t_end": 0.5}, quiet=True)
            points = fre.evaluate({"kp": np.array([0.4])}, base={"t_end": 1.0},
                                  progress=lambda done, total: None)
            info = fre.provenance(points)
            base = fre.base(fre.scenario("gains"))
            rows = fre.params()
            print(e, row, trace, names, table, info, base, rows, fre.__version__)
            """
        )
    )
    bad = tmp_path / "bad.py"
    bad.write_text("import fre\nx: int = fre.scenarios()\n")
    mypy = [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir", str(tmp_path / "c")]
    ok = subprocess.run([*mypy, good], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    caught = subprocess.run([*mypy, bad], capture_output=True, text=True)
    assert caught.returncode == 1 and "list[str]" in caught.stdout, caught.stdout


def test_dir_star_import_and_problem_without_pymoo():
    """Item 9: ``"Problem" in dir(fre)`` was False; ``from fre import *`` failed without pymoo,
    and ``fre.Problem`` gave no install hint."""
    assert "Problem" in dir(fre) and "evaluate" in dir(fre)
    without = textwrap.dedent(
        """
        import sys
        sys.modules["pymoo"] = None  # as if it were not installed
        from fre import *
        import fre
        assert "evaluate" in dir() and "Problem" not in dir(), dir()
        try:
            fre.Problem
        except ImportError as e:
            assert "pip install" in str(e) and "pymoo" in str(e), e
            print("hint ok")
        """
    )
    p = subprocess.run([sys.executable, "-c", without], capture_output=True, text=True)
    assert p.returncode == 0 and "hint ok" in p.stdout, p.stderr


def test_metadata_is_complete_and_the_module_is_stripped():
    """Item 9: empty METADATA (no description, licence file) and a 98 MB unstripped module."""
    meta = importlib.metadata.metadata("fre")
    assert meta["Summary"] and "Flash-Reluctance" in meta["Summary"]
    assert meta.get("License-Expression") == "MIT OR Apache-2.0"
    assert sorted(meta.get_all("License-File") or []) == ["LICENSE-APACHE", "LICENSE-MIT"]
    assert "fre.evaluate" in (meta.get_payload() or "")
    assert "pymoo" in (meta.get_all("Provides-Extra") or [])
    files = importlib.metadata.files("fre") or []
    assert any(str(f).endswith("py.typed") for f in files)
    assert any(str(f).endswith("_fre.pyi") for f in files)
    sections = elf_sections(Path(fre._fre.__file__).read_bytes())
    assert ".text" in sections and ".debug_info" not in sections and ".symtab" not in sections


def elf_sections(elf: bytes) -> list:
    """The section names of a 64-bit little-endian ELF file (its section header table)."""
    import struct

    assert elf[:4] == b"\x7fELF" and elf[4] == 2 and elf[5] == 1, "a 64-bit little-endian ELF"
    (shoff,) = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", elf, 0x3A)
    header = lambda i: struct.unpack_from("<IIQQQQ", elf, shoff + i * shentsize)
    names_at = header(shstrndx)[4]
    name = lambda off: elf[names_at + off : elf.index(b"\0", names_at + off)].decode()
    return [name(header(i)[0]) for i in range(shnum)]


def test_the_docs_python_snippets_run_from_a_folder_outside_the_repository(tmp_path):
    """Item 7: every snippet needed the repository root as its working folder. Each ```python
    block of docs/python.md runs, in a fresh interpreter, from an empty folder."""
    pytest.importorskip("pymoo")
    text = (REPO / "docs" / "python.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert len(blocks) >= 2
    for k, block in enumerate(blocks):
        p = subprocess.run(
            [sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=600
        )
        assert p.returncode == 0, f"snippet {k}:\n{block}\n{p.stderr}"
    assert (tmp_path / "my-study" / "gains" / "records.csv").exists()


def test_a_scenario_s_warning_reaches_the_fre_logger_once(tmp_path, capfd, caplog):
    """What the command says on its standard error (a scenario's warnings) goes to the ``fre``
    logger, once, with or without ``out``, never to the process's file descriptors."""
    scenario = tmp_path / "cold.json"
    scenario.write_text(
        json.dumps(
            {
                "name": "cold",
                "extends": str(REPO / "scenarios" / "gains.json"),
                "base": {"t_end": 0.5, "t_min": 600.0},
                "sweep": {"axes": [{"param": "kp", "values": [0.5, 0.8]}]},
            }
        )
    )
    for out in [None, tmp_path / "cold"]:
        caplog.clear()
        with caplog.at_level(logging.INFO, logger="fre"):
            fre.sweep(scenario, out=out)
        warned = [r for r in caplog.records if "t_min = 600" in r.getMessage()]
        assert len(warned) == 1 and warned[0].levelno == logging.WARNING, [r.getMessage() for r in caplog.records]
        assert capfd.readouterr() == ("", ""), out
