"""Parameter studies on a real dask cluster: a scheduler and two worker processes, loopback.

Marked ``cluster`` (``pytest -m "not cluster"`` leaves them out); they run by default and in CI,
on a few dozen variants.
"""

import logging
import os
import signal

import pandas as pd
import pytest

import railss
from study_helpers import kill_during_study

distributed = pytest.importorskip("distributed")
pytestmark = [pytest.mark.cluster, pytest.mark.slow]

DISTRIBUTIONS = {"gamma": ("uniform", 0.05, 0.3), "c_sy": ("uniform", 1e4, 4e4)}


@pytest.fixture(scope="module")
def design():
    # Long enough (about 1 s of work on an idle core) that a kill lands mid-study.
    return railss.sample_design(DISTRIBUTIONS, 128, "sobol", seed=5)


@pytest.fixture(scope="module")
def local(design):
    return railss.parameter_study("seed", design, workers=2, chunk_size=8)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster) as client:
        yield client


def test_cluster_results_equal_local_results_bit_for_bit(client, design, local):
    table = railss.parameter_study("seed", design, client, chunk_size=8)
    pd.testing.assert_frame_equal(table.table, local.table, check_exact=True)
    assert len(client.nthreads()) == 2


def test_a_worker_killed_during_the_study_loses_no_variant(client, design, local, tmp_path):
    out = tmp_path / "study"

    def kill():
        pids = client.run(os.getpid)
        os.kill(next(iter(pids.values())), signal.SIGKILL)  # its nanny starts a new one

    table = kill_during_study(out, lambda: railss.parameter_study(
        "seed", design, client, chunk_size=2, out=out), kill)
    pd.testing.assert_frame_equal(table.table, local.table, check_exact=True)
    assert len(list((out / "chunks").glob("chunk-*"))) == 64
