"""fre runs with the GIL released (another Python thread keeps running), and Ctrl-C stops it
cleanly: ``KeyboardInterrupt`` within a batch of instances, whether it comes while the points
are checked or while they run, long before the run would have ended, with no output folder
half-written; and so under load, every core kept busy by other processes."""

import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import fre

# 4 × 4096 points of a 20 s run each: several seconds on two cores, in chunks of 4096.
POINTS = {"kp": np.linspace(0.2, 1.8, 4 * 4096), "kd": np.full(4 * 4096, 0.15)}
BASE = {"t_end": 20.0}


def ticking(call):
    """``call()``'s result, how many times another thread ticked (a tick a millisecond when it
    may run) while it ran, and how long it ran, s."""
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
        result = call()
    finally:
        done.set()
        t.join()
    return result, ticks, time.perf_counter() - t0


def test_the_gil_is_released_while_fre_runs():
    _, ticks, seconds = ticking(
        lambda: fre.evaluate({k: v[:4096] for k, v in POINTS.items()}, base=BASE)
    )
    # Held, the GIL would stop the counter for the whole run; released, it ticks about once a
    # millisecond throughout (a tenth of that leaves room for a loaded machine).
    assert seconds > 0.2, "the run is long enough to tell"
    assert ticks > 100 * seconds, (ticks, seconds)


def test_the_gil_is_released_while_a_million_points_are_checked():
    """Issue 37, item 4: the GIL was held while points were validated (about 1.5 µs a point).
    A million points of an 8-step run: the call is mostly their checks, and another thread
    keeps ticking through it."""
    n = 1_000_000
    points = {"kp": np.linspace(0.2, 1.8, n), "kd": np.full(n, 0.15)}
    table, ticks, seconds = ticking(lambda: fre.evaluate(points, base={"t_end": 0.008}))
    assert table.num_rows == n
    assert seconds > 0.2, "the call is long enough to tell"
    assert ticks > 100 * seconds, (ticks, seconds)


def test_the_memory_check_comes_before_the_points_checks(monkeypatch):
    """Issue 37, item 4: the memory check ran after validation. With the last point bad and
    the table too large, the memory error is the one raised."""
    monkeypatch.setenv("FRE_MEMORY_LIMIT", "4M")
    kp = np.full(200_000, 0.8)
    kp[-1] = np.nan
    with pytest.raises(ValueError, match="200000 instances' records .* would take"):
        fre.evaluate({"kp": kp}, base={"t_end": 1.0})
    monkeypatch.delenv("FRE_MEMORY_LIMIT")
    with pytest.raises(ValueError, match="row 199999, column `kp`"):
        fre.evaluate({"kp": kp}, base={"t_end": 1.0})


@pytest.fixture
def busy_cores():
    """Every core kept busy by another process for the test's length: the load the other test
    suites put on CI's machine, under which a signal must still be honoured."""
    hogs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        for _ in range(os.cpu_count() or 2)
    ]
    yield
    for h in hogs:
        h.kill()
        h.wait()


# A signal is honoured between batches of instances (a few milliseconds each here) after a poll
# of at most 50 ms, whether it comes while the points are checked or while they run: well under
# a second even with every core taken by another process. One chunk of the command's records
# (65 536 runs of 4 s) takes about 10 s unloaded on this project's 2-core machine and twice that
# under this load, so a bound of 3 s proves the interrupt stops the work inside a chunk, not at
# its end, and is far from what a slow machine needs to honour it.
BOUND_S = 3.0

CTRL_C = """
import os, signal, sys, threading, time
import numpy as np
import fre
# Python's own Ctrl-C handler, as at a terminal: a parent that ignores SIGINT (a background
# job of a non-interactive shell) leaves Python without one, and then no Ctrl-C reaches it.
signal.signal(signal.SIGINT, signal.default_int_handler)
{prepare}
sent = []
def ctrl_c():
    sent.append(time.perf_counter())
    os.kill(os.getpid(), signal.SIGINT)
threading.Timer({delay}, ctrl_c).start()
t0 = time.perf_counter()
try:
    {call}
except KeyboardInterrupt:
    print("interrupted after", time.perf_counter() - sent[0])
    sys.exit(0)
print("not interrupted after", time.perf_counter() - t0, "s;", "sent" if sent else "not sent")
sys.exit(1)
"""


@pytest.mark.parametrize(
    "when", ["while its points are checked", "as a sweep starts", "between a sweep's chunks"]
)
def test_ctrl_c_interrupts_cleanly_under_load(tmp_path, busy_cores, when):
    env = dict(os.environ)
    if when == "while its points are checked":
        # 4 million points, made before the clock starts and handed over without a copy in
        # Python (a float64 array and columns=): fre's own check of them takes seconds, with
        # the GIL released, so the signal lands inside fre, not in Python's own code.
        prepare = "X = np.linspace(0.2, 1.8, 4_000_000)[:, None]"
        call = "fre.evaluate(X, columns=['kp'], base={'t_end': 4.0})"
        delay = 0.3
    elif when == "as a sweep starts":
        # A million grid points: the signal lands while they are checked or in the first
        # chunk of 65 536 runs (about 10 s of work): either way it is honoured at once.
        prepare = ""
        call = f"fre.sweep({str(fre_scenario(tmp_path, 1024))!r}, out={str(tmp_path / 'out')!r})"
        delay = 1.0
    else:
        # Chunks of 4096 runs (half a second each): some are journaled before the signal.
        env["FRE_SWEEP_CHUNK"] = "4096"
        prepare = ""
        call = f"fre.sweep({str(fre_scenario(tmp_path, 256))!r}, out={str(tmp_path / 'out')!r})"
        delay = 3.0
    script = CTRL_C.format(prepare=prepare, delay=delay, call=call)
    p = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=600, env=env
    )
    assert p.returncode == 0, p.stdout + p.stderr
    after = float(p.stdout.split()[-1])
    assert after < BOUND_S, f"Ctrl-C {when} honoured only after {after:.2f} s"
    assert not (tmp_path / "out").exists(), "nothing half-written"
    if when == "between a sweep's chunks":
        journal = tmp_path / "out.journal"
        assert journal.is_dir(), "the journal stays for --resume"
        assert len(list(journal.iterdir())) >= 2, "a header and at least one chunk journaled"


def fre_scenario(tmp_path, side):
    """A sweep of side × side points of 4 s each, kp × kd."""
    path = tmp_path / "long.json"
    path.write_text(
        '{"name": "long", "extends": "%s", "base": {"t_end": 4.0},'
        ' "sweep": {"axes": [{"param": "kp", "linear": {"from": 0.2, "to": 1.8, "count": %d}},'
        ' {"param": "kd", "linear": {"from": 0.0, "to": 0.35, "count": %d}}]}}'
        % (fre_repo() / "scenarios" / "baseline.json", side, side)
    )
    return path


def fre_repo():
    from conftest import REPO

    return REPO


FORKED = textwrap.dedent(
    """
    import multiprocessing as mp
    import fre

    def work(i):
        # Enough points to fill many batches: a single batch runs on the calling thread.
        kp = [0.5 + 0.001 * k + 0.1 * i for k in range(1000)]
        return fre.evaluate({"kp": kp}, set={"t_end": 0.5}).column("e_em_J").to_pylist()

    if __name__ == "__main__":
        # The parent runs fre first: its rayon pool's threads exist in the parent only.
        parent = [work(i) for i in range(2)]
        with mp.get_context("fork").Pool(2) as pool:
            children = pool.map_async(work, range(2)).get(timeout=60)
        assert children == parent
        print("forked children ran:", len(children[0]), "records each")
    """
)


def test_a_child_forked_after_fre_ran_runs_fre(tmp_path):
    """Issue 37: after any fre call in the parent, ``multiprocessing``'s fork start method
    (the default on Linux up to Python 3.13) gave children that waited forever on the
    parent's thread pool. A forked child now runs fre in a pool of its own and gets the
    parent's records; the script's own timeout turns a hang into a failure."""
    script = tmp_path / "forked.py"
    script.write_text(FORKED)
    p = subprocess.run(
        [sys.executable, "-W", "ignore::DeprecationWarning", str(script)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert "forked children ran" in p.stdout, p.stdout
