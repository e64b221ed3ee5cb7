"""Types of ``fre._fre``, the extension module under the package (python/src/lib.rs): what the
package's functions call. Every record table comes back as a ``RecordStream`` (the Arrow
PyCapsule stream interface), which ``pyarrow.table`` imports without a copy."""

from typing import Any, Callable, List, Optional, Tuple

__version__: str

class RecordStream:
    def __arrow_c_stream__(self, requested_schema: Optional[Any] = None) -> Any: ...

def run(
    set: List[str],
    scenario: Optional[str] = None,
    backend: str = "cpu",
    precision: Optional[str] = None,
    trace_every: Optional[int] = None,
) -> Tuple[RecordStream, Optional[str]]: ...
def sweep(
    scenario: str,
    set: List[str],
    backend: str = "cpu",
    precision: Optional[str] = None,
    out: Optional[str] = None,
    format: str = "csv",
    progress: Optional[Callable[[int, int], Any]] = None,
) -> RecordStream: ...
def evaluate(
    names: List[str],
    values: bytes,
    scenario: Optional[str] = None,
    set: List[str] = ...,
    backend: str = "cpu",
    precision: Optional[str] = None,
    origin: str = "points",
    progress: Optional[Callable[[int, int], Any]] = None,
) -> RecordStream: ...
def cli(args: List[str]) -> int: ...
def params_json() -> str: ...
def sweep_json(scenario: str, set: List[str] = ...) -> str: ...
def base_json(scenario: Optional[str] = None, set: List[str] = ...) -> str: ...
def effort_column(scenario: Optional[str], varied: List[str], set: List[str] = ...) -> str: ...
def record_columns() -> List[str]: ...
