"""fre runs with the GIL released (another Python thread keeps running), and Ctrl-C stops it
cleanly: ``KeyboardInterrupt`` within about a chunk, long before the run would have ended,
with no output folder half-written."""

import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import fre

# 4 × 4096 points of a 20 s run each: several seconds on two cores, in chunks of 4096.
POINTS = {"kp": np.linspace(0.2, 1.8, 4 * 4096), "kd": np.full(4 * 4096, 0.15)}
BASE = {"t_end": 20.0}


def test_the_gil_is_released_while_fre_runs():
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    try:
        fre.evaluate({k: v[:4096] for k, v in POINTS.items()}, base=BASE)
    finally:
        done.set()
        t.join()
    seconds = time.perf_counter() - t0
    # Held, the GIL would stop the counter for the whole run; released, it ticks about once a
    # millisecond throughout (a tenth of that leaves room for a loaded machine).
    assert seconds > 0.2, "the run is long enough to tell"
    assert ticks > 100 * seconds, (ticks, seconds)


def test_ctrl_c_interrupts_cleanly(tmp_path):
    script = textwrap.dedent(
        f"""
        import os, signal, threading, time, sys
        import numpy as np
        import fre
        threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        t0 = time.perf_counter()
        try:
            fre.sweep({str(fre_scenario(tmp_path))!r}, out={str(tmp_path / "out")!r})
        except KeyboardInterrupt:
            print("interrupted after", time.perf_counter() - t0)
            sys.exit(0)
        print("not interrupted")
        sys.exit(1)
        """
    )
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    after = float(p.stdout.split()[-1])
    assert after < 20, p.stdout
    assert not (tmp_path / "out").exists(), "nothing half-written"
    # The journal of the chunks done stays for --resume.
    assert (tmp_path / "out.journal").exists()


def fre_scenario(tmp_path):
    """A sweep long enough to interrupt: 1024 × 1024 points of 4 s each, a minute or more on two
    cores, in the command's chunks of 65 536."""
    path = tmp_path / "long.json"
    path.write_text(
        '{"name": "long", "extends": "%s", "base": {"t_end": 4.0},'
        ' "sweep": {"axes": [{"param": "kp", "linear": {"from": 0.2, "to": 1.8, "count": 1024}},'
        ' {"param": "kd", "linear": {"from": 0.0, "to": 0.35, "count": 1024}}]}}'
        % (fre_repo() / "scenarios" / "baseline.json")
    )
    return path


def fre_repo():
    from conftest import REPO

    return REPO
