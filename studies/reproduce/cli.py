"""The reproduction's command line: ``python -m studies.reproduce``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from sphere_env.cli import HelpFormatter

from ..common import reports
from .cases import build_cases, run_cases
from .report import COLUMNS, case_metrics, checks, fmt_csv, v1_observations, write_markdown


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m studies.reproduce",
        description="Reproduce the paper's Section V and the corrected-model comparison.",
    )
    parser.add_argument("--out", default="runs/reproduce", help="output directory")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-figures", action="store_true", help="metrics only")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    cases = build_cases()
    records = run_cases(cases, progress=not args.no_progress)
    rows = {c.key: case_metrics(c, records[c.key]) for c in cases}
    elapsed = time.perf_counter() - start
    reports.write_csv(out / "metrics.csv", [rows[c.key] for c in cases], COLUMNS, fmt_csv)
    write_markdown(cases, rows, out / "metrics.md", elapsed)
    if args.no_figures:
        figures = []
    else:
        from .figures import make_figures

        figures = make_figures(records, out)
    total = time.perf_counter() - start
    for text, ok, detail in checks(rows):
        print(f"[{'holds' if ok else 'DOES NOT HOLD'}] {text}: {detail}")
    for text, detail in v1_observations(rows):
        print(f"[v1] {text}: {detail}")
    print(f"wrote {len(figures)} figures, metrics.csv and metrics.md to {out} in {total:.0f} s")
    return 0
