"""``python -m studies.follower3d``."""

from .targets import main

raise SystemExit(main())
