"""fre against its peers, on the same grid, in the same run:

    python3 benches/peers/bench.py [--fre target/release/fre] [--sizes 10000,100000]
                                   [--numpy-max 10000] [--out results/peers/peers.json]

Runs `fre bench` on the baseline grid (cpu-f32 and cpu-f64 on the SIMD path this process picks),
which also writes the grid (`--write-grid`), then the Numba and NumPy peers on the same
instances, and prints one table of instance-steps per second with each rate's ratio to Numba's,
and the load average before and after; writes the figures as JSON (--out: with fre's provenance
and the peers' versions) and the table as Markdown beside it (.md). NumPy is timed only up to
--numpy-max instances (it takes minutes beyond)."""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from model import load_grid  # noqa: E402
from run import peer, timed  # noqa: E402


def peer_versions():
    """The Python, NumPy and Numba the peers ran on."""
    import numba
    import numpy
    return {"python": sys.version.split()[0], "numpy": numpy.__version__,
            "numba": numba.__version__}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fre", default="target/release/fre")
    ap.add_argument("--sizes", default="10000,100000")
    ap.add_argument("--numpy-max", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", default="results/peers/peers.json")
    a = ap.parse_args()
    sizes = [int(s) for s in a.sizes.split(",")]
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        grid_file = Path(tmp) / "grid.json"
        subprocess.run(
            [a.fre, "bench", "--sizes", a.sizes, "--cpu", "f32,f64", "--gpu", "no",
             "--repeat", str(a.repeat), "--write-grid", str(grid_file),
             "--out", str(Path(tmp) / "bench")],
            check=True,
        )
        fre = json.loads((Path(tmp) / "bench" / "bench.json").read_text())
        rows = [
            {"implementation": f'fre {p["backend"]} ({p["simd"]})', "instances": p["instances"],
             "rate": p["instance_steps_per_second"]}
            for p in fre["points"]
        ]
        for name in ["numba", "numpy"]:
            module = peer(name)
            for n in sizes:
                if name == "numpy" and n > a.numpy_max:
                    continue
                table, chambers, n_steps = load_grid(grid_file, n)
                best = min(timed(module, table, chambers, n_steps)[1] for _ in range(a.repeat))
                rows.append({"implementation": f"{name} f64", "instances": n,
                             "rate": n * n_steps / best})
                print(f"{name}: {n} instances in {best:.3f} s", flush=True)
    load_after = os.getloadavg()
    numba = {r["instances"]: r["rate"] for r in rows if r["implementation"] == "numba f64"}
    commit = fre["provenance"].get("git_commit") or "an unknown commit"
    lines = [
        f"baseline grid, {fre['points'][0]['steps']} steps; fre at {commit}; "
        f"CPU: {fre['cpu_model']}, {fre['cpu_threads']} threads; "
        f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after; instance-steps/s",
        "",
        "| implementation | " + " | ".join(f"{n:,} instances" for n in sizes) + " |",
        "|---|" + "---|" * len(sizes),
    ]
    for impl in dict.fromkeys(r["implementation"] for r in rows):
        cells = []
        for n in sizes:
            r = next((r for r in rows if r["implementation"] == impl and r["instances"] == n), None)
            cells.append("–" if r is None else f'{r["rate"]:.3g} ({r["rate"] / numba[n]:.2f}× Numba)')
        lines.append(f"| {impl} | " + " | ".join(cells) + " |")
    print("\n" + "\n".join(lines))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).with_suffix(".md").write_text("\n".join(lines) + "\n")
    Path(a.out).write_text(json.dumps({
        "cpu_model": fre["cpu_model"], "cpu_threads": fre["cpu_threads"],
        "steps": fre["points"][0]["steps"], "load_average_before": load_before[0],
        "load_average_after": load_after[0], "measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "rows": rows,
        # Where fre's figures came from (its build, commit and SIMD path), and the peers' stack.
        "fre_provenance": fre["provenance"],
        "peer_versions": peer_versions(),
    }, indent=2))
    print(f"\nwrote {a.out}")


if __name__ == "__main__":
    main()
