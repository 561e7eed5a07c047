"""How accurate is the decoupled model? SphereRoll-v0 and -v1 against the 3D MuJoCo robot.

``python -m studies.validate --out DIR``: see :mod:`studies.validate.cli` for what it writes;
:mod:`.open_loop` holds the open-loop runs, :mod:`.controllers` the closed-loop ones and
:mod:`.report` the tables and the figure.
"""

from .cli import main
from .controllers import controller_study
from .open_loop import decoupling_study, straight_line_study, turning_radius_study

__all__ = [
    "controller_study",
    "decoupling_study",
    "main",
    "straight_line_study",
    "turning_radius_study",
]
