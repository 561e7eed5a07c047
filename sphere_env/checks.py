"""Argument checks shared by the whole project.

Every check returns the value in its canonical form or raises ``ValueError`` with one message
style: ``"<name> must be <allowed values>, got <value>"``. A value of the wrong type (``None``,
a string where a number belongs) is a ``ValueError`` too, never a ``TypeError``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = [
    "choice",
    "finite",
    "integer",
    "is_integer",
    "nonnegative",
    "positive",
    "positive_time",
    "real_in",
    "vec2",
]


def is_integer(value) -> bool:
    """True for a Python or NumPy integer (a ``bool`` is not one)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def integer(value, name: str, low: int = 1, high: float = math.inf, unit: str = "") -> int:
    """``value`` as an ``int`` in the closed range ``[low, high]``."""
    if not (is_integer(value) and low <= value <= high):
        top = "inf)" if math.isinf(high) else f"{high:g}]"
        unit = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be an integer in [{low:g}, {top}{unit}, got {value!r}")
    return int(value)


def _real(value, name: str, allowed: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number in {allowed}, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number in {allowed}, got {value!r}") from None


def real_in(value, name: str, low: float = 0.0, high: float = math.inf) -> float:
    """``value`` as a float in the open interval ``(low, high)``."""
    allowed = f"({low:g}, {high:g})"
    out = _real(value, name, allowed)
    if not (math.isfinite(out) and low < out < high):
        raise ValueError(f"{name} must be in {allowed}, got {value!r}")
    return out


def finite(value, name: str, unit: str = "") -> float:
    """``value`` as a finite float."""
    unit = f" ({unit})" if unit else ""
    out = _real(value, name, "(-inf, inf)")
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite{unit}, got {value!r}")
    return out


def positive(value, name: str) -> float:
    """``value`` as a finite float in ``(0, inf)``."""
    out = _real(value, name, "(0, inf)")
    if not math.isfinite(out) or out <= 0.0:
        raise ValueError(f"{name} must be in (0, inf), got {value!r}")
    return out


def positive_time(value, name: str) -> float:
    """``value`` as a duration in ``(0, inf)`` s."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a time in (0, inf) s, got {value!r}") from None
    if not math.isfinite(out) or out <= 0.0:
        raise ValueError(f"{name} must be a time in (0, inf) s, got {value!r}")
    return out


def nonnegative(value, name: str) -> float:
    """``value`` as a finite float in ``[0, inf)``."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be in [0, inf), got {value!r}") from None
    if not math.isfinite(out) or out < 0.0:
        raise ValueError(f"{name} must be in [0, inf), got {value!r}")
    return out


def vec2(value, name: str, unit: str = "m") -> np.ndarray:
    """``value`` as a finite float64 array of shape ``(2,)``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite length-2 vector ({unit}), got {value!r}")
    return arr


def choice(value, name: str, allowed: Iterable):
    """``value`` if it is one of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value
