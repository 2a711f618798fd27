"""The analyses on executors: thread and process pools and a real Dask LocalCluster
on loopback give the local numbers exactly, also when a worker dies mid-run."""
import multiprocessing
import os
import signal
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo as mc
from shoulderfire.analyses import sensitivity

# Dask's own sockets and servers are closed lazily at interpreter shutdown.
pytestmark = [pytest.mark.filterwarnings("ignore::ResourceWarning"),
              pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")]

DISTS = {"K1": "normal:rel_sd=0.1", "C2": "lognormal:rel_sd=0.2", "impulse": "uniform:rel=0.05"}


@pytest.fixture(scope="module")
def local_mc():
    return mc.run(dists=DISTS, n=30_000, seed=3, progress=False)


def test_thread_pool_equals_local(local_mc):
    with ThreadPoolExecutor(2) as pool:
        res = mc.run(dists=DISTS, n=30_000, seed=3, progress=False, chunk=4096, executor=pool)
        assert res.summary == local_mc.summary
        oat_local = sensitivity.oat(points=5)
        oat_pool = sensitivity.oat(points=5, executor=pool)
        assert oat_pool.spread == oat_local.spread and oat_pool.ranking == oat_local.ranking


def test_process_pool_equals_local(local_mc):
    ctx = multiprocessing.get_context("spawn")  # never fork a process running rayon threads
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        res = mc.run(dists=DISTS, n=30_000, seed=3, progress=False, chunk=8192, executor=pool)
        assert res.summary == local_mc.summary
        s_local = sensitivity.sobol(names=("K1", "C2"), n=64, seed=1)
        s_pool = sensitivity.sobol(names=("K1", "C2"), n=64, seed=1, executor=pool)
        for k, v in s_local.indices.items():
            np.testing.assert_array_equal(v, s_pool.indices[k])
        kept = mc.run(dists=DISTS, n=5000, seed=9, keep="all", progress=False, chunk=4096, executor=pool)
        kept_local = mc.run(dists=DISTS, n=5000, seed=9, keep="all", progress=False)
        np.testing.assert_array_equal(kept.outputs["theta_end"], kept_local.outputs["theta_end"])


def test_bad_executor():
    with pytest.raises(sf.InputError, match="submit"):
        mc.run(dists=DISTS, n=10, executor=object())


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=":0")
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_dask_cluster_equals_local(client, local_mc):
    res = mc.run(dists=DISTS, n=30_000, seed=3, progress=False, chunk=4096, executor=client)
    assert res.summary == local_mc.summary
    m_local = sensitivity.morris(trajectories=8, seed=2)
    m_dask = sensitivity.morris(trajectories=8, seed=2, executor=client.get_executor())
    for k, v in m_local.indices.items():
        np.testing.assert_array_equal(v, m_dask.indices[k])


def test_killed_worker_is_retried_and_result_identical(client):
    kw = dict(dists=DISTS, n=400_000, seed=5, progress=False, chunk=4096)
    local = mc.run(**kw)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killer = threading.Timer(0.8, os.kill, (victim, signal.SIGKILL))
    killer.start()
    try:
        res = mc.run(executor=client, **kw)
    finally:
        killer.cancel()
    assert victim not in client.run(os.getpid).values(), "the worker was not killed during the run"
    assert res.summary == local.summary


def test_cli_runs_on_a_local_dask_cluster(capsys):
    from shoulderfire.command.cli import main

    pytest.importorskip("dask.distributed")
    argv = ["montecarlo", "--n", "6000", "--seed", "2", "--dist", "K1=normal:rel_sd=0.1", "--json", "--no-progress"]
    assert main(argv) == 0
    local = capsys.readouterr().out
    assert main(argv + ["--workers", "2"]) == 0
    import json

    assert json.loads(capsys.readouterr().out) == json.loads(local)
    assert main(argv + ["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "not both" in capsys.readouterr().err
