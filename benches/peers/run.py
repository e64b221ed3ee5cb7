"""Runs one peer on a grid file and writes its records as CSV (the columns of model.COLUMNS):

    python3 benches/peers/run.py numba|numpy GRID.json OUT.csv [--limit N]

Prints the seconds the integration took (compilation excluded: the Numba peer is compiled on a
one-instance grid first)."""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from model import load_grid, write_csv  # noqa: E402


def peer(name):
    if name == "numba":
        import numba_peer as module
    elif name == "numpy":
        import numpy_peer as module
    else:
        raise SystemExit(f"unknown peer {name!r}: numba or numpy")
    return module


def timed(module, table, chambers, n_steps):
    """(records, seconds) of one run, after a warm-up that compiles what needs compiling."""
    module.simulate(table[:1], chambers[:1], 2)
    t0 = time.perf_counter()
    records = module.simulate(table, chambers, n_steps)
    return records, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("peer")
    ap.add_argument("grid")
    ap.add_argument("out")
    ap.add_argument("--limit", type=int)
    a = ap.parse_args()
    table, chambers, n_steps = load_grid(a.grid, a.limit)
    records, seconds = timed(peer(a.peer), table, chambers, n_steps)
    write_csv(a.out, records)
    print(f"{a.peer}: {len(table)} instances x {n_steps} steps in {seconds:.3f} s")


if __name__ == "__main__":
    main()
