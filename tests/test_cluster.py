"""Any experiment, and either check tier, runs on a Dask cluster through joblib's backend, with the same records."""

from __future__ import annotations

import re

import pytest
from joblib import parallel_config

from lwprfq.__main__ import main
from lwprfq.experiments import paper
from lwprfq.experiments.records import DEFAULT_RESULTS


def _without_timing(records):
    return [{k: v for k, v in r.items() if k != "meta"} for r in records]


@pytest.fixture(scope="module")
def cluster():
    """A local cluster of two worker processes, as a real one runs them."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as local:
        yield local


def test_table1_on_a_local_dask_cluster_gives_the_records_of_a_run_in_process(tmp_path, cluster):
    from dask.distributed import Client, get_task_stream

    grid = {"variants": ("constant_D", "online"), "sizes": (50,), "n_runs": 2, "progress": False}
    # in this process, so that the kernels compile once here and the cluster's workers load them
    # from the cache (two local workers would compile each one twice at the same time)
    local = paper.table1(n_jobs=1, results_dir=tmp_path / "local", **grid)
    with Client(cluster) as client:
        with get_task_stream(client) as stream, parallel_config(backend="dask"):
            on_dask = paper.table1(results_dir=tmp_path / "dask", **grid)
        used = {task["worker"] for task in stream.data}
        cluster_workers = set(client.scheduler_info()["workers"])
    assert len(stream.data) >= 4 and used and used <= cluster_workers  # the four runs ran on the cluster
    assert _without_timing(on_dask) == _without_timing(local)


def _verdict(text: str) -> list[str]:
    return [re.sub(r" in \d+ s:", ":", line) for line in text.splitlines() if not line.startswith("on the Dask")]


def test_the_quick_tier_on_a_dask_cluster_from_the_command_line_gives_the_verdict_in_process(cluster, tmp_path,
                                                                                            capsys):
    from dask.distributed import Client, get_task_stream

    # Table I's kinds, and a growing batch checked by its first rounds
    argv = ["reproduce", "--check", "--quick", "table1", "growing_heuristic", "--results", str(DEFAULT_RESULTS)]
    assert main([*argv, "--n-jobs", "1"]) == 0
    in_process = capsys.readouterr().out
    with Client(cluster) as client, get_task_stream(client) as stream:
        assert main([*argv, "--dask", cluster.scheduler_address, "--scratch", str(tmp_path / "scratch")]) == 0
    on_dask = capsys.readouterr().out
    assert on_dask.startswith(f"on the Dask cluster at {cluster.scheduler_address}: 2 worker(s)")
    assert len(stream.data) >= 4  # the three Table I records and the growing batch's, on the cluster's workers
    assert _verdict(on_dask) == _verdict(in_process) and "every record identical" in on_dask
    assert "growing_heuristic: 1 identical, 0 differ (1 by their first rounds only" in on_dask
    assert len(list((tmp_path / "scratch").rglob("run_*.json"))) == 4
