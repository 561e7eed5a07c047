"""The benchmark's tables: on the console (rich) and as markdown."""

from __future__ import annotations

from collections import defaultdict

from ..common import reports
from ..common.policies import CLASSICAL, LEARNED, TEST_TUNED
from .limits import ratio_cells


def best_by_family(summary: list[dict], task: str = "paper_circle") -> list[dict]:
    """Per (env, control_dt): the best classical (tuned on training tasks or not tuned) and the
    best learned policy on ``task``."""
    cells: dict[tuple, dict] = defaultdict(dict)
    for s in summary:
        if s["task"] == task and s["condition"] == "nominal":
            cells[(s["env"], s["control_dt"])][s["policy"]] = s["rms_error_mean"]
    out = []
    for (env_id, dt), by_policy in cells.items():
        classical = {p: v for p, v in by_policy.items() if p in CLASSICAL and p not in TEST_TUNED}
        learned = {p: v for p, v in by_policy.items() if p in LEARNED}
        entry = {"env": env_id, "control_dt": dt}
        for fam, d in (("classical", classical), ("learned", learned)):
            if d:
                best = min(d, key=d.get)
                entry[f"best_{fam}"] = best
                entry[f"best_{fam}_rms"] = d[best]
        out.append(entry)
    return out


def headline_markdown(summary: list[dict]) -> str:
    """The headline: per decoupled env and period with agents, the best classical and the best
    learned policy on the paper circle (nominal plant), and their ratio."""
    body = []
    for e in best_by_family(summary):
        if (
            "best_learned" not in e
            or "best_classical" not in e
            or e["env"].startswith("SphereRoll3D")
        ):
            continue
        ratio = e["best_learned_rms"] / e["best_classical_rms"]
        body.append(
            [
                e["env"],
                f"{e['control_dt']:g}",
                f"{e['best_classical']} {reports.fmt_mm(e['best_classical_rms'])}",
                f"{e['best_learned']} {reports.fmt_mm(e['best_learned_rms'])}",
                f"{ratio:.2f}x",
            ]
        )
    header = [
        "env",
        "control_dt (s)",
        "best classical (mm)",
        "best learned (mm)",
        "learned / classical",
    ]
    return reports.markdown_grid(header, body)


def table_rows(summary: list[dict], policies, condition_filter=None):
    """Rows ``(env, dt, task, condition, cells...)`` of mean RMS in mm per policy."""
    cells: dict[tuple, dict] = defaultdict(dict)
    for s in summary:
        if condition_filter is not None and not condition_filter(s["condition"]):
            continue
        mark = "*" if s["failed"] else ""
        cells[(s["env"], s["control_dt"], s["task"], s["condition"])][s["policy"]] = (
            reports.fmt_mm(s["rms_error_mean"]) + mark
        )
    return [(*key, *(cells[key].get(p, "-") for p in policies)) for key in cells]


def short_env(env_id: str) -> str:
    return env_id.replace("SphereRoll", "").lstrip("-")


def print_tables(summary: list[dict], policies) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(120, Console().width))
    for title, filt in (
        ("nominal", lambda c: c == "nominal"),
        ("robustness", lambda c: c != "nominal"),
    ):
        rows = table_rows(summary, policies, filt)
        if not rows:
            continue
        table = Table(title=f"RMS tracking error, mm, mean over seeds ({title}; * = a run failed)")
        for col in ("env", "dt s", "task", "condition", *policies):
            table.add_column(col, justify="right" if col in policies else "left", no_wrap=True)
        for env_id, dt, *rest in rows:
            table.add_row(short_env(env_id), f"{dt:g}", *map(str, rest))
        console.print(table)


def print_optimal(rows: list[dict], policies) -> None:
    from rich.console import Console
    from rich.table import Table

    if not rows:
        return
    table = Table(title="RMS error as a multiple of the optimal open-loop tracking (nominal)")
    for col in ("env", "dt s", "task", "optimal mm", *policies):
        table.add_column(col, justify="left" if col in ("env", "task") else "right")
    for r in rows:
        cells = ratio_cells(r, policies)
        table.add_row(
            short_env(r["env"]),
            f"{r['control_dt']:g}",
            r["task"],
            f"{1000 * r['optimal_rms']:.2f}",
            *cells,
        )
    Console(width=max(120, Console().width)).print(table)


def markdown_table(summary: list[dict], policies, task="paper_circle") -> str:
    """Markdown table of mean RMS (mm) on ``task``, nominal plant, one row per env and period."""
    body = (
        [row[0], f"{row[1]:g}", *row[4:]]
        for row in table_rows(summary, policies, lambda c: c == "nominal")
        if row[2] == task
    )
    return reports.markdown_grid(["env", "control_dt (s)", *policies], body)
