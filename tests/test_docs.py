"""The README and the docs site: generated results are included, never pasted, and the site
builds without a broken link or reference."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
HEADLINE = ROOT / "docs" / "benchmark" / "headline.md"

# generated folder -> the command that writes it (named in the folder's README.md)
GENERATED = {
    "docs/benchmark": "python -m studies.benchmark --out docs/benchmark",
    "docs/validation": "python -m studies.validate --out docs/validation",
    "docs/reproduce": "python -m studies.reproduce --out docs/reproduce",
    "docs/follower3d": "python -m studies.follower3d --out docs/follower3d",
    "docs/animation": "python -m studies.animate --out docs/animation",
    "studies/limit/data": "python -m studies.limit --out studies/limit/data",
}


def _sync_readme():
    spec = importlib.util.spec_from_file_location("sync_readme", ROOT / "scripts/sync_readme.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_headline_is_the_benchmarks_file():
    block = _sync_readme().readme_block(README.read_text())
    assert block == HEADLINE.read_text(), (
        "README.md's headline block differs from docs/benchmark/headline.md: "
        "run python scripts/sync_readme.py"
    )


def test_sync_readme_replaces_only_the_block():
    sync = _sync_readme()
    text = "intro\n<!-- headline:start -->\nold\n<!-- headline:end -->\nrest\n"
    new = sync.synced(text, "| a |\n|---|\n")
    assert new == "intro\n<!-- headline:start -->\n| a |\n|---|\n<!-- headline:end -->\nrest\n"
    assert sync.synced(new, "| a |\n|---|\n") == new
    with pytest.raises(ValueError):
        sync.synced("no markers\n", "| a |\n")


def test_readme_is_short_and_starts_with_what_a_user_needs():
    text = README.read_text()
    assert len(text.encode()) <= 15_000
    lines = text.splitlines()
    assert sum(line.startswith("|") for line in lines) <= 30
    first = "\n".join(lines[:80])
    for needle in ("pip install", "gym.make(", "![", "SphereRoll-v0"):
        assert needle in first, needle
    assert "@software{" in text and "@misc{" in text  # BibTeX for the software and the paper
    image = re.search(r"!\[[^\]]*\]\(([^)]+)\)", first).group(1)
    assert (ROOT / image).is_file(), image


def test_readme_setup_commands_are_those_ci_runs():
    text = README.read_text()
    ci = (ROOT / ".ci/run").read_text()
    main_job = 'pip install torch==2.13.0 && pip install -e ".[all]" && python -m studies.benchmark'
    assert main_job in text
    assert ". .venv/bin/activate && python -m pytest -q" in text
    assert "pip install -q torch==2.13.0" in ci and 'pip install -q -e ".[all]"' in ci


def test_readme_links_exist():
    text = README.read_text()
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if "://" not in target:
            assert (ROOT / target).exists(), target


@pytest.mark.parametrize("folder", sorted(GENERATED))
def test_generated_folders_name_their_command(folder):
    readme = ROOT / folder / "README.md"
    assert readme.is_file(), f"{folder} has no README.md naming the command that writes it"
    assert GENERATED[folder] in readme.read_text()


def test_docs_include_generated_tables_instead_of_pasting_them():
    """No page outside the generated folders repeats a row of a generated table."""
    generated_rows = set()
    for folder in GENERATED:
        for path in (ROOT / folder).glob("*.md"):
            generated_rows.update(
                line.strip()
                for line in path.read_text().splitlines()
                if line.startswith("| SphereRoll") or line.startswith("| Follower3D")
            )
    pages = [README, *(ROOT / "docs").glob("*.md")]
    for sub in ("guide", "background", "api"):
        pages += (ROOT / "docs" / sub).glob("*.md")
    for page in pages:
        pasted = [line for line in page.read_text().splitlines() if line.strip() in generated_rows]
        if page == README:  # the headline block is synced, not pasted
            headline = set(HEADLINE.read_text().splitlines())
            pasted = [line for line in pasted if line not in headline]
        assert not pasted, f"{page.relative_to(ROOT)} pastes generated rows: {pasted[:2]}"


@pytest.mark.slow
def test_mkdocs_build_is_strict_clean(tmp_path):
    for module in ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(module.split(".")[0]) is None:
            pytest.skip(f"{module} is not installed (pip install -e '.[docs]')")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for page in ("index.html", "api/sphere_env/index.html", "results/index.html"):
        assert (tmp_path / page).is_file(), page
    api = (tmp_path / "api/baselines/index.html").read_text()
    assert 'id="baselines.PathFollower3D"' in api and 'id="baselines.optimal_tracking"' in api
    assert 'id="sphere_env.EnvConfig"' in (tmp_path / "api/sphere_env/index.html").read_text()
    assert 'id="agents.load_pretrained"' in (tmp_path / "api/agents/index.html").read_text()


def _table_rows(text: str) -> list[tuple[str, ...]]:
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("|") and not set(line) <= set("|-: "):
            cells = line.strip("|").split("|")
            rows.append(tuple(cell.strip().replace("``", "`") for cell in cells))
    return rows


def test_observation_table_matches_the_env_docstring():
    import sphere_env

    doc = sphere_env.SphereRollEnv.__doc__
    doc_table = doc[doc.index("## Observation Space") : doc.index("## Rewards")]
    page = (ROOT / "docs/guide/environments.md").read_text()
    page_table = page[page.index("## Observation") : page.index("**Action**")]
    assert _table_rows(page_table) == _table_rows(doc_table)
