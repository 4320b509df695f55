"""The sensitivity and beyond-the-paper experiments: shared seeds, records, sizes."""

from __future__ import annotations

import numpy as np

from lwprfq.experiments import paper, sensitivity
from lwprfq.experiments.records import DEFAULT_RESULTS, load_records
from lwprfq.experiments.runner import seed_sequence


def _rng(experiment, setting, run=0):
    return np.random.default_rng(seed_sequence(experiment, setting, run))


def test_table1_sweep_at_table1s_own_d_reproduces_its_record():
    """The sweep shares Table I's seeds: at d = 5 it is Table I's run, bit for bit."""
    record = next(r for r in load_records("table1", DEFAULT_RESULTS)
                  if r["setting"] == {"variant": "online", "n_trajectories": 50} and r["run"] == 0)
    setting = {"variant": "online", "n_trajectories": 50, "d": paper.TABLE1_D}
    result = paper.run_table1(setting, _rng(*sensitivity.table1_seed(setting)))
    assert result == record["result"]


def test_bellman_readings_end_at_figure_3s_record():
    setting = {"variant": "constant_D", "n_trajectories": 10}
    record = next(r for r in load_records("mountain_car_constant_D", DEFAULT_RESULTS)
                  if r["setting"] == {"d": 25.0, "n_trajectories": 10} and r["run"] == 0)
    out = sensitivity.run_bellman_readings(setting, _rng(*sensitivity.mountain_car_seed(setting)))
    assert out["iterations"][0] == 1 and out["iterations"][-1] == paper.MC_MAX_ITERATIONS
    assert out["independent"][-1] == record["result"]["bellman_residual"]
    assert out["independent_zero_q"] == record["result"]["bellman_residual_zero_q"]
    assert out["training_zero_q"] > 0 and all(v >= 0 for v in out["training"])


def test_sweeps_are_the_grids_they_say():
    groups = sensitivity.table1_d.groups()
    by_d = [dict(t.setting) for t in groups[0].tasks()]
    assert {s["d"] for s in by_d} == {1.0, 2.5, 5.0, 10.0, 25.0, 50.0}
    # d at 5 values for every variant and size; the penalty at 2 values for each of the 6 d and 3 sizes
    assert len(by_d) == (5 * 3 * 3 + 2 * 6 * 3) * paper.TABLE1_RUNS
    assert all(s["d"] != paper.TABLE1_D or "penalty" in s for s in by_d)  # d = 5 without a penalty is Table I's
    starts = [dict(t.setting) for t in groups[1].tasks()]
    assert {(s["n_trajectories"], s["eval_starts"]) for s in starts} == {(n, k) for n in (50, 100, 200)
                                                                         for k in (1, 10)}
    assert {dict(t.setting)["n_trajectories"] for t in sensitivity.convergence.groups()[0].tasks()} == {50, 100, 200}
    table2 = sensitivity.table2_sensitivity.groups()[0].tasks()
    assert {dict(t.setting).get("d") for t in table2 if dict(t.setting)["n_noise"] == 4} == {None, 2.5, 10.0}


def test_convergence_curve_runs_all_iterations(monkeypatch):
    monkeypatch.setattr(paper, "TABLE1_MAX_ITERATIONS", 8)
    out = sensitivity.run_convergence({"variant": "constant_D", "n_trajectories": 20}, np.random.default_rng(0))
    measured = [i for i in sensitivity.CURVE_AT if i <= 8]
    assert out["iterations"] == measured and len(out["length"]) == len(measured) and measured[-1] == 8
    assert all(0 < v <= paper.TABLE1_MAX_STEPS for v in out["length"])


def test_acrobot_experiment_records_its_diagnostics(tmp_path, monkeypatch):
    from lwprfq.experiments import beyond

    monkeypatch.setattr(beyond, "ACROBOT_EPISODES", 4)
    monkeypatch.setattr(beyond, "ACROBOT_ITERATIONS", 10)
    records = beyond.acrobot(methods=("constant_D", "trees"), sizes=(2,), costly_sizes=(2,), n_runs=1,
                             results_dir=tmp_path, progress=False, n_jobs=1)
    assert [r["setting"]["method"] for r in records] == ["constant_D", "trees"]
    a, b = (r["result"] for r in records)
    assert a["n_transitions"] == b["n_transitions"] and a["goals_in_data"] == b["goals_in_data"]  # the same data
    assert -500 <= a["mean_return"] <= 0 and 0 <= a["success"] <= 1 and a["v_min"] <= a["v_max"]
