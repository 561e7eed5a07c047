"""Writing the benchmark's results into a folder."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from agents import available
from baselines.lqr import TUNED_WEIGHTS
from baselines.tuned import tuned_tables

from ..common import reports
from . import seeds, verdict
from .config import CONDITIONS, Config
from .limits import optimal_markdown, optimal_rows
from .tables import best_by_family, headline_markdown, markdown_table


def write_outputs(
    out: Path,
    cfg: Config,
    rows,
    summary,
    traces,
    seed_study=((), ()),
    limits=None,
    verdict_rows=(),
    verdict_summary=None,
) -> None:
    """Write the results; no wall-clock fields, so the same run gives the same files."""
    out.mkdir(parents=True, exist_ok=True)
    if verdict_rows:
        conditions = ("nominal", *cfg.conditions)
        if verdict_summary is None:
            verdict_summary = verdict.summarize(list(verdict_rows))
        reports.write_json(out / "verdict.json", {"summary": verdict_summary})
        reports.write_csv(out / "verdict_runs.csv", list(verdict_rows))
        text = verdict.markdown(verdict_summary, cfg.seed_episodes, conditions)
        (out / "verdict.md").write_text(text)
        if cfg.plots:
            from .plots import plot_profiles

            fig = plot_profiles(verdict.profiles(list(verdict_rows)), conditions)
            if fig is not None:
                fig.savefig(out / "verdict_profiles.png", dpi=90)
    seed_rows, seed_summary = seed_study
    if seed_summary:
        reports.write_json(out / "seeds.json", {"summary": seed_summary, "rows": seed_rows})
        (out / "seeds.md").write_text(seeds.markdown(seed_summary, cfg.seed_episodes))
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in rows[0], k))
    reports.write_csv(out / "results.csv", rows, keys)
    reports.write_csv(out / "summary.csv", summary)
    agents_info = [
        {"algo": a, "env_id": e, "control_dt": dt} for a, e, dt in available(cfg.pretrained_dir)
    ]
    reports.write_json(
        out / "results.json",
        {
            "config": dataclasses.asdict(cfg),
            "conditions": CONDITIONS,
            "tuned": tuned_tables(),
            "lqr_circle": TUNED_WEIGHTS,
            "pretrained": agents_info,
            "best_on_paper_circle": best_by_family(summary),
            "summary": summary,
            "rows": rows,
        },
    )
    (out / "paper_circle_table.md").write_text(markdown_table(summary, cfg.policies) + "\n")
    headline = headline_markdown(summary)
    if verdict_rows:
        conditions = ("nominal", *cfg.conditions)
        if verdict_summary is None:
            verdict_summary = verdict.summarize(list(verdict_rows))
        headline += "\n\nOn the test tasks (IQM of the RMS error, 95 % intervals):\n\n"
        headline += verdict.sentences(verdict_summary, conditions)
    (out / "headline.md").write_text(headline + "\n")
    if limits is None:
        limits = optimal_rows(cfg, summary)
    if limits:
        reports.write_json(out / "optimal.json", limits)
        (out / "optimal_table.md").write_text(optimal_markdown(limits, cfg.policies) + "\n")
    if cfg.plots:
        from .plots import plot_all

        plot_all(out, cfg, summary, traces)
