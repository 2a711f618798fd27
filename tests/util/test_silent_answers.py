"""No silent wrong answers: tables read by name, values floating point cannot carry, accurate statistics (issue 9)."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from limits import assert_one_line_error, run_cli
from shoulderfire.analyses import montecarlo
from shoulderfire.analyses.calibration import read_csv


def test_a_dataframe_is_read_by_column_name():
    pd = pytest.importorskip("pandas")
    rows = np.tile(sf.Params().to_array(), (3, 1))
    rows[:, sf.Params.FIELDS.index("K1")] = [1500.0, 2000.0, 2500.0]
    frame = pd.DataFrame(rows, columns=sf.Params.FIELDS)
    expected = sf.simulate_batch(rows).theta_end
    shuffled = frame[list(reversed(sf.Params.FIELDS))]
    np.testing.assert_array_equal(sf.simulate_batch(shuffled).theta_end, expected)
    structured = np.rec.fromarrays([frame[c].to_numpy() for c in shuffled.columns], names=list(shuffled.columns))
    np.testing.assert_array_equal(sf.simulate_batch(structured).theta_end, expected)
    with pytest.raises(sf.InputError, match="lacks"):
        sf.simulate_batch(frame.drop(columns=["C2"]))
    with pytest.raises(sf.InputError, match="unknown Params field"):
        sf.simulate_batch(frame.rename(columns={"K1": "k1"}))
    # burst_values may be a frame too.
    bv = pd.DataFrame({"impulse": [5.0, 6.0, 7.0]})
    assert np.isfinite(sf.simulate_batch(frame, burst_values=bv).theta_end).all()


@pytest.mark.parametrize("make", [
    lambda: sf.Burst.tabulated([0.0, 1e-3, 2e-3], [0.0, 1e308, 1e308]),  # impulse overflows
    lambda: sf.Burst.tabulated([0.0, 1e-3, 2e-3], [0.0, 1e308, 1e308], impulse=6.0, duration=2e-3),
    lambda: sf.Burst.tabulated([0.0, 5e-324, 2e-3], [0.0, 5.0, 0.0]),  # knots collapse when normalised
    lambda: sf.Burst(rounds=3, duration=1e-18, barrel_time=0.0),  # pulses below the float spacing
    lambda: sf.Burst(rounds=2, rate_rpm=1e-3, duration=1e-12, barrel_time=0.0),  # second shot at 60000 s
    lambda: sf.Params(theta0=1e20),
    lambda: sf.Params(X0=1e20),
    lambda: sf.Params(L0=-1e20),
    lambda: sf.Params(g=1e20),
])
def test_values_meaningless_in_floating_point_are_errors(make):
    with pytest.raises(sf.InputError):
        make()


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # an idealised body on purpose
def test_short_but_resolvable_pulses_still_deliver_their_impulse():
    # 1 ns pulses at 0.1 s spacing: resolvable. Free weapon (no springs, dampers,
    # gravity, coupling): momentum after three shots is exactly 3 J.
    p = sf.Params(K1=0.0, K2=0.0, C1=0.0, C2=0.0, g=0.0, delta=0.0, delta_p=0.0)
    b = sf.Burst(rounds=3, duration=1e-9, barrel_time=0.0, impulse=6.0)
    res = sf.simulate(p, b, t_end=0.25, gravity="off", rtol=1e-10, atol=1e-12)
    assert res.success
    assert p.MA * res.xdot[-1] == pytest.approx(-18.0, rel=1e-6)


def test_a_csv_channel_given_twice_is_an_error(tmp_path):
    path = tmp_path / "twice.csv"
    path.write_text("t (ms),recoil (mm),recoil (m)\n0,0,0\n1,1,0.001\n")
    with pytest.raises(sf.InputError, match="second column for 'recoil'"):
        read_csv(str(path))
    path.write_text("t (ms),t (s),recoil (mm)\n0,0,0\n1,0.001,1\n")
    with pytest.raises(sf.InputError, match="second column for 't'"):
        read_csv(str(path))


@pytest.mark.parametrize("value", ["0", "nan", "-100", "inf", "1e300"])
def test_simulate_rejects_a_bad_range(value):
    line = assert_one_line_error(run_cli("simulate", "--range", value))
    assert "range" in line


@pytest.mark.parametrize("rel_sd", [1e-6, 1e-4, 1e-2, 1.0])
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_dispersion_statistics_are_accurate_relative_to_themselves(rel_sd):
    # One round and three: R50, CEP50 and percentile widths against exact values from
    # the kept samples, for spreads from 1e-6 to 1 of the MPI, over several blocks.
    for rounds in (1, 3):
        res = montecarlo.run(burst=sf.Burst(rounds=rounds), dists={"K1": {"dist": "lognormal", "rel_sd": rel_sd}},
                             n=3 * montecarlo.BLOCK + 123, seed=7, keep="all", progress=False, chunk=4096)
        imp = res.summary["impact"]
        offsets = (imp["range_m"] * np.tan(res.outputs["launch_angles"])).ravel()
        mpi = offsets.mean()
        assert imp["mpi"] == pytest.approx(mpi, rel=1e-12)
        exact_r50 = np.quantile(np.abs(offsets - mpi), 0.5, method="lower")
        exact_cep = np.quantile(np.abs(offsets), 0.5, method="lower")
        if rounds == 1:
            assert exact_r50 < 1e-3 * abs(mpi) or rel_sd > 1e-3  # the case that used to fail
        # The stated bound, which itself is a small fraction of the statistic.
        assert abs(imp["r50"] - exact_r50) <= imp["r50_error_bound"] * (1 + 1e-9) + 1e-300
        assert imp["r50_error_bound"] <= 2e-4 * exact_r50
        assert abs(imp["cep50"] - exact_cep) <= imp["cep50_error_bound"] * (1 + 1e-9)
        th = res.outputs["theta_end"]
        for q in (5, 50, 95):
            exact = np.quantile(th, q / 100, method="lower")
            got = res.summary["theta_end"]["percentiles"][q]
            assert abs(got - exact) <= 2e-4 * (abs(exact - th[:montecarlo.BLOCK].mean()) + 1e-300)
        p5, p95 = (np.quantile(th, q, method="lower") for q in (0.05, 0.95))
        got_width = res.summary["theta_end"]["percentiles"][95] - res.summary["theta_end"]["percentiles"][5]
        assert got_width == pytest.approx(p95 - p5, rel=1e-3)


def test_centred_statistics_do_not_depend_on_chunking():
    kw = dict(dists={"K1": "normal:rel_sd=1e-5"}, n=2 * montecarlo.BLOCK + 5, seed=3, progress=False)
    a = montecarlo.run(chunk=1, **kw).summary
    b = montecarlo.run(chunk=10**6, **kw).summary
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
