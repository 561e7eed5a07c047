"""``python -m studies.reproduce``."""

from .cli import main

raise SystemExit(main())
