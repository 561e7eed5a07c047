"""The optimal-control limit of the benchmark's episodes: ``python -m studies.limit``.

See :mod:`studies.limit.references`; the benchmark reads the shipped references
(``studies/limit/data/optimal.json``) to state every policy's RMS as a multiple of the optimum.
"""

from .references import main

__all__ = ["main"]
