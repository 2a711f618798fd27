"""Comparing cases: differences from the baseline, against independent solves and
scipy's t interval on the paired per-shooter differences."""
import json

import numpy as np
import pytest
from scipy import stats

import shoulderfire as sf
from conftest import error_line, shoulderfire_cli
from shoulderfire.analyses.compare import Case, compare


def test_single_bursts_differ_as_their_own_solves():
    soft = sf.Params(C2=32.0)
    res = compare({"paper": sf.Params(), "soft C2": soft, "5 rounds": {"burst": sf.Burst(rounds=5)}},
                  outputs=["climb_last", "theta_end", "peak_shoulder_force", "burst_spread"], range_m=200.0)
    a, b, c = sf.simulate(), sf.simulate(soft), sf.simulate(burst=sf.Burst(rounds=5))
    assert res.cases == ("paper", "soft C2", "5 rounds") and res.n == 1 and res.ci is None
    assert res.diff["climb_last"][1] == pytest.approx(b.shot_angles[-1] - a.shot_angles[-1], rel=1e-12)
    assert res.diff["theta_end"][2] == pytest.approx(c.theta_end - a.theta_end, rel=1e-12)
    spread = lambda r: 200.0 * (np.tan(r.launch_angles).max() - np.tan(r.launch_angles).min())
    assert res.values["burst_spread"][2] == pytest.approx(spread(c), rel=1e-12)
    assert res.diff["peak_shoulder_force"][0] == 0.0
    rows = res.rows()
    assert len(rows) == 4 * 3 and {"output", "unit", "case", "value", "diff", "rel_diff"} <= set(rows[0])


def test_populations_on_common_random_numbers_match_scipy_paired_t_interval():
    n, seed = 4000, 11
    res = compare([Case("base"), Case("stiff", params=sf.Params(K1=3000.0))], outputs=["climb_last"], n=n,
                  dists={"K1": {"dist": "normal", "rel_sd": 0.1}, "C2": {"dist": "normal", "rel_sd": 0.1}},
                  seed=seed, confidence=0.9)
    # The documented draws: PCG64(SeedSequence(seed)).random((n, len(dists))), each case's normal at its base.
    u = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed))).random((n, 2))
    c2 = stats.norm.ppf(u[:, 1], loc=sf.Params().C2, scale=0.1 * sf.Params().C2)
    y = [sf.simulate_batch({"K1": stats.norm.ppf(u[:, 0], loc=k1, scale=0.1 * k1), "C2": c2}).shot_angles[:, -1]
         for k1 in (2000.0, 3000.0)]
    d = y[1] - y[0]
    lo, hi = stats.t.interval(0.9, n - 1, loc=d.mean(), scale=stats.sem(d))
    assert res.diff["climb_last"][1] == pytest.approx(d.mean(), rel=1e-9)
    np.testing.assert_allclose(res.ci["climb_last"][1], [lo, hi], rtol=1e-9)
    # Common random numbers: the paired interval is far narrower than that of two independent populations.
    welch = stats.t.ppf(0.95, n - 1) * np.sqrt(y[0].var(ddof=1) / n + y[1].var(ddof=1) / n)
    assert (hi - lo) / 2 < 0.5 * welch


def test_compare_refuses_what_it_cannot_do():
    with pytest.raises(sf.InputError, match="at least two"):
        compare([Case("one")])
    with pytest.raises(sf.InputError, match="share a name"):
        compare([Case("a"), Case("a")])
    with pytest.raises(sf.InputError, match="give `n`"):
        compare([Case("a"), Case("b")], dists={"K1": "normal:rel_sd=0.1"})
    with pytest.raises(sf.InputError, match="needs the spatial model"):
        compare([Case("a"), Case("b")], outputs=["psi_end"])
    with pytest.raises(sf.InputError, match="needs a target"):
        compare([Case("a"), Case("b")], outputs=["hit_any"])
    with pytest.raises(sf.InputError, match="did you mean"):
        compare([Case("a"), Case("b")], outputs=["group_size"])


def test_the_compare_command(tmp_path):
    base, soft = tmp_path / "base.toml", tmp_path / "soft.toml"
    base.write_text("[params]\n")
    soft.write_text("[params]\nC2 = 32.0\n")
    code, out, err = shoulderfire_cli("compare", base, soft, "--json", "--rounds", "5")
    assert code == 0, err
    d = json.loads(out)
    assert d["cases"] == ["base", "soft"] and len(d["inputs_of_cases"]) == 2
    row = next(r for r in d["rows"] if r["output"] == "climb_last" and r["case"] == "soft")
    five = sf.Burst(rounds=5)
    assert row["diff"] == pytest.approx(sf.simulate(sf.Params(C2=32.0), five).climb_last
                                        - sf.simulate(burst=five).climb_last, rel=1e-9)
    code, out, _ = shoulderfire_cli("compare", base, soft, "--n", "500", "--seed", "3", "--outputs", "climb_last",
                                    "-q", "--plot", tmp_path / "cmp.png")
    assert code == 0 and "CI [" in out and (tmp_path / "cmp.png").stat().st_size > 5000
    code, _, err = shoulderfire_cli("compare", base)
    assert code == 2 and "two or more" in error_line(err)
