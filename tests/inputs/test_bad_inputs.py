"""Every bad input raises a clear exception that names what is wrong."""
import numpy as np
import pytest

import shoulderfire as sf

NP = len(sf.Params.FIELDS)


def test_input_error_is_a_value_error():
    assert issubclass(sf.InputError, ValueError)


@pytest.mark.parametrize("field,value", [
    ("MA", 0.0), ("MB", -1.0), ("IA", float("nan")), ("IB", float("inf")), ("MA", -4.5),
    ("K1", -1.0), ("K2", -0.1), ("C1", -300.0), ("C2", float("nan")),
    ("L0", float("inf")), ("X0", float("nan")), ("theta0", float("-inf")), ("g", -9.81),
])
def test_bad_params_name_field_and_value(field, value):
    with pytest.raises(sf.InputError, match=rf"`{field}` must be ") as info:
        sf.Params(**{field: value})
    got = float(str(info.value).rsplit("got ", 1)[1])
    assert got == value or (np.isnan(got) and np.isnan(value))


def test_params_type_and_name_errors():
    with pytest.raises(TypeError, match="`K1` must be a real number"):
        sf.Params(K1="stiff")
    with pytest.raises(TypeError, match="`MA` must be a real number"):
        sf.Params(MA=True)
    with pytest.raises(TypeError, match="unknown Params field"):
        sf.Params().replace(K3=1.0)
    with pytest.raises(TypeError, match="unknown Params field"):
        sf.Params().scaled(k1=2.0)


def test_mass_matrix_not_positive_definite():
    # det M = M_A (a22 - M_A delta^2) vanishes relative to a22 when delta dominates a22.
    with pytest.raises(sf.InputError, match="positive definite"):
        sf.Params(delta=1e3, IA=1e-12, IB=1e-12, X0=0.0, L0=0.0, delta0=0.0)


@pytest.mark.parametrize("kw,match", [
    (dict(rounds=0), "`rounds` must be an integer >= 1"),
    (dict(rate_rpm=0.0), "`rate_rpm` must be finite and > 0"),
    (dict(rate_rpm=float("nan")), "`rate_rpm`"),
    (dict(impulse=-1.0), "`impulse` must be finite and >= 0"),
    (dict(duration=0.0), "`duration` must be finite and > 0"),
    (dict(duration=0.2), "longer than the shot period"),
    (dict(barrel_time=-1e-3), "`barrel_time`"),
    (dict(shape="bore-exp", barrel_time=4e-3), "bore-exp"),
    (dict(shape="square"), "`shape` must be one of"),
    (dict(shape="tabulated"), "needs `table"),
    (dict(table=((0, 1e-3), (1, 0))), "only used with shape='tabulated'"),
])
def test_bad_bursts(kw, match):
    with pytest.raises(sf.InputError, match=match):
        sf.Burst(**kw)


def test_rounds_must_be_an_integer():
    with pytest.raises(TypeError, match="`rounds` must be an integer"):
        sf.Burst(rounds=2.5)


@pytest.mark.parametrize("t,f,match", [
    ([0.0, 2e-3, 1e-3], [0, 1, 0], "strictly increasing"),
    ([-1e-3, 1e-3], [1, 0], r"`t\[0\]` must be finite and >= 0"),
    ([0.0, 1e-3], [1, -1], r"`force\[1\]` must be finite and >= 0"),
    ([0.0, 1e-3], [0, 0], "impulse"),
    ([0.0, 1e-3, 2e-3], [0, 1], "equal length"),
    ([0.0], [1.0], "equal length >= 2"),
])
def test_bad_tables(t, f, match):
    with pytest.raises(sf.InputError, match=match):
        sf.Burst.tabulated(t, f)


@pytest.mark.parametrize("kw,match", [
    (dict(rtol=0.0), "`rtol` must be finite and > 0"),
    (dict(atol=-1e-9), "`atol` must be finite and > 0"),
    (dict(t_end=0.0), "`t_end` must be finite and > 0"),
    (dict(t_end=float("nan")), "`t_end`"),
    (dict(t_end=0.15), "ends before the muzzle exit of the last shot"),
    (dict(gravity="moon"), "`gravity` must be one of"),
    (dict(max_steps=0), "`max_steps` must be an integer >= 1"),
    (dict(t_eval=[0.1, 0.05]), "`t_eval` must be sorted"),
    (dict(t_eval=[0.0, 0.4]), r"`t_eval\[1\]` = 0.4 lies outside"),
    (dict(t_eval=[[0.1]]), "`t_eval` must be 1-D"),
])
def test_bad_solver_options(kw, match):
    with pytest.raises(sf.InputError, match=match):
        sf.simulate(**kw)
    with pytest.raises(sf.InputError, match=match):
        sf.simulate_batch(sf.Params(), **kw)


def test_solver_option_types():
    with pytest.raises(TypeError, match="`rtol` must be a real number"):
        sf.simulate(rtol="tight")
    with pytest.raises(TypeError, match="`params` must be a Params"):
        sf.simulate({"K1": 1.0})


def test_nan_row_reports_its_index():
    mat = np.tile(sf.Params().to_array(), (6, 1))
    mat[4, sf.Params.FIELDS.index("K2")] = np.nan
    with pytest.raises(sf.InputError, match=r"row 4: `K2` must be finite"):
        sf.simulate_batch(mat)
    with pytest.raises(sf.InputError, match=r"row 2: `C1` must be finite and >= 0, got -1"):
        sf.simulate_batch({"C1": [1.0, 2.0, -1.0]})


@pytest.mark.parametrize("arr,match", [
    (np.ones((3, NP - 1)), f"needs {NP} columns"),
    (np.ones(NP), "must be 2-D"),
    (np.ones((2, NP, 1)), "must be 2-D"),
    (np.array(5.0), "must be 2-D"),
    (np.array([["a"] * NP]), "must hold real numbers"),
    (np.ones((2, NP), dtype=complex), "must hold real numbers"),
    (np.array([[object()] * NP], dtype=object), "must hold real numbers"),
    ([[1.0, 2.0], [3.0]], "cannot be read as a numeric array|must hold real numbers"),
])
def test_bad_batch_arrays(arr, match):
    with pytest.raises(sf.InputError, match=match):
        sf.simulate_batch(arr)


def test_bad_batch_mappings_and_bursts():
    with pytest.raises(sf.InputError, match="equal lengths"):
        sf.simulate_batch({"K1": [1.0, 2.0], "C1": [1.0]})
    with pytest.raises(TypeError, match="unknown Params field"):
        sf.simulate_batch({"K9": [1.0]})
    with pytest.raises(sf.InputError, match="sequence of 2 Bursts"):
        sf.simulate_batch([sf.Params()] * 2, [sf.Burst()])
    with pytest.raises(sf.InputError, match="same shape, rounds, table and operating group"):
        sf.simulate_batch([sf.Params()] * 2, [sf.Burst(), sf.Burst(rounds=2)])
    with pytest.raises(sf.InputError, match="cannot vary per row"):
        sf.simulate_batch([sf.Params()] * 2, burst_values={"rounds": [1, 2]})
    with pytest.raises(sf.InputError, match=r"row 1: `duration` \(0.2 s\) is longer"):
        sf.simulate_batch([sf.Params()] * 2, burst_values={"duration": [3e-3, 0.2]})
    with pytest.raises(sf.InputError, match="`threads` must be an integer >= 1"):
        sf.simulate_batch(sf.Params(), threads=0)


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_integer_arrays_are_converted():
    # A parameter matrix of int64 (every field a whole number in SI) gives the same bits
    # as the same values as float64.
    ints = sf.Params(MA=4, MB=7, IA=1, IB=1, K1=2000, K2=55, C1=300, C2=65, L0=1, delta0=0, X0=1, delta=0,
                     delta_p=1, theta0=0, g=10, Lm=1, tau_c=1, Tmax_theta=1000).to_array().astype(np.int64)
    mat = np.tile(ints, (2, 1))
    assert mat.dtype == np.int64
    out = sf.simulate_batch(mat)
    ref = sf.simulate_batch(mat.astype(np.float64))
    assert out.success.all() and np.isfinite(out.theta_end).all()
    np.testing.assert_array_equal(out.theta_end, ref.theta_end)
    np.testing.assert_array_equal(out.shot_angles, ref.shot_angles)
