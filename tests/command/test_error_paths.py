"""Every failure path ends in the package's own exceptions (API) and one line (CLI):
no private exception, no scipy or numpy type, no traceback."""
import numpy as np
import pytest

import shoulderfire as sf
from conftest import error_line, shoulderfire_cli
from shoulderfire.analyses import montecarlo, sensitivity


def test_optimize_with_no_solvable_design_is_a_solve_error_not_a_private_one():
    with pytest.raises(sf.SolveError, match="no candidate design could be solved"):
        sf.optimize(vary={"K1": (1000.0, 3000.0)}, max_steps=10, maxiter=2, progress=False)
    code, _, err = shoulderfire_cli("optimize", "--vary", "K1=1000:3000", "--max-steps", "10", "--maxiter", "2")
    assert code == 1 and "_Abort" not in err and "solve failed" in error_line(err)


def test_optimize_polish_stays_inside_the_error_handling():
    # An objective that fails only in the polish (a callable that raises an InputError past
    # generation 0 would reach scipy's minimize); the user sees the InputError itself.
    calls = [0]

    def objective(batch):
        calls[0] += 1
        if calls[0] > 3:
            return np.zeros(len(batch) + 1)  # a wrong shape: an InputError through _Abort
        return batch.theta_end

    with pytest.raises(sf.InputError, match="one value per row"):
        sf.optimize(objective, vary={"K1": (1000.0, 3000.0)}, maxiter=1, popsize=2, progress=False)


@pytest.mark.parametrize("bad", [lambda b: 1.0, lambda b: "x", lambda b: np.zeros((len(b), 2))])
def test_a_custom_objective_must_give_one_number_per_row(bad):
    with pytest.raises(sf.InputError, match="objective callable"):
        sf.optimize(bad, vary={"K1": (1000.0, 3000.0)}, maxiter=1, progress=False)


def test_paper_with_a_failed_sweep_reports_it():
    code, out, err = shoulderfire_cli("paper", "--no-figures", "--max-steps", "120")
    assert code == 1 and "Traceback" not in err and "KeyError" not in err
    assert "failed" in out and "not ranked" in out


def test_calibration_inputs_that_numpy_or_scipy_would_reject():
    t = np.linspace(0.0, 0.2, 20)
    data = {"t": t, "recoil": -0.01 * np.sin(10 * t)}
    with pytest.raises(sf.InputError, match="rel_step"):
        sf.calibrate(data, fit=["K1"], rel_step=0, progress=False)
    with pytest.raises(sf.InputError, match="rel_step"):
        sf.calibrate(data, fit=["K1"], rel_step=0.5, progress=False)
    with pytest.raises(sf.InputError, match=r"data\['recoil'\]"):
        sf.calibrate({"t": t, "recoil": ["a"] * 20}, fit=["K1"], progress=False)
    with pytest.raises(sf.InputError, match="bounds"):
        sf.calibrate(data, fit=["K1"], bounds={"K2": (1, 2)}, progress=False)
    with pytest.raises(sf.InputError, match="weights"):
        sf.calibrate(data, fit=["K1"], weights={"pitch": 1.0}, progress=False)
    with pytest.raises(sf.InputError, match="did you mean 'K1'"):
        sf.calibrate(data, fit=["K1"], bounds={"k1": (1, 2)}, progress=False)


def test_booleans_are_not_guessed_from_strings():
    for call in (lambda: sensitivity.sobol(n=8, second_order="false", progress=False),
                 lambda: sensitivity.oat(progress="no"),
                 lambda: sf.optimize(vary={"K1": (1e3, 3e3)}, polish="yes", progress=False)):
        with pytest.raises(sf.InputTypeError, match="true or false"):
            call()


def test_masked_arrays_are_refused_rather_than_unmasked():
    col = np.ma.masked_array([2000.0, 2500.0, 3000.0], mask=[False, True, False])
    with pytest.raises(sf.InputError, match="masked"):
        sf.simulate_batch({"K1": col})
    # A masked array with nothing masked is just its data.
    plain = np.ma.masked_array([2000.0, 2500.0])
    np.testing.assert_array_equal(sf.simulate_batch({"K1": plain}).theta_end,
                                  sf.simulate_batch({"K1": np.array([2000.0, 2500.0])}).theta_end)


def test_worst_case_memory_is_refused_before_any_work(monkeypatch):
    monkeypatch.setenv("SHOULDERFIRE_MEMORY_LIMIT", str(1 << 30))
    with pytest.raises(sf.InputTooLargeError, match="keep='all'"):
        montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=10**12, keep="all", progress=False)
    with pytest.raises(sf.InputTooLargeError, match="Sobol"):
        sensitivity.sobol(n=2**26, progress=False)
    with pytest.raises(sf.InputTooLargeError, match="Morris"):
        sensitivity.morris(trajectories=10**7, progress=False)
    with pytest.raises(sf.InputTooLargeError, match="generation"):
        sf.optimize(vary={"K1": (1e3, 3e3)}, popsize=10**5, robust={"dists": {"C2": "normal:rel_sd=0.1"},
                                                                     "n": 10**7}, progress=False)
    code, _, err = shoulderfire_cli("montecarlo", "--n", str(10**12), "--keep", "all")
    assert code == 2 and "out of memory" in error_line(err)


def test_messages_show_a_few_significant_digits():
    with pytest.raises(sf.InputError) as info:
        sf.Params(K1=-(0.1 + 0.2))
    assert "0.30000000000000004" not in str(info.value) and "-0.3" in str(info.value)
    with pytest.raises(sf.InputError) as info:
        sf.simulate(t_end=-(0.1 + 0.2))
    assert "0.30000000000000004" not in str(info.value)


def test_an_unexpected_error_is_one_line_from_the_cli(monkeypatch, capsys):
    from shoulderfire.command import cli

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setitem(cli.COMMAND_FUNCTIONS, "outputs", broken)
    monkeypatch.delenv("SHOULDERFIRE_DEBUG", raising=False)
    assert cli.main(["outputs"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: a bug" in err
