"""``python -m studies.validate``."""

from .cli import main

raise SystemExit(main())
