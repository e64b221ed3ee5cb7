"""Points in any of the forms a notebook holds them, as fre's Rust core takes them: the column
names and a C-contiguous float64 array of one row per point. A column that is not numeric is
refused here, naming it; the names and the values (unknown parameters, NaN, out of range) are
checked by fre itself, which names the column and the row."""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence, Tuple

import numpy as np
import pyarrow as pa


def _not_numeric(name: str, what: str) -> ValueError:
    return ValueError(
        f"points: column `{name}`: {what} is not a number type (a parameter column holds numbers)"
    )


def _from_arrow(table: pa.Table) -> Tuple[list, np.ndarray]:
    names = list(table.column_names)
    columns = []
    for name in names:
        col = table.column(name)
        t = col.type
        if not (pa.types.is_integer(t) or pa.types.is_floating(t)):
            raise _not_numeric(name, f"Arrow type {t}")
        if col.null_count:
            row = next(i for i, v in enumerate(col.is_null().to_pylist()) if v)
            raise ValueError(f"points: row {row}, column `{name}`: null (no value)")
        columns.append(col.to_numpy().astype(np.float64))
    values = np.column_stack(columns) if columns else np.empty((table.num_rows, 0))
    return names, np.ascontiguousarray(values, dtype=np.float64)


def _from_array(array: np.ndarray, columns: Optional[Sequence[str]]) -> Tuple[list, np.ndarray]:
    if array.dtype.names:
        if columns is not None:
            raise ValueError("points: a structured array names its columns: drop columns=")
        return _from_arrow(pa.table({n: array[n] for n in array.dtype.names}))
    if columns is None:
        raise ValueError("points: a plain array has no column names: give columns=[...]")
    if array.ndim != 2 or array.shape[1] != len(columns):
        raise ValueError(
            f"points: an array of shape {array.shape} for {len(columns)} columns: "
            "give one row per point and one column per name"
        )
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise _not_numeric(str(columns[0]), f"dtype {array.dtype}")
    return [str(c) for c in columns], np.ascontiguousarray(array, dtype=np.float64)


def _as_table(points: Any) -> Optional[pa.Table]:
    """``points`` as an Arrow table when it is a named table of columns (an Arrow table or
    batch, a pandas or polars DataFrame, anything speaking Arrow's stream interface), else
    None. A pandas index labels rows and is never a parameter column: a sorted, sampled or
    filtered frame keeps the labels of the rows it kept, so it is dropped, named or not."""
    if isinstance(points, pa.RecordBatch):
        return pa.Table.from_batches([points])
    if isinstance(points, pa.Table):
        return points
    if type(points).__module__.startswith("pandas") and hasattr(points, "columns"):
        return pa.Table.from_pandas(points, preserve_index=False)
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


def as_points(points: Any, columns: Optional[Sequence[str]] = None) -> Tuple[list, np.ndarray]:
    """``points`` (module docs) as (names, float64 rows)."""
    if isinstance(points, np.ndarray):
        return _from_array(points, columns)
    if isinstance(points, Mapping):
        try:
            table = pa.table({str(k): pa.array(np.asarray(v)) for k, v in points.items()})
        except (pa.ArrowInvalid, pa.ArrowTypeError, ValueError) as e:
            raise ValueError(f"points: {e}") from None
        return _from_arrow(table if columns is None else _named(table, columns))
    table = _as_table(points)
    if table is not None:
        return _from_arrow(table if columns is None else _named(table, columns))
    if columns is not None:
        return _from_array(np.asarray(points), columns)
    raise ValueError(
        f"points: a {type(points).__name__} is not a table of parameter columns (give a "
        "pyarrow.Table, a DataFrame, a mapping of names to sequences, or an array and columns=)"
    )
