"""Hardening: property tests over the valid parameter space, a fuzzed Python
boundary, extreme physics, Ctrl-C and Rust panics."""
import contextlib
import math
import os
import signal

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import shoulderfire as sf
from limits import ctrl_c_after
from reference_model import rhs_factory
from shoulderfire.analyses import montecarlo

# Random and extreme shooters are implausible by design; the warning is tested in test_usability.
pytestmark = pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")

NP = len(sf.Params.FIELDS)
LM = sf.Params.FIELDS.index("Lm")  # rounds to 0 m, which is no muzzle
TAU = sf.Params.FIELDS.index("tau_c")  # rounds to 0 s, which is no delay

params_st = st.builds(
    sf.Params,
    MA=st.floats(0.5, 20), MB=st.floats(0.5, 30), IA=st.floats(0.01, 5), IB=st.floats(0.01, 5),
    K1=st.floats(0, 1e5), K2=st.floats(0, 1e3), C1=st.floats(0, 3e3), C2=st.floats(0, 500),
    L0=st.floats(0, 1), delta0=st.floats(-0.1, 0.1), X0=st.floats(0.05, 0.5), delta=st.floats(-0.1, 0.1),
    delta_p=st.floats(-0.1, 0.1), theta0=st.floats(-0.5, 0.5),
)
burst_st = st.builds(
    sf.Burst, rounds=st.integers(1, 5), rate_rpm=st.floats(100, 1200), impulse=st.floats(0, 20),
    duration=st.floats(1e-4, 0.01), barrel_time=st.floats(1e-6, 9e-5),
    shape=st.sampled_from(["rectangular", "half-sine", "triangular", "bore-exp"]),
)
gravity_st = st.sampled_from(["compensated", "raw", "off"])
method_st = st.sampled_from(sf.METHODS)
# CI sees the same examples every run (derandomized). A wider random search by hand:
#   SHOULDERFIRE_HYPOTHESIS_RANDOM=1 SHOULDERFIRE_HYPOTHESIS_EXAMPLES=500 pytest tests/solve/test_properties.py
SETTINGS = settings(max_examples=int(os.environ.get("SHOULDERFIRE_HYPOTHESIS_EXAMPLES", "60")), deadline=None,
                    derandomize=os.environ.get("SHOULDERFIRE_HYPOTHESIS_RANDOM") != "1",
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(params_st, burst_st, gravity_st, method_st)
def test_every_solve_is_finite_or_reports_failure(p, b, gravity, method):
    t_end = b.shot_times[-1] + b.barrel_time + 0.05
    res = sf.simulate(p, b, t_end=t_end, gravity=gravity, max_steps=20_000, method=method)
    if res.success:
        assert np.isfinite(res.y).all() and math.isfinite(res.theta_end)
        assert np.isfinite(res.shot_angles).all() and res.t[-1] == t_end
    else:
        assert res.message and math.isnan(res.theta_end)
        assert res.status in (sf.Status.MAX_STEPS_REACHED, sf.Status.STEP_SIZE_UNDERFLOW,
                              sf.Status.NON_FINITE_STATE)


@SETTINGS
@given(st.lists(params_st, min_size=1, max_size=6), burst_st, method_st)
def test_batch_equals_single(ps, b, method):
    _assert_batch_equals_single(ps, b, method)


def _assert_batch_equals_single(ps, b, method):
    """Each row of one batch against its own single solve, bit for bit (the yaw too)."""
    t_end = b.shot_times[-1] + b.barrel_time + 0.05
    batch = sf.simulate_batch(ps, b, t_end=t_end, max_steps=20_000, method=method)
    for i, p in enumerate(ps):
        single = sf.simulate(p, b, t_end=t_end, max_steps=20_000, method=method)
        assert int(single.status) == int(batch.status[i])
        np.testing.assert_array_equal(single.shot_angles, batch.shot_angles[i])
        if batch.model == "spatial":
            np.testing.assert_array_equal(single.shot_angles_h, batch.shot_angles_h[i])
        if single.success:
            np.testing.assert_array_equal(single.y[:, -1], batch.y_end[i])


@SETTINGS
@given(params_st)
def test_energy_never_grows_without_shots(p):
    # The raw mode sags under gravity from rest: T + V (independent formula) must not
    # increase, damping only removes energy (up to the solver's tolerance).
    res = sf.simulate(p, sf.Burst(impulse=0.0), gravity="raw", t_end=0.5, rtol=1e-9, atol=1e-12,
                      max_steps=50_000)
    assume(res.success)  # a failed solve is covered by the first property
    _, energy = rhs_factory(p.as_dict(), "raw")
    e = np.array([energy(res.y[:, i]) for i in range(res.t.size)])
    x, xd, thd = res.y[0], res.y[2], res.y[3]
    a22 = p.IA + p.IB + p.MA * (x ** 2 + p.delta ** 2) + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
    kinetic = 0.5 * (a22 * thd ** 2 + p.MA * xd ** 2 - 2 * p.MA * p.delta * xd * thd)
    scale = max(kinetic.max(), 1e-12)  # the energy that moves between T and V
    assert (e - e[0]).max() <= 1e-6 * scale, (e - e[0]).max() / scale


# ------------------------------------------------------------- the Python boundary

def _rows(n=3):
    return np.tile(sf.Params().to_array(), (n, 1))


def _fuzz_cases():
    base = _rows()
    huge = base.copy()
    huge[1, 0] = 1e308
    tiny = base.copy()
    tiny[2, 2] = 1e-308
    neg_inf = base.copy()
    neg_inf[0, 4] = -np.inf
    ro = base.copy()
    ro.flags.writeable = False
    return {
        "nan": (np.where(np.eye(3, NP, 5) > 0, np.nan, base), sf.InputError),
        "inf": (neg_inf, sf.InputError),
        "huge": (huge, sf.InputError),
        "tiny inertia": (tiny, None),
        "empty": (np.empty((0, NP)), None),
        "0-d": (np.array(1.0), sf.InputError),
        "1-d": (base[0], sf.InputError),
        "3-d": (base[None], sf.InputError),
        "too few columns": (base[:, :-1], sf.InputError),
        "too many columns": (np.hstack([base, base[:, :1]]), sf.InputError),
        "int dtype": (np.round(np.where(np.isinf(base), 1e6, base)).astype(int)
                      + ((np.arange(NP) < 4) | (np.arange(NP) == LM) | (np.arange(NP) == TAU)), None),
        "object dtype": (base.astype(object), sf.InputError),
        "bool dtype": (base > 0, sf.InputError),
        "fortran order": (np.asfortranarray(base), None),
        "strided": (np.repeat(base, 2, axis=1)[:, ::2], None),
        "read-only": (ro, None),
        "mixed list": ([list(base[0]), ["a"] * NP], sf.InputError),
        "ragged list": ([list(base[0]), list(base[0][:3])], sf.InputError),
        "none": (None, sf.InputError),
        "string": ("K1", sf.InputError),
    }


@pytest.mark.parametrize("case", sorted(_fuzz_cases()))
def test_fuzzed_batch_inputs(case):
    arr, error = _fuzz_cases()[case]
    if error is None:
        out = sf.simulate_batch(arr, max_steps=50_000)
        assert len(out) == (0 if np.size(arr) == 0 else 3)
    else:
        with pytest.raises(error):
            sf.simulate_batch(arr)


@pytest.mark.parametrize("t_eval", [np.array([np.nan]), np.array([[0.1]]), np.array(["a"]),
                                    np.array([0.2, 0.1]), np.array([-1.0]), [0.1, "x"]])
def test_fuzzed_t_eval(t_eval):
    with pytest.raises(sf.InputError):
        sf.simulate(t_eval=t_eval)


def test_t_eval_conversions():
    ro = np.linspace(0, 0.3, 7)
    ro.flags.writeable = False
    np.testing.assert_array_equal(sf.simulate(t_eval=ro).t, ro)
    np.testing.assert_array_equal(sf.simulate(t_eval=np.linspace(0, 0.3, 13)[::2]).t, ro)
    assert sf.simulate(t_eval=[]).y.shape == (4, 0)
    np.testing.assert_array_equal(sf.simulate(t_eval=[0, 0.1]).t, [0.0, 0.1])  # ints convert


# ------------------------------------------------------------- extreme physics

@pytest.mark.parametrize("kw,burst_kw,t_end", [
    (dict(K1=1e8, K2=1e6), {}, 0.3),
    (dict(C1=1e-9, C2=1e-9), {}, 0.3),
    ({}, dict(rounds=100), 10.2),
    ({}, {}, 10.0),
    (dict(K1=1e12, C1=0.0), {}, 0.3),
])
def test_extreme_but_valid_physics_ends_in_bounded_time(kw, burst_kw, t_end):
    with _timeout(10):  # a hang fails the test instead of stalling the suite
        res = sf.simulate(sf.Params(**kw), sf.Burst(**burst_kw), t_end=t_end)
    assert res.status in (sf.Status.SUCCESS, sf.Status.MAX_STEPS_REACHED), res.message
    if res.success:
        assert np.isfinite(res.y).all()
    else:
        assert "maximum number of steps" in res.message


@contextlib.contextmanager
def _timeout(seconds):
    """Raise TimeoutError if the block runs longer than `seconds` (SIGALRM; the core
    checks for signals every 20 ms, so a long solve is interrupted too)."""
    def on_alarm(signum, frame):
        raise TimeoutError(f"took longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


# ------------------------------------------------------------- interruption, panics

def test_ctrl_c_stops_a_long_batch_within_a_second():
    rng = np.random.default_rng(0)
    cols = {"K1": 2000 * rng.uniform(0.5, 1.5, 60_000)}  # 100-round bursts: ~15 s of work
    with ctrl_c_after(0.5) as ctrl_c, pytest.raises(KeyboardInterrupt):
        sf.simulate_batch(cols, sf.Burst(rounds=100))
    # A core that kept the GIL would hold the signal back to the batch's end, ~15 s; one
    # that ignored it would raise as late, counted from the signal. Room for a loaded
    # 2-core host (the core polls every 20 ms).
    assert ctrl_c.held_back() < 1.0 and ctrl_c.seconds_since() < 1.0


def test_ctrl_c_stops_a_monte_carlo_within_a_second():
    with ctrl_c_after(0.5) as ctrl_c, pytest.raises(KeyboardInterrupt):
        montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=5_000_000, seed=1, progress=False)
    assert ctrl_c.held_back() < 1.0 and ctrl_c.seconds_since() < 1.0


@pytest.mark.parametrize("in_parallel", [False, True])
def test_a_rust_panic_is_a_python_exception(in_parallel):
    if not hasattr(sf._core, "_panic_for_tests"):
        # A released wheel carries no test hooks: only the wheel stage of CI may meet one.
        if os.environ.get("SHOULDERFIRE_EXPECT_WHEEL"):
            pytest.skip("a wheel without the test-hooks feature (as released)")
        pytest.fail('the core was built without its test hooks: MATURIN_PEP517_ARGS="--features test-hooks" '
                    'pip install ".[test]" (the README\'s test command)')
    with pytest.raises(RuntimeError, match="internal error in the shoulderfire core.*deliberate test panic"):
        sf._core._panic_for_tests(in_parallel)
    # The interpreter and the thread pool still work afterwards.
    assert sf.simulate_batch({"K1": [2000.0, 2100.0]}).success.all()


# Every path at once: the spatial model's yaw fields, muzzle devices, the delayed aim
# control with saturation, the tabulated shape and barrel times up to the pulse's length.
spatial_st = st.builds(
    sf.SpatialParams,
    K1=st.floats(200, 2e4), K2=st.floats(5, 300), C1=st.floats(20, 2e3), C2=st.floats(5, 300),
    delta=st.floats(-0.05, 0.05), delta_p=st.floats(-0.05, 0.05), theta0=st.floats(-0.3, 0.3),
    e=st.floats(-0.15, 0.15), IT=st.floats(0.2, 3.0), K3=st.floats(5, 300), C3=st.floats(5, 200),
    psi0=st.floats(-0.3, 0.3), tau_c=st.floats(0.02, 0.3), Kp_theta=st.floats(0, 150), Kd_theta=st.floats(0, 10),
    Tmax_theta=st.one_of(st.just(math.inf), st.floats(1, 50)), Kp_psi=st.floats(0, 150), Kd_psi=st.floats(0, 10),
    Tmax_psi=st.one_of(st.just(math.inf), st.floats(1, 50)),
)


@st.composite
def any_burst_st(draw):
    duration = draw(st.floats(5e-4, 0.01))
    kw = dict(rounds=draw(st.integers(1, 4)), rate_rpm=draw(st.floats(200, 1000)), impulse=draw(st.floats(0, 15)),
              duration=duration, barrel_time=draw(st.floats(1e-5, 1.0)) * duration,
              eta=draw(st.floats(0, 1)), kappa_v=draw(st.floats(-0.2, 0.2)), kappa_h=draw(st.floats(-0.2, 0.2)))
    if draw(st.booleans()):
        # A curve with some force in it (an all-zero curve is an input error, tested elsewhere).
        force = [0.0, draw(st.floats(1.0, 5e3)), *draw(st.lists(st.floats(0, 5e3), min_size=1, max_size=4))]
        device = {k: kw.pop(k) for k in ("eta", "kappa_v", "kappa_h")}
        return sf.Burst.tabulated(np.linspace(0.0, 1.0, len(force)), force, **kw).replace(**device)
    return sf.Burst(shape=draw(st.sampled_from(["rectangular", "half-sine", "triangular", "bore-exp"])), **kw)


@SETTINGS
@given(st.lists(spatial_st, min_size=1, max_size=4), any_burst_st(), method_st)
def test_batch_equals_single_on_every_path(ps, b, method):
    _assert_batch_equals_single(ps, b, method)


passive_spatial_st = st.builds(
    sf.SpatialParams,
    K1=st.floats(200, 2e4), K2=st.floats(5, 300), C1=st.floats(0, 2e3), C2=st.floats(0, 300),
    delta=st.floats(-0.05, 0.05), theta0=st.floats(-0.3, 0.3), e=st.floats(-0.15, 0.15), IT=st.floats(0.2, 3.0),
    K3=st.floats(5, 300), C3=st.floats(0, 200), psi0=st.floats(-0.3, 0.3),
)


@SETTINGS
@given(passive_spatial_st)
def test_energy_never_grows_without_shots_in_the_spatial_model(p):
    """The spatial model from rest under the raw potential (it sags and swings in yaw):
    T + V of the sympy derivation (tests/support/spatial_reference.py) never grows, the
    dampers only take energy out."""
    import spatial_reference as ref

    res = sf.simulate(p, sf.Burst(impulse=0.0), gravity="raw", t_end=0.5, rtol=1e-9, atol=1e-12, max_steps=50_000)
    assume(res.success)
    energy = ref.energy_function({k: v for k, v in p.as_dict().items() if k in ref.NAMES}, "raw")
    e = np.array([energy(res.y[:, i]) for i in range(0, res.t.size, max(1, res.t.size // 200))])
    # What moves (the energy the dampers take) sets the scale; the solver's own error
    # (rtol 1e-9) allows a rise of a few 1e-10 of the energy held where nothing is damped.
    allowed = 1e-6 * float(np.max(np.abs(e - e[0]))) + 1e-9 * abs(e[0])
    assert (e - e[0]).max() <= allowed, ((e - e[0]).max(), allowed)
