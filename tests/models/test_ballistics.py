"""The bullet's flight: py-ballisticcalc through shoulderfire.inputs.flight against an
independent point-mass integration (tests/support/point_mass.py), the zero, and the
small-deviation form against full flight solves of every shot."""
import math

import numpy as np
import pytest

from shoulderfire.inputs.flight import Engagement, Flight
from shoulderfire.models.ballistics import row_tables
from support.point_mass import PointMass

pytest.importorskip("py_ballisticcalc")

RANGES = [50.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]
CASES = [  # (flight keywords, muzzle velocity m/s)
    ({}, 915.0),
    ({"crosswind": 4.0}, 915.0),
    ({"crosswind": -7.5, "zero_range": 200.0}, 915.0),
    ({"zero_range": 100.0}, 915.0),
    ({}, 850.0),
    ({"bullet": "7.62x39-M43", "zero_range": 200.0, "crosswind": 3.0}, 718.0),
    ({"bullet": "7.62x51-M80", "temperature": -10.0, "sight_height": 0.04}, 838.0),
]


def _reference(flight, v0):
    b = flight.bullet
    return PointMass(b.drag_table, b.bc, flight.sight_height, flight.temperature)


@pytest.mark.parametrize("kw, v0", CASES)
def test_drop_and_drift_match_an_independent_point_mass_solve(kw, v0):
    f = Flight(**kw)
    pm = _reference(f, v0)
    zero = pm.zero(f.zero_range, v0)
    ref = pm.shot(RANGES, v0, zero, 0.0, 0.0, f.crosswind)
    table = f.table(RANGES, v0)
    np.testing.assert_allclose(table.drop, ref[:, 1], atol=1e-3)  # 1 mm out to 600 m
    np.testing.assert_allclose(table.drift, ref[:, 0], atol=1e-3)
    assert abs(table.drop[-1]) > 0.5  # a real drop at 600 m, not a flat line
    if f.crosswind:
        assert np.sign(table.drift[-1]) == np.sign(f.crosswind)  # + from the left drifts right


@pytest.mark.parametrize("zero_range", [25.0, 100.0, 250.0, 400.0])
def test_the_zeroed_nominal_shot_hits_the_point_of_aim_at_the_zero_range(zero_range):
    f = Flight(zero_range=zero_range)
    t = f.table([zero_range, 2 * zero_range], 915.0)
    assert abs(t.drop[0]) < 1e-5 and abs(t.drop[1]) > 1e-3  # the library zeroes to 5e-6 ft


def test_the_small_deviation_form_matches_full_solves_of_every_shot():
    # Shots with launch angles up to 50 mrad (a long burst's climb), muzzle-velocity and
    # crosswind deviations, each solved in full by the independent integrator.
    rng = np.random.default_rng(7)
    f = Flight(crosswind=3.0)
    v0 = 915.0
    pm = _reference(f, v0)
    zero = pm.zero(f.zero_range, v0)
    table = f.table(RANGES, v0)
    n = 24
    av, ah = rng.uniform(-0.01, 0.05, n), rng.uniform(-0.03, 0.03, n)
    dv0, dw = rng.normal(0.0, 10.0, n), rng.normal(0.0, 1.5, n)
    lin = table.impacts(av, ah, dv0, dw)  # (n, ranges, 2)
    for i in range(n):
        full = pm.shot(RANGES, v0 + dv0[i], zero, math.tan(av[i]), math.tan(ah[i]), f.crosswind + dw[i])
        tol = np.maximum(1e-3, 0.01 * np.abs(full))
        assert np.all(np.abs(lin[i] - full) <= tol), (i, lin[i] - full, full)


def test_many_muzzle_velocities_are_interpolated_between_exact_tables():
    eng = Engagement()
    v0 = np.linspace(880.0, 950.0, 40)
    rows = row_tables(eng.flight, RANGES, v0)
    for j in (0, 17, 39):
        exact = eng.flight.table(RANGES, float(v0[j]))
        np.testing.assert_allclose(rows.drop[j], exact.drop, atol=1e-6)
        np.testing.assert_allclose(rows.dh_dwind[j], exact.dh_dwind, atol=1e-7)


def test_the_cached_table_is_read_only():
    """The table is cached per (flight, ranges, v0): an in-place edit by one caller would
    change every later caller's answer, so its arrays refuse writes."""
    f = Flight(crosswind=1.0)
    t = f.table([100.0, 200.0], 915.0)
    drop = t.drop.copy()
    for name in ("drop", "drift", "dv_dangle", "ranges", "time"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(t, name)[0] = 1.0
    np.testing.assert_array_equal(f.table([100.0, 200.0], 915.0).drop, drop)
    assert f.table([100.0, 200.0], 915.0) is t  # the same cached object, unharmed
