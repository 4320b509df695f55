"""The experiment runner: seeding, atomic records, resumption, worker independence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwprfq.experiments import paper, runner


def toy_run(setting, rng):
    return {"draw": float(rng.standard_normal()), "x": setting["x"]}


def flaky_run(setting, rng):
    if setting["x"] == 2:
        raise RuntimeError("interrupted")
    return toy_run(setting, rng)


SETTINGS = [{"x": 1}, {"x": 2}, {"x": 3}]


def test_seeds_depend_on_experiment_setting_and_run_only():
    a = runner.seed_sequence("exp", {"x": 1, "y": 2.0}, 0)
    b = runner.seed_sequence("exp", {"y": 2.0, "x": 1}, 0)
    assert a.generate_state(4).tolist() == b.generate_state(4).tolist()
    others = [runner.seed_sequence("exp", {"x": 1, "y": 2.0}, 1), runner.seed_sequence("exp2", {"x": 1, "y": 2.0}, 0),
              runner.seed_sequence("exp", {"x": 2, "y": 2.0}, 0)]
    assert all(o.generate_state(4).tolist() != a.generate_state(4).tolist() for o in others)


def test_records_do_not_depend_on_the_number_of_workers(tmp_path):
    one = runner.run_tasks("toy", toy_run, SETTINGS, 3, tmp_path / "one", n_jobs=1, progress=False)
    two = runner.run_tasks("toy", toy_run, SETTINGS, 3, tmp_path / "two", n_jobs=2, progress=False)
    assert [r["result"] for r in one] == [r["result"] for r in two]
    assert [r["seed"] for r in one] == [r["seed"] for r in two]
    assert len({r["result"]["draw"] for r in one}) == 9


def test_an_interrupted_experiment_resumes(tmp_path):
    with pytest.raises(RuntimeError, match="interrupted"):
        runner.run_tasks("toy", flaky_run, SETTINGS, 2, tmp_path, n_jobs=1, progress=False)
    done = sorted(p.parent.name + "/" + p.name for p in tmp_path.rglob("*.json"))
    assert "x=1/run_000.json" in done and not any(d.startswith("x=2") for d in done)
    assert not list(tmp_path.rglob("*.tmp"))
    stamp = (tmp_path / "toy" / "x=1" / "run_000.json").stat().st_mtime_ns
    records = runner.run_tasks("toy", toy_run, SETTINGS, 2, tmp_path, n_jobs=1, progress=False)
    assert len(records) == 6
    assert (tmp_path / "toy" / "x=1" / "run_000.json").stat().st_mtime_ns == stamp  # not recomputed
    fresh = runner.run_tasks("toy", toy_run, SETTINGS, 2, tmp_path / "fresh", n_jobs=1, progress=False)
    assert [r["result"] for r in records] == [r["result"] for r in fresh]


def test_records_are_json_with_their_provenance(tmp_path):
    runner.run_tasks("toy", toy_run, SETTINGS[:1], 1, tmp_path, progress=False)
    rec = json.loads((tmp_path / "toy" / "x=1" / "run_000.json").read_text())
    assert rec["experiment"] == "toy" and rec["setting"] == {"x": 1} and rec["run"] == 0
    assert rec["seed"]["entropy"] == runner.ENTROPY and len(rec["seed"]["spawn_key"]) == 3
    assert rec["meta"]["seconds"] >= 0


def test_table1_run_is_reproducible():
    setting = {"variant": "constant_D", "n_trajectories": 20}
    a = paper.run_table1(setting, np.random.default_rng(runner.seed_sequence("table1", setting, 0)))
    b = paper.run_table1(setting, np.random.default_rng(runner.seed_sequence("table1", setting, 0)))
    assert a == b and a["n_transitions"] > 100 and len(a["length_bound"]) == a["iterations"]


def committed_result(experiment, setting, run=0):
    """The committed record's result of one run (its path from the setting); a missing one fails the test."""
    path = runner.DEFAULT_RESULTS / experiment / runner.setting_key(setting) / f"run_{run:03d}.json"
    if not path.exists():
        pytest.fail(f"committed record {path} missing: python -m lwprfq reproduce computes it")
    return json.loads(path.read_text())["result"]


def seeded(experiment, setting, run=0):
    return np.random.default_rng(runner.seed_sequence(experiment, setting, run))


def test_mountain_car_run_reports_the_committed_criteria():
    setting = {"d": 25.0, "n_trajectories": 10}
    res = paper.run_mountain_car(setting, seeded("mountain_car_constant_D", setting))
    record = committed_result("mountain_car_constant_D", setting)
    assert json.loads(json.dumps(res)) == record  # E[n], success, both residuals, the fields: every value
    assert res["iterations"] == paper.MC_MAX_ITERATIONS


@pytest.mark.parametrize("experiment, setting", [
    ("d_heuristic_mountain_car", {"problem": "mountain_car", "method": "local", "factor": 3.0, "n_trajectories": 50}),
    ("d_heuristic_mountain_car_learning",
     {"problem": "mountain_car", "method": "learning_local_nearest", "factor": 3.0, "n_trajectories": 50}),
    ("d_heuristic_pendulum", {"problem": "pendulum", "method": "global", "factor": 1.5, "n_trajectories": 200}),
    ("d_heuristic_pendulum", {"problem": "pendulum", "method": "grid", "d": 25.0, "n_trajectories": 200}),
])
def test_heuristic_runs_report_their_problems_committed_criteria(experiment, setting):
    res = paper.run_heuristic(setting, seeded(experiment, setting))
    keys = {"E[n]", "success", "bellman_residual"} if setting["problem"] == "mountain_car" else {"length_bound"}
    assert keys <= set(res) and len(res["n_rfs"]) == 3
    assert json.loads(json.dumps(res)) == committed_result(experiment, setting)


def test_the_grid_records_are_unchanged_by_the_shared_run_code():
    """run_table1 and run_mountain_car reproduce records made before they shared code."""
    for exp, fn, setting in [("table1", paper.run_table1, {"variant": "constant_D", "n_trajectories": 50}),
                             ("mountain_car_constant_D", paper.run_mountain_car, {"d": 5.0, "n_trajectories": 10})]:
        path = runner.DEFAULT_RESULTS / exp / runner.setting_key(setting) / "run_000.json"
        if not path.exists():
            pytest.fail(f"committed record {path} missing: python -m lwprfq reproduce computes it")
        rec = json.loads(path.read_text())
        new = fn(setting, np.random.default_rng(runner.seed_sequence(exp, setting, 0)))
        assert json.loads(json.dumps(new)) == rec["result"]


def test_baselines_run_on_the_data_of_the_lwpr_runs_they_sit_beside(tmp_path):
    from lwprfq.experiments import baselines

    lwpr = paper.table1(variants=("constant_D",), sizes=(50,), n_runs=2, results_dir=tmp_path, progress=False)
    base = baselines.table1(methods=("lspi",), sizes=(50,), n_runs=2, results_dir=tmp_path, progress=False)
    assert [r["seed"] for r in base] == [r["seed"] for r in lwpr]
    assert [r["result"]["n_transitions"] for r in base] == [r["result"]["n_transitions"] for r in lwpr]
    assert all(r["experiment"] == "table1_baselines" for r in base)


def test_records_keep_lists_of_numbers_on_one_line(tmp_path):
    def run_fn(setting, rng):
        return {"shares": [[0.25, 0.75], [1.0, 0.0]], "names": ["a", "b"], "nested": {"x": [1, -2e-05]}}

    (record,) = runner.run_tasks("layout", run_fn, [{"k": 1}], 1, tmp_path, n_jobs=1, progress=False)
    text = next(tmp_path.glob("layout/*/run_000.json")).read_text()
    assert '[0.25, 0.75]' in text and '"x": [1, -2e-05]' in text and '"a",\n' in text
    assert json.loads(text) == record and record["result"]["shares"] == [[0.25, 0.75], [1.0, 0.0]]


STARTED = []


def logged_run(setting, rng):
    STARTED.append(setting["x"])
    return toy_run(setting, rng)


def test_tasks_run_longest_first_across_groups_and_records_keep_group_order(tmp_path, monkeypatch):
    costs = {("a", "x=1"): 1.0, ("a", "x=2"): 30.0, ("b", "x=3"): 10.0}
    monkeypatch.setattr(runner, "recorded_seconds", lambda folder: (costs, {"b": 5.0}))
    groups = [runner.Group("a", logged_run, ({"x": 1}, {"x": 2}), 1),
              runner.Group("b", logged_run, ({"x": 3}, {"x": 4}), 1)]
    STARTED.clear()
    stats = {}
    records = runner.run_groups(groups, tmp_path, n_jobs=1, progress=False, stats=stats)
    assert STARTED == [2, 3, 4, 1]  # 30 s, 10 s, b's median 5 s, 1 s
    assert [(r["experiment"], r["setting"]["x"]) for r in records] == [("a", 1), ("a", 2), ("b", 3), ("b", 4)]
    assert stats["a"]["computed"] == 2 and stats["b"]["computed"] == 2 and stats["wall"] > 0
    assert stats["a"]["finished"] <= stats["wall"] and stats["a"]["task_seconds"] >= 0


def test_an_experiment_exposes_its_groups_without_running_them(tmp_path):
    groups = paper.mountain_car.groups(d_values=(5.0,), penalties=(1e-4,), sizes=(10,))
    assert [(g.experiment, g.n_runs, len(g.tasks())) for g in groups] == [
        ("mountain_car_constant_D", paper.MC_RUNS_CONSTANT, paper.MC_RUNS_CONSTANT),
        ("mountain_car_learning_D", paper.MC_RUNS_LEARNING, paper.MC_RUNS_LEARNING)]
    assert not list(tmp_path.iterdir())


def test_expected_seconds_come_from_the_committed_records():
    path = runner.DEFAULT_RESULTS / "table2" / "n_noise=4" / "run_000.json"
    if not path.exists():
        pytest.fail(f"committed record {path} missing: python -m lwprfq reproduce computes it")
    slow, fast = (runner.Task("table2", (("n_noise", k),), 0) for k in (4, 1))
    assert runner.expected_seconds(slow) > runner.expected_seconds(fast) > 0


def blas_threads_run(setting, rng):
    from threadpoolctl import threadpool_info

    return {"threads": sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})}


def test_every_task_runs_with_one_blas_thread_whatever_the_workers(tmp_path):
    # LSPI's results depend on the BLAS's thread count; the runner fixes it
    for n_jobs in (1, 2):
        records = runner.run_tasks("blas", blas_threads_run, SETTINGS[:2], 1, tmp_path / str(n_jobs), n_jobs=n_jobs,
                                   progress=False)
        assert all(r["result"]["threads"] in ([1], []) for r in records)


def test_run_experiments_schedules_several_experiments_at_once(tmp_path, monkeypatch):
    import lwprfq.experiments as experiments

    calls = []
    real = experiments.run_groups
    monkeypatch.setattr(experiments, "run_groups",
                        lambda groups, *a, **k: calls.append(groups) or real(groups, *a, **k))
    toy = runner.experiment(lambda: [runner.Group("toy", toy_run, tuple(SETTINGS), 2)])
    other = runner.experiment(lambda: [runner.Group("other", toy_run, tuple(SETTINGS[:1]), 1)])
    monkeypatch.setattr(experiments, "EXPERIMENTS", {"toy": toy, "other": other})
    records = experiments.run_experiments(["other", "toy"], n_jobs=1, results_dir=tmp_path, progress=False)
    assert len(calls) == 1 and [g.experiment for g in calls[0]] == ["other", "toy"]  # one schedule
    assert [r["experiment"] for r in records] == ["other"] + ["toy"] * 6
    again = toy(results_dir=tmp_path, n_jobs=1, progress=False)
    assert [r["result"] for r in again] == [r["result"] for r in records[1:]]
    with pytest.raises(ValueError, match="unknown experiment"):
        experiments.run_experiments(["toy", "tabel2"], results_dir=tmp_path)
