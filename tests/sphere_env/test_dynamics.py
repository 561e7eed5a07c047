"""The decoupled equations of motion against independent references.

- sympy derives M, V and Q from the Lagrangians: eqs. (23)/(24) as printed for the paper's
  model, and for the rolling model from positions differentiated under rolling without slip
  (centre at y = R theta, x = -R phi) and virtual work of a motor between shell and pendulum;
- scipy's DOP853 integrates the same equations to 1e-12;
- total energy is conserved under zero torque.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from sphere_env import SphereParams
from sphere_env.dynamics import (
    accelerations,
    bias_vector,
    energy,
    generalized_forces,
    mass_matrix,
    rk4_step,
)

MODELS = ("paper", "rolling")


@functools.cache
def symbolic_axis(model: str, axis: str):
    """``(M, V, Q)`` of one axis as functions of (q1, q2, dq1, dq2, tau), derived by sympy."""
    t = sp.symbols("t")
    ms, mp, r, length, g, tau = sp.symbols("M_s m_p R l g tau", positive=True)
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    dq1, dq2 = q1.diff(t), q2.diff(t)
    inertia_s = sp.Rational(2, 3) * ms * r**2
    inertia_p = mp * length**2 / 12 + mp * (length / 2) ** 2
    rel = q2 - q1  # pendulum angle from the downward vertical
    if model == "paper":
        # eqs. (23) and (24), term by term
        if axis == "theta":
            lag = (
                sp.Rational(1, 2) * ms * (-r * dq1) ** 2
                + sp.Rational(1, 2) * inertia_s * dq1**2
                + sp.Rational(1, 2)
                * mp
                * (
                    (-r * dq1 + length * sp.cos(rel) * (dq2 - dq1)) ** 2
                    + (length * sp.sin(rel) * (dq2 - dq1)) ** 2
                )
                + sp.Rational(1, 2) * inertia_p * (dq2 - dq1) ** 2
                + mp * g * length * sp.cos(rel)
            )
        else:
            lag = (
                sp.Rational(1, 2) * ms * (r * dq1) ** 2
                + sp.Rational(1, 2) * inertia_s * dq1**2
                + sp.Rational(1, 2)
                * mp
                * (
                    (r * dq1 - length * sp.cos(rel) * (dq2 - dq1)) ** 2
                    + (length * sp.sin(rel) * (dq2 - dq1)) ** 2
                )
                + sp.Rational(1, 2) * inertia_p * (dq2 - dq1) ** 2
                + mp * g * length * sp.cos(rel)
            )
        forces = [tau, tau]  # eqs. (26), (28)
    else:
        # positions under rolling without slip, differentiated: no velocity formula assumed
        if axis == "theta":
            centre = sp.Matrix([r * q1, 0])  # (y, z); v = +R dtheta j
            bob = centre + sp.Matrix([length * sp.sin(rel), -length * sp.cos(rel)])  # eq. (11)
        else:
            centre = sp.Matrix([-r * q1, 0])  # (x, z); v = -R dphi i
            bob = centre + sp.Matrix([-length * sp.sin(rel), -length * sp.cos(rel)])  # eq. (12)
        v_c, v_p = centre.diff(t), bob.diff(t)
        kinetic = (
            sp.Rational(1, 2) * ms * v_c.dot(v_c)
            + sp.Rational(1, 2) * inertia_s * dq1**2
            + sp.Rational(1, 2) * mp * v_p.dot(v_p)
            + sp.Rational(1, 2) * inertia_p * (dq2 - dq1) ** 2
        )
        lag = kinetic - mp * g * bob[1]
        # virtual work of a motor between shell (-dq1) and pendulum (dq2 - dq1): tau * dq2
        power = tau * dq2
        forces = [sp.diff(power, dq1), sp.diff(power, dq2)]
    a1, a2, w1, w2, x1, x2 = sp.symbols("a1 a2 w1 w2 x1 x2")
    subs = {q1.diff(t, 2): a1, q2.diff(t, 2): a2}
    eqs = [(sp.diff(lag.diff(dq), t) - lag.diff(q)).subs(subs) for q, dq in ((q1, dq1), (q2, dq2))]
    plain = {dq1: w1, dq2: w2}
    eqs = [e.subs(plain).subs({q1: x1, q2: x2}) for e in eqs]
    mass = sp.Matrix(2, 2, lambda i, j: sp.diff(eqs[i], (a1, a2)[j]))
    bias = sp.Matrix([sp.simplify(eqs[i] - mass[i, 0] * a1 - mass[i, 1] * a2) for i in range(2)])
    forces = sp.Matrix([sp.sympify(f).subs(plain) for f in forces])
    args = (x1, x2, w1, w2, tau, ms, mp, r, length, g)
    return (
        sp.lambdify(args, sp.simplify(mass), "numpy"),
        sp.lambdify(args, bias, "numpy"),
        sp.lambdify(args, forces, "numpy"),
    )


def random_params(rng) -> SphereParams:
    radius = rng.uniform(0.1, 0.5)
    return SphereParams(
        sphere_mass=rng.uniform(0.5, 5),
        pendulum_mass=rng.uniform(0.5, 5),
        radius=radius,
        pendulum_length=rng.uniform(0.1, 0.9) * radius,
        gravity=rng.uniform(1, 20),
    )


@pytest.mark.parametrize("model", MODELS)
def test_matches_symbolic_derivation(model):
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = random_params(rng)
        q = rng.uniform(-np.pi, np.pi, 4)
        qd = rng.uniform(-5, 5, 4)
        torque = rng.uniform(-2.5, 2.5, 2)
        mass, bias = mass_matrix(q, p, model), bias_vector(q, qd, p, model)
        forces = generalized_forces(torque, model)
        consts = (p.sphere_mass, p.pendulum_mass, p.radius, p.pendulum_length, p.gravity)
        for block, axis in ((slice(0, 2), "theta"), (slice(2, 4), "phi")):
            m_fn, v_fn, q_fn = symbolic_axis(model, axis)
            i = block.start
            args = (q[i], q[i + 1], qd[i], qd[i + 1], torque[i // 2], *consts)
            np.testing.assert_allclose(
                mass[block, block], np.array(m_fn(*args), float), rtol=1e-12, atol=1e-14
            )
            np.testing.assert_allclose(
                bias[block], np.array(v_fn(*args), float).ravel(), rtol=1e-12, atol=1e-12
            )
            np.testing.assert_allclose(
                forces[block], np.array(q_fn(*args), float).ravel(), rtol=1e-12, atol=1e-14
            )
        # the two axes do not couple: off-diagonal blocks are zero
        assert np.all(mass[:2, 2:] == 0) and np.all(mass[2:, :2] == 0)


def test_rolling_model_locked_pendulum_inertia():
    """Pendulum locked hanging: inertia about the contact point is A + d - 2b.

    See docs/background/model.md."""
    p = SphereParams()
    mass = mass_matrix(np.zeros(4), p, "rolling")
    # alpha is measured relative to the shell: locked means dalpha = 0, so Ek = 1/2 M11 dtheta^2
    locked = mass[0, 0]
    expected = (
        p.sphere_inertia
        + p.sphere_mass * p.radius**2
        + p.pendulum_inertia
        + p.pendulum_mass * (p.radius - p.pendulum_length) ** 2
    )
    assert locked == pytest.approx(expected, rel=1e-12)
    # the printed model puts the pendulum's mass above the contact point instead
    printed = mass_matrix(np.zeros(4), p, "paper")[0, 0]
    assert printed > expected


@pytest.mark.parametrize("model", MODELS)
def test_compiled_kernel_matches_linear_solve(model):
    """One tiny RK4 step's velocity change equals dt * M^-1 (Q - V) to first order."""
    rng = np.random.default_rng(2)
    for _ in range(10):
        state = np.concatenate([rng.uniform(-2, 2, 4), rng.uniform(-3, 3, 4)])
        torque = rng.uniform(-2.5, 2.5, 2)
        h = 1e-7
        nxt = rk4_step(state, torque, h, 1, model=model)
        np.testing.assert_allclose(
            (nxt[4:] - state[4:]) / h,
            accelerations(state, torque, model=model),
            rtol=1e-5,
            atol=1e-5,
        )


def _rhs(model, torque):
    def f(_t, s):
        return np.concatenate([s[4:], accelerations(s, torque, model=model)])

    return f


@pytest.mark.parametrize("model", MODELS)
def test_control_step_matches_dop853(model):
    rng = np.random.default_rng(3)
    for _ in range(5):
        state = np.concatenate([rng.uniform(-1, 1, 4), rng.uniform(-2, 2, 4)])
        torque = rng.uniform(-2.5, 2.5, 2)
        ours = rk4_step(state, torque, 1e-3, 10, model=model)  # one 10 ms control step
        ref = solve_ivp(
            _rhs(model, torque), (0, 0.01), state, method="DOP853", rtol=1e-12, atol=1e-12
        ).y[:, -1]
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-8)


@pytest.mark.parametrize("model", MODELS)
def test_energy_conserved_without_torque(model):
    state = np.array([0.3, 1.2, -0.5, -1.0, 0.5, -2.0, 1.0, 0.7])
    e0 = energy(state, model=model)
    worst = 0.0
    for _ in range(100):  # 10 s in 0.1 s chunks
        state = rk4_step(state, np.zeros(2), 1e-3, 100, model=model)
        worst = max(worst, abs(energy(state, model=model) - e0) / abs(e0))
    assert worst < 1e-8
    # and the motion is not trivial: the pendulums swing
    assert abs(state[1] - state[0]) > 1e-3
