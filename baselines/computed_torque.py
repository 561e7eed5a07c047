"""Computed-torque (feedback linearization) PD controller of the paper, Sec. IV.A (eqs. 40-42).

The paper writes the law (41) for a fully actuated ``M dd q + V = u``. Each decoupled axis of the
robot has one motor torque for two coordinates, so (41) cannot be applied as printed; what can be
done -- and what this class does -- is to linearize the *rolling* coordinate exactly
(non-collocated partial feedback linearization, Spong 1994). From ``dd q = M^-1 (B tau - V)``::

    dd q1 = a tau - h,   a = [M^-1 B]_1,   h = [M^-1 V]_1
    tau = (dd q1_d + Kv de + Kp e + h) / a                                   (41, per axis)

so that, with a matching model and no saturation, the rolling-angle error ``e = q1_d - q1`` obeys
``e'' + Kv e' + Kp e = 0`` (42). The pendulum is left as internal dynamics: stable (undamped) in
the paper's printed model, **unstable** in the corrected rolling model
(docs/background/model.md, "Control: the system is underactuated"), where this controller
therefore runs away.
"""

from __future__ import annotations

import numpy as np

from .base import AxisModel, BasePolicy, check_real, decode

__all__ = ["ComputedTorquePD", "regularized_inverse"]


def regularized_inverse(numerator, gain, min_gain):
    """``numerator / gain``, continued linearly through the singularity ``gain = 0``.

    Returns ``numerator * gain / max(gain^2, min_gain^2)``: the exact quotient for
    ``|gain| >= min_gain``; below, ``numerator * gain / min_gain^2``, which meets the quotient
    at ``|gain| = min_gain``, keeps the sign of ``gain``, is bounded by
    ``|numerator| / min_gain`` and goes to zero at the singular configuration. So the torque is
    continuous everywhere, never NaN and never spikes (a plain sign-preserving clamp of
    ``|gain|`` would jump between the two saturation limits as ``gain`` crosses zero).
    """
    return numerator * gain / np.maximum(gain * gain, min_gain * min_gain)


class ComputedTorquePD(BasePolicy):
    """Feedback-linearizing PD controller per decoupled axis (paper, eqs. 40-42, Fig. 5).

    Parameters
    ----------
    kp, kv : float
        Proportional and derivative gains of the outer loop, in (0, inf). The paper selects
        ``Kp = Kv = 1`` (damping ratio 0.5: 16.3 % overshoot, 8.1 s 2 % settling).
    params : SphereParams or dict or None
        The controller's own model parameters; may differ from the plant's (model mismatch).
    model : {"paper", "rolling"}
        The controller's own model variant (``"paper"`` for SphereRoll-v0).
    singular_tol : float
        In (0, 1). The input gain ``a = n_a / det M`` is regularized (see
        :func:`regularized_inverse`) where ``|n_a| < singular_tol * |n_a(hanging)|``, the latter
        with the pendulum straight down. ``a`` vanishes with the pendulum upright in the
        printed model and 60 deg from down in the rolling model (``cos = d / b``). Default
        0.1: the law is exact in every configuration the printed model reaches under the
        paper's gains.

    Notes
    -----
    Everything is computed from the observation alone: the rolling error and its rate from the
    position and velocity errors (``q1 = ground / (sign R)``), the reference acceleration from
    the observation's feed-forward entries, ``a`` and ``h`` from the pendulum's sine, cosine and
    rate. The torque is saturated at the action bounds (``max_torque`` of ``params``).
    """

    def __init__(
        self,
        kp: float = 1.0,
        kv: float = 1.0,
        params=None,
        model: str = "paper",
        singular_tol: float = 0.1,
    ):
        self.kp = check_real(kp, "kp")
        self.kv = check_real(kv, "kv")
        self.singular_tol = check_real(singular_tol, "singular_tol", 0.0, high=1.0)
        self.axis_model = AxisModel(params, model)
        self.model = self.axis_model.model
        self.params = self.axis_model.params
        # Regularization threshold on n_a, the numerator of a = n_a / det (det > 0).
        self.min_gain = self.singular_tol * abs(self.axis_model.hanging_gain_numerator())

    def outer_loop(self, e, de):
        """The commanded error acceleration ``Kp e + Kv de`` (rad/s^2) of the linearized loop."""
        return self.kp * e + self.kv * de

    def _torque(self, obs):
        st = decode(obs, self.axis_model)
        # dd q1 = (n_a tau - n_h) / det; want dd q1 = dd q1_d + outer(e, de)  (eq. 42)
        n_a, det, n_h = self.axis_model.linearizing_terms(st.s, st.c, st.pend_rate)
        wanted = (st.dd_ref + self.outer_loop(st.e, st.de)) * det + n_h  # = n_a tau
        return regularized_inverse(wanted, n_a, self.min_gain)

    def __repr__(self) -> str:
        return f"ComputedTorquePD(kp={self.kp}, kv={self.kv}, model={self.model!r})"
