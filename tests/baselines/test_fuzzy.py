"""The PD-type fuzzy controller (paper Sec. IV.B, Table II) against scikit-fuzzy."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.fuzzy import (
    LABELS,
    PEAKS,
    TABLE_II,
    FuzzyPD,
    FuzzySurface,
    fuzzy_pd_direct,
    input_memberships,
    rule_table,
)

OUTPUT_RANGE = 2.0  # the output universe [-1, 1]


def test_table_ii_is_the_standard_pd_rule_base():
    # docs/background/model.md: with the sets indexed -3..3 the output is clip(i + j, -3, 3).
    idx = np.arange(7) - 3
    expected = np.clip(idx[:, None] + idx[None, :], -3, 3) + 3
    np.testing.assert_array_equal(rule_table(), expected)
    assert list(TABLE_II) == list(reversed(LABELS))  # printed with PL on top, as in the paper


def test_memberships_are_seven_triangles_forming_a_partition_of_unity():
    x = np.linspace(-1.5, 1.5, 3001)
    mu = input_memberships(x)
    assert mu.shape == (3001, 7)
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(input_memberships(PEAKS), np.eye(7), atol=1e-12)
    # saturating at the ends of the universe
    np.testing.assert_array_equal(input_memberships(np.array([-7.0, 7.0]))[:, [0, 6]], np.eye(2))


@pytest.fixture(scope="module")
def skfuzzy_pd():
    skfuzzy = pytest.importorskip("skfuzzy")
    from skfuzzy import control as ctrl

    universe = np.linspace(-1.0, 1.0, 2001)
    err = ctrl.Antecedent(universe, "e")
    rate = ctrl.Antecedent(universe, "de")
    out = ctrl.Consequent(universe, "u", defuzzify_method="centroid")
    for var in (err, rate, out):
        for label, peak in zip(LABELS, PEAKS, strict=True):
            var[label] = skfuzzy.trimf(universe, [peak - 1 / 3, peak, peak + 1 / 3])
    # the rules straight from the printed table
    rules = [
        ctrl.Rule(err[e_label] & rate[LABELS[j]], out[u_label])
        for e_label, row in TABLE_II.items()
        for j, u_label in enumerate(row)
    ]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), clip_to_bounds=True)

    def evaluate(e, de):
        sim.input["e"] = e
        sim.input["de"] = de
        sim.compute()
        return sim.output["u"]

    return evaluate


@pytest.mark.slow
def test_inference_matches_scikit_fuzzy(skfuzzy_pd):
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.0, 1.0, (200, 2))
    pts = np.vstack([pts, rng.uniform(-1.5, 1.5, (20, 2)), [[0, 0], [1, 1], [-1, 1], [1 / 3, 0]]])
    ref = np.array([skfuzzy_pd(*np.clip(p, -1, 1)) for p in pts])
    direct = fuzzy_pd_direct(pts[:, 0], pts[:, 1])
    surface = FuzzySurface()(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(direct - ref)) < 1e-3 * OUTPUT_RANGE
    assert np.max(np.abs(surface - ref)) < 1e-3 * OUTPUT_RANGE
    # output spans the centroid's range, not a degenerate constant
    assert ref.max() > 0.8 and ref.min() < -0.8


def test_surface_matches_direct_inference_densely():
    rng = np.random.default_rng(4)
    e, de = rng.uniform(-1.2, 1.2, (2, 50_000))
    err = np.abs(FuzzySurface()(e, de) - fuzzy_pd_direct(e, de))
    assert err.max() < 1e-3 * OUTPUT_RANGE
    # exact at grid nodes, including the kinks at the membership peaks
    grid = np.linspace(-1, 1, 601)[::25]
    ge, gd = np.meshgrid(grid, grid)
    np.testing.assert_allclose(FuzzySurface()(ge, gd), fuzzy_pd_direct(ge, gd), atol=1e-12)


def test_output_is_odd_and_has_the_sign_of_the_pd_term():
    rng = np.random.default_rng(5)
    e, de = rng.uniform(-1, 1, (2, 2000))
    np.testing.assert_allclose(fuzzy_pd_direct(-e, -de), -fuzzy_pd_direct(e, de), atol=1e-12)
    out = fuzzy_pd_direct(e, de)
    clear = np.abs(e + de) > 1e-3
    np.testing.assert_array_equal(np.sign(out[clear]), np.sign(e + de)[clear])
    assert fuzzy_pd_direct(0.0, 0.0) == pytest.approx(0.0, abs=1e-15)
    # (Mamdani centroids need not be monotone: F(e, 0.2) dips slightly near e = 0.8.)


def test_fuzzy_outer_loop_applies_the_scaling_gains():
    ctl = FuzzyPD(error_gain=0.7, rate_gain=1.9, output_gain=3.1)
    rng = np.random.default_rng(6)
    e, de = rng.uniform(-2, 2, (2, 500))
    expected = 3.1 * fuzzy_pd_direct(0.7 * e, 1.9 * de)
    np.testing.assert_allclose(ctl.outer_loop(e, de), expected, atol=3.1e-3)
