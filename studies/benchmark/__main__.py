"""``python -m studies.benchmark``."""

from .cli import main

raise SystemExit(main())
