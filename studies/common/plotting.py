"""Figures without pyplot: :class:`matplotlib.figure.Figure` needs no GUI backend, so nothing
here chooses one and the studies run the same on a desktop and on a headless machine."""

from __future__ import annotations

from pathlib import Path

__all__ = ["figure", "save", "cycle_colors"]


def figure(nrows: int = 1, ncols: int = 1, figsize=(6.0, 4.0), **subplot_kw):
    """A new ``Figure`` and its axes (as ``Figure.subplots`` returns them)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **subplot_kw)


def save(fig, path: str | Path, dpi: int = 110) -> Path:
    """Lay out ``fig`` (``tight_layout``) and write it to ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return Path(path)


def cycle_colors() -> list[str]:
    """Matplotlib's default colour cycle."""
    import matplotlib

    return matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
