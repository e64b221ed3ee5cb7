"""Points in any of the forms a notebook holds them, as fre's Rust core takes them: the column
names and a C-contiguous float64 array of one row per point.

What is a column is decided by names, never by position: a named table's columns are its own
(``columns=`` picks among them), a pandas index labels rows and is never a column, a mapping's
pandas Series are paired by their index as pandas pairs them, and a list of dicts (Optuna's
``trial.params``) is a row each. A scalar in a mapping is broadcast over the points.

A column that is not numbers is refused here, naming it and, for a bad value, its row; the
names and the values (unknown parameters, NaN, out of range) are checked by fre itself, which
names the column and the row. A wrong Python type (a points object that is no table of
columns) is a ``TypeError``; every other bad input a ``ValueError``."""

from __future__ import annotations

from typing import Any, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import pyarrow as pa


def _not_numeric(name: str, what: str) -> ValueError:
    return ValueError(
        f"points: column `{name}`: {what} is not a number type (a parameter column holds numbers)"
    )


def _is_pandas(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "pandas"


def _is_polars(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "polars"


def _column(name: str, values: Any) -> np.ndarray:
    """One column's values as float64: integers and floats of any width and byte order; a
    bool, complex, text or object column refused naming it, and a value that is no number
    named with its row."""
    if _is_pandas(values) and hasattr(values, "sparse") and str(values.dtype).startswith("Sparse"):
        values = values.sparse.to_dense()
    if isinstance(values, (pa.Array, pa.ChunkedArray)):
        t = values.type
        if not (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_decimal(t)):
            raise _not_numeric(name, f"Arrow type {t}")
        if values.null_count:
            row = next(i for i, v in enumerate(values.is_null().to_pylist()) if v)
            raise ValueError(f"points: row {row}, column `{name}`: null (no value)")
        return np.asarray(values.to_numpy(zero_copy_only=False), dtype=np.float64)
    array = np.asarray(values)
    if array.ndim != 1:
        raise ValueError(f"points: column `{name}`: {array.ndim}-dimensional (give one value a point)")
    kind = array.dtype.kind
    if kind in "iuf":
        # Any width (float16, longdouble) and either byte order.
        return array.astype(np.float64)
    if kind == "b":
        raise _not_numeric(name, "bool")
    if kind in "US":
        for row, v in enumerate(array):
            try:
                float(v)
            except ValueError:
                raise ValueError(f"points: row {row}, column `{name}`: {str(v)!r} is not a number") from None
        raise _not_numeric(name, "text")
    if kind == "c":
        raise _not_numeric(name, f"a complex dtype ({array.dtype})")
    if kind == "O":
        out = np.empty(len(array), dtype=np.float64)
        for row, v in enumerate(array):
            if v is None:
                raise ValueError(f"points: row {row}, column `{name}`: None (no value)")
            if isinstance(v, (bool, np.bool_, str, bytes)) or not np.isreal(v):
                raise ValueError(f"points: row {row}, column `{name}`: {v!r} is not a number")
            try:
                out[row] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"points: row {row}, column `{name}`: {v!r} is not a number") from None
        return out
    raise _not_numeric(name, f"dtype {array.dtype}")


def _checked_names(names: Sequence[Any]) -> List[str]:
    out = []
    for n in names:
        if not isinstance(n, str):
            raise ValueError(f"points: column names are parameter names (text), not {n!r}")
        if n in out:
            raise ValueError(f"points: column `{n}` is given twice: name each parameter once")
        out.append(n)
    return out


def _from_arrow(table: pa.Table) -> Tuple[List[str], np.ndarray]:
    names = _checked_names(table.column_names)
    columns = [_column(n, table.column(i)) for i, n in enumerate(names)]
    return names, _stack(columns, table.num_rows)


def _stack(columns: List[np.ndarray], rows: int) -> np.ndarray:
    values = np.column_stack(columns) if columns else np.empty((rows, 0))
    return np.ascontiguousarray(values, dtype=np.float64)


def _from_array(array: np.ndarray, columns: Optional[Sequence[str]]) -> Tuple[List[str], np.ndarray]:
    if array.dtype.names:
        if columns is not None:
            raise ValueError("points: a structured array names its columns: drop columns=")
        names = _checked_names(list(array.dtype.names))
        return names, _stack([_column(n, array[n]) for n in names], len(array))
    if columns is None:
        raise ValueError("points: a plain array has no column names: give columns=[...]")
    names = _checked_names([c for c in columns])
    if array.ndim != 2 or array.shape[1] != len(names):
        raise ValueError(
            f"points: an array of shape {array.shape} for {len(names)} columns: "
            "give one row per point and one column per name"
        )
    return names, _stack([_column(n, array[:, j]) for j, n in enumerate(names)], len(array))


def _as_table(points: Any) -> Optional[pa.Table]:
    """``points`` as an Arrow table when it is a named table of columns (an Arrow table or
    batch, a pandas or polars DataFrame or Series, anything speaking Arrow's stream
    interface), else None. A pandas index labels rows and is never a parameter column: a
    sorted, sampled or filtered frame keeps the labels of the rows it kept, so it is dropped,
    named or not."""
    if isinstance(points, pa.RecordBatch):
        return pa.Table.from_batches([points])
    if isinstance(points, pa.Table):
        return points
    if _is_pandas(points) and hasattr(points, "to_frame") and not hasattr(points, "columns"):
        if points.name is None:
            raise ValueError("points: a Series without a name: name it after its parameter (s.rename('kp'))")
        points = points.to_frame()
    if _is_pandas(points) and hasattr(points, "columns"):
        _checked_names(list(points.columns))
        points = points.reset_index(drop=True)
        return pa.table({str(c): _column(str(c), points[c]) for c in points.columns})
    if _is_polars(points) and hasattr(points, "to_frame") and not hasattr(points, "columns"):
        points = points.to_frame()
    if hasattr(points, "__arrow_c_stream__"):
        return pa.table(points)
    if hasattr(points, "to_arrow"):
        return points.to_arrow()
    return None


def _named(table: pa.Table, columns: Sequence[str]) -> pa.Table:
    """The columns ``columns`` of ``table``, by name: a named table is never relabelled by
    position."""
    missing = [str(c) for c in columns if str(c) not in table.column_names]
    if missing:
        raise ValueError(
            f"points: columns=: `{missing[0]}` is not a column of the points (they have "
            f"{', '.join(table.column_names)}); columns= picks a named table's columns by name"
        )
    return table.select([str(c) for c in columns])


def _is_scalar(v: Any) -> bool:
    return np.ndim(v) == 0 and not isinstance(v, (str, bytes))


def _from_mapping(points: Mapping[Any, Any]) -> pa.Table:
    """A mapping of names to columns: sequences of one length, pandas Series paired by index
    (as pandas pairs them), scalars broadcast over the points."""
    names = _checked_names(list(points.keys()))
    values = list(points.values())
    series = [(n, v) for n, v in zip(names, values) if _is_pandas(v) and hasattr(v, "index")]
    if series:
        first_name, first = series[0]
        for n, s in series[1:]:
            if not s.index.equals(first.index):
                if len(s.index) != len(first.index) or not s.index.isin(first.index).all():
                    raise ValueError(
                        f"points: the Series `{n}` and `{first_name}` have different indices: "
                        "pandas pairs values by index, and some have no partner (align them, "
                        "e.g. pd.DataFrame(...).dropna())"
                    )
        values = [v.reindex(first.index) if _is_pandas(v) and hasattr(v, "index") else v for v in values]
    lengths = {n: len(v) for n, v in zip(names, values) if not _is_scalar(v)}
    if len(set(lengths.values())) > 1:
        desc = ", ".join(f"`{n}` {k}" for n, k in lengths.items())
        raise ValueError(f"points: columns of different lengths ({desc}): give one value a point")
    rows = next(iter(lengths.values()), 1)
    columns = []
    for n, v in zip(names, values):
        if _is_scalar(v):
            number = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
            v = np.full(rows, v, dtype=np.float64 if number else object)
        elif _is_pandas(v) and hasattr(v, "to_numpy"):
            v = v.to_numpy()
        columns.append(_column(n, v))
    return pa.table(dict(zip(names, columns)))


def _from_rows(points: Sequence[Mapping[Any, Any]]) -> pa.Table:
    """A list of dicts (Optuna's ``trial.params``, a JSON log): a point each, every row naming
    the same parameters."""
    names = _checked_names(list(points[0].keys()))
    for row, p in enumerate(points):
        if not isinstance(p, Mapping):
            raise TypeError(f"points: row {row} is a {type(p).__name__}, not a mapping like the rows before it")
        if set(p.keys()) != set(names):
            extra = sorted(map(str, set(p.keys()) - set(names)))
            lost = sorted(set(names) - set(p.keys()))
            what = f"has no `{lost[0]}`" if lost else f"has `{extra[0]}`, which row 0 has not"
            raise ValueError(f"points: row {row} {what} (every row names the same parameters)")
    return pa.table({n: _column(n, np.array([p[n] for p in points], dtype=object)) for n in names})


def as_points(points: Any, columns: Optional[Sequence[str]] = None) -> Tuple[List[str], np.ndarray]:
    """``points`` (module docs) as (names, float64 rows)."""
    if isinstance(points, np.ndarray):
        return _from_array(points, columns)
    if isinstance(points, Mapping):
        table = _from_mapping(points)
        return _from_arrow(table if columns is None else _named(table, columns))
    if (
        isinstance(points, (list, tuple))
        and points
        and all(isinstance(p, Mapping) for p in points[:1])
    ):
        table = _from_rows(points)
        return _from_arrow(table if columns is None else _named(table, columns))
    table = _as_table(points)
    if table is not None:
        return _from_arrow(table if columns is None else _named(table, columns))
    if columns is not None:
        return _from_array(np.asarray(points), columns)
    raise TypeError(
        f"points: a {type(points).__name__} is not a table of parameter columns (give a "
        "pyarrow.Table, a DataFrame or Series, a mapping of names to sequences, a list of "
        "dicts, or an array and columns=)"
    )
