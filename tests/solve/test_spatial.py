"""The spatial model against its sympy derivation (tests/support/spatial_reference.py), and
its Python API."""
import math

import numpy as np
import pytest
import sympy as sp

import shoulderfire as sf
import spatial_reference as ref
from shoulderfire import _core
from shoulderfire.analyses import montecarlo, sensitivity


def test_derived_mass_matrix_has_model_md_facts():
    M, f, P, _, qs, qds, _, _ = ref.derivation()
    x, th = qs[0], qs[1]
    c, s = sp.cos(th), sp.sin(th)
    m33 = (P["IT"] + (P["IA"] + P["IB"]) * c ** 2
           + P["MA"] * ((x * c - P["delta"] * s) ** 2 + P["e"] ** 2)
           + P["MB"] * ((P["L0"] * c - P["delta0"] * s) ** 2 + P["e"] ** 2))
    assert sp.simplify(M[2, 2] - m33) == 0
    assert sp.simplify(M - M.T) == sp.zeros(3, 3)
    at_zero = {P["e"]: 0}
    assert sp.simplify(M[0, 2].subs(at_zero)) == 0 and sp.simplify(M[1, 2].subs(at_zero)) == 0
    # With e = 0 the psi equation does not drive x or theta.
    assert sp.simplify(sp.diff(f[0].subs(at_zero), qs[2])) == 0


@pytest.mark.parametrize("gravity", ["compensated", "raw", "off"])
def test_kernel_equals_the_sympy_equations_at_random_states(gravity):
    rng = np.random.default_rng(11)
    for _ in range(40):
        p = sf.SpatialParams(K1=rng.uniform(500, 4000), C2=rng.uniform(5, 100), e=rng.uniform(-0.2, 0.2),
                             IT=rng.uniform(0.2, 3), K3=rng.uniform(0, 300), C3=rng.uniform(0, 200),
                             theta0=rng.uniform(-0.5, 0.5), psi0=rng.uniform(-0.5, 0.5),
                             delta=rng.uniform(-0.05, 0.05), X0=rng.uniform(0.1, 0.4))
        y = np.array([p.X0 + rng.normal(0, 0.03), p.theta0 + rng.normal(0, 0.2), p.psi0 + rng.normal(0, 0.2),
                      *rng.normal(0, 2.0, 3)])
        force = rng.uniform(0, 3000)
        got = _core.rhs(p.to_array(), force, y, gravity, "spatial")
        want = ref.accel(ref.full_params(p.as_dict(), gravity), y, force)
        np.testing.assert_allclose(got[:3], y[3:], rtol=0, atol=0)
        np.testing.assert_allclose(got[3:], want, rtol=1e-10, atol=1e-10 * np.abs(want).max())


@pytest.mark.parametrize("method", sf.METHODS)
@pytest.mark.parametrize("gravity", ["compensated", "raw"])
def test_burst_matches_scipy_on_the_sympy_equations(gravity, method):
    p = sf.SpatialParams(theta0=0.1, psi0=-0.2, e=0.07)
    res = sf.simulate(p, gravity=gravity, rtol=1e-11, atol=1e-13, method=method)
    y, shots = ref.solve_spatial_reference(p.as_dict(), gravity)
    np.testing.assert_allclose(res.y[:, -1], y, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(res.shot_angles_h, [h for h, _ in shots], rtol=1e-6, atol=1e-11)
    np.testing.assert_allclose(res.shot_angles, [v for _, v in shots], rtol=1e-6, atol=1e-11)
    assert res.psi_end == pytest.approx(y[2] - p.psi0, rel=1e-6)


def test_zero_offset_is_the_planar_model():
    planar = sf.simulate(sf.Params(K1=1500.0), rtol=1e-10, atol=1e-12)
    spatial = sf.simulate(sf.Params(K1=1500.0), model="spatial", rtol=1e-10, atol=1e-12)
    assert spatial.model == "spatial" and spatial.params.e == 0.05
    flat = sf.simulate(sf.SpatialParams(K1=1500.0, e=0.0), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(flat.shot_angles, planar.shot_angles, rtol=0, atol=1e-12)
    assert flat.theta_end == pytest.approx(planar.theta_end, abs=1e-12)
    assert flat.psi_end == 0.0 and np.all(flat.shot_angles_h == 0.0)
    assert abs(spatial.psi_end) > 1e-3  # the offset turns the torso


def test_default_burst_climbs_and_drifts_right():
    res = sf.simulate(model="spatial")
    pts = res.impact_points(100.0)
    assert np.all(np.diff(pts[:, 0]) > 0) and np.all(np.diff(pts[:, 1]) > 0)
    assert res.psi_end < 0  # muzzle to the right = negative yaw
    # The offsets are R tan(angle) of the recorded angles.
    np.testing.assert_allclose(pts[:, 0], 100 * np.tan(res.launch_angles_h))


def test_batch_matches_single_solves_and_names_the_model():
    rows = [sf.SpatialParams(K1=k, e=e) for k, e in ((1500.0, 0.03), (2500.0, -0.04))]
    b = sf.simulate_batch(rows)
    assert b.model == "spatial" and b.y_end.shape == (2, 6)
    for i, p in enumerate(rows):
        one = sf.simulate(p)
        assert b.psi_end[i] == one.psi_end and b.peak_yaw[i] == one.peak_yaw
        np.testing.assert_array_equal(b.shot_angles_h[i], one.shot_angles_h)
    m = sf.simulate_batch({"e": [0.03, -0.04], "K1": [1500.0, 2500.0]}, model="spatial")
    np.testing.assert_array_equal(m.shot_angles_h, b.shot_angles_h)
    frame = b.to_frame()
    assert {"psi_end", "peak_yaw", "psi_final", "shot1_h_offset"} <= set(frame.columns)
    assert b.output("psi_end").shape == (2,)


def test_spatial_inputs_are_checked():
    with pytest.raises(sf.InputError, match="IT"):
        sf.SpatialParams(IT=0.0)
    with pytest.raises(sf.InputError, match="model='spatial'"):
        sf.simulate_batch(np.tile(sf.SpatialParams().to_array(), (2, 1)))
    with pytest.raises(sf.InputError, match="yaw fields would be ignored"):
        sf.simulate(sf.SpatialParams(), model="planar")
    with pytest.raises(sf.InputError, match="model"):
        sf.simulate(model="3d")
    with pytest.raises(sf.InputTypeError, match="SpatialParams"):
        sf.simulate_batch({"K3": [1.0]})
    with pytest.raises(sf.InputError, match="spatial model"):
        sf.simulate_batch({"K1": [1.0e3]}).output("psi_end")
    with pytest.raises(sf.InputError, match="row 1"):
        sf.simulate_batch({"psi0": [0.0, 2.0]}, model="spatial")


def test_free_torso_angular_momentum_from_the_impulse_moment():
    # K3 = C3 = 0, no gravity: the vertical angular momentum p_psi = (M q_dot)_psi
    # after the pulses equals -e sum(J cos theta) to the accuracy of theta's change.
    p = sf.SpatialParams(K3=0.0, C3=0.0, e=0.08)
    res = sf.simulate(p, sf.Burst(rounds=1), gravity="off", t_end=0.004, rtol=1e-11, atol=1e-13)
    m_fn = ref._compiled()[0]
    y = res.y[:, -1]
    args = [*y, 0.0, 0.0, 0.0, *(ref.full_params(p.as_dict(), "off")[n] for n in ref.NAMES)]
    p_psi = (np.array(m_fn(*args), dtype=float) @ y[3:])[2]
    # theta moves by < 1e-3 rad during the 3 ms pulse: cos theta = 1 to 1e-6.
    assert p_psi == pytest.approx(-p.e * 6.0, rel=1e-5)
    assert math.isfinite(res.psi_end)


def test_state_properties_name_the_right_components():
    t = np.linspace(0, 0.3, 61)
    planar = sf.simulate(sf.Params(C1=250.0), t_eval=t, rtol=1e-10, atol=1e-12)
    flat = sf.simulate(sf.SpatialParams(C1=250.0, e=0.0, psi0=0.1), t_eval=t, rtol=1e-10, atol=1e-12)
    for name in ("x", "theta", "xdot", "thetadot", "recoil", "pitch"):
        np.testing.assert_allclose(getattr(flat, name), getattr(planar, name), rtol=1e-7, atol=1e-10,
                                   err_msg=name)
    np.testing.assert_allclose(flat.yaw, 0.0, atol=1e-15)
    turned = sf.simulate(sf.SpatialParams(psi0=0.1), t_eval=t)
    np.testing.assert_allclose(turned.yaw, turned.y[2] - 0.1)
    assert turned.xdot.min() < -1.0  # m/s: the recoil velocity, not the yaw rate


def test_analyses_take_the_spatial_model():
    # Morris on a yaw field: its elementary effects are the differences of psi_end along
    # each trajectory, so mu* > 0 for K3 and the planar fields still count.
    res = sensitivity.morris(names=("K3", "C2"), trajectories=4, seed=2, objective="psi_end", model="spatial",
                                keep=True)
    assert res.indices["mu_star"][0] > 0
    direct = sf.simulate_batch({"K3": res.samples[:, 0], "C2": res.samples[:, 1]}, model="spatial").psi_end
    np.testing.assert_array_equal(res.outputs, direct)
    with pytest.raises(sf.InputError, match="spatial model"):
        sensitivity.morris(names=("K3",), trajectories=4)
    with pytest.raises(sf.InputError, match="spatial model"):
        montecarlo.run(dists={"e": "normal:rel_sd=0.1"}, n=10, progress=False)


def test_calibration_fits_yaw_fields_from_a_yaw_channel():
    t = np.linspace(0.0, 0.25, 100)
    truth = sf.SpatialParams(K3=150.0, C3=60.0)
    r = sf.simulate(truth, t_eval=t)
    fit = sf.calibrate({"t": t, "yaw": r.yaw, "pitch": r.pitch}, fit=("K3", "C3"))
    assert fit.params.MODEL == "spatial"
    assert fit.values["K3"] == pytest.approx(150.0, rel=1e-5) and fit.values["C3"] == pytest.approx(60.0, rel=1e-5)
    with pytest.raises(sf.InputError, match="spatial model"):
        sf.calibrate({"t": t, "yaw": r.yaw}, fit=("K1",), model="planar")
