"""Studies on a real Dask distributed cluster: TCP on loopback, worker processes, a worker killed.

One LocalCluster (two single-threaded worker processes under nannies, 127.0.0.1, no dashboard)
serves the module; every test is bounded in time by SIGALRM.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from fosusp_core.executors import DaskExecutor, ProcessPool
from fosusp_core.result_stores import MemoryStore
from fosusp_core.study import Study
from fosusp_core.study_parse import study_from_dict
from fosusp_core.sweep import SweepResult, run_study

distributed = pytest.importorskip("distributed")

_LIMIT_S = 120


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
    )
    c = distributed.Client(cluster)
    c.wait_for_workers(2, timeout=60)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _study() -> Study:
    return study_from_dict(
        {
            "name": "dask",
            "base": "fo_isd",
            "road": {"class": "C", "speed": 20.0},
            "parameters": {
                "k": {"lo": 12000.0, "hi": 80000.0, "num": 30},
                "c": {"lo": 100.0, "hi": 3000.0, "num": 30},
            },
        }
    )


@pytest.fixture(scope="module")
def reference() -> SweepResult:
    # Requested before the cluster: with no threads yet the pool forks instead of spawning.
    with ProcessPool(2) as pool:
        return run_study(_study(), executor=pool)


def _assert_identical(got: SweepResult, ref: SweepResult) -> None:
    assert list(got.table.columns) == list(ref.table.columns)
    for name, col in ref.table.columns.items():
        assert np.array_equal(np.asarray(got.column(name)), np.asarray(col)), name


def test_dask_cluster_gives_the_process_pool_results(reference: SweepResult, client: Any) -> None:
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    ex = DaskExecutor(client=client)
    assert ex.workers == 2
    got = run_study(_study(), executor=ex, chunk_size=60)
    _assert_identical(got, reference)
    ex.close()
    assert client.status == "running"  # a client passed in stays open
    # By address, as `fosusp sweep --scheduler tcp://...` connects: its own client, same numbers.
    with DaskExecutor(client.scheduler.address) as by_address:
        _assert_identical(run_study(_study(), executor=by_address, chunk_size=100), reference)
    assert len(client.scheduler_info()["workers"]) == 2  # closing that client left the cluster up


def test_a_killed_worker_loses_no_point_and_duplicates_none(reference: SweepResult, client: Any) -> None:
    ex = DaskExecutor(client=client)
    pids: dict[str, int] = client.run(os.getpid)
    killed: list[int] = []
    held: list[int] = []

    def kill_one(done: int, total: int) -> None:
        # After a few chunks, kill the worker holding most of the queued tasks: its running and
        # queued tasks are lost and the scheduler must hand them to the other worker.
        if not killed and 0 < done < total // 3:
            busy = client.processing()
            victim = max(pids, key=lambda w: len(busy.get(w, ())))
            held.append(len(busy.get(victim, ())))
            os.kill(pids[victim], signal.SIGKILL)
            killed.append(pids[victim])

    store = MemoryStore()
    got = run_study(_study(), executor=ex, store=store, progress=kill_one, chunk_size=15, flush_seconds=0.0)
    assert killed and held[0] > 0, "no worker holding tasks was killed mid-study"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    keys = list(got.column("point_key"))
    assert len(keys) == got.n_points == 900 and len(set(keys)) == 900
    assert sorted(got.column("point").tolist()) == list(range(900))
    _assert_identical(got, reference)
    saved = store.load()
    assert saved is not None and len(saved) == 900 and len(set(saved.columns["point_key"])) == 900
    # The nanny restarts the worker: the cluster is whole again for the next user.
    deadline = time.monotonic() + 60
    while len(client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(client.scheduler_info()["workers"]) == 2
