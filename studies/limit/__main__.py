"""``python -m studies.limit``."""

from .references import main

raise SystemExit(main())
