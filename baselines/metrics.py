"""Performance metrics of a closed-loop run (recorded by :mod:`sphere_env.rollout`).

- :func:`step_metrics`: rise time (10-90 %), overshoot and undershoot in %, 2 % settling time,
  peak -- the definitions of python-control's ``step_info`` (the tests compare against it);
- :func:`tracking_metrics`: RMS and maximum of the position error;
- :func:`torque_metrics`: peak torque, control effort ``integral of tau^2 dt``, fraction of
  time saturated;
- :func:`summarize`: tracking and torque metrics of one recorded episode.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["step_metrics", "tracking_metrics", "torque_metrics", "summarize"]


def _first_time(time, mask):
    idx = np.flatnonzero(mask)
    return float(time[idx[0]]) if idx.size else math.nan


def step_metrics(
    time,
    response,
    final_value,
    initial_value: float = 0.0,
    settling_threshold: float = 0.02,
    rise_limits=(0.1, 0.9),
) -> dict:
    """Step-response characteristics of a sampled response.

    The response is normalized as ``r = (response - initial_value) / (final_value -
    initial_value)``, so ``r`` goes from 0 to 1 and every figure is relative to the step size.

    Parameters
    ----------
    time, response : array_like, shape (N,)
        Sample times (s, increasing) and the response.
    final_value : float
        The commanded value (the reference), not the last sample.
    initial_value : float
        The value before the step.
    settling_threshold : float
        Settling band as a fraction of the step (0.02: the 2 % settling time).
    rise_limits : (float, float)
        Rise-time limits as fractions of the step (10-90 %).

    Returns
    -------
    dict
        ``rise_time`` (s, first sample at or past 90 % minus first at or past 10 %),
        ``overshoot`` (% of the step above the final value), ``undershoot`` (% of the step
        below the initial value, the opposite direction), ``settling_time`` (s, the first
        sample after the last one outside the band; ``nan`` if the last sample is outside),
        ``peak`` (the largest ``r``), ``peak_time`` (s), ``final_error`` (``1 - r`` at the end).
        Times are as in ``time`` (not shifted to start at 0).
    """
    time = np.asarray(time, dtype=float)
    response = np.asarray(response, dtype=float)
    if time.ndim != 1 or time.shape != response.shape or time.size < 2:
        raise ValueError("time and response must be 1-D arrays of the same length >= 2")
    step = float(final_value) - float(initial_value)
    if step == 0.0 or not math.isfinite(step):
        raise ValueError(f"final_value - initial_value must be finite and nonzero, got {step!r}")
    r = (response - initial_value) / step
    lo, hi = rise_limits
    rise = _first_time(time, r >= hi) - _first_time(time, r >= lo)
    outside = np.flatnonzero(~(np.abs(r - 1.0) < settling_threshold))  # NaN counts as outside
    if outside.size == 0:
        settling = float(time[0])
    elif outside[-1] + 1 < time.size:
        settling = float(time[outside[-1] + 1])
    else:
        settling = math.nan
    finite = np.isfinite(r)
    peak_idx = int(np.argmax(np.where(finite, r, -np.inf)))
    peak = float(r[peak_idx])
    return {
        "rise_time": rise,
        "overshoot": 100.0 * max(0.0, peak - 1.0),
        "undershoot": 100.0 * max(0.0, -float(np.min(np.where(finite, r, np.inf)))),
        "settling_time": settling,
        "peak": peak,
        "peak_time": float(time[peak_idx]),
        "final_error": float(1.0 - r[-1]),
    }


def tracking_metrics(position, reference) -> dict:
    """RMS and maximum of the Euclidean position error ``|reference - position|`` (m).

    ``position`` and ``reference`` have shape ``(N, 2)`` (or ``(N,)`` for one axis), sampled
    uniformly in time.
    """
    err = np.asarray(reference, dtype=float) - np.asarray(position, dtype=float)
    dist = np.abs(err) if err.ndim == 1 else np.linalg.norm(err, axis=-1)
    return {"rms_error": float(np.sqrt(np.mean(dist**2))), "max_error": float(np.max(dist))}


def torque_metrics(torque, dt: float, max_torque: float = 2.5, rtol: float = 1e-6) -> dict:
    """Peak torque, control effort and saturation of a zero-order-held torque sequence.

    Parameters
    ----------
    torque : array_like, shape (N,) or (N, 2)
        Applied motor torques (N m), ``torque[k]`` held over the k-th interval of length ``dt``.
    dt : float
        The hold interval (s).
    max_torque : float
        Saturation level (N m).
    rtol : float
        A sample counts as saturated when ``|tau| >= max_torque (1 - rtol)`` on any axis.

    Returns
    -------
    dict
        ``peak_torque`` (N m), ``effort`` (``sum_k sum_axes tau^2 dt``, N^2 m^2 s, the exact
        integral of ``tau^2`` under the hold), ``saturated_fraction`` (of the intervals).
    """
    tau = np.asarray(torque, dtype=float)
    if tau.ndim == 1:
        tau = tau[:, None]
    if tau.size == 0:
        return {"peak_torque": 0.0, "effort": 0.0, "saturated_fraction": 0.0}
    sat = np.any(np.abs(tau) >= max_torque * (1.0 - rtol), axis=1)
    return {
        "peak_torque": float(np.max(np.abs(tau))),
        "effort": float(np.sum(tau**2) * dt),
        "saturated_fraction": float(np.mean(sat)),
    }


def summarize(record: dict) -> dict:
    """Tracking and torque metrics of a :func:`rollout` record."""
    out = tracking_metrics(record["position"], record["reference"])
    out.update(torque_metrics(record["torque"], record["dt"], record["max_torque"]))
    return out
