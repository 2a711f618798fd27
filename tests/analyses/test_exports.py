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
    from shoulderfire.analyses import montecarlo

    path = tmp_path / "pop.parquet"
    kw = dict(dists={"K1": "normal:rel_sd=0.1"}, n=10_000, seed=5, chunk=4096, progress=False)
    streamed = montecarlo.run(parquet=str(path), **kw)
    kept = montecarlo.run(keep="all", **kw)
    assert streamed.outputs is None  # nothing held in memory
    table = pq.read_table(path)
    assert table.num_rows == 10_000 and pq.ParquetFile(path).num_row_groups >= 2
    np.testing.assert_array_equal(table["K1_N_m"].to_numpy(), kept.samples["K1"])
    assert table.schema.field("K1_N_m").metadata == {b"unit": b"N/m"}
    np.testing.assert_array_equal(table["shot3_angle_rad"].to_numpy(), kept.outputs["shot_angles"][:, 2])
    np.testing.assert_array_equal(table["climb_last_rad"].to_numpy(), kept.outputs["shot_angles"][:, -1])
    # Independent: row 17 solved alone.
    one = sf.simulate(sf.Params(K1=float(kept.samples["K1"][17])))
    assert table["theta_end_rad"].to_numpy()[17] == pytest.approx(one.theta_end, rel=1e-12)


def test_an_interrupted_stream_leaves_no_file(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow")
    from shoulderfire.analyses import montecarlo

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


def test_a_parquet_population_replays_from_its_own_record(tmp_path):
    """The file's metadata holds the version, the command and the scenario tables (the seed
    and the distributions among them): `--config FILE.parquet` draws the same population."""
    pq = pytest.importorskip("pyarrow.parquet")
    first, again = tmp_path / "p1.parquet", tmp_path / "p2.parquet"
    code, _, err = shoulderfire_cli("montecarlo", "--n", "3000", "--rounds", "4", "--dist", "C2=lognormal:rel_sd=0.2",
                                    "--dist", "impulse=normal:rel_sd=0.05", "--parquet", first, "-q")
    assert code == 0, err
    record = json.loads(pq.read_schema(first).metadata[b"shoulderfire"])
    assert record["shoulderfire"]["command"] == "montecarlo"
    assert record["inputs"]["burst"]["rounds"] == 4 and isinstance(record["inputs"]["montecarlo"]["seed"], int)
    code, _, err = shoulderfire_cli("montecarlo", "--config", first, "--parquet", again, "-q")
    assert code == 0, err
    a, b = pq.read_table(first), pq.read_table(again)
    assert a.equals(b) and {"C2_N_m_s_rad", "impulse_N_s"} <= set(a.column_names)
    assert a.schema.field("impulse_N_s").metadata == {b"unit": b"N s"}


def test_an_api_population_records_its_arguments(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from shoulderfire.analyses import montecarlo

    path, again = tmp_path / "api.parquet", tmp_path / "cli.parquet"
    montecarlo.run(sf.Params(K1=2400.0), sf.Burst(rounds=2), dists={"K2": {"dist": "normal", "rel_sd": 0.1}}, n=500,
                   seed=11, parquet=str(path), progress=False)
    record = json.loads(pq.read_schema(path).metadata[b"shoulderfire"])
    assert record["inputs"]["montecarlo"]["seed"] == 11 and record["inputs"]["params"]["K1"] == 2400.0
    code, _, err = shoulderfire_cli("montecarlo", "--config", path, "--parquet", again, "-q")
    assert code == 0, err
    assert pq.read_table(path).equals(pq.read_table(again))


def test_a_csv_result_replays_from_its_first_line(tmp_path):
    shots, record = tmp_path / "shots.csv", tmp_path / "r.json"
    code, _, err = shoulderfire_cli("simulate", "--K1", "2600", "--rounds", "4", "--csv", shots, "--json", record, "-q")
    assert code == 0, err
    line = shots.read_text().splitlines()[0]
    assert line.startswith("# shoulderfire: ")
    assert json.loads(line[16:])["inputs"] == json.loads(record.read_text())["inputs"]
    again = tmp_path / "again.json"
    code, _, err = shoulderfire_cli("simulate", "--config", shots, "--json", again, "-q")
    assert code == 0, err
    assert json.loads(again.read_text())["shots"] == json.loads(record.read_text())["shots"]
