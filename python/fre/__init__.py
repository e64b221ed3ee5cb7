"""fre from Python: the Flash-Reluctance Engine design-space explorer.

    import fre
    record = fre.run({"kp": 1.2})                      # one design: its summary record
    table = fre.sweep("scenarios/gains.json")          # a scenario's grid: a pyarrow.Table
    table = fre.evaluate({"kp": [0.4, 0.8], "kd": [0.1, 0.2]})   # any points, one ensemble
    problem = fre.Problem(["kp", "kd"], "scenarios/gains.json")  # a pymoo Problem

Every table has the columns of the records files `fre sweep` writes (`records.csv`): the
index, the varied parameters, every record column with its unit in its name (`e_em_J`), the
predicates (booleans) and the regime; each field's unit is also in its Arrow metadata. The
records come from fre's Rust core through the Arrow C stream interface, without a copy.

fre releases the GIL while it runs; Ctrl-C interrupts it within one chunk of 4096 instances
(raising ``KeyboardInterrupt``, with nothing half-written); bad input raises ``ValueError``
carrying fre's message (naming the parameter, the column, the row).
"""

from __future__ import annotations

import difflib
import importlib.util
import io
import json
import logging
import os
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import pyarrow as pa
import pyarrow.csv

from . import _fre
from ._points import as_points

__all__ = [
    "run",
    "sweep",
    "evaluate",
    "base",
    "params",
    "scenario",
    "scenarios",
    "provenance",
    "__version__",
]
# fre.Problem needs pymoo (the `pymoo` extra): `from fre import *` names it only where pymoo is
# installed, so that the star import never fails.
def _have(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


if _have("pymoo"):
    __all__.append("Problem")
__version__ = _fre.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _param_names() -> List[str]:
    return [row["name"] for row in params()]


def _set_args(params: Optional[Mapping[str, Any]], what: str = "set") -> List[str]:
    """`--set name=value` overrides of a mapping (numbers, choice names, null for none); a
    name that is no parameter is refused here, naming the argument it came in (``what``)."""
    if params is not None and not isinstance(params, Mapping):
        raise ValueError(
            f"{what}: a mapping of names to values (a dict), not a {type(params).__name__}"
        )
    known = _param_names() if params else []
    out = []
    for name, value in (params or {}).items():
        if not isinstance(name, str):
            raise ValueError(f"{what}: parameter names are strings, not {name!r}")
        if name not in known:
            near = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean `{near[0]}`?)" if near else " (fre.params() lists them)"
            raise ValueError(f"{what}: `{name}` is not a parameter{hint}")
        if isinstance(value, bool):
            raise ValueError(f"parameter `{name}`: {value!r} is not a number or a choice")
        if value is None:
            value = "null"
        elif not isinstance(value, str):
            try:
                value = repr(float(value))
            except (TypeError, ValueError):
                raise ValueError(
                    f"parameter `{name}`: {value!r} is not a number or a choice"
                ) from None
        out.append(f"{name}={value}")
    return out


# `progress(done, total)`: instances whose records are made, of all, called on the calling
# thread whenever the count moves (every 50 ms at most) and at the end. An exception it raises
# stops the run and is raised (a tqdm bar: ``lambda done, total: bar.update(done - bar.n)``).
Progress = Callable[[int, int], Any]


def _told(call: Callable[[], Any], quiet: bool) -> Any:
    """``call()`` with what the command writes to the process's standard output and error
    (its summary; its log lines, "fre: …") caught in files and handed on where Python code
    can capture it: the output to ``sys.stdout`` unless ``quiet``, each log line to the
    ``fre`` logger at INFO (a warning at WARNING), also when the call fails."""
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        saved = os.dup(1), os.dup(2)
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        try:
            return call()
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            out.seek(0)
            err.seek(0)
            text = out.read().decode(errors="replace")
            if text and not quiet:
                sys.stdout.write(text)
            for line in err.read().decode(errors="replace").splitlines():
                level = logging.WARNING if line.startswith("fre: warning") else logging.INFO
                _log.log(level, "%s", line)


_log = logging.getLogger("fre")


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _table(stream: Any) -> pa.Table:
    return pa.RecordBatchReader.from_stream(stream).read_all()


@overload
def run(
    params: Optional[Mapping[str, Any]] = None,
    trace: Literal[False] = False,
    *,
    scenario: Optional[PathLike] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    trace_every: int = 1,
) -> Dict[str, Any]: ...


@overload
def run(
    params: Optional[Mapping[str, Any]],
    trace: Literal[True],
    *,
    scenario: Optional[PathLike] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    trace_every: int = 1,
) -> Tuple[Dict[str, Any], pa.Table]: ...


def run(
    params: Optional[Mapping[str, Any]] = None,
    trace: bool = False,
    *,
    scenario: Optional[PathLike] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    trace_every: int = 1,
) -> Union[Dict[str, Any], Tuple[Dict[str, Any], pa.Table]]:
    """One design: the scenario (default the baseline) with ``params`` set, as ``fre run``.

    Returns its summary record as a dict (the records table's row: ``e_em_J``,
    ``eps_omega_rad_s``, …, the predicates and the ``regime``); with ``trace=True`` also the
    dense trace (``trace.csv``'s columns, every ``trace_every``-th step) as a ``pyarrow.Table``.
    """
    if isinstance(trace_every, bool) or not isinstance(trace_every, int) or trace_every < 1:
        raise ValueError(f"trace_every: {trace_every!r} must be a whole number ≥ 1 (every n-th step)")
    stream, trace_text = _fre.run(
        _set_args(params, "params"),
        scenario=_path(scenario),
        backend=backend,
        precision=precision,
        trace_every=trace_every if trace else None,
    )
    row: Dict[str, Any] = _table(stream).to_pylist()[0]
    del row["index"]
    if not trace:
        return row
    return row, pyarrow.csv.read_csv(io.BytesIO(trace_text.encode()))


def sweep(
    scenario: PathLike,
    backend: str = "cpu",
    precision: Optional[str] = None,
    set: Optional[Mapping[str, Any]] = None,
    out: Optional[PathLike] = None,
    format: str = "csv",
    *,
    quiet: bool = True,
    progress: Optional[Progress] = None,
) -> pa.Table:
    """The records of a scenario's sweep grid, as a ``pyarrow.Table`` (``records.csv``'s
    columns, in grid order). ``fre.scenario(name)`` gives a shipped scenario's file.

    With ``out``, this is ``fre sweep SCENARIO --out OUT --format FORMAT``: every file the
    command writes (records, fronts, maps, boundaries, the decision), and the same records
    handed back. Without, only the records are computed, and nothing is written. What the
    command says (its summary, the files it wrote) goes to ``sys.stdout`` unless ``quiet``,
    and its log lines (a scenario's warnings) to the ``fre`` logger (``logging``), after the
    run.
    """
    # (A bad `format` is refused by the extension, before any work, with or without `out`.)
    def call() -> Any:
        return _fre.sweep(
            os.fspath(scenario),
            _set_args(set),
            backend=backend,
            precision=precision,
            out=_path(out),
            format=format,
            progress=progress,
        )

    return _table(_told(call, quiet))


def evaluate(
    points: Any,
    base: Union[None, PathLike, Mapping[str, Any]] = None,
    *,
    columns: Optional[Sequence[str]] = None,
    set: Optional[Mapping[str, Any]] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    progress: Optional[Progress] = None,
) -> pa.Table:
    """The records of arbitrary points, run as one ensemble (a DoE sample, an optimiser's batch).

    ``points`` is a table of parameter columns: a ``pyarrow.Table``, a pandas or polars
    DataFrame, a mapping of names to sequences, a NumPy structured array, or a 2-D array with
    ``columns`` naming its columns (for a named table, ``columns`` picks its columns by name,
    never relabels them by position; a pandas index labels rows and is never a column, so a
    sorted, sampled or filtered frame gives its rows' records). ``base`` is what the points start from: a scenario file (its
    ``sweep.horizon`` then runs each point to its own horizon, as its sweep would), a mapping of
    parameters set on the baseline, or ``None`` for the built-in baseline (whatever the working
    folder holds). The points' columns vary what ``base`` sets; ``set`` sets parameters the
    points and a mapping ``base`` leave alone (a parameter in both is refused, naming it).

    Returns ``records.csv``'s columns for the points, in their order (``index`` is the row).
    An unknown column, a non-numeric column or a NaN raises ``ValueError`` naming it.
    """
    names, values = as_points(points, columns)
    overrides = _set_args(set)
    # A parameter given twice is refused, naming it, as fre.sweep refuses an override of an
    # axis: which of the two was meant cannot be guessed. (The points vary what `base` sets:
    # that is what a base is for.)
    for name in (set or {}):
        if name in names:
            raise ValueError(
                f"set: `{name}` is also a column of the points: give it once (drop it from "
                "set=, or from the points)"
            )
        if isinstance(base, Mapping) and name in base:
            raise ValueError(f"set: `{name}` is also in base: give it once")
    scenario = None
    if isinstance(base, Mapping):
        overrides = _set_args(base, "base") + overrides
    elif base is not None:
        scenario = _path(base)
    return _table(
        _fre.evaluate(
            names,
            values.tobytes(),
            scenario=scenario,
            set=overrides,
            backend=backend,
            precision=precision,
            progress=progress,
        )
    )


def base(scenario: Optional[PathLike] = None, set: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """A scenario's parameters as fre resolves them (its ``extends`` chain, then ``set``): the
    base its sweep and ``fre.evaluate`` start from. Default: the baseline."""
    return json.loads(_fre.base_json(_path(scenario), _set_args(set)))


_SCENARIOS = Path(__file__).resolve().parent / "scenarios"


def scenarios() -> List[str]:
    """The names of the scenarios shipped with the package (the repository's ``scenarios/``):
    ``fre.scenario(name)`` gives each one's file."""
    return sorted(p.stem for p in _SCENARIOS.glob("*.json"))


def scenario(name: str) -> Path:
    """The file of the shipped scenario ``name`` (``"gains"`` or ``"gains.json"``), from any
    working folder: ``fre.sweep(fre.scenario("gains"))``. Its ``extends`` chain is shipped
    beside it."""
    stem = name[:-5] if name.endswith(".json") else name
    path = _SCENARIOS / f"{stem}.json"
    if "/" in stem or "\\" in stem or not path.is_file():
        raise ValueError(
            f"scenario: `{name}` is not a shipped scenario (they are {', '.join(scenarios())}); "
            "a file of your own is given by its path"
        )
    return path


def provenance(table: pa.Table) -> Dict[str, Any]:
    """Where a table of records came from, from its schema metadata: the backend and
    precision that ran (``backend``, ``precision``), the CPU's SIMD path (``cpu_simd``), the
    scenario file and its overrides, the parameters they resolved to, the grid's hash, the fre
    version and commit, when it started and finished (UTC) and the seconds it took."""
    meta = table.schema.metadata or {}
    out: Dict[str, Any] = {}
    for k, v in meta.items():
        key, text = k.decode(), v.decode()
        try:
            out[key] = text if key in _TEXT_PROVENANCE else json.loads(text)
        except ValueError:
            out[key] = text
    return out


# Provenance fields that are text even where they read as JSON (a version "0.1", a hash).
_TEXT_PROVENANCE = {"fre_version", "git_commit", "grid_hash", "scenario_file", "backend",
                    "precision", "cpu_simd", "started_utc", "finished_utc"}


def params() -> List[Dict[str, Any]]:
    """The parameter table (``fre params --json``): name, unit, provenance, default, range
    (as text, and as numbers ``min``/``max``, None where unbounded), meaning."""
    return json.loads(_fre.params_json())


def __getattr__(name: str) -> Any:
    # fre.Problem needs pymoo, which the rest of fre does not: imported on first use.
    if name == "Problem":
        try:
            from .problem import Problem
        except ModuleNotFoundError as e:
            if e.name != "pymoo" and not str(e.name).startswith("pymoo."):
                raise
            raise ImportError(
                "fre.Problem is a pymoo Problem, and pymoo is not installed: "
                "pip install 'pymoo>=0.6' (or the package's extra: pip install './python[pymoo]')"
            ) from e
        return Problem
    raise AttributeError(f"module 'fre' has no attribute {name!r}")


def __dir__() -> List[str]:
    return sorted(set(globals()) | set(__all__))
