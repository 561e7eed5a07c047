"""PD-type fuzzy controller in the linearizing loop (paper, Sec. IV.B, Fig. 6, Table II).

The fuzzy system has two inputs, the rolling-angle error ``e`` and its rate ``de``, each through
an input scaling gain onto the normalized universe [-1, 1], and one output scaled by an output
gain into the loop *in place of* the PD term ``Kp e + Kv de`` of the computed-torque law::

    tau = (dd q1_d + K_u F(K_e e, K_de de) + h) / a

``F`` is a Mamdani system: seven evenly spaced triangular membership functions NL, NM, NS, ZR,
PS, PM, PL per variable (peaks at -1, -2/3, ..., 1, half width 1/3; Fig. 7 is missing from the
paper's text, this is the usual reading), inputs saturating at the ends of the universe, the 49
rules of Table II, AND = min, rule aggregation = max, centroid defuzzification over [-1, 1].

The centroid is computed exactly (the aggregated membership is piecewise linear: between two
neighbouring output peaks it is ``max(min(S_k, 1 - u), min(S_k+1, u))``, linear between the
breakpoints ``{0, 1, S_k, 1 - S_k, S_k+1, 1 - S_k+1, 1/2}``), vectorized over a batch.
:func:`fuzzy_pd_surface` evaluates that on a fine grid once; the controller interpolates the
grid bilinearly (tests bound the difference to the direct inference and to scikit-fuzzy).
"""

from __future__ import annotations

import functools

import numpy as np

from sphere_env.checks import is_integer

from .base import check_real
from .computed_torque import ComputedTorquePD

__all__ = [
    "LABELS",
    "TABLE_II",
    "rule_table",
    "input_memberships",
    "fuzzy_pd_direct",
    "fuzzy_pd_surface",
    "FuzzySurface",
    "FuzzyPD",
]

#: Linguistic labels, from most negative to most positive.
LABELS = ("NL", "NM", "NS", "ZR", "PS", "PM", "PL")

#: Table II of the paper as printed: rows are the error (PL first), columns the error rate
#: (NL .. PL); each entry is the output label.
TABLE_II = {
    "PL": ("ZR", "PS", "PM", "PL", "PL", "PL", "PL"),
    "PM": ("NS", "ZR", "PS", "PM", "PL", "PL", "PL"),
    "PS": ("NM", "NS", "ZR", "PS", "PM", "PL", "PL"),
    "ZR": ("NL", "NM", "NS", "ZR", "PS", "PM", "PL"),
    "NS": ("NL", "NL", "NM", "NS", "ZR", "PS", "PM"),
    "NM": ("NL", "NL", "NL", "NM", "NS", "ZR", "PS"),
    "NL": ("NL", "NL", "NL", "NL", "NM", "NS", "ZR"),
}

N_SETS = len(LABELS)
PEAKS = np.linspace(-1.0, 1.0, N_SETS)  # -1, -2/3, ..., 1
HALF_WIDTH = 2.0 / (N_SETS - 1)  # 1/3


def rule_table() -> np.ndarray:
    """Table II as an integer array ``out[i, j]``: output set index for error set ``i`` and
    error-rate set ``j`` (indices into :data:`LABELS`)."""
    out = np.empty((N_SETS, N_SETS), dtype=np.int64)
    for err_label, row in TABLE_II.items():
        for j, out_label in enumerate(row):
            out[LABELS.index(err_label), j] = LABELS.index(out_label)
    return out


# Rules sorted by output set, for one reduceat over the 49 firing strengths.
_RULES = rule_table().ravel()
_ORDER = np.argsort(_RULES, kind="stable")
_STARTS = np.searchsorted(_RULES[_ORDER], np.arange(N_SETS))
if not np.array_equal(np.unique(_RULES), np.arange(N_SETS)):  # pragma: no cover - data check
    raise RuntimeError("Table II must use every output label")


def input_memberships(x) -> np.ndarray:
    """Degrees of membership ``(..., 7)`` of normalized inputs in NL..PL (clipped to [-1, 1])."""
    x = np.clip(np.asarray(x, dtype=np.float64), -1.0, 1.0)
    return np.maximum(0.0, 1.0 - np.abs(x[..., None] - PEAKS) / HALF_WIDTH)


def fuzzy_pd_direct(e_n, de_n) -> np.ndarray:
    """Mamdani inference of Table II with exact centroid defuzzification, vectorized.

    Parameters
    ----------
    e_n, de_n : array_like
        Normalized error and error rate (broadcast together); clipped to [-1, 1].

    Returns
    -------
    ndarray
        The crisp output in [-8/9, 8/9] (the centroid of the end set alone is +-8/9).
    """
    e_n, de_n = np.broadcast_arrays(np.asarray(e_n, float), np.asarray(de_n, float))
    shape = e_n.shape
    mu_e = input_memberships(e_n.ravel())
    mu_de = input_memberships(de_n.ravel())
    firing = np.minimum(mu_e[:, :, None], mu_de[:, None, :]).reshape(-1, N_SETS * N_SETS)
    strength = np.maximum.reduceat(firing[:, _ORDER], _STARTS, axis=1)  # (N, 7), max aggregation
    left, right = strength[:, :-1, None], strength[:, 1:, None]  # (N, 6, 1) per interval
    # Breakpoints of f(u) = max(min(left, 1 - u), min(right, u)) on u in [0, 1].
    knots = np.concatenate(
        [
            np.broadcast_to(np.array([0.0, 0.5, 1.0]), (*left.shape[:2], 3)),
            left,
            1.0 - left,
            right,
            1.0 - right,
        ],
        axis=2,
    )
    knots.sort(axis=2)
    f = np.maximum(np.minimum(left, 1.0 - knots), np.minimum(right, knots))
    du = np.diff(knots, axis=2)
    f0, f1, u0, u1 = f[..., :-1], f[..., 1:], knots[..., :-1], knots[..., 1:]
    area = 0.5 * du * (f0 + f1)  # exact for linear pieces
    moment = du / 6.0 * (u0 * (2.0 * f0 + f1) + u1 * (f0 + 2.0 * f1))
    area_k = area.sum(axis=2)  # (N, 6), in units of u
    moment_k = moment.sum(axis=2)
    # y = peak_k + HALF_WIDTH * u on interval k: the common factor HALF_WIDTH cancels.
    num = (PEAKS[:-1] * area_k + HALF_WIDTH * moment_k).sum(axis=1)
    den = area_k.sum(axis=1)
    return (num / den).reshape(shape)


def _check_points(points) -> int:
    if not is_integer(points) or points < 7 or (points - 1) % (N_SETS - 1):
        raise ValueError(f"surface_points must be an integer 6 k + 1 with k >= 1, got {points!r}")
    return int(points)


def fuzzy_pd_surface(points: int = 601) -> np.ndarray:
    """``F`` on the grid ``linspace(-1, 1, points)^2`` (rows: error, columns: error rate).

    ``points - 1`` must be a multiple of 6 so the grid contains every membership peak (the
    lines where the surface has kinks). Cached; read-only.
    """
    return _surface(_check_points(points))


@functools.lru_cache(maxsize=4)
def _surface(points: int) -> np.ndarray:
    grid = np.linspace(-1.0, 1.0, points)
    surface = np.empty((points, points))
    rows_per_chunk = max(1, 20000 // points)  # keep the (N, 6, 7) temporaries in cache
    for start in range(0, points, rows_per_chunk):
        rows = grid[start : start + rows_per_chunk, None]
        surface[start : start + rows_per_chunk] = fuzzy_pd_direct(rows, grid[None, :])
    # F(-e, -de) = -F(e, de) exactly (Table II and the sets are symmetric): enforce it on the
    # rounding level too, so zero error gives exactly zero output.
    surface = 0.5 * (surface - surface[::-1, ::-1])
    surface.setflags(write=False)
    return surface


class FuzzySurface:
    """Bilinear interpolation of :func:`fuzzy_pd_surface`, inputs clipped to the universe.

    ``surface(e_n, de_n)`` approximates ``fuzzy_pd_direct(e_n, de_n)``; the grid holds every
    membership peak, and the tests bound the difference.
    """

    def __init__(self, points: int = 601):
        points = _check_points(points)
        self.points = points
        self.table = fuzzy_pd_surface(points)
        self._flat = self.table.ravel()
        self._half = (points - 1) / 2.0
        # flat offsets of the four corners of a grid cell: (i, j), (i, j+1), (i+1, j), (i+1, j+1)
        self._corners = np.array([0, 1, points, points + 1])

    def cell_coordinates(self, x):
        """Grid coordinate of normalized inputs, in [0, points - 1]."""
        return np.minimum(np.maximum(x * self._half + self._half, 0.0), self.points - 1.0)

    def interpolate(self, gx, gy):
        """Bilinear interpolation at grid coordinates ``gx`` (error) and ``gy`` (rate)."""
        last = self.points - 2
        i = np.minimum(gx.astype(np.intp), last)
        j = np.minimum(gy.astype(np.intp), last)
        fx = gx - i
        fy = gy - j
        v = self._flat[(i * self.points + j)[..., None] + self._corners]
        top = v[..., 0] + fy * (v[..., 1] - v[..., 0])
        bottom = v[..., 2] + fy * (v[..., 3] - v[..., 2])
        return top + fx * (bottom - top)

    def __call__(self, e_n, de_n):
        e_n = np.asarray(e_n, dtype=np.float64)
        de_n = np.asarray(de_n, dtype=np.float64)
        return self.interpolate(self.cell_coordinates(e_n), self.cell_coordinates(de_n))


class FuzzyPD(ComputedTorquePD):
    """The paper's PD-type fuzzy controller inside the computed-torque loop (Sec. IV.B, Fig. 6).

    Parameters
    ----------
    params : SphereParams or dict or None
        The controller's own model parameters.
    model : {"paper", "rolling"}
        The controller's own model variant.
    error_gain : float
        Input scaling gain of the rolling-angle error, 1/rad, in (0, inf): the error at which the
        input saturates at NL/PL is ``1 / error_gain`` rad.
    rate_gain : float
        Input scaling gain of the error rate, s/rad, in (0, inf).
    output_gain : float
        Output scaling gain, rad/s^2, in (0, inf): the fuzzy output in [-1, 1] times this is the
        commanded error acceleration.
    singular_tol : float
        As in :class:`ComputedTorquePD`.
    surface_points : int
        Grid size of the precomputed control surface (``6 k + 1``).

    Notes
    -----
    Defaults ``error_gain = rate_gain = 1`` (the normalized inputs saturate at 1 rad and
    1 rad/s, i.e. 0.2 m and 0.2 m/s), ``output_gain = 2`` rad/s^2. Near the origin
    ``F ~ 1.44 (e_n + de_n)``, so small errors see a PD with ``Kp = Kv ~ 2.9`` (damping ratio
    about 0.85), while a large error saturates the output at ``8/9 * output_gain``, about twice
    the paper PD's initial command on a 1 rad step. The gains were chosen from a handful of
    candidates by the paper's claims of Sec. V (smaller rise time, overshoot and settling time
    than the PD, settling under 7 s, torque within 2.5 N m), not tuned on the circle; the
    measured step responses are in ``docs/reproduce/metrics.md``
    (``python -m studies.reproduce``).
    """

    def __init__(
        self,
        params=None,
        model: str = "paper",
        error_gain: float = 1.0,
        rate_gain: float = 1.0,
        output_gain: float = 2.0,
        singular_tol: float = 0.1,
        surface_points: int = 601,
    ):
        # kp, kv of the base class are unused: outer_loop below replaces the PD term
        super().__init__(kp=1.0, kv=1.0, params=params, model=model, singular_tol=singular_tol)
        self.error_gain = check_real(error_gain, "error_gain")
        self.rate_gain = check_real(rate_gain, "rate_gain")
        self.output_gain = check_real(output_gain, "output_gain")
        self.surface = FuzzySurface(surface_points)
        half = self.surface._half
        self._to_grid = (self.error_gain * half, self.rate_gain * half, half)

    def outer_loop(self, e, de):
        """``output_gain * F(error_gain * e, rate_gain * de)`` (rad/s^2), replacing the PD term."""
        e_scale, rate_scale, half = self._to_grid
        top = self.surface.points - 1.0
        # = cell_coordinates(error_gain * e); np.minimum/np.maximum beat np.clip on small arrays
        gx = np.minimum(np.maximum(e * e_scale + half, 0.0), top)
        gy = np.minimum(np.maximum(de * rate_scale + half, 0.0), top)
        return self.output_gain * self.surface.interpolate(gx, gy)

    def __repr__(self) -> str:
        return (
            f"FuzzyPD(error_gain={self.error_gain}, rate_gain={self.rate_gain}, "
            f"output_gain={self.output_gain}, model={self.model!r})"
        )
