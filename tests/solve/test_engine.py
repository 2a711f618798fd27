"""The engine against independent computations: scipy's DOP853, MODEL.md's numbers,
closed forms and conservation laws."""
import math

import numpy as np
import pytest

import shoulderfire as sf
from reference_model import PAPER, rhs_factory, solve_reference

TABLE = ([2e-4, 8e-4, 1.5e-3, 3e-3], [900.0, 3000.0, 1500.0, 0.0])

SCENARIOS = [
    # (params overrides, burst kwargs, gravity, t_end)
    ({}, dict(shape="half-sine"), "compensated", 0.3),
    (dict(theta0=0.1, K1=3000.0), dict(shape="rectangular", rounds=5, rate_rpm=900.0), "raw", 0.35),
    (dict(C2=30.0), dict(shape="triangular", rounds=2, duration=5e-3), "off", 0.2),
    (dict(theta0=-0.05), dict(shape="bore-exp", impulse=8.0, barrel_time=1.2e-3), "compensated", 0.3),
    (dict(K2=20.0), dict(shape="tabulated", table=TABLE, impulse=5.0, duration=4e-3), "raw", 0.25),
]


def _burst(kw):
    return sf.Burst(**kw)


@pytest.mark.parametrize("method", sf.METHODS)
@pytest.mark.parametrize("overrides,burst_kw,gravity,t_end", SCENARIOS)
def test_final_state_matches_scipy_dop853(overrides, burst_kw, gravity, t_end, method):
    burst = _burst(burst_kw)
    table = burst.table if burst.shape == "tabulated" else None
    ref, pieces = solve_reference(
        overrides, shape=burst.shape, rounds=burst.rounds, rate_rpm=burst.rate_rpm,
        impulse=burst.impulse, duration=burst.duration, barrel_time=burst.barrel_time,
        table=table, t_end=t_end, gravity=gravity, rtol=1e-12, atol=1e-15)
    res = sf.simulate(sf.Params(**{**PAPER, **overrides}), burst, t_end=t_end, gravity=gravity,
                      rtol=1e-10, atol=1e-13, method=method)
    assert res.success, res.message
    assert res.method == method
    # Relative to each component's scale over the motion (a velocity can pass near 0).
    traj = np.concatenate([p.y for p in pieces], axis=1)
    scale = np.abs(traj).max(axis=1)
    scale[1] = max(scale[1], np.abs(traj[1] - traj[1, 0]).max())
    rel = np.abs(res.y[:, -1] - ref) / scale
    assert rel.max() < 1e-8, rel


@pytest.mark.parametrize("method", sf.METHODS)
def test_dense_output_and_shot_angles_match_scipy(method):
    burst = sf.Burst(shape="bore-exp")
    t_eval = np.linspace(0.0, 0.3, 301)
    _, pieces = solve_reference(shape="bore-exp", rtol=1e-12, atol=1e-15, dense=True)
    ref = np.empty((4, t_eval.size))
    for i, t in enumerate(t_eval):
        sol = next(p for p in pieces if p.t[0] <= t <= p.t[-1])
        ref[:, i] = sol.sol(t)
    res = sf.simulate(burst=burst, t_eval=t_eval, rtol=1e-10, atol=1e-13, method=method)
    np.testing.assert_array_equal(res.t, t_eval)
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.abs(res.y - ref).max(axis=1).max() < 1e-7 * scale.max()
    assert (np.abs(res.y - ref) / scale).max() < 1e-6
    exits = burst.muzzle_exit_times
    for k, te in enumerate(exits):
        sol = next(p for p in pieces if p.t[0] <= te <= p.t[-1])
        assert res.shot_angles[k] == pytest.approx(sol.sol(te)[1], abs=1e-9)


def test_defaults_reproduce_model_md_reference_values():
    res = sf.simulate(rtol=1e-10, atol=1e-13)
    # MODEL.md: theta(0.3 s) = 8.49368e-3 rad; min(x - X0) = -30.58 mm; min x_dot = -1.211 m/s.
    assert res.theta_end == pytest.approx(8.49368e-3, abs=5e-9)
    assert res.peak_recoil == pytest.approx(30.58e-3, abs=0.005e-3)
    assert res.xdot.min() == pytest.approx(-1.211, abs=0.002)
    # Default tolerances stay close to the tight answer.
    loose = sf.simulate()
    assert loose.theta_end == pytest.approx(res.theta_end, rel=1e-4)


def test_paper_units_convert_per_degree_to_per_radian():
    p = sf.Params.from_paper(K2=0.96, C2=1.13)
    # 0.96 deg^-1 = 0.96 * 180/pi rad^-1 = 55.0039; 1.13 * 180/pi = 64.7442 (MODEL.md's
    # table prints 64.7437, an arithmetic slip: 1.13 * 57.29578 = 64.74423).
    assert p.K2 == pytest.approx(0.96 * 180 / math.pi, rel=1e-15)
    assert p.K2 == pytest.approx(55.0039, abs=1e-4)
    assert p.C2 == pytest.approx(64.74423, abs=1e-5)
    assert p == sf.Params()


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # an idealised body on purpose
def test_energy_is_conserved_without_damping_or_shots():
    # Nothing moves from rest without shots in compensated mode, so use the raw mode:
    # the weapon sags under gravity and T + V must stay constant (scipy-independent
    # energy function in the reference model).
    p = dict(PAPER, C1=0.0, C2=0.0)
    _, energy = rhs_factory(p, "raw")
    res = sf.simulate(sf.Params(**p), sf.Burst(impulse=0.0), gravity="raw", t_end=1.0,
                      rtol=1e-10, atol=1e-13)
    e = np.array([energy(res.y[:, i]) for i in range(res.t.size)])
    kinetic_scale = 0.5 * (p["MB"] * p["L0"] ** 2) * np.abs(res.thetadot).max() ** 2
    assert kinetic_scale > 1e-3  # there is motion to conserve
    assert np.abs(e - e[0]).max() < 1e-7 * kinetic_scale


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # an idealised body on purpose
def test_free_weapon_momentum_jumps_by_the_impulse():
    p = sf.Params(K1=0.0, K2=0.0, C1=0.0, C2=0.0, g=0.0)
    for shape in ("rectangular", "half-sine", "triangular", "bore-exp"):
        res = sf.simulate(p, sf.Burst(rounds=1, impulse=6.0, shape=shape), t_end=0.005,
                          gravity="off", rtol=1e-11, atol=1e-14)
        # Angular momentum about O gains exactly J delta' (no other torque about O).
        x, xd, thd = res.y[0, -1], res.y[2, -1], res.y[3, -1]
        a22 = p.IA + p.IB + p.MA * (x ** 2 + p.delta ** 2) + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
        p_theta = -p.MA * p.delta * xd + a22 * thd
        assert p_theta == pytest.approx(6.0 * p.delta_p, rel=1e-8), shape


def test_late_short_pulse_changes_the_result():
    base = sf.Burst(rounds=2, rate_rpm=240.0, duration=1e-4, barrel_time=5e-5)
    quiet = sf.simulate(burst=base.replace(rounds=1), t_end=0.3)
    late = sf.simulate(burst=base, t_end=0.3)
    assert late.t.size > 0 and np.diff(late.t[late.t < 0.25]).max() > 1e-3
    ref, _ = solve_reference(shape="half-sine", rounds=2, rate_rpm=240.0, duration=1e-4,
                             barrel_time=5e-5, rtol=1e-10, atol=1e-13)
    assert late.y[2, -1] == pytest.approx(ref[2], abs=1e-5)
    assert abs(late.y[2, -1] - quiet.y[2, -1]) > 0.03


@pytest.mark.parametrize("method", sf.METHODS)
def test_batch_equals_loop_of_singles_and_threads_do_not_matter(method):
    rng = np.random.default_rng(1)
    n = 40
    k1 = 2000 * rng.uniform(0.5, 1.5, n)
    c2 = sf.Params().C2 * rng.uniform(0.5, 1.5, n)
    b1 = sf.simulate_batch({"K1": k1, "C2": c2}, threads=1, method=method)
    b2 = sf.simulate_batch({"K1": k1, "C2": c2}, threads=2, method=method)
    assert b1.method == method and f"method={method}" in repr(b1)
    for name in ("theta_end", "y_end", "shot_angles", "peak_recoil", "peak_pitch", "nfev", "status",
                 "peak_shoulder_force", "energy_absorbed"):
        np.testing.assert_array_equal(getattr(b1, name), getattr(b2, name))
    for i in range(n):
        single = sf.simulate(sf.Params(K1=k1[i], C2=c2[i]), method=method)
        assert single.theta_end == b1.theta_end[i]
        np.testing.assert_array_equal(single.shot_angles, b1.shot_angles[i])
        assert single.peak_recoil == b1.peak_recoil[i]
        assert single.nfev == b1.nfev[i]
        np.testing.assert_array_equal(single.y[:, -1], b1.y_end[i])


def test_batch_input_forms_agree():
    ps = [sf.Params(K1=1500.0), sf.Params(K1=2500.0, C1=200.0)]
    a = sf.simulate_batch(ps)
    b = sf.simulate_batch(np.array([p.to_array() for p in ps]))
    c = sf.simulate_batch({"K1": [1500.0, 2500.0], "C1": [300.0, 200.0]})
    np.testing.assert_array_equal(a.theta_end, b.theta_end)
    np.testing.assert_array_equal(a.theta_end, c.theta_end)
    # Fortran-ordered and strided inputs are read correctly.
    mat = np.asfortranarray(np.array([p.to_array() for p in ps]))
    np.testing.assert_array_equal(sf.simulate_batch(mat).theta_end, a.theta_end)
    wide = np.repeat(np.array([p.to_array() for p in ps]), 2, axis=0)[::2]
    np.testing.assert_array_equal(sf.simulate_batch(wide).theta_end, a.theta_end)


def test_per_row_bursts_equal_single_solves():
    bursts = [sf.Burst(impulse=j, duration=d) for j, d in ((5.0, 2e-3), (7.0, 4e-3), (6.0, 3e-3))]
    batch = sf.simulate_batch([sf.Params()] * 3, bursts)
    via_values = sf.simulate_batch([sf.Params()] * 3,
                                   burst_values={"impulse": [5.0, 7.0, 6.0], "duration": [2e-3, 4e-3, 3e-3]})
    np.testing.assert_array_equal(batch.theta_end, via_values.theta_end)
    for i, b in enumerate(bursts):
        assert sf.simulate(burst=b).theta_end == batch.theta_end[i]


@pytest.mark.parametrize("method", sf.METHODS)
def test_batch_samples_equal_single_dense_output(method):
    t_eval = np.linspace(0, 0.3, 31)
    batch = sf.simulate_batch({"C1": [200.0, 400.0]}, t_eval=t_eval, method=method)
    assert batch.samples.shape == (2, 4, 31)  # the layout of SimulationResult.y: (state, time)
    single = sf.simulate(sf.Params(C1=400.0), t_eval=t_eval, method=method)
    np.testing.assert_array_equal(batch.samples[1], single.y)


def test_empty_batch():
    out = sf.simulate_batch(np.empty((0, len(sf.Params.FIELDS))))
    assert len(out) == 0 and out.shot_angles.shape == (0, 3)


def test_gravity_modes_differ_as_physics_says():
    raw = sf.simulate(burst=sf.Burst(impulse=0.0), gravity="raw")
    comp = sf.simulate(burst=sf.Burst(impulse=0.0), gravity="compensated")
    off = sf.simulate(burst=sf.Burst(impulse=0.0), gravity="off")
    assert comp.theta_end == 0.0 and off.theta_end == 0.0
    # Raw: the arm sags (muzzle down) toward the static deflection -M g l / K2.
    assert raw.theta_end < -0.05
    p = sf.Params()
    sag = -(p.MB * p.g * p.L0 + p.MA * p.g * p.X0) / p.K2
    assert raw.theta.min() > 2.2 * sag  # bounded by twice the static deflection (+ margin)


@pytest.mark.parametrize("method", sf.METHODS)
def test_max_steps_is_reported_not_raised(method):
    res = sf.simulate(max_steps=10, method=method)
    assert res.status == sf.Status.MAX_STEPS_REACHED and not res.success
    assert math.isnan(res.theta_end) and "maximum number of steps" in res.message
    batch = sf.simulate_batch({"K1": [2000.0, 2000.0]}, max_steps=10, method=method)
    assert (batch.status == sf.Status.MAX_STEPS_REACHED).all()
    assert np.isnan(batch.theta_end).all()


def test_long_batches_are_solved_in_slices_without_seams():
    # The binding solves 16,384 rows at a time (Ctrl-C checks in between): rows on
    # both sides of a seam must equal their single solves, samples included.
    n = 16_384 + 700
    k1 = np.linspace(1000.0, 3000.0, n)
    t_eval = [0.05, 0.15, 0.3]
    batch = sf.simulate_batch({"K1": k1}, t_eval=t_eval, burst_values={"impulse": np.linspace(5, 7, n)})
    for i in (0, 16_383, 16_384, n - 1):
        single = sf.simulate(sf.Params(K1=k1[i]), sf.Burst(impulse=np.linspace(5, 7, n)[i]), t_eval=t_eval)
        np.testing.assert_array_equal(batch.samples[i], single.y)
        assert batch.theta_end[i] == single.theta_end


def test_batch_to_frame_and_result_plot(tmp_path):
    pytest.importorskip("pandas")
    b = sf.simulate_batch({"K1": [1500.0, 2500.0]})
    df = b.to_frame()
    assert list(df["theta_end"]) == list(b.theta_end) and df.shape[0] == 2
    np.testing.assert_array_equal(df["shot3_offset"], 100.0 * np.tan(b.launch_angles[:, 2]))
    import matplotlib

    matplotlib.use("Agg")
    from shoulderfire.plots import plotting

    axes = sf.simulate(t_eval=np.linspace(0, 0.3, 61)).plot()
    assert len(axes) == 4  # recoil, velocity, pitch, shoulder force
    plotting.save(axes, str(tmp_path / "r.png"))
    assert (tmp_path / "r.png").stat().st_size > 5000


@pytest.mark.parametrize("shape", ["rectangular", "half-sine", "triangular", "bore-exp"])
def test_burst_force_integrates_to_the_impulse(shape):
    b = sf.Burst(shape=shape, rounds=2, impulse=5.5)
    t = np.linspace(0.0, 0.2, 400_001)
    assert np.trapezoid(b.force(t), t) == pytest.approx(2 * 5.5, rel=1e-4)
    assert b.force(0.2) == 0.0 and b.force(b.duration + 1e-6) == 0.0
    np.testing.assert_array_equal(b.breakpoints(0.2)[[0, -1]], [0.0, 0.2])


def test_dop853_needs_fewer_evaluations_where_tolerances_are_tight():
    # The reason to offer it: at rtol 1e-10 the 8th-order pair reaches the same answer
    # (scipy's DOP853 at 1e-12 decides) with far fewer right-hand-side evaluations.
    ref, _ = solve_reference(rtol=1e-12, atol=1e-15)
    runs = {m: sf.simulate(rtol=1e-10, atol=1e-13, method=m) for m in sf.METHODS}
    for m, r in runs.items():
        assert abs(r.theta_end - ref[1]) < 1e-11, m
    assert runs["dop853"].nfev < 0.5 * runs["dopri5"].nfev, {m: r.nfev for m, r in runs.items()}


def test_unknown_method_is_named():
    with pytest.raises(sf.InputError, match="method.*dop853"):
        sf.simulate(method="rk45")
    with pytest.raises(sf.InputError, match="method"):
        sf.simulate_batch({"K1": [1000.0]}, method="DOP8")
