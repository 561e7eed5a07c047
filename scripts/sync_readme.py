"""Copy the benchmark's headline table into the README, between its markers.

``python -m studies.benchmark --out docs/benchmark`` writes ``docs/benchmark/headline.md``;
this script puts that file, unchanged, between ``<!-- headline:start -->`` and
``<!-- headline:end -->`` in ``README.md``. ``--check`` changes nothing and exits with 1 when
the README's block differs from the file (``tests/test_docs.py`` checks the same).

Usage::

    python scripts/sync_readme.py            # rewrite the block
    python scripts/sync_readme.py --check    # exit 1 if it is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
HEADLINE = ROOT / "docs" / "benchmark" / "headline.md"
START = "<!-- headline:start -->"
END = "<!-- headline:end -->"


def _split(text: str) -> tuple[str, str, str]:
    """The README as (before the block, the block, after it); the markers stay outside."""
    if text.count(START) != 1 or text.count(END) != 1:
        raise ValueError(f"README.md must hold {START} and {END} once each")
    head, rest = text.split(START)
    block, tail = rest.split(END)
    if not block.startswith("\n"):
        raise ValueError(f"{START} must end its line")
    return head + START + "\n", block[1:], END + tail


def readme_block(text: str) -> str:
    """The text between the README's headline markers."""
    return _split(text)[1]


def synced(readme: str, headline: str) -> str:
    """``readme`` with its headline block replaced by ``headline``."""
    head, _, tail = _split(readme)
    return head + headline.rstrip("\n") + "\n" + tail


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python scripts/sync_readme.py", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--check", action="store_true", help="only check, exit 1 if outdated")
    args = parser.parse_args(argv)
    readme = README.read_text()
    new = synced(readme, HEADLINE.read_text())
    if new == readme:
        print("README.md: headline block up to date")
        return 0
    if args.check:
        print(f"README.md: headline block differs from {HEADLINE.relative_to(ROOT)}")
        return 1
    README.write_text(new)
    print(f"README.md: headline block copied from {HEADLINE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
