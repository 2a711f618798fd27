"""Shooter populations: their draws against independent samplers and closed forms, the
two-stage estimate from fitted shooters, their file, and the analyses that take them."""
import json
import math
import warnings

import numpy as np
import pytest
from scipy import stats

import shoulderfire as sf
from measured import NOISE, record
from shoulderfire.analyses import compare, montecarlo, sensitivity
from shoulderfire.analyses.population_fit import PopulationWarning, population_from_estimates, population_from_fits
from shoulderfire.analyses.prediction import population_band
from shoulderfire.inputs.population import Empirical, Gaussian, Independent, Mixture, load

NAMES = ("K1", "C1", "K2", "C2")
MEAN = np.log([2000.0, 300.0, 60.0, 65.0])
SD = np.array([0.2, 0.15, 0.3, 0.2])
CORR = np.array([[1, 0.4, 0, 0], [0.4, 1, 0, 0], [0, 0, 1, -0.7], [0, 0, -0.7, 1.0]])
TRUTH = Gaussian(NAMES, MEAN, CORR * np.outer(SD, SD), (True,) * 4)


def test_a_gaussian_population_draws_its_log_mean_and_covariance():
    x = TRUTH.sample(200_000, seed=1)
    logs = np.log(np.column_stack([x[n] for n in NAMES]))
    assert np.allclose(logs.mean(axis=0), MEAN, atol=4 * SD / math.sqrt(200_000) + 1e-4)
    assert np.allclose(np.cov(logs, rowvar=False), TRUTH.cov, atol=2e-3)
    # Its marginals drop the correlations and keep the lognormal means: E[x] = exp(mu + s^2/2).
    marg = TRUTH.marginals()
    assert marg.independent and not TRUTH.independent
    assert marg.dists["K2"].mean == pytest.approx(math.exp(MEAN[2] + SD[2] ** 2 / 2), rel=1e-12)


def test_empirical_and_mixture_draws():
    rows = np.array([[1000.0, 50.0], [2000.0, 60.0], [3000.0, 70.0]])
    emp = Empirical(("K1", "K2"), rows)
    x = emp.sample(30_000, seed=2)
    vals, counts = np.unique(x["K1"], return_counts=True)
    assert list(vals) == [1000.0, 2000.0, 3000.0] and stats.chisquare(counts).pvalue > 1e-3
    passive = Independent({"K2": {"dist": "normal", "mean": 55.0, "sd": 5.0}})
    trained = Independent({"K2": {"dist": "normal", "mean": 55.0, "sd": 5.0},
                           "Kp_theta": {"dist": "uniform", "low": 200.0, "high": 260.0}})
    mix = Mixture([passive, trained], [2.0, 1.0]).resolve({"K2": 55.0, "Kp_theta": 0.0})
    assert mix.names == ("K2", "Kp_theta") and mix.weights == pytest.approx((2 / 3, 1 / 3))
    d = mix.sample(30_000, seed=3)
    active = d["Kp_theta"] > 0
    assert active.mean() == pytest.approx(1 / 3, abs=0.01)  # the passive third keeps the nominal gain, 0
    assert ((d["Kp_theta"][active] >= 200) & (d["Kp_theta"][active] <= 260)).all()
    with pytest.raises(sf.InputError, match="unset"):
        Mixture([passive, trained], [2.0, 1.0]).sample(10)


def test_a_population_file_reads_back(tmp_path):
    pop = population_from_estimates(NAMES, np.exp(MEAN) * np.ones((5, 4)) * np.linspace(0.9, 1.1, 5)[:, None],
                                    np.zeros((5, 4, 4)), bootstrap=3, seed=1)
    for p in (pop, Independent({"K1": "lognormal:rel_sd=0.1"}).resolve({"K1": 2000.0}),
              Mixture([Empirical(("K1",), [[1000.0], [2000.0]]), Independent({"K1": "normal:mean=1500,sd=10"})],
                      [1, 1])):
        p.save(tmp_path / "p.json")
        back = load(tmp_path / "p.json")
        assert back.as_spec() == p.as_spec()
        u = np.random.default_rng(0).random((64, p.width))
        assert np.array_equal(back.draw(u), p.draw(u))
    (tmp_path / "bad.json").write_text(json.dumps({"kind": "gaussian"}))
    with pytest.raises(sf.InputError, match="not a shoulderfire population file"):
        load(tmp_path / "bad.json")
    with pytest.raises(sf.InputError, match="positive semi-definite"):
        Gaussian(("K1", "K2"), [0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]])


def test_the_two_stage_estimate_removes_each_fits_own_noise():
    rng = np.random.default_rng(5)
    m = 4000
    shooters = np.exp(MEAN + rng.multivariate_normal(np.zeros(4), TRUTH.cov, m))
    # Each fit's noise: 10 % relative sd, correlated between K2 and C2 like a real fit's.
    fit_corr = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -0.9], [0, 0, -0.9, 1.0]])
    rel = 0.1 * np.ones(4)
    noise = rng.multivariate_normal(np.zeros(4), fit_corr * np.outer(rel, rel), m)
    est = shooters * np.exp(noise)
    covs = np.array([fit_corr * np.outer(rel * e, rel * e) for e in est])  # the delta method's inverse
    pop = population_from_estimates(NAMES, est, covs, bootstrap=0)
    assert np.allclose(pop.mean, MEAN, atol=0.02)
    assert np.allclose(pop.cov, TRUTH.cov, atol=0.006)  # the naive sample covariance would be off by 0.01
    naive = np.cov(np.log(est), rowvar=False)
    assert np.abs(naive - TRUTH.cov).max() > 0.008


def test_a_population_from_fits_and_too_few_shooters_warn():
    burst = sf.Burst(rounds=3)
    shooters = TRUTH.sample(6, seed=7)
    fits = []
    for i in range(6):
        truth = sf.Params(**{n: float(shooters[n][i]) for n in NAMES})
        fits.append(sf.calibrate(record(truth, burst, 0.001 * i, seed=i), burst=burst,
                                 noise={"recoil": NOISE["recoil"], "pitch": NOISE["pitch"]}, progress=False))
    pop = population_from_fits(fits, bootstrap=20)
    assert pop.names == NAMES and pop.log == (True,) * 4 and len(pop.replicates) == 20
    est = np.log([[f.values[n] for n in NAMES] for f in fits])
    assert np.allclose(pop.mean, est.mean(axis=0), rtol=1e-12)
    with pytest.raises(sf.InputError, match="two or more"):
        population_from_fits(fits[:1])
    with pytest.warns(PopulationWarning) as caught:
        population_from_fits(fits[:3], bootstrap=0)
    assert any("3 shooters for 4 fields" in str(w.message) for w in caught)


def test_the_monte_carlo_draws_the_correlations():
    burst = sf.Burst(rounds=3)
    mc = montecarlo.run(burst=burst, dists=TRUTH, n=4096, seed=1, progress=False, keep="all")
    # An independent sampler of the same population, solved directly.
    rng = np.random.default_rng(9)
    x = np.exp(rng.multivariate_normal(MEAN, TRUTH.cov, 4096))
    direct = sf.simulate_batch({n: x[:, j] for j, n in enumerate(NAMES)}, burst=burst)
    sd_mc, sd_direct = mc.summary["theta_end"]["sd"], float(np.std(direct.theta_end, ddof=1))
    assert sd_mc == pytest.approx(sd_direct, rel=0.08)
    indep = montecarlo.run(burst=burst, dists=TRUTH.marginals(), n=4096, seed=1, progress=False)
    # K2 and C2 both hold the muzzle down: correlated at -0.7 they cancel part of each other's spread, which
    # independent marginals (the Monte Carlo's only input before) overstate.
    assert indep.summary["theta_end"]["sd"] > 1.1 * sd_mc
    assert "gaussian population" in mc.report() and mc.dists == {}


def test_compare_and_sobol_take_a_population():
    burst = sf.Burst(rounds=3)
    res = compare.compare({"a": {"params": sf.Params(), "burst": burst}, "b": {"params": sf.Params(MA=5.0),
                           "burst": burst}}, n=256, dists=TRUTH, outputs=("theta_end",), seed=1)
    mc = montecarlo.run(burst=burst, dists=TRUTH, n=256, seed=1, progress=False)
    assert res.values["theta_end"][0] == pytest.approx(mc.summary["theta_end"]["mean"], rel=0.05)
    marg = Independent({"K1": "lognormal:rel_sd=0.2", "K2": "normal:rel_sd=0.2"})
    r = sensitivity.sobol(dists=marg, n=64, seed=1, progress=False, keep=True)
    # The design is drawn from the marginals themselves (a KS test against scipy's lognormal).
    k1 = r.samples[:, 0]
    s2 = math.log1p(0.2 ** 2)
    assert stats.kstest(k1, stats.lognorm(s=math.sqrt(s2), scale=2000.0 * math.exp(-s2 / 2)).cdf).pvalue > 1e-3
    assert "inputs drawn from" in r.report()
    with pytest.raises(sf.InputError, match="not independent"):
        sensitivity.morris(dists=TRUTH, trajectories=4, progress=False)
    with pytest.raises(sf.InputError, match="not both"):
        sensitivity.sobol(dists=marg, bounds={"K1": (1.0, 2.0)}, n=8, progress=False)


def test_population_bands_cover_the_truth_over_repeated_experiments():
    """Repeated synthetic experiments: 10 shooters drawn from the truth, each fitted with
    its own noise (at the estimates' level), the population and its bootstrap band of the
    mean peak recoil; the truth's own mean (on the same draws) should fall in the band."""
    burst = sf.Burst(rounds=1)
    rng = np.random.default_rng(11)
    rel = 0.05
    covered = 0
    runs = 30
    for k in range(runs):
        shooters = np.exp(MEAN + rng.multivariate_normal(np.zeros(4), TRUTH.cov, 10))
        est = shooters * np.exp(rng.normal(0, rel, shooters.shape))
        covs = np.array([np.diag((rel * e) ** 2) for e in est])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PopulationWarning)
            pop = population_from_estimates(NAMES, est, covs, bootstrap=100, seed=k)
        band = population_band(pop, "peak_recoil", burst=burst, n=64, level=0.9, seed=k)
        u = np.random.default_rng(k).random((64, 4))
        x = TRUTH.draw(u)
        truth_mean = float(np.mean(sf.simulate_batch({n: x[:, j] for j, n in enumerate(NAMES)},
                                                      burst=burst).peak_recoil))
        covered += band.low <= truth_mean <= band.high
    # A percentile bootstrap over 10 shooters under-covers a little; 90 % nominal.
    assert covered >= 0.7 * runs, covered


def test_a_bayesian_population_samples_the_hierarchical_posterior():
    pytest.importorskip("emcee")
    rng = np.random.default_rng(3)
    m, names = 40, ("K1", "K2")
    cov = np.array([[0.04, -0.02], [-0.02, 0.06]])
    est = np.exp(np.log([2000.0, 60.0]) + rng.multivariate_normal([0.0, 0.0], cov, m))
    covs = np.array([np.diag((0.05 * e) ** 2) for e in est])
    pop = population_from_estimates(names, est, covs, bootstrap=300, method="bayes", seed=1)
    mus = np.array([r[0] for r in pop.replicates])
    sigmas = np.array([r[1] for r in pop.replicates])
    assert mus.shape == (300, 2) and (np.linalg.eigvalsh(sigmas) > 0).all()
    # The posterior of the mean: about the sample mean, with the sd of a mean of m draws of Sigma + S.
    z = np.log(est)
    assert np.allclose(mus.mean(axis=0), z.mean(axis=0), atol=0.03)
    sd_closed = np.sqrt((np.diag(np.cov(z, rowvar=False))) / m)
    assert np.allclose(mus.std(axis=0), sd_closed, rtol=0.35)
    # Reproducible from its seed.
    again = population_from_estimates(names, est, covs, bootstrap=300, method="bayes", seed=1)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(pop.replicates, again.replicates))


def test_the_bayesian_prior_is_a_density_on_sigma_that_ignores_the_fields_order():
    """The prior on Sigma is the same under a permutation of the fields (the issue's flat
    prior on the Cholesky factor was not: its density on Sigma is 1 / |J|, which depends on
    the order), and the sampler's Jacobian matches a finite-difference determinant."""
    from shoulderfire.analyses.population_fit import log_jacobian_of_factor, log_prior_sigma

    rng = np.random.default_rng(9)
    k = 4
    a = rng.normal(size=(20, k, k))
    sigma = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(k)
    scale = np.array([0.5, 1.0, 2.0, 0.3])
    base = log_prior_sigma(sigma, scale)
    for perm in ([3, 2, 1, 0], [1, 3, 0, 2]):
        moved = sigma[:, perm][:, :, perm]
        assert np.allclose(log_prior_sigma(moved, scale[perm]), base, rtol=0, atol=1e-10)
        # The flat prior on the factor's coordinates is not invariant.
        low, low_moved = np.linalg.cholesky(sigma), np.linalg.cholesky(moved)
        flat = -log_jacobian_of_factor(low)
        assert np.abs(-log_jacobian_of_factor(low_moved) - flat).max() > 0.1
    # The Jacobian of theta = (log L_jj, L_ij) -> vech(Sigma), by central differences.
    low = np.linalg.cholesky(sigma[0])
    tril, diag = np.tril_indices(k, -1), np.diag_indices(k)
    theta = np.concatenate([np.log(np.diag(low)), low[tril]])

    def vech(t):
        m = np.zeros((k, k))
        m[diag] = np.exp(t[:k])
        m[tril] = t[k:]
        return (m @ m.T)[np.tril_indices(k)]

    h = 1e-6
    jac = np.column_stack([(vech(theta + h * e) - vech(theta - h * e)) / (2 * h) for e in np.eye(theta.size)])
    assert np.linalg.slogdet(jac)[1] == pytest.approx(log_jacobian_of_factor(low[None])[0] + k * math.log(2),
                                                      abs=1e-6)


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
def test_the_coverage_study_small_version():
    """docs/calibration.md's coverage study, small: 40 cohorts of 12 shooters x 4 fields.
    The Bayesian 90 % intervals of the means, sds and correlations cover at least 80 %; the
    bootstrap's means too, and its sds under-cover, as the page says."""
    pytest.importorskip("emcee")
    from shoulderfire.analyses.population_coverage import coverage_study

    bayes = coverage_study(12, 40, method="bayes", replicates=200, seed=12)
    assert min(bayes.mean, bayes.sd, bayes.r) >= 0.80, bayes
    boot = coverage_study(12, 40, method="bootstrap", replicates=200, seed=12)
    assert boot.mean >= 0.75 and boot.sd < 0.85, boot


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")
def test_a_population_band_from_one_reweighted_pool_matches_solving_every_replicate():
    """The pool's importance-weighted statistics against each replicate's own shooters
    solved (pool=None, common random numbers): the same value and band, within the Monte
    Carlo error of both, from a twentieth of the solves; a singular population falls back
    to solving each replicate."""
    rng = np.random.default_rng(21)
    # The replicates of a population of about 12 shooters: means off by cov / 12, covariances
    # scaled by a chi-square / dof each.
    reps = tuple((MEAN + rng.multivariate_normal(np.zeros(4), TRUTH.cov / 12),
                  TRUTH.cov * rng.chisquare(11) / 11) for _ in range(60))
    pop = Gaussian(NAMES, MEAN, TRUTH.cov, (True,) * 4, reps)
    burst = sf.Burst(rounds=2)
    for stat in ("mean", "sd", "p90"):
        pooled = population_band(pop, "peak_recoil", burst=burst, stat=stat, pool=4096, seed=1)
        direct = population_band(pop, "peak_recoil", burst=burst, stat=stat, pool=None, n=2048, seed=1)
        assert pooled.solves == 4096 and direct.solves == 61 * 2048 and pooled.ess >= 100
        width = direct.high - direct.low
        for a, b in ((pooled.value, direct.value), (pooled.low, direct.low), (pooled.high, direct.high)):
            assert abs(a - b) < 0.15 * width, (stat, pooled, direct)
    # A singular replicate (no density) gets its own n shooters; the others stay pooled.
    flat = np.diag([0.04, 0.0, 0.09, 0.04])
    mixed = Gaussian(NAMES, MEAN, TRUTH.cov, (True,) * 4, reps[:10] + ((MEAN, flat),))
    band = population_band(mixed, "peak_recoil", burst=burst, n=32, pool=1024)
    assert band.solves == 1024 + 32 and band.draws.size == 11
