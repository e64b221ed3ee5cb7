"""What the Python package's tests share: the repository, the `fre` binary the package is
held to (``FRE_BIN``, set by tests/python.rs to the one cargo built; else target/release/fre),
and a scratch folder per test."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FRE_BIN = os.environ.get("FRE_BIN") or str(REPO / "target" / "release" / "fre")


def fre_cli(*args, cwd=None, check=True):
    """Runs the `fre` binary; its completed process."""
    p = subprocess.run(
        [FRE_BIN, *map(str, args)], cwd=cwd, capture_output=True, text=True
    )
    if check and p.returncode != 0:
        raise AssertionError(f"fre {' '.join(map(str, args))} failed: {p.stderr}")
    return p


@pytest.fixture
def repo():
    return REPO
