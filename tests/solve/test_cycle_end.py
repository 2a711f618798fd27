"""The end of a cycling solve (docs/mechanism.md, "The end of the solve"): a t_end the user
gives is honoured, for every row of a batch; the early end is the single solve's default
only; a round counts as fired once its bullet has left the muzzle within the solve."""
import json
import warnings

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.command.cli import main
from shoulderfire.solve.cycling import cycle_t_end

GROUP = sf.OperatingGroup()


def test_a_given_t_end_is_honoured_and_reported():
    burst = sf.Burst(rounds=5, group=GROUP)
    res = sf.simulate(burst=burst, t_end=0.45)
    assert res.t_reached == res.t_end == 0.45 and res.t[-1] == pytest.approx(0.45)
    # theta_end is the pitch at 0.45 s: the trajectory's last sample there.
    assert res.theta_end == pytest.approx(res.theta[-1] - res.params.theta0, abs=1e-12)
    d = res.to_dict()
    assert d["t_end_s"] == 0.45 and d["cycle"]["t_reached_s"] == 0.45


def test_the_default_ends_once_the_burst_is_decided():
    burst = sf.Burst(rounds=5, group=GROUP)
    res = sf.simulate(burst=burst)
    last = res.cycle.shot_times[0, -1]
    # Past the last shot's pulse and drive, plus one nominal period (60 / rate_rpm).
    extent = max(burst.duration, burst.barrel_time, GROUP.t_port + GROUP.d_c)
    assert res.t_reached == pytest.approx(last + extent + burst.period, rel=1e-12)
    assert res.t_end == res.t_reached < cycle_t_end(burst)


def test_a_batch_ends_every_row_at_one_time():
    burst = sf.Burst(rounds=4, group=GROUP)
    m_c = [0.35, 0.47, 0.6]
    given = sf.simulate_batch({"K1": [2000.0] * 3}, burst, burst_values={"m_c": m_c}, t_end=0.5)
    assert np.all(given.t_reached == 0.5)
    default = sf.simulate_batch({"K1": [2000.0] * 3}, burst, burst_values={"m_c": m_c})
    assert np.all(default.t_reached == cycle_t_end(burst))
    # Each row is its single solve to that end, bit for bit.
    for i, m in enumerate(m_c):
        one = sf.simulate(burst=burst.replace(m_c=m), t_end=cycle_t_end(burst))
        assert one.theta_end == default.theta_end[i]


def test_a_shot_due_after_the_end_is_not_fired():
    """Semi, pulls every 0.3 s, t_end 0.45 s: shots at 0 and 0.3 s only, the rate of those two."""
    burst = sf.Burst(rounds=5, group=sf.OperatingGroup(mode="semi", pull_interval=0.3))
    res = sf.simulate(burst=burst, t_end=0.45)
    assert res.rounds_fired == 2 and res.cycle.outcome_names == ["cut by t_end"]
    np.testing.assert_allclose(res.cycle.shot_times[0, :2], [0.0, 0.3], atol=1e-12)
    assert np.isnan(res.cycle.shot_times[0, 2:]).all() and np.isnan(res.shot_angles[2:]).all()
    assert res.cycle.cyclic_rate[0] == pytest.approx(60.0 / 0.3, rel=1e-12)
    # A t_end between a shot's start and its muzzle exit: that round has not left the muzzle.
    cut = sf.simulate(burst=burst, t_end=0.3 + 0.5 * burst.barrel_time)
    assert cut.rounds_fired == 1 and np.isnan(cut.cycle.cyclic_rate[0])
    # Automatic fire with the same rule, every fired shot's exit inside the solve.
    auto = sf.simulate(burst=sf.Burst(rounds=5, group=GROUP), t_end=0.15)
    fired = auto.cycle.shot_times[0, :auto.rounds_fired]
    assert np.all(fired + auto.burst.barrel_time <= 0.15) and auto.rounds_fired == 3


@pytest.mark.parametrize("solve", ["one", "batch"])
def test_a_t_end_before_the_first_muzzle_exit_is_refused(solve):
    burst = sf.Burst(group=GROUP)
    with pytest.raises(sf.InputError, match="first shot's muzzle exit") as e:
        if solve == "one":
            sf.simulate(burst=burst, t_end=0.0005)
        else:
            sf.simulate_batch({"K1": [2000.0, 2100.0]}, burst, t_end=0.0005)
    assert e.value.field == "t_end"


def test_a_t_end_of_minutes_warns_as_in_the_fixed_mode():
    for burst in (sf.Burst(group=GROUP), sf.Burst()):
        with pytest.warns(sf.ParameterWarning, match="t_end = 300 s is outside the plausible range"):
            sf.simulate(burst=burst, t_end=300.0, rtol=1e-3)


@pytest.mark.filterwarnings("ignore:the shooter's delayed aim loop is unstable")
def test_an_unstable_aim_loop_reports_no_rounds_and_no_rate():
    burst = sf.Burst(rounds=5, group=GROUP)
    res = sf.simulate(sf.Params(Kp_theta=3000.0), burst=burst)
    assert res.status == sf.Status.CLOSED_LOOP_UNSTABLE
    assert res.rounds_fired == 0 and np.isnan(res.cycle.cyclic_rate[0]) and np.isnan(res.cycle.shot_times).all()
    batch = sf.simulate_batch({"Kp_theta": [0.0, 3000.0]}, burst)
    assert list(batch.cycle.rounds_fired) == [5, 0] and np.isnan(batch.cycle.cyclic_rate[1])
    assert np.isfinite(batch.cycle.cyclic_rate[0])


@pytest.mark.parametrize("args", [["--max-steps", "5"], ["--t-end", "0.0005"]])
def test_ordinary_choices_give_answers_not_internal_errors(args, capsys):
    rc = main(["simulate", "--mode", "automatic", *args])
    out, err = capsys.readouterr()
    assert "internal error" not in err and "All-NaN" not in err
    if "--t-end" in args:
        assert rc == 2 and "first shot's muzzle exit" in err
    else:  # a failed solve, reported as one (exit 1, as in the fixed mode)
        assert rc == 1 and "the solve failed" in out and "maximum number of steps" in out


def test_the_json_t_end_is_the_end_solved(tmp_path):
    path = tmp_path / "r.json"
    assert main(["simulate", "--mode", "automatic", "--rounds", "5", "--t-end", "0.45", "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    assert d["t_end_s"] == 0.45 and d["cycle"]["t_reached_s"] == 0.45
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["simulate", "--mode", "automatic", "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    assert d["t_end_s"] == d["cycle"]["t_reached_s"] < 0.7


def test_a_monte_carlo_reports_the_one_end_of_its_rows():
    from shoulderfire.analyses import montecarlo

    burst = sf.Burst(rounds=3, group=GROUP)
    mc = montecarlo.run(burst=burst, dists={"m_c": "normal:rel_sd=0.05"}, n=16, seed=1, progress=False)
    assert mc.t_end == cycle_t_end(burst) and f"every row at t_end = {cycle_t_end(burst):g} s" in mc.report()
    given = montecarlo.run(burst=burst, dists={"m_c": "normal:rel_sd=0.05"}, n=16, seed=1, progress=False, t_end=0.5)
    assert given.t_end == 0.5 and "t_end = 0.5 s" in given.report()
    # Every row's theta_end at that time: the batch of the same draws, solved to it, gives it.
    kept = montecarlo.run(burst=burst, dists={"m_c": "normal:rel_sd=0.05"}, n=16, seed=1, progress=False,
                          t_end=0.5, keep="all")
    batch = sf.simulate_batch({"K1": np.full(16, 2000.0)}, burst, burst_values={"m_c": kept.samples["m_c"]},
                              t_end=0.5)
    np.testing.assert_array_equal(batch.theta_end, kept.outputs["theta_end"])
    assert np.all(batch.t_reached == 0.5)
    fixed = montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=16, seed=1, progress=False)
    assert fixed.t_end is None and "every row at" not in fixed.report()


@pytest.mark.parametrize("model", ["planar", "spatial"])
@pytest.mark.parametrize("port", [False, True])
def test_an_empty_t_eval_gives_the_solve_without_samples(model, port):
    """t_eval=[] asks for no samples: the same solve, its state's rows kept (the model's,
    s, s_dot and, with the port drive, p_k), as a fixed-rate solve keeps its own."""
    group = sf.OperatingGroup.preset(lower="carbine", upper="20-rifle") if port else GROUP
    burst = sf.Burst(rounds=3, group=group)
    empty = sf.simulate(burst=burst, t_eval=[], model=model)
    sampled = sf.simulate(burst=burst, t_eval=[0.01, 0.02], model=model)
    n_state = {"planar": 4, "spatial": 6}[model] + 2 + port
    assert empty.t.shape == (0,) and empty.y.shape == (n_state, 0) and sampled.y.shape == (n_state, 2)
    assert empty.theta_end == sampled.theta_end
    np.testing.assert_array_equal(empty.cycle.shot_times, sampled.cycle.shot_times)
