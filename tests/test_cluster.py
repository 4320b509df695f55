"""Any experiment runs on a Dask cluster through joblib's backend, with the same records."""

from __future__ import annotations

from joblib import parallel_config

from lwprfq.experiments import paper


def _without_timing(records):
    return [{k: v for k, v in r.items() if k != "meta"} for r in records]


def test_table1_on_a_local_dask_cluster_gives_the_records_of_a_run_in_process(tmp_path):
    from dask.distributed import Client, LocalCluster, get_task_stream

    grid = {"variants": ("constant_D", "online"), "sizes": (50,), "n_runs": 2, "progress": False}
    # in this process, so that the kernels compile once here and the cluster's workers load them
    # from the cache (two local workers would compile each one twice at the same time)
    local = paper.table1(n_jobs=1, results_dir=tmp_path / "local", **grid)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        with get_task_stream(client) as stream, parallel_config(backend="dask"):
            on_dask = paper.table1(results_dir=tmp_path / "dask", **grid)
        used = {task["worker"] for task in stream.data}
        cluster_workers = set(client.scheduler_info()["workers"])
    assert len(stream.data) >= 4 and used and used <= cluster_workers  # the four runs ran on the cluster
    assert _without_timing(on_dask) == _without_timing(local)
