"""The reproduction script end to end, on shortened episodes (the full run takes ~30 s)."""

from __future__ import annotations

import csv
import dataclasses

import pytest

from studies import reproduce

pytest.importorskip("matplotlib")


@pytest.mark.slow
def test_reproduce_writes_figures_and_tables(tmp_path, monkeypatch):
    full = reproduce.build_cases()
    keys = {c.key for c in full}
    # every figure of Section V and the v1 comparison has its runs
    assert {"v0_step_pd_kp1_kv1", "v0_step_pd_kp1_kv0.8", "v0_step_fuzzy"} <= keys
    periods = (0.001, 0.1, 0.15)
    assert {f"v0_circle_rest_{n}_{p:g}" for n in ("pd", "fuzzy") for p in periods} <= keys
    assert {f"v1_step2d_lqr_{p:g}" for p in (0.01, 0.1, 0.15)} <= keys
    short = [dataclasses.replace(c, episode_time=0.3) for c in full]
    monkeypatch.setattr(reproduce, "build_cases", lambda: short)
    assert reproduce.main(["--out", str(tmp_path), "--no-progress"]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 16 and "fig04_radius_of_curvature.png" in pngs
    assert {f"fig{n}" for n in range(14, 20)} <= {p[:5] for p in pngs}
    with open(tmp_path / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["case"] for r in rows] == [c.key for c in short]
    text = (tmp_path / "metrics.md").read_text()
    assert "## Claims and acceptance" in text and "SphereRoll-v1" in text
