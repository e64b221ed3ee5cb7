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

import io
import json
import os
from typing import Any, Mapping, Optional, Sequence, Union

import pyarrow as pa
import pyarrow.csv

from . import _fre
from ._points import as_points

__all__ = ["run", "sweep", "evaluate", "base", "params", "Problem", "__version__"]
__version__ = _fre.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _set_args(params: Optional[Mapping[str, Any]]) -> list:
    """`--set name=value` overrides of a mapping (numbers, choice names, null for none)."""
    if params is not None and not isinstance(params, Mapping):
        raise ValueError(
            f"parameters: a mapping of names to values (a dict), not a {type(params).__name__}"
        )
    out = []
    for name, value in (params or {}).items():
        if not isinstance(name, str):
            raise ValueError(f"parameter names are strings, not {name!r}")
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


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _table(stream: Any) -> pa.Table:
    return pa.RecordBatchReader.from_stream(stream).read_all()


def run(
    params: Optional[Mapping[str, Any]] = None,
    trace: bool = False,
    *,
    scenario: Optional[PathLike] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    trace_every: int = 1,
):
    """One design: the scenario (default the baseline) with ``params`` set, as ``fre run``.

    Returns its summary record as a dict (the records table's row: ``e_em_J``,
    ``eps_omega_rad_s``, …, the predicates and the ``regime``); with ``trace=True`` also the
    dense trace (``trace.csv``'s columns, every ``trace_every``-th step) as a ``pyarrow.Table``.
    """
    if isinstance(trace_every, bool) or not isinstance(trace_every, int) or trace_every < 1:
        raise ValueError(f"trace_every: {trace_every!r} must be a whole number ≥ 1 (every n-th step)")
    stream, trace_text = _fre.run(
        _set_args(params),
        scenario=_path(scenario),
        backend=backend,
        precision=precision,
        trace_every=trace_every if trace else None,
    )
    row = _table(stream).to_pylist()[0]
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
) -> pa.Table:
    """The records of a scenario's sweep grid, as a ``pyarrow.Table`` (``records.csv``'s
    columns, in grid order).

    With ``out``, this is ``fre sweep SCENARIO --out OUT --format FORMAT``: every file the
    command writes (records, fronts, maps, boundaries, the decision), and the same records
    handed back. Without, only the records are computed, and nothing is written.
    """
    return _table(
        _fre.sweep(
            os.fspath(scenario),
            _set_args(set),
            backend=backend,
            precision=precision,
            out=_path(out),
            format=format,
        )
    )


def evaluate(
    points: Any,
    base: Union[None, PathLike, Mapping[str, Any]] = None,
    *,
    columns: Optional[Sequence[str]] = None,
    set: Optional[Mapping[str, Any]] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
) -> pa.Table:
    """The records of arbitrary points, run as one ensemble (a DoE sample, an optimiser's batch).

    ``points`` is a table of parameter columns: a ``pyarrow.Table``, a pandas or polars
    DataFrame, a mapping of names to sequences, a NumPy structured array, or a 2-D array with
    ``columns`` naming its columns (for a named table, ``columns`` picks its columns by name,
    never relabels them by position; a pandas index labels rows and is never a column, so a
    sorted, sampled or filtered frame gives its rows' records). ``base`` is what the points start from: a scenario file (its
    ``sweep.horizon`` then runs each point to its own horizon, as its sweep would), a mapping of
    parameters set on the baseline, or ``None`` for the baseline. ``set`` overrides more.

    Returns ``records.csv``'s columns for the points, in their order (``index`` is the row).
    An unknown column, a non-numeric column or a NaN raises ``ValueError`` naming it.
    """
    names, values = as_points(points, columns)
    overrides = _set_args(set)
    scenario = None
    if isinstance(base, Mapping):
        overrides = _set_args(base) + overrides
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
        )
    )


def base(scenario: Optional[PathLike] = None, set: Optional[Mapping[str, Any]] = None) -> dict:
    """A scenario's parameters as fre resolves them (its ``extends`` chain, then ``set``): the
    base its sweep and ``fre.evaluate`` start from. Default: the baseline."""
    return json.loads(_fre.base_json(_path(scenario), _set_args(set)))


def params() -> list:
    """The parameter table (``fre params --json``): name, unit, provenance, default, range
    (as text, and as numbers ``min``/``max``, None where unbounded), meaning."""
    return json.loads(_fre.params_json())


def __getattr__(name: str):
    # fre.Problem needs pymoo, which the rest of fre does not: imported on first use.
    if name == "Problem":
        from .problem import Problem

        return Problem
    raise AttributeError(f"module 'fre' has no attribute {name!r}")
