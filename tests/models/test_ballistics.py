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


def _form_written_out(t, av, ah, dv0, dw, j):
    """The small-deviation form of docs/model.md, term by term (numpy), at range j of a
    table `t` of (ranges,) fields: the core's evaluation is checked against it."""
    tv, th = np.tan(av), np.tan(ah)
    v = t.drop[j] + t.dv_dangle[j] * tv + 0.5 * t.d2v_dangle2[j] * tv**2 + 0.5 * t.d2v_dhangle2[j] * th**2 \
        + t.dv_dv0[j] * dv0 + 0.5 * t.d2v_dv02[j] * dv0**2
    h = t.drift[j] + t.dh_dangle[j] * th + t.dh_dvangle[j] * tv + 0.5 * t.d2h_dvangle2[j] * tv**2 \
        + (t.dh_dwind[j] + t.dh_dwind_dv0[j] * dv0) * dw + t.dh_dv0[j] * dv0 + 0.5 * t.d2h_dv02[j] * dv0**2
    return h, v


def test_per_row_tables_layouts_and_the_nominal_offset_follow_the_form():
    """Each row of a per-row table (N, ranges) serves its own burst's rounds; the
    range-major layout holds the same points transposed; `from_nominal` leaves out exactly
    the drop and drift; broadcast deviations count per shot."""
    rng = np.random.default_rng(3)
    f = Flight(crosswind=2.0)
    v0 = np.array([880.0, 915.0, 940.0])
    rows = row_tables(f, RANGES, v0)
    av, ah = rng.uniform(-0.01, 0.04, (3, 5)), rng.uniform(-0.02, 0.02, (3, 5))
    dv0, dw = rng.normal(0.0, 8.0, (3, 5)), 1.5
    by_shot = rows.impacts(av, ah, dv0, dw)  # (3, 5, ranges, 2)
    by_range = rows.impacts(av, ah, dv0, dw, range_major=True, from_nominal=True)  # (ranges, 3, 5, 2)
    assert by_shot.shape == (3, 5, len(RANGES), 2) and by_range.shape == (len(RANGES), 3, 5, 2)
    for i, v in enumerate(v0):
        exact = f.table(RANGES, float(v))
        for j in range(len(RANGES)):
            h, vv = _form_written_out(exact, av[i], ah[i], dv0[i], dw, j)
            np.testing.assert_allclose(by_shot[i, :, j, 0], h, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(by_shot[i, :, j, 1], vv, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(by_range[j, i, :, 0], h - exact.drift[j], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(by_range[j, i, :, 1], vv - exact.drop[j], rtol=1e-9, atol=1e-9)


def test_a_shared_table_takes_angles_of_any_shape_and_nan_stays_nan():
    f = Flight()
    t = f.table(RANGES, 915.0)
    av = np.full((2, 3, 4), 0.01)
    av[1, 2, 3] = np.nan  # a round not fired
    out = t.impacts(av, 0.0)
    assert out.shape == (2, 3, 4, len(RANGES), 2)
    assert np.isnan(out[1, 2, 3]).all() and np.isfinite(out[0]).all()
    h, v = _form_written_out(t, 0.01, 0.0, 0.0, 0.0, 2)
    assert out[0, 0, 0, 2, 0] == pytest.approx(h, abs=1e-12) and out[0, 0, 0, 2, 1] == pytest.approx(v, abs=1e-12)
    assert t.impacts(0.01, 0.0).shape == (len(RANGES), 2)


def test_a_per_row_table_refuses_angles_of_another_row_count():
    from shoulderfire import InputError

    rows = row_tables(Flight(), RANGES, np.array([900.0, 915.0]))
    with pytest.raises(InputError, match="2 rows"):
        rows.impacts(np.zeros((3, 5)), np.zeros((3, 5)))
    with pytest.raises(InputError, match="2 rows"):
        rows.impacts(0.0, 0.0)
