"""Muzzle devices and the bullet's launch (MODEL.md "Beyond the muzzle"): the generalized
forces against their sympy derivation from p_M, whole bursts against scipy's DOP853 on
the sympy equations, the limits, momentum and energy, jump in closed form, bad values."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, simpson

import shoulderfire as sf
import spatial_reference as ref
from shoulderfire import _core
from shoulderfire.inputs.devices import DEVICES

DEVICE = dict(eta=0.3, kappa_v=0.04, kappa_h=0.03)


def _planar_state(y6):
    return np.array([y6[0], y6[1], y6[3], y6[4]])


@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_kernel_forces_match_the_sympy_derivation(model):
    """The axial force and the ports' normal forces enter as G . dp_M/dq (sympy), at
    random states, parameters and forces."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        fields = dict(K1=rng.uniform(500, 4000), C2=rng.uniform(20, 120), theta0=rng.uniform(-0.3, 0.3),
                      Lm=rng.uniform(0.2, 0.9), delta_p=rng.uniform(-0.05, 0.05))
        if model == "spatial":
            fields.update(e=rng.uniform(-0.1, 0.1), psi0=rng.uniform(-0.2, 0.2))
            params = sf.SpatialParams(**fields)
        else:
            params = sf.Params(**fields)
        p = ref.full_params({**params.as_dict(), **({} if model == "spatial" else {"e": 0.0})})
        yaw = model == "spatial"
        y6 = np.array([0.2 + 0.02 * rng.standard_normal(), fields["theta0"] + 0.1 * rng.standard_normal(),
                       (p["psi0"] + 0.1 * rng.standard_normal()) if yaw else 0.0,
                       rng.standard_normal(), rng.standard_normal(), rng.standard_normal() if yaw else 0.0])
        force, fv, fh = rng.uniform(0, 5000), rng.uniform(-300, 300), rng.uniform(-300, 300)
        if model == "planar":
            fh = 0.0  # no yaw: the lateral ports do nothing
        want = ref.accel(p, y6, force, fv, fh)
        y = y6 if model == "spatial" else _planar_state(y6)
        got = _core.rhs(params._row, force, y, "compensated", model, normal_v=fv, normal_h=fh)
        n = len(y) // 2
        np.testing.assert_allclose(got[n:], want[:n], rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(got[:n], y[n:])


CASES = [
    ("planar", "half-sine", dict(DEVICE, kappa_h=0.0), "dopri5"),
    ("planar", "bore-exp", dict(eta=0.45, kappa_v=0.01, kappa_h=0.0), "dop853"),
    ("spatial", "half-sine", DEVICE, "dop853"),
    ("spatial", "triangular", dict(eta=1.2, kappa_v=-0.02, kappa_h=0.05), "dopri5"),
    ("spatial", "rectangular", dict(eta=0.0, kappa_v=0.0, kappa_h=-0.04), "dop853"),
]


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # eta = 1.2: a brake that throws gas back
@pytest.mark.parametrize("model,shape,device,method", CASES)
def test_bursts_with_devices_match_scipy_on_the_sympy_equations(model, shape, device, method):
    fields = dict(K1=1500.0, C2=50.0, theta0=0.05, Lm=0.6)
    params = sf.SpatialParams(e=0.06, psi0=0.02, **fields) if model == "spatial" else sf.Params(**fields)
    burst = sf.Burst(rounds=4, shape=shape, muzzle_velocity=800.0, **device)
    res = sf.simulate(params, burst, rtol=1e-11, atol=1e-13, method=method)
    p = {**params.as_dict(), **device, "v0": 800.0, **({} if model == "spatial" else {"e": 0.0})}
    launches = []
    y_ref, bores = ref.solve_spatial_reference(p, shape=shape, rounds=4, t_end=res.t_end, launches=launches)
    y_end = res.y[:, -1]
    np.testing.assert_allclose(y_end, y_ref if model == "spatial" else _planar_state(y_ref), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(res.shot_angles, [v for _, v in bores], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(res.launch_angles, [v for _, v in launches], rtol=1e-6, atol=1e-9)
    if model == "spatial":
        np.testing.assert_allclose(res.shot_angles_h, [h for h, _ in bores], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(res.launch_angles_h, [h for h, _ in launches], rtol=1e-6, atol=1e-9)
    # The device moves the group: the reference without it differs by far more than 1e-6.
    assert not np.allclose(res.shot_angles, sf.simulate(params, burst.replace(eta=0.0, kappa_v=0.0, kappa_h=0.0),
                                                         method=method).shot_angles, rtol=1e-3)


@pytest.mark.parametrize("model,gravity", [("planar", "raw"), ("spatial", "raw"), ("spatial", "off")])
def test_raised_aims_and_other_gravity_modes_with_a_device_match_scipy(model, gravity):
    fields = dict(theta0=0.3, K2=80.0, C1=250.0, Lm=0.45, delta_p=0.03)
    params = sf.SpatialParams(e=-0.04, psi0=-0.1, **fields) if model == "spatial" else sf.Params(**fields)
    device = dict(eta=0.6, kappa_v=0.08, kappa_h=-0.05 if model == "spatial" else 0.0)
    burst = sf.Burst(rounds=3, shape="bore-exp", barrel_time=1.2e-3, duration=4e-3, **device)
    res = sf.simulate(params, burst, gravity=gravity, rtol=1e-11, atol=1e-13)
    p = {**params.as_dict(), **device, **({} if model == "spatial" else {"e": 0.0})}
    launches = []
    y_ref, bores = ref.solve_spatial_reference(p, gravity=gravity, shape="bore-exp", rounds=3, duration=4e-3,
                                               barrel_time=1.2e-3, t_end=res.t_end, launches=launches)
    np.testing.assert_allclose(res.y[:, -1], y_ref if model == "spatial" else _planar_state(y_ref), rtol=1e-6,
                               atol=1e-9)
    np.testing.assert_allclose(res.launch_angles, [v for _, v in launches], rtol=1e-6, atol=1e-9)


def test_per_row_devices_in_a_batch_equal_single_solves():
    eta, kv, kh = [0.0, 0.2, 0.5, 0.3], [0.0, 0.05, -0.02, 0.1], [0.0, 0.0, 0.04, -0.03]
    v0 = [915.0, 800.0, 700.0, 950.0]
    b = sf.simulate_batch({"K1": [1500.0, 2000.0, 2500.0, 3000.0]}, sf.Burst(rounds=4), model="spatial",
                          burst_values={"eta": eta, "kappa_v": kv, "kappa_h": kh, "muzzle_velocity": v0})
    for i in range(4):
        one = sf.simulate(sf.SpatialParams(K1=b.param_rows[i, 4]),
                          sf.Burst(rounds=4, eta=eta[i], kappa_v=kv[i], kappa_h=kh[i], muzzle_velocity=v0[i]))
        for name in ("y_end", "shot_angles", "launch_angles", "launch_angles_h", "nfev"):
            np.testing.assert_array_equal(getattr(b, name)[i], getattr(one, name))


def test_a_bare_muzzle_is_the_paper_model():
    """The bare muzzle's (device fields all 0) burst against the independent reference of
    MODEL.md's planar equations (tests/support/reference_model.py, scipy at rtol 1e-12);
    the explicit zeros and the defaults are the same object (plumbing, kept as such)."""
    from reference_model import solve_reference

    assert sf.Burst(rounds=5) == sf.Burst(rounds=5, eta=0.0, kappa_v=0.0, kappa_h=0.0)
    for k1 in (1500.0, 2500.0):
        res = sf.simulate(sf.Params(K1=k1), sf.Burst(rounds=5, eta=0.0, kappa_v=0.0, kappa_h=0.0),
                          rtol=1e-11, atol=1e-13)
        y_ref, _ = solve_reference({"K1": k1}, rounds=5, t_end=res.t_end)
        np.testing.assert_allclose(res.y_end, y_ref, rtol=1e-7, atol=1e-10)
    # kappa_h = 0 and e = 0: the spatial model is the planar one, device and all.
    burst = sf.Burst(rounds=5, eta=0.3, kappa_v=0.04)
    sp = sf.simulate(sf.SpatialParams(e=0.0), burst, rtol=1e-11, atol=1e-13)
    pl = sf.simulate(sf.Params(), burst, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(sp.shot_angles, pl.shot_angles, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(sp.launch_angles, pl.launch_angles, rtol=1e-9, atol=1e-13)
    assert sp.psi_end == 0.0 and np.all(sp.launch_angles_h == 0.0)


@pytest.mark.parametrize("shape,bore", [
    ("half-sine", lambda J, tb, tau: J * (1 - math.cos(math.pi * tb / tau)) / 2),
    ("rectangular", lambda J, tb, tau: J * tb / tau),
    ("triangular", lambda J, tb, tau: J * 2 * (tb / tau) ** 2),  # tb <= tau / 2
])
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # eta = 1.5, K1 = C1 = 0
@pytest.mark.parametrize("eta", [0.0, 0.35, 1.5])
def test_the_weapon_receives_the_in_bore_impulse_and_1_minus_eta_of_the_jet(shape, bore, eta):
    # No spring, damper, gravity or lever arm: nothing but the gas moves the weapon, so
    # M_A x_dot after the pulse is minus the axial impulse it received.
    params = sf.Params(K1=0.0, C1=0.0, delta=0.0, delta_p=0.0)
    burst = sf.Burst(rounds=1, shape=shape, eta=eta, barrel_time=1e-3, duration=3e-3)
    res = sf.simulate(params, burst, gravity="off", t_end=0.004, rtol=1e-12, atol=1e-14)
    jb = bore(6.0, 1e-3, 3e-3)
    assert res.y[2, -1] * params.MA == pytest.approx(-(jb + (1 - eta) * (6.0 - jb)), rel=1e-9)
    assert np.all(res.y[1] == params.theta0)


def test_a_cartridge_burst_splits_its_impulse_as_the_textbook_says():
    b = sf.Burst.from_cartridge("5.56x45-M855")
    from shoulderfire.inputs.ammunition import cartridge

    c = cartridge("5.56x45-M855")
    want = c.bullet_mass * c.muzzle_velocity + 0.5 * c.charge_mass * c.muzzle_velocity
    assert b.bore_impulse == pytest.approx(want, rel=1e-12) and b.muzzle_velocity == c.muzzle_velocity
    tb, tau = b.barrel_time, b.duration
    in_bore = quad(lambda t: float(b.force(np.array([t]))[0]), 0, tb, limit=200)[0]
    jet = quad(lambda t: float(b.force(np.array([t]))[0]), tb, tau, limit=200)[0]
    assert in_bore == pytest.approx(want, rel=1e-9)
    assert jet == pytest.approx(c.charge_mass * (c.gas_velocity_factor - 0.5) * c.muzzle_velocity, rel=1e-9)


def test_energy_balance_with_the_devices_work():
    """T + V at t_end = the work of the gas and of the ports minus what the dampers took."""
    params = sf.SpatialParams()
    device = dict(eta=0.3, kappa_v=0.05, kappa_h=0.03)
    burst = sf.Burst(rounds=2, **device)
    t_end = 0.2
    p = ref.full_params({**params.as_dict(), **device}, "off")
    work = 0.0
    for k in range(2):
        t0 = k * burst.period
        for a, b, jet in ((t0, t0 + burst.barrel_time, False), (t0 + burst.barrel_time, t0 + burst.duration, True)):
            t = np.linspace(a, b, 2001)
            y = sf.simulate(params, burst, gravity="off", t_end=t_end, t_eval=t, rtol=1e-12, atol=1e-14).y
            f = burst.force(t)
            ax, fv, fh = ((1 - device["eta"]) * f, device["kappa_v"] * f, device["kappa_h"] * f) if jet else (f, 0, 0)
            th, u = y[1], y[0] + params.Lm
            power = (-ax * y[3] + ax * params.delta_p * y[4] - ax * params.e * np.cos(th) * y[5]
                     - fv * u * y[4] + fv * params.e * np.sin(th) * y[5]
                     + fh * (u * np.cos(th) - params.delta_p * np.sin(th)) * y[5])
            work += simpson(power, x=t)
    res = sf.simulate(params, burst, gravity="off", t_end=t_end, rtol=1e-12, atol=1e-14)
    y = res.y[:, -1]
    m = np.array(ref._compiled()[0](*y, 0.0, 0.0, 0.0, *(p[n] for n in ref.NAMES)), dtype=float)
    kinetic = 0.5 * y[3:] @ m @ y[3:]
    stored = 0.5 * (params.K1 * (y[0] - params.X0) ** 2 + params.K2 * (y[1] - params.theta0) ** 2
                    + params.K3 * (y[2] - params.psi0) ** 2)
    assert res.energy_stored == pytest.approx(stored, rel=1e-12)
    assert kinetic + stored == pytest.approx(work - res.energy_dissipated, rel=1e-6)


def test_jump_is_the_muzzles_velocity_across_the_bore():
    """At muzzle exit the bullet leaves at v0 along the bore plus the muzzle point's
    velocity: x_dot - delta' theta_dot along it, (x + Lm) theta_dot across (closed form)."""
    params = sf.Params(K1=3000.0, C2=20.0, Lm=0.7)
    burst = sf.Burst(rounds=3, muzzle_velocity=400.0)
    exits = burst.muzzle_exit_times
    res = sf.simulate(params, burst)
    at = sf.simulate(params, burst, t_eval=exits).y
    jump = np.arctan2((at[0] + params.Lm) * at[3], 400.0 + at[2] - params.delta_p * at[3])
    np.testing.assert_allclose(res.launch_angles - res.shot_angles, jump, rtol=1e-12, atol=1e-16)
    assert np.all(np.abs(jump[1:]) > 1e-6)  # the muzzle is moving at the later shots


def test_launch_moves_the_documented_impacts_by_about_a_hundredth_of_a_milliradian():
    res = sf.simulate()
    jump = res.launch_angles - res.shot_angles
    assert np.all(np.abs(jump) < 5e-5) and abs(jump[-1]) > 1e-6


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["eta", "kappa_v", "kappa_h", "muzzle_velocity"]),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(float("nan"))))
def test_device_fields_are_checked(name, value):
    limits = {"eta": (0.0, 2.0), "kappa_v": (-1.0, 1.0), "kappa_h": (-1.0, 1.0), "muzzle_velocity": (50.0, 1e4)}
    low, high = limits[name]
    ok = math.isfinite(value) and low <= value <= high
    if ok:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sf.ParameterWarning)
            sf.Burst(**{name: value})
    else:
        with pytest.raises(sf.InputError, match=name):
            sf.Burst(**{name: value})


@pytest.mark.parametrize("value", [0.0, -0.1, float("nan"), float("inf"), 2e3])
def test_the_muzzle_distance_is_checked(value):
    with pytest.raises(sf.InputError, match="Lm"):
        sf.Params(Lm=value)


def test_bore_impulse_needs_the_bore_exp_shape_and_its_range():
    with pytest.raises(sf.InputError, match="bore-exp"):
        sf.Burst(bore_impulse=2.0)
    with pytest.raises(sf.InputError, match="bore_impulse"):
        sf.Burst(shape="bore-exp", bore_impulse=7.0)


def test_every_preset_is_valid_labelled_and_documented():
    from pathlib import Path

    page = (Path(__file__).resolve().parents[2] / "docs" / "devices.md").read_text()
    for name, d in DEVICES.items():
        b = sf.Burst().with_device(name)
        assert (b.eta, b.kappa_v, b.kappa_h) == (d.eta, d.kappa_v, d.kappa_h)
        assert d.source and d.description and f"`{name}`" in page
        assert name == "bare" or any(w in d.source for w in ("vendor claim", "secondary", "assumption"))
    assert not sf.Burst().with_device("bare").has_device
    with pytest.raises(sf.InputError, match="two-port-brake"):
        sf.Burst().with_device("two-port brake")
