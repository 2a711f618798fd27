"""The output registry: one definition per output, used by every analysis."""
import itertools
import math

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import optimization, sensitivity
from shoulderfire.inputs.flight import Engagement, ErrorBudget, Flight
from shoulderfire.plots import plotting

TARGET = sf.Target(width=0.6, height=0.9, center_h=0.1, center_v=0.2, dispersion_mrad=1.5)
# The same target with the bullet's flight, no shared error: the hits-at-range outputs are
# then the independent shots' of the flight's mean points (written out below).
AT = Engagement(target=TARGET, flight=Flight(crosswind=2.0), budget=ErrorBudget(muzzle_velocity_sd=5.0))


@pytest.fixture(scope="module")
def batch():
    n = 5
    return sf.simulate_batch({"K1": np.linspace(1500, 2500, n), "C2": np.linspace(40, 90, n),
                              "e": np.linspace(-0.05, 0.08, n), "MA": np.linspace(3.5, 5.5, n)}, sf.Burst(rounds=4),
                             model="spatial", t_end=0.4)


def _linear_quantile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = math.floor(pos)
    return v[lo] + (pos - lo) * (v[min(lo + 1, len(v) - 1)] - v[lo])


def _phi(z):
    return 0.5 * (1 + math.erf(z / math.sqrt(2)))


def _hit(h, v, r):
    """Rectangle hit probability of one shot, written out with math.erf."""
    s = r * 1.5e-3
    a, b = TARGET.width / 2, TARGET.height / 2
    dh, dv = h - TARGET.center_h, v - TARGET.center_v
    return (_phi((a - dh) / s) - _phi((-a - dh) / s)) * (_phi((b - dv) / s) - _phi((-b - dv) / s))


def _composed_from_the_table(b, r, i):
    """Plumbing, not an independent value: row i's hits at range r composed from the flight
    table's coefficients (each shot's mean point, its sds (R d, sqrt((S_v d)^2 + (dv/dv0
    muzzle_velocity_sd)^2)), the rectangle's normal probability, the shots independent). It checks that
    the output registry wires the table, the budget and the target together; the values
    themselves are checked against full point-mass flights of every shot in
    test_hits_at_range_match_full_point_mass_flights_of_each_shot below."""
    t = AT.flight.table([r], 915.0)
    d, sv0 = 1.5e-3, AT.budget.muzzle_velocity_sd
    sh = math.hypot(r * d, t.dh_dv0[0] * sv0)
    sv = math.hypot(t.dv_dangle[0] * d, t.dv_dv0[0] * sv0)
    p = []
    for av, ah in zip(b.launch_angles[i], b.launch_angles_h[i]):
        tv, th = math.tan(av), math.tan(ah)
        v = t.drop[0] + t.dv_dangle[0] * tv + 0.5 * t.d2v_dangle2[0] * tv ** 2 + 0.5 * t.d2v_dhangle2[0] * th ** 2
        h = t.drift[0] + r * th + t.dh_dvangle[0] * tv + 0.5 * t.d2h_dvangle2[0] * tv ** 2
        a, c = TARGET.width / 2, TARGET.height / 2
        dh, dv = h - TARGET.center_h, v - TARGET.center_v
        p.append((_phi((a - dh) / sh) - _phi((-a - dh) / sh)) * (_phi((c - dv) / sv) - _phi((-c - dv) / sv)))
    return {"range_hit_first": p[0], "range_hits_expected": sum(p), "range_hit_any": 1 - math.prod(1 - x for x in p)}


def _independent(name, b, r):
    """Each output written out again from the batch's arrays, burst by burst: the shot
    statistics from the bore's angles, the impacts from the launch directions."""
    a, ah = b.shot_angles, b.shot_angles_h
    la, lah = b.launch_angles, b.launch_angles_h
    rows = []
    if sf.OUTPUTS[name].needs_engagement:
        return np.array([_composed_from_the_table(b, r, i)[name] for i in range(len(b))])
    for i in range(len(b)):
        h, v = [r * math.tan(x) for x in lah[i]], [r * math.tan(x) for x in la[i]]
        mh, mv = sum(h) / len(h), sum(v) / len(v)
        radii = [math.hypot(x - mh, y - mv) for x, y in zip(h, v)]
        hits = [_hit(x, y, r) for x, y in zip(h, v)]
        miss_all = math.prod(1 - p for p in hits)
        rows.append({
            "theta_end": b.theta_end[i], "climb_last": a[i][-1], "impact_last": v[-1],
            "climb_max": max(a[i], key=abs),
            "peak_pitch": b.peak_pitch[i], "peak_recoil": b.peak_recoil[i],
            "shot_mean": a[i].mean(), "shot_spread": a[i].max() - a[i].min(), "shot_sd": a[i].std(ddof=1),
            "burst_spread": max(v) - min(v), "impact": sum(abs(y) for y in v) / len(v),
            "psi_end": b.psi_end[i], "peak_yaw": b.peak_yaw[i], "shot_h_mean": ah[i].mean(),
            "mpi_h": mh, "mpi_v": mv, "group_sd_h": np.std(h, ddof=1), "group_sd_v": np.std(v, ddof=1),
            "mean_radius": sum(radii) / len(radii), "group_r50": _linear_quantile(radii, 0.5),
            "group_r90": _linear_quantile(radii, 0.9),
            "extreme_spread": max(math.dist(p, q) for p, q in itertools.combinations(zip(h, v), 2)),
            "hit_expected": sum(hits), "hit_any": 1 - miss_all, "hit_mean": sum(hits) / len(hits),
            "peak_shoulder_force": b.peak_shoulder_force[i], "shoulder_force_time": b.shoulder_force_time[i],
            "shoulder_impulse": b.shoulder_impulse[i], "energy_stored": b.energy_stored[i],
            "energy_dissipated": b.dissipated_recoil[i] + b.dissipated_pitch[i] + b.dissipated_yaw[i],
            "energy_absorbed": b.dissipated_recoil[i] + b.dissipated_pitch[i] + b.dissipated_yaw[i]
            + b.energy_stored[i],
            "free_recoil_velocity": 6.0 / b.param_rows[i, 0], "free_recoil_energy": 36.0 / (2 * b.param_rows[i, 0]),
        }[name])
    return np.array(rows)


@pytest.mark.parametrize("name", sorted(n for n, o in sf.OUTPUTS.items() if not o.needs_cycle))
def test_every_output_is_wired_to_its_definition(batch, name):
    for r in (50.0, 300.0):
        np.testing.assert_allclose(batch.output(name, r, AT), _independent(name, batch, r), rtol=1e-12,
                                   atol=1e-15)
    out = sf.OUTPUTS[name]
    assert out.unit in ("rad", "m", "hits", "1", "N", "s", "N s", "J", "m/s") and out.is_angle == (out.unit == "rad")
    assert plotting._objective_display(name) == (out.label, out.display_unit, out.display_scale)


@pytest.fixture(scope="module")
def cycling():
    """Two automatic bursts of 3 rounds, one complete, one short-stroked, core and reference."""
    import carrier_reference as ref

    tight = dict(rtol=1e-10, atol=1e-13)
    burst = sf.Burst(rounds=3, group=sf.OperatingGroup())
    b = sf.simulate_batch({"K1": [2000.0, 2000.0]}, burst, burst_values={"J_c": [2.6, 1.2]}, **tight)
    refs = [ref.solve({"e": 0.0}, {"J_c": j}, rounds=3, max_step=2e-5) for j in (2.6, 1.2)]
    return b, refs


def test_every_operating_group_output_is_wired_to_its_definition(cycling):
    """The mechanism's outputs against the independent sympy/scipy solution of MODEL.md
    (tests/support/carrier_reference.py): its shot times, outcome, travel and dense maxima."""
    b, refs = cycling
    names = sorted(n for n, o in sf.OUTPUTS.items() if o.needs_cycle)
    assert names == ["carrier_peak_velocity", "cyclic_rate", "min_travel", "peak_buffer_force", "rounds_fired",
                     "short_stroke"]
    for i, r in enumerate(refs):
        t = r["shot_times"]
        want = {"cyclic_rate": 60 * (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 else math.nan,
                "rounds_fired": r["rounds_fired"], "short_stroke": float(r["outcome"] == "short-stroke"),
                "min_travel": r["travel"].min()}
        for name, value in want.items():
            got = b.output(name)[i]
            assert (math.isnan(value) and math.isnan(got)) or got == pytest.approx(value, rel=2e-5), (name, i)
    # The peaks against the reference's maxima over its (2e-5 s) steps: a lower bound, close.
    assert b.output("carrier_peak_velocity")[0] == pytest.approx(refs[0]["peak_sd"], rel=1e-4)
    assert b.output("carrier_peak_velocity")[0] >= refs[0]["peak_sd"] - 1e-9
    assert b.output("peak_buffer_force")[0] == pytest.approx(refs[0]["peak_fb"], rel=1e-3)
    assert b.output("peak_buffer_force")[1] == 0.0 == refs[1]["peak_fb"]
    for name in names:
        out = sf.OUTPUTS[name]
        assert plotting._objective_display(name) == (out.label, out.display_unit, out.display_scale)
        with pytest.raises(sf.InputError, match="operating group"):
            sf.simulate_batch({"K1": [2000.0]}).output(name)


def test_hits_at_range_match_full_point_mass_flights_of_each_shot(batch):
    """The hits-at-range outputs of one burst against scipy's point-mass flight of every
    shot (tests/support/point_mass.py): each mean point from a full solve along the shot's
    launch direction, the sds from central differences of full solves in the launch angle
    and the muzzle velocity. Nothing comes from the package's flight table."""
    pytest.importorskip("py_ballisticcalc")
    from support.point_mass import PointMass

    f, r, i, v0 = AT.flight, 300.0, 2, 915.0
    pm = PointMass(f.bullet.drag_table, f.bullet.bc, f.sight_height, f.temperature)
    zero = pm.zero(f.zero_range, v0)
    d, sv0, du, dv = 1.5e-3, AT.budget.muzzle_velocity_sd, 1e-4, 2.0
    p = []
    for av, ah in zip(batch.launch_angles[i], batch.launch_angles_h[i]):
        tv, th = math.tan(av), math.tan(ah)
        (h, v), = pm.shot([r], v0, zero, tv, th, f.crosswind)
        slope_v = (pm.shot([r], v0, zero, tv + du, th, f.crosswind) - pm.shot([r], v0, zero, tv - du, th,
                                                                               f.crosswind))[0] / (2 * du)
        slope_h = (pm.shot([r], v0, zero, tv, th + du, f.crosswind) - pm.shot([r], v0, zero, tv, th - du,
                                                                               f.crosswind))[0] / (2 * du)
        by_v0 = (pm.shot([r], v0 + dv, zero, tv, th, f.crosswind) - pm.shot([r], v0 - dv, zero, tv, th,
                                                                             f.crosswind))[0] / (2 * dv)
        sh, sv = math.hypot(slope_h[0] * d, by_v0[0] * sv0), math.hypot(slope_v[1] * d, by_v0[1] * sv0)
        a, c = TARGET.width / 2, TARGET.height / 2
        dh, dvv = h - TARGET.center_h, v - TARGET.center_v
        p.append((_phi((a - dh) / sh) - _phi((-a - dh) / sh)) * (_phi((c - dvv) / sv) - _phi((-c - dvv) / sv)))
    assert 0.05 < p[0] < 0.95  # a burst that is neither sure to hit nor sure to miss
    # The table's small-deviation form is good to well under 1 mm at these small launch
    # angles (measured: the probabilities agree to 1e-6); 1e-4 leaves room for the
    # differences' truncation and still fails on any misplaced term (a 1 mm bias in the
    # mean point moves p[0] by about 1e-3).
    assert batch.output("range_hit_first", r, AT)[i] == pytest.approx(p[0], abs=1e-4)
    assert batch.output("range_hits_expected", r, AT)[i] == pytest.approx(sum(p), abs=2e-4)
    assert batch.output("range_hit_any", r, AT)[i] == pytest.approx(1 - math.prod(1 - x for x in p), abs=1e-4)


@pytest.mark.parametrize("name", sorted(sf.OUTPUTS))
def test_every_output_is_an_analysis_objective(name):
    # The operating group's outputs need a burst whose group times the shots.
    burst = sf.Burst(group=sf.OperatingGroup()) if sf.OUTPUTS[name].needs_cycle else None
    res = sensitivity.oat(burst=burst, names=("K1",), points=3, objective=name, range_m=200.0, model="spatial",
                          target=AT)
    # The spread is R (max tan - min tan) for angles, max - min otherwise.
    y = res.curves["K1"]
    expected = 200.0 * (np.tan(y).max() - np.tan(y).min()) if sf.OUTPUTS[name].is_angle else y.max() - y.min()
    assert res.spread["K1"] == pytest.approx(expected, rel=1e-12)
    fn, unit = optimization.objective_function(name)
    assert unit == sf.OUTPUTS[name].unit


def test_planar_batches_have_a_vertical_group_and_refuse_spatial_outputs():
    b = sf.simulate_batch({"K1": [1500.0, 2500.0]})
    np.testing.assert_array_equal(b.output("mpi_h"), 0.0)
    np.testing.assert_allclose(b.output("extreme_spread"), b.output("burst_spread"), rtol=1e-14)
    for name in (n for n, o in sf.OUTPUTS.items() if o.spatial):
        with pytest.raises(sf.InputError, match="spatial model"):
            b.output(name)
        with pytest.raises(sf.InputError, match="spatial model"):
            sensitivity.oat(names=("K1",), points=2, objective=name)
    for name in (n for n, o in sf.OUTPUTS.items() if o.needs_target):
        with pytest.raises(sf.InputError, match="needs a target"):
            sensitivity.sobol(names=("K1",), n=4, objective=name)


def test_range_reaches_global_analyses():
    kw = dict(names=("K1", "C2"), n=64, seed=3, objective="burst_spread")
    near, far = sensitivity.sobol(range_m=100.0, keep=True, **kw), sensitivity.sobol(range_m=200.0, keep=True, **kw)
    np.testing.assert_allclose(far.outputs, 2.0 * near.outputs, rtol=1e-12)  # offsets are linear in R
    assert sf.OUTPUTS["theta_end"].signed and not sf.OUTPUTS["peak_recoil"].signed
    with pytest.raises(sf.InputError, match="objective"):
        sensitivity.oat(objective="nope")
