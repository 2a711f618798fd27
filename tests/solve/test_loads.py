"""What the shooter's body takes: against scipy on the independent reference model,
an energy balance, and closed forms."""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

import shoulderfire as sf
from reference_model import PAPER, rhs_factory, solve_reference
from shoulderfire.analyses import montecarlo, sensitivity

TIGHT = dict(rtol=1e-11, atol=1e-13)


def _reference_loads(params, **burst):
    """Peak shoulder force and its time, impulse and dissipation from scipy's dense output."""
    p = {**PAPER, **params}
    _, pieces = solve_reference(params, dense=True, rtol=1e-12, atol=1e-14, **burst)

    def fs(sol, t):
        y = sol.sol(t)
        return p["K1"] * (p["X0"] - y[0]) - p["C1"] * y[2]

    def integral(fn):
        return sum(quad(lambda t, s=s: fn(s, t), s.t[0], s.t[-1], epsabs=1e-13, limit=200)[0] for s in pieces)

    impulse = integral(fs)
    d1 = integral(lambda s, t: p["C1"] * s.sol(t)[2] ** 2)
    d2 = integral(lambda s, t: p["C2"] * s.sol(t)[3] ** 2)
    best = (-math.inf, 0.0)
    for s in pieces:
        grid = np.linspace(s.t[0], s.t[-1], 200)
        i = int(np.argmax(fs(s, grid)))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        r = minimize_scalar(lambda t, s=s: -fs(s, t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if -r.fun > best[0]:
            best = (-r.fun, r.x)
    return best[0], best[1], impulse, d1, d2


OTHER_BURST = {"shape": "triangular", "rounds": 4, "impulse": 5.0, "rate_rpm": 900.0}


@pytest.mark.parametrize("params,burst", [({}, {}), ({"K1": 3500.0, "C1": 150.0, "C2": 30.0}, OTHER_BURST)])
def test_loads_match_scipy_on_the_reference_model(params, burst):
    peak, t_peak, impulse, d1, d2 = _reference_loads(params, **burst)
    res = sf.simulate(sf.Params(**params), sf.Burst(**burst), t_end=0.3, **TIGHT)  # the reference's t_end
    assert res.peak_shoulder_force == pytest.approx(peak, rel=1e-8)
    assert res.shoulder_force_time == pytest.approx(t_peak, abs=1e-6)
    assert res.shoulder_impulse == pytest.approx(impulse, rel=1e-8)
    assert res.dissipated_recoil == pytest.approx(d1, rel=1e-7)
    assert res.dissipated_pitch == pytest.approx(d2, rel=1e-7)


def _gas_work(res, generalized_velocity):
    """The work of the gas force, int F(t) v_F(t) dt, by 64-point Gauss-Legendre over
    each pulse (where F is smooth), the states at the nodes by dense output."""
    b, t_end = res.burst, res.t_end
    x, w = np.polynomial.legendre.leggauss(64)
    nodes, weights = [], []
    for t0 in b.shot_times:
        a, c = t0, min(t0 + b.duration, t_end)
        nodes.append(a + (x + 1) * (c - a) / 2)
        weights.append(w * (c - a) / 2)
    t, wt = np.concatenate(nodes), np.concatenate(weights)
    order = np.argsort(t)
    t, wt = t[order], wt[order]
    dense = sf.simulate(res.params, b, t_eval=t, t_end=t_end, gravity=res.gravity, **TIGHT)
    return float(np.sum(wt * b.force(t, t_end) * generalized_velocity(dense)))


@pytest.mark.parametrize("gravity", ["compensated", "raw", "off"])
def test_energy_balance_planar(gravity):
    # Work of F(t) = change of kinetic + potential energy + energy dissipated.
    p = sf.Params(C1=200.0)
    res = sf.simulate(p, gravity=gravity, **TIGHT)
    work = _gas_work(res, lambda d: -d.xdot + p.delta_p * d.thetadot)
    _, energy = rhs_factory(p.as_dict(), gravity)
    change = energy(res.y[:, -1]) - energy(res.y[:, 0])
    assert work == pytest.approx(change + res.energy_dissipated, rel=1e-8)
    assert res.energy_stored == pytest.approx(0.5 * p.K1 * (res.x[-1] - p.X0) ** 2
                                              + 0.5 * p.K2 * res.pitch[-1] ** 2, rel=1e-12)


def test_energy_balance_spatial():
    import spatial_reference as ref  # in-repo: a broken reference fails here, never skips

    p = sf.SpatialParams(e=0.08, C3=40.0, theta0=0.05)
    res = sf.simulate(p, **TIGHT)
    work = _gas_work(res, lambda d: -d.xdot + p.delta_p * d.thetadot - p.e * np.cos(d.theta) * d.y[5])
    # T + V from MODEL.md's kinematics (the sympy derivation's mass matrix and potential).
    energy = ref.energy_function({k: v for k, v in p.as_dict().items() if k in ref.NAMES}, "compensated")
    change = energy(res.y[:, -1]) - energy(res.y[:, 0])
    assert res.dissipated_yaw > 0
    assert work == pytest.approx(change + res.energy_dissipated, rel=1e-8)


def test_free_recoil_and_the_batch_agree_with_single_solves():
    b = sf.simulate_batch({"K1": [1500.0, 2500.0], "MA": [4.0, 5.0]}, burst_values={"impulse": [5.0, 7.0]},
                          t_eval=np.linspace(0, 0.3, 31))
    np.testing.assert_allclose(b.free_recoil_velocity, [5.0 / 4.0, 7.0 / 5.0])
    np.testing.assert_allclose(b.free_recoil_energy, [25.0 / 8.0, 49.0 / 10.0])
    for i, (k1, ma, j) in enumerate(((1500.0, 4.0, 5.0), (2500.0, 5.0, 7.0))):
        one = sf.simulate(sf.Params(K1=k1, MA=ma), sf.Burst(impulse=j), t_eval=np.linspace(0, 0.3, 31))
        assert one.free_recoil_energy == pytest.approx(j * j / (2 * ma))
        for name in ("peak_shoulder_force", "shoulder_force_time", "shoulder_impulse", "dissipated_recoil",
                     "dissipated_pitch", "energy_stored"):
            assert getattr(b, name)[i] == getattr(one, name), name
        np.testing.assert_allclose(b.shoulder_force[i], one.shoulder_force, rtol=1e-15)
        np.testing.assert_allclose(one.shoulder_force, k1 * (0.205 - one.x) - 300.0 * one.xdot)
    frame = b.to_frame()
    assert {"peak_shoulder_force", "energy_absorbed", "free_recoil_energy"} <= set(frame.columns)
    with pytest.raises(sf.InputError, match="t_eval"):
        _ = sf.simulate_batch({"K1": [1500.0]}).shoulder_force


def test_failed_solves_report_nan_loads():
    b = sf.simulate_batch({"K1": [1500.0, 2500.0]}, max_steps=10)
    assert not b.success.any() and np.isnan(b.peak_shoulder_force).all() and np.isnan(b.energy_absorbed).all()


def test_montecarlo_summarises_registry_outputs_exactly():
    res = montecarlo.run(dists={"K1": "normal:rel_sd=0.2", "C1": "normal:rel_sd=0.2"}, n=6000, seed=3,
                            keep="all", progress=False, outputs=("peak_shoulder_force", "energy_absorbed", "impact"))
    for name in ("peak_shoulder_force", "energy_absorbed", "impact"):
        v = res.outputs[name]
        o = res.summary["outputs"][name]
        assert o["mean"] == pytest.approx(v.mean(), rel=1e-12) and o["sd"] == pytest.approx(v.std(ddof=1), rel=1e-9)
        exact = np.quantile(v, 0.95, method="lower")
        assert abs(o["percentiles"][95] - exact) <= 1e-4 * abs(exact - v[:4096].mean()) + 1e-15
    assert "peak_shoulder_force" in res.report()
    with pytest.raises(sf.InputError, match="outputs"):
        montecarlo.run(dists={"K1": "normal:rel_sd=0.2"}, n=10, outputs=("nope",), progress=False)
    with pytest.raises(sf.InputError, match="target"):
        montecarlo.run(dists={"K1": "normal:rel_sd=0.2"}, n=10, outputs=("hit_any",), progress=False)


def test_load_objectives_in_sensitivity_and_optimisation():
    res = sensitivity.oat(names=("K1", "C1"), points=5, objective="peak_shoulder_force")
    base = sf.simulate()
    assert res.base_objective == pytest.approx(base.peak_shoulder_force, rel=1e-12)
    best = sf.optimize("energy_absorbed", vary={"C1": (100.0, 600.0)}, maxiter=5, popsize=5, seed=1, polish=False)
    assert best.fun == pytest.approx(sf.simulate(sf.Params(C1=best.values["C1"])).energy_absorbed, rel=1e-12)
