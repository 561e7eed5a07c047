"""Physical parameters of the spherical rolling robot (paper, Sec. V and eq. 21)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["SphereParams", "as_params"]


@dataclasses.dataclass(frozen=True)
class SphereParams:
    """Masses, lengths and limits of the robot, in SI units.

    Defaults are the paper's Section V values.

    Parameters
    ----------
    sphere_mass : float
        Shell mass :math:`M^s` in kg.
    pendulum_mass : float
        Pendulum mass :math:`m^p` in kg.
    radius : float
        Shell radius :math:`R` in m.
    pendulum_length : float
        Distance :math:`l` from the sphere's centre to the pendulum's centre of mass, in m.
        Must be smaller than ``radius``.
    gravity : float
        Gravitational acceleration :math:`g` in m/s^2.
    max_torque : float
        Motor torque saturation in N m (2.5 N m in the paper).
    """

    sphere_mass: float = 3.0
    pendulum_mass: float = 2.0
    radius: float = 0.2
    pendulum_length: float = 0.075
    gravity: float = 9.81
    max_torque: float = 2.5

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{field.name} must be a real number in (0, inf), got {value!r}")
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{field.name} must be in (0, inf), got {value!r}")
            object.__setattr__(self, field.name, float(value))
        if self.pendulum_length >= self.radius:
            raise ValueError(
                f"pendulum_length must be in (0, radius={self.radius}) so the pendulum "
                f"fits inside the sphere, got {self.pendulum_length!r}"
            )

    @property
    def sphere_inertia(self) -> float:
        """Shell moment of inertia :math:`I^s = 2/3 M^s R^2` (thin shell, eq. 21), kg m^2."""
        return 2.0 / 3.0 * self.sphere_mass * self.radius**2

    @property
    def pendulum_inertia(self) -> float:
        """Pendulum moment of inertia about its centre of mass, eq. (21), kg m^2.

        :math:`I^p = m^p l^2 / 12 + m^p (l/2)^2 = m^p l^2 / 3`.
        """
        length = self.pendulum_length
        return self.pendulum_mass * length**2 / 12.0 + self.pendulum_mass * (length / 2.0) ** 2

    def replace(self, **changes: Any) -> SphereParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def as_params(params: SphereParams | Mapping[str, Any] | None) -> SphereParams:
    """Accept a :class:`SphereParams`, a mapping of its fields, or ``None`` (defaults)."""
    if params is None:
        return SphereParams()
    if isinstance(params, SphereParams):
        return params
    if isinstance(params, Mapping):
        names = {f.name for f in dataclasses.fields(SphereParams)}
        unknown = sorted(set(params) - names)
        if unknown:
            raise ValueError(
                f"params has unknown field(s) {unknown}; allowed fields are {sorted(names)}"
            )
        return SphereParams(**params)
    raise ValueError(
        f"params must be a SphereParams, a dict of its fields or None, got {type(params).__name__}"
    )
