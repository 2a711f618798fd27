"""Exports: the time history, the result file's inputs, and a population streamed to
Parquet; each checked against an independent solve."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from conftest import shoulderfire_cli


def test_simulate_history_is_the_dense_solution(tmp_path):
    path = tmp_path / "h.csv"
    code, _, err = shoulderfire_cli("simulate", "--model", "spatial", "--history", path, "--history-points", "101",
                                    "-q")
    assert code == 0, err
    data = np.genfromtxt(path, delimiter=",", names=True)
    t = np.linspace(0.0, 0.3, 101)
    ref = sf.simulate(model="spatial", t_eval=t)
    np.testing.assert_allclose(data["t_s"], t)
    np.testing.assert_allclose(data["theta_rad"], ref.y[1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(data["yaw_rad"], ref.yaw, rtol=0, atol=1e-15)
    np.testing.assert_allclose(data["shoulder_force_N"], 2000.0 * (0.205 - ref.y[0]) - 300.0 * ref.y[3],
                               rtol=1e-12, atol=1e-9)


def test_a_result_file_records_its_inputs_and_repeats_itself(tmp_path):
    first = tmp_path / "r1.json"
    code, _, err = shoulderfire_cli("montecarlo", "--n", "3000", "--rounds", "4", "--K1", "2500", "--json", first,
                                    "-q", "--dist", "C2=lognormal:rel_sd=0.2")
    assert code == 0, err
    r1 = json.loads(first.read_text())
    inputs = r1["inputs"]
    assert r1["shoulderfire"] == {"version": sf.__version__, "command": "montecarlo"}
    assert inputs["params"]["K1"] == 2500.0 and inputs["burst"]["rounds"] == 4
    assert inputs["solver"]["t_end"] == pytest.approx(0.4) and isinstance(inputs["montecarlo"]["seed"], int)
    again = tmp_path / "r2.json"
    code, _, err = shoulderfire_cli("montecarlo", "--config", first, "--json", again, "-q")
    assert code == 0, err
    r2 = json.loads(again.read_text())
    assert r2["inputs"] == inputs
    same = ("theta_end", "impact", "outputs")
    assert {k: r2[k] for k in same} == {k: r1[k] for k in same}


def test_population_streamed_to_parquet_equals_the_kept_rows(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from shoulderfire import montecarlo

    path = tmp_path / "pop.parquet"
    kw = dict(dists={"K1": "normal:rel_sd=0.1"}, n=10_000, seed=5, chunk=4096, progress=False)
    streamed = montecarlo.run(parquet=str(path), **kw)
    kept = montecarlo.run(keep="all", **kw)
    assert streamed.outputs is None  # nothing held in memory
    table = pq.read_table(path)
    assert table.num_rows == 10_000 and pq.ParquetFile(path).num_row_groups >= 2
    np.testing.assert_array_equal(table["K1"].to_numpy(), kept.samples["K1"])
    np.testing.assert_array_equal(table["shot3_angle_rad"].to_numpy(), kept.outputs["shot_angles"][:, 2])
    np.testing.assert_array_equal(table["climb_last_rad"].to_numpy(), kept.outputs["shot_angles"][:, -1])
    # Independent: row 17 solved alone.
    one = sf.simulate(sf.Params(K1=float(kept.samples["K1"][17])))
    assert table["theta_end_rad"].to_numpy()[17] == pytest.approx(one.theta_end, rel=1e-12)


def test_an_interrupted_stream_leaves_no_file(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow")
    from shoulderfire import montecarlo

    real = montecarlo._run_chunk

    def failing(*args):  # the second chunk fails, after the first was written
        if args[1] > 1:
            raise sf.SolveError("stop")
        return real(*args)

    monkeypatch.setattr(montecarlo, "_run_chunk", failing)
    path = tmp_path / "pop.parquet"
    with pytest.raises(sf.SolveError):
        montecarlo.run(parquet=str(path), dists={"K1": "normal:rel_sd=0.1"}, n=20_000, chunk=4096, progress=False)
    assert not path.exists() and not list(tmp_path.iterdir())
