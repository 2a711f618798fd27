"""The shooter's delayed aim control against independent computations: the method of
steps on scipy's dense output (tests/support/dde_reference.py), the characteristic
roots of the linearised delayed loop, the undelayed limit, the saturation read back
from the trajectory, and the presets' crossover design."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import dde_reference
import shoulderfire as sf
from dde_reference import loop_roots
from reference_model import PAPER, rhs_factory
from shoulderfire.analyses import montecarlo, sensitivity

TIGHT = dict(rtol=1e-11, atol=1e-13)


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


CASES = {
    # name: (model, fields, burst keywords, gravity)
    "planar PD, 10 rounds": ("planar", dict(tau_c=0.2, Kp_theta=150.0, Kd_theta=8.0), dict(rounds=10), "compensated"),
    "planar saturated": ("planar", dict(tau_c=0.15, Kp_theta=300.0, Kd_theta=2.0, Tmax_theta=3.0), dict(rounds=6),
                         "compensated"),
    "planar raised aim, raw gravity": ("planar", dict(tau_c=0.1, Kp_theta=80.0, theta0=0.3), dict(rounds=4), "raw"),
    "planar with a device": ("planar", dict(tau_c=0.12, Kp_theta=120.0, Kd_theta=4.0, Tmax_theta=5.0, eta=0.3,
                                            kappa_v=0.05), dict(rounds=4), "compensated"),
    "spatial, both axes saturated": ("spatial", dict(tau_c=0.15, Kp_theta=200.0, Kd_theta=3.0, Tmax_theta=4.0,
                                                     Kp_psi=250.0, Kd_psi=5.0, Tmax_psi=3.0), dict(rounds=4),
                                     "compensated"),
    "spatial yaw only, device, raw gravity": ("spatial", dict(tau_c=0.1, Kp_psi=150.0, theta0=0.2, eta=0.2,
                                                              kappa_h=0.04), dict(rounds=3), "raw"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_delayed_loop_matches_the_method_of_steps_on_scipy(case):
    model, fields, burst_kw, gravity = CASES[case]
    device = {k: fields.pop(k) for k in ("eta", "kappa_v", "kappa_h") if k in fields}
    rounds = burst_kw["rounds"]
    t_end = 0.1 * rounds + 0.2
    t_eval = np.linspace(0.0, t_end, 23)
    params = sf.MODELS[model](**fields)
    res = sf.simulate(params, burst=sf.Burst(rounds=rounds, **device), t_end=t_end, gravity=gravity, t_eval=t_eval,
                      method="dop853", **TIGHT)
    assert res.success and res.nhistory > 0
    y_ref, shots_ref, samples_ref = dde_reference.solve(model, {**params.as_dict(), **device}, rounds=rounds,
                                                           gravity=gravity, t_end=t_end, t_eval=t_eval)
    # The motion (state minus rest) to 1e-7 of its size, sample by sample and at t_end.
    rest = np.asarray(samples_ref[:, :1])
    assert _rel(res.y - rest, samples_ref - rest) < 1e-7, case
    assert _rel(res.y_end - rest[:, 0], y_ref - rest[:, 0]) < 1e-7, case
    if model == "planar":
        assert _rel(res.shot_angles, shots_ref) < 1e-7


def test_batch_rows_equal_single_solves_and_passive_rows_keep_their_bits():
    base = sf.Params()
    rows = [base, base.with_control("trained"), base.with_control("novice", Tmax_theta=2.0), base.replace(C2=30.0)]
    burst = sf.Burst(rounds=10)
    batch = sf.simulate_batch(np.array([p.to_array() for p in rows]), burst)
    for i, p in enumerate(rows):
        one = sf.simulate(p, burst=burst)
        assert batch.theta_end[i] == one.theta_end and (batch.shot_angles[i] == one.shot_angles).all()
        assert batch.nhistory[i] == one.nhistory
    # Gains 0 are the passive solve whatever tau_c and Tmax say: the same bits, no history.
    passive = sf.simulate(base.replace(tau_c=0.05, Tmax_theta=1.0), burst=burst)
    assert passive.nhistory == 0 and (passive.y == sf.simulate(base, burst=burst).y).all()




def _rightmost_root(j, c, k, kp, kd, tau):
    """The rightmost root of the linearised loop."""
    return max(loop_roots(j, c, k, kp, kd, tau, np.linspace(-30.0, 10.0, 9), np.linspace(0.5, 80.0, 17)),
               key=lambda r: r.real)


@pytest.mark.parametrize("tau, kp, kd", [(0.1, 100.0, 5.0), (0.2, 60.0, 0.0), (0.05, 400.0, 20.0)])
def test_the_free_decay_has_the_rate_of_the_characteristic_root(tau, kp, kd):
    # delta = 0 and no gravity: linearised, the pitch is J th'' + C2 th' + K2 th =
    # -(Kp th(t - tau) + Kd th'(t - tau)), with J = IA + IB + MA X0^2 + MB (L0^2 + delta0^2).
    p = sf.Params(delta=0.0, C2=10.0, tau_c=tau, Kp_theta=kp, Kd_theta=kd)
    j = p.IA + p.IB + p.MA * p.X0 ** 2 + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
    root = _rightmost_root(j, p.C2, p.K2, kp, kd, tau)
    assert root.real < 0, "a stable case"
    t = np.linspace(0.0, 4.0, 40001)
    res = sf.simulate(p, burst=sf.Burst(rounds=1, impulse=0.5), t_end=4.0, gravity="off", t_eval=t, **TIGHT)
    th = res.theta
    # Extrema of the late free oscillation: log-amplitude slope and spacing.
    late = t > 1.0
    i = np.flatnonzero(late[1:-1] & (np.abs(th[1:-1]) > np.abs(th[:-2])) & (np.abs(th[1:-1]) >= np.abs(th[2:]))) + 1
    i = i[np.abs(th[i]) > 1e-12 * np.abs(th).max() * 1e3]
    assert len(i) >= 4, len(i)
    sigma = np.polyfit(t[i], np.log(np.abs(th[i])), 1)[0]
    omega = math.pi / np.mean(np.diff(t[i]))
    assert sigma == pytest.approx(root.real, rel=0.01), (sigma, root)
    assert omega == pytest.approx(root.imag, rel=0.01), (omega, root)


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # delays far below a human's, on purpose
def test_a_vanishing_delay_approaches_the_undelayed_pd():
    kp, kd = 150.0, 5.0
    t_end = 0.6
    rhs, _ = rhs_factory(PAPER, "compensated")
    p0 = sf.Params()
    m = np.array([[p0.MA, -p0.MA * p0.delta], [-p0.MA * p0.delta, 0.0]])

    def undelayed(burst):
        # The plain ODE with T = -(Kp th + Kd th'), segment by segment over the pulses.
        period, tau_p = 60.0 / burst.rate_rpm, burst.duration
        edges = sorted({0.0, t_end, *(k * period + e for k in range(burst.rounds) for e in (0.0, tau_p))})
        y = np.array([p0.X0, 0.0, 0.0, 0.0])
        for a, b in zip(edges[:-1], edges[1:]):
            on = ((0.5 * (a + b)) % period) < tau_p and (0.5 * (a + b)) // period < burst.rounds

            def f(t, yy, on=on):
                force = math.pi * burst.impulse / (2 * tau_p) * math.sin(math.pi * (t % period) / tau_p) if on else 0.0
                xd, thd, xdd, thdd = rhs(t, yy, force)
                m[1, 1] = p0.IA + p0.IB + p0.MA * (yy[0] ** 2 + p0.delta ** 2) + p0.MB * (p0.L0 ** 2 + p0.delta0 ** 2)
                extra = np.linalg.solve(m, [0.0, -(kp * yy[1] + kd * yy[3])])
                return [xd, thd, xdd + extra[0], thdd + extra[1]]
            y = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        return y

    burst = sf.Burst(rounds=5)
    ref = undelayed(burst)
    errors = []
    for tau in (1e-2, 1e-3, 1e-4):
        res = sf.simulate(p0.replace(tau_c=tau, Kp_theta=kp, Kd_theta=kd), burst=burst, t_end=t_end, **TIGHT)
        errors.append(abs(res.y_end[1] - ref[1]) / abs(ref[1]))
    # First order in the delay: ten times shorter, about ten times closer.
    assert errors[2] < 2e-3 and errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5, errors


def test_saturation_bounds_the_torque_read_back_from_the_trajectory():
    # Between pulses the force is 0: the applied torque is M (q'' - q''_passive) about
    # pitch, with q'' from the dense samples and q''_passive from the passive equations.
    tmax = 2.0
    p = sf.Params(tau_c=0.15, Kp_theta=400.0, Kd_theta=10.0, Tmax_theta=tmax)
    dt = 2e-5
    t = np.arange(0.0, 1.0, dt)
    res = sf.simulate(p, burst=sf.Burst(rounds=8), t_end=1.0, t_eval=t, **TIGHT)
    y = res.y
    acc = np.gradient(y[2:], dt, axis=1)
    row = p.to_array()
    torques = []
    for i in range(5, len(t) - 5):
        if (t[i] % 0.1) < 0.005 or t[i] > 0.79:  # skip the pulses (the force is 0 between them)
            continue
        passive = sf._core.rhs(row, 0.0, np.ascontiguousarray(y[:, i]))[2:]
        a22 = p.IA + p.IB + p.MA * (y[0, i] ** 2 + p.delta ** 2) + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
        mm = np.array([[p.MA, -p.MA * p.delta], [-p.MA * p.delta, a22]])
        torques.append((mm @ (acc[:, i] - passive))[1])
    torques = np.abs(np.array(torques))
    assert torques.max() <= tmax * 1.002, torques.max()
    assert torques.max() >= tmax * 0.99, "the case saturates"


@pytest.mark.filterwarnings("ignore:the shooter's delayed aim loop is unstable")  # the warning: tested below
def test_gains_too_high_for_the_delay_end_in_a_plain_status():
    res = sf.simulate(sf.Params(Kp_theta=3000.0), burst=sf.Burst(rounds=10), t_end=3.0)
    assert res.status == sf.Status.CLOSED_LOOP_UNSTABLE
    assert "closed loop is unstable" in res.message and "tau_c" in res.message
    batch = sf.simulate_batch({"Kp_theta": [0.0, 3000.0]}, sf.Burst(rounds=10), t_end=3.0)
    assert list(batch.status) == [sf.Status.SUCCESS, sf.Status.CLOSED_LOOP_UNSTABLE]


def test_the_history_does_not_grow_with_t_end_or_rounds():
    p = sf.Params().with_control("trained")
    held = [sf.simulate(p, burst=sf.Burst(rounds=r), t_end=t).nhistory for r, t in ((10, 1.2), (30, 3.2), (30, 12.0))]
    steps = sf.simulate(p, burst=sf.Burst(rounds=30), t_end=12.0).nsteps
    assert held[1] == held[2] and held[1] <= 1.25 * held[0] and held[0] < steps / 10, (held, steps)






def test_bad_control_inputs_name_the_field():
    for kw, name in [(dict(tau_c=0.0), "tau_c"), (dict(Kp_theta=-1.0), "Kp_theta"), (dict(Tmax_theta=0.0),
                                                                                      "Tmax_theta")]:
        with pytest.raises(sf.InputError, match=name):
            sf.Params(**kw)
    with pytest.raises(sf.InputError, match="Kd_psi"):
        sf.SpatialParams(Kd_psi=-2.0)
    with pytest.raises(sf.InputError, match="did you mean 'trained'"):
        sf.Params().with_control("trainde")
    with pytest.raises(sf.InputTypeError, match="Kp_psi"):
        sf.Params(Kp_psi=10.0)
    with pytest.raises(sf.InputTypeError, match="not control fields"):
        sf.Params().with_control("trained", K1=3.0)


def test_the_control_fields_vary_in_every_analysis():
    trained = sf.Params().with_control("trained")
    burst = sf.Burst(rounds=10)
    # OAT: "what matters more in a 10-round burst, the shoulder's damping or the reaction time?"
    res = sensitivity.oat(trained, burst, names=("C2", "tau_c", "Kp_theta"), objective="climb_last", points=5,
                             progress=False)
    for name in ("C2", "tau_c", "Kp_theta"):
        direct = [sf.simulate(trained.replace(**{name: v}), burst=burst).climb_last for v in res.values[name]]
        np.testing.assert_allclose(res.curves[name], direct, rtol=1e-12)
    assert set(res.ranking) == {"C2", "tau_c", "Kp_theta"}
    # Monte Carlo: a population with a spread of reaction times and gains.
    mc = montecarlo.run(trained, burst, dists={"tau_c": "normal:rel_sd=0.2", "Kp_theta": "normal:rel_sd=0.2"},
                           n=64, seed=3, progress=False, keep="all")
    assert mc.summary["n_ok"] == 64
    drawn = mc.samples
    one = sf.simulate(trained.replace(tau_c=float(drawn["tau_c"][5]), Kp_theta=float(drawn["Kp_theta"][5])),
                      burst=burst)
    assert mc.outputs["theta_end"][5] == one.theta_end
    assert np.ptp(drawn["tau_c"]) > 0.05 and np.ptp(mc.outputs["theta_end"]) > 1e-4


def test_calibration_recovers_the_delay_and_gain_from_a_pitch_record():
    truth = sf.Params().with_control("trained")
    burst = sf.Burst(rounds=10)
    t = np.linspace(0.0, 1.2, 241)
    rec = sf.simulate(truth, burst=burst, t_end=1.2, t_eval=t, rtol=1e-10, atol=1e-12)
    data = {"t": t, "pitch": rec.theta - truth.theta0}
    start = truth.replace(tau_c=0.2, Kp_theta=150.0)
    fit = sf.calibrate(data, fit=("tau_c", "Kp_theta"), params=start, burst=burst, t_end=1.2,
                       bounds={"tau_c": (0.05, 0.4), "Kp_theta": (10.0, 1000.0)}, progress=False,
                       rtol=1e-10, atol=1e-12)
    assert fit.params.tau_c == pytest.approx(truth.tau_c, rel=1e-4)
    assert fit.params.Kp_theta == pytest.approx(truth.Kp_theta, rel=1e-4)






def test_an_unstable_aim_loop_never_reports_success():
    """The issue's case: Kp_theta 3000 over 10 rounds climbs 275 mrad yet stayed under the
    1 rad guard. The linearised loop decides it before the solve."""
    p = sf.Params(Kp_theta=3000.0)
    with pytest.warns(sf.ParameterWarning, match="unstable"):
        res = sf.simulate(p, sf.Burst(rounds=10))
    assert res.status == sf.Status.CLOSED_LOOP_UNSTABLE and not res.success
    with pytest.warns(sf.ParameterWarning, match="unstable for 1 of 3"):
        batch = sf.simulate_batch({"Kp_theta": [0.0, 100.0, 3000.0]}, sf.Burst(rounds=10))
    assert list(batch.status) == [0, 0, int(sf.Status.CLOSED_LOOP_UNSTABLE)]
    for name in ("trained", "novice"):  # the presets keep a phase margin: stable
        assert sf.simulate(sf.Params().with_control(name), sf.Burst(rounds=10)).success
        assert sf.simulate(sf.SpatialParams().with_control(name), sf.Burst(rounds=5)).success


def test_an_unstable_yaw_loop_is_found_too():
    p = sf.SpatialParams(Kp_psi=5000.0)
    with pytest.warns(sf.ParameterWarning, match="unstable"):
        assert sf.simulate(p).status == sf.Status.CLOSED_LOOP_UNSTABLE
