"""LWPR beside the baselines, and the relevance tables, from records alone."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwprfq import reporting as cmp
from lwprfq.experiments.records import load_records
from lwprfq.reporting import files as figures


def write(root, experiment, setting, run, result, seconds=2.0):
    key = "_".join(f"{k}={v}" for k, v in sorted(setting.items()))
    path = root / experiment / key / f"run_{run:03d}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    record = {"experiment": experiment, "setting": setting, "run": run,
              "seed": {"entropy": 0, "spawn_key": [0, 0, run]}, "result": result, "meta": {"seconds": seconds}}
    path.write_text(json.dumps(record))


def fake(root):
    for r in range(2):
        write(root, "table1", {"variant": "constant_D", "n_trajectories": 50}, r,
              {"success": r == 0, "iterations": 4, "n_transitions": 450}, seconds=1.0)
        for m in ("trees", "lspi"):
            write(root, "table1_baselines", {"method": m, "n_trajectories": 50}, r,
                  {"success": True, "iterations": 3 + r, "n_transitions": 450}, seconds=5.0 + r)
        mc = {"E[n]": 50.0 + r, "success": 1.0, "bellman_residual": 1e-4 * (r + 1), "bellman_residual_zero_q": 1e-2,
              "iterations": 150}
        write(root, "mountain_car_constant_D", {"d": 25.0, "n_trajectories": 10}, r, mc)
        write(root, "mountain_car_constant_D", {"d": 5.0, "n_trajectories": 10}, r, mc)  # not figure 1's d = 25
        write(root, "mountain_car_baselines", {"method": "trees", "n_trajectories": 10}, r, mc | {"iterations": 50})
        for k in (1, 2):
            n_in = 2 + k
            directions = np.full((2, n_in), 0.0)
            directions[0, :2] = 0.5   # a field on the pendulum's inputs only
            directions[1, :] = 1 / n_in  # a field treating all alike, with 3 times the data
            rel = {"directions": directions.tolist(), "metric": np.full((2, n_in), 1 / n_in).tolist(),
                   "n_data": [1.0, 3.0]}
            write(root, "table2", {"n_noise": k}, r,
                  {"average_length": 1000.0 * (r + 1), "n_rfs": [2, 2], "relevance": [rel, rel]})
            write(root, "table2_baselines", {"method": "lspi", "n_noise": k}, r, {"average_length": 3000.0})
            write(root, "relevance_learning_D", {"n_noise": k}, r, {"average_length": 10.0, "relevance": [rel]})


def test_comparison_tables(tmp_path):
    fake(tmp_path)
    t1 = cmp.table1_comparison(load_records("table1", tmp_path) + load_records("table1_baselines", tmp_path))
    assert [(r["method"], r["successes"], r["runs"], r["paper"], r["seconds_per_run"]) for r in t1] == [
        ("constant_D", 1, 2, 0, 1.0), ("trees", 2, 2, None, 5.5), ("lspi", 2, 2, None, 5.5)]
    mc = cmp.mountain_car_comparison(load_records("mountain_car_constant_D", tmp_path)
                                     + load_records("mountain_car_baselines", tmp_path))
    assert [(r["method"], r["runs"], r["E[n]"], r["iterations"]) for r in mc] == [
        ("constant_D", 2, 50.5, 150.0), ("trees", 2, 50.5, 50.0)]
    assert mc[0]["bellman_residual_median"] == pytest.approx(1.5e-4)
    t2 = cmp.table2_comparison(load_records("table2", tmp_path) + load_records("table2_baselines", tmp_path))
    assert [(r["method"], r["n_noise"], r["average_length"]) for r in t2] == [
        ("constant_D", 1, 1500.0), ("constant_D", 2, 1500.0), ("lspi", 1, 3000.0), ("lspi", 2, 3000.0)]


def test_relevance_rows_pool_fields_by_their_data(tmp_path):
    fake(tmp_path)
    rows = cmp.relevance_rows(load_records("table2", tmp_path))
    one, two = rows
    assert one["fields"] == 8 and one["uniform"] == pytest.approx(1 / 3)
    # (1 * 0.5 + 3 / 3) / 4 for each pendulum input; the noise input gets (3 / 3) / 4
    assert one["theta"] == pytest.approx(0.375) and one["noise_1"] == pytest.approx(0.25)
    assert one["relevant"] == pytest.approx(0.75) and one["fields_mostly_relevant"] == pytest.approx(0.5)
    assert two["theta"] == pytest.approx((0.5 + 0.75) / 4) and two["noise_2"] == pytest.approx(0.75 / 4)


def test_figures_include_the_comparisons(tmp_path):
    fake(tmp_path / "results")
    written = {p.name for p in figures.write_all(tmp_path / "results", tmp_path / "figs")}
    for name in ("table1_baselines.md", "mountain_car_baselines.csv", "mountain_car_baselines.png",
                 "table2_baselines.md", "relevance.md", "relevance.png", "relevance_learning_D.md"):
        assert name in written
    block = figures.readme_block(tmp_path / "results")
    assert "**Baselines, Table I**" in block and "relevance.png" in block
