"""The ``fre`` console script that ``pip install`` puts on the PATH: the ``fre`` command itself
(``fre run``, ``fre sweep``, ``fre eval``, …), run by the extension module, so that a package
install gives the command the README and the docs use, with the same flags, output and exit
status (0, or 1 for any error) as the binary ``cargo build`` makes."""

import sys

from . import _fre


def main() -> None:
    sys.exit(_fre.cli(sys.argv[1:]))
