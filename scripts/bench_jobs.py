"""Speed-up of the benchmark with worker processes: ``python scripts/bench_jobs.py``.

Runs ``python -m studies.benchmark`` on one grid (default: SphereRoll-v1 and SphereRoll3D-v1
at 0.1 s, decoupled and 3D envs) with ``--jobs 1``, ``2`` and every core, in that order, and
checks that every run writes the same ``results.csv`` as ``--jobs 1``. The wall times come
from the same session, one run after another, so their ratios are what the machine gave at
that moment. Writes a markdown table to ``--out`` (default ``docs/speed/jobs.md``).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from studies.common.reports import markdown_grid

GRID = ["--envs", "SphereRoll-v1", "SphereRoll3D-v1", "--control-dts", "0.1"]


def run(jobs: int, out: Path, grid: list[str]) -> float:
    """Wall time (s) of one benchmark run with ``jobs`` worker processes."""
    cmd = [sys.executable, "-m", "studies.benchmark", *grid, "--jobs", str(jobs)]
    cmd += ["--no-progress", "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="docs/speed/jobs.md", help="markdown table to write")
    parser.add_argument("--grid", nargs=argparse.REMAINDER, help="benchmark arguments")
    ns = parser.parse_args(argv)
    grid = ns.grid or GRID
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    counts = sorted({1, 2, cores})
    rows, reference = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for jobs in counts:
            out = Path(tmp) / f"jobs{jobs}"
            wall = run(jobs, out, grid)
            results = (out / "results.csv").read_bytes()
            reference = reference or results
            rows.append((jobs, wall, results == reference))
            print(f"--jobs {jobs}: {wall:.1f} s, results.csv identical: {results == reference}")
    base = rows[0][1]
    lines = [
        "# Benchmark speed-up with worker processes",
        "",
        f"Written by `python scripts/bench_jobs.py` on a {cores}-core {platform.machine()} "
        f"machine: `python -m studies.benchmark {' '.join(grid)} --jobs N`, one run after "
        "another in the same session.",
        "",
        markdown_grid(
            ["--jobs", "wall time (s)", "speed-up", "results.csv as with --jobs 1"],
            (
                [str(j), f"{w:.1f}", f"{base / w:.2f}x", "yes" if same else "NO"]
                for j, w, same in rows
            ),
        ),
    ]
    Path(ns.out).parent.mkdir(parents=True, exist_ok=True)
    Path(ns.out).write_text("\n".join(lines) + "\n")
    return 0 if all(same for *_, same in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
