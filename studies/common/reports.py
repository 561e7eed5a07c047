"""Writing study results: CSV files, markdown tables and JSON, one way for every study."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "fmt_fixed",
    "fmt_mm",
    "fmt_sig",
    "markdown_grid",
    "markdown_table",
    "write_csv",
    "write_json",
]


def write_csv(
    path: str | Path,
    rows: Sequence[Mapping],
    columns: Sequence[str] | None = None,
    fmt: Callable[[Any], Any] | None = None,
) -> Path:
    """``rows`` as CSV; ``columns`` default to the first row's keys (others are dropped)."""
    columns = list(rows[0]) if columns is None else list(columns)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow(row if fmt is None else {k: fmt(row.get(k, "")) for k in columns})
    return Path(path)


def fmt_sig(value) -> str:
    """Three significant digits, scientific notation for very small or large values."""
    if isinstance(value, str):
        return value
    if value == 0.0:
        return "0"
    if abs(value) < 1e-3 or abs(value) >= 1e4:
        return f"{value:.1e}"
    return f"{value:.3g}"


def fmt_mm(value: float) -> str:
    """A length in m as mm with one decimal, or in m (3 significant digits) from 1 m on."""
    if not math.isfinite(value):
        return "nan"
    mm = 1000.0 * value
    return f"{mm:.1f}" if mm < 1000 else f"{value:.3g} m"


def fmt_fixed(value, digits: int = 3) -> str:
    """``digits`` decimals, scientific notation out of range, ``-`` for NaN."""
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if value != 0 and (abs(value) < 10**-digits or abs(value) >= 1e4):
            return f"{value:.2e}"
        return f"{value:.{digits}f}"
    return str(value)


def markdown_grid(header: Sequence[str], body: Iterable[Sequence[str]]) -> str:
    """A markdown table of ready cells: the one writer of every study's tables.

    ``header`` and each row of ``body`` are strings, one per column; an empty cell is drawn as
    a single space (``| | a |``).
    """

    def line(cells) -> str:
        return "|" + "|".join(f" {c} " if c != "" else " " for c in cells) + "|"

    lines = [line(header), "|" + "|".join("---" for _ in header) + "|"]
    lines += [line(cells) for cells in body]
    return "\n".join(lines)


def markdown_table(
    rows: Sequence[Mapping],
    columns: Mapping[str, str],
    fmt: Callable[[str, Any], str] | None = None,
) -> str:
    """A markdown table of ``rows``; ``columns`` maps keys to headers, ``fmt(key, value)``."""
    fmt = fmt or (lambda _key, value: fmt_sig(value))
    body = ([fmt(key, row[key]) for key in columns] for row in rows)
    return markdown_grid(list(columns.values()), body)


def _json_default(value):
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    raise TypeError(f"not JSON serializable: {type(value)!r}")


def write_json(path: str | Path, doc) -> Path:
    """``doc`` as indented JSON (NumPy scalars as plain numbers)."""
    Path(path).write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")
    return Path(path)
