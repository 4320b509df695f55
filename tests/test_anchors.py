"""The field's anchors: Tianshou's per-seed curves, kept as published and read by code."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq.experiments.controllability import REWARD_THRESHOLD
from lwprfq.experiments.robots import ROBOTS
from lwprfq.reporting import anchors


def test_the_kept_files_are_tianshous_ten_seed_curves():
    for robot in anchors.ENVS:
        for algo in anchors.WARM_UP:
            steps, returns = anchors.tianshou_curves(robot, algo)
            assert returns.shape == (len(steps), 10) and steps[0] >= 0 and np.all(np.diff(steps) > 0)
    assert (anchors.ANCHOR_DIR / "LICENSE").read_text().startswith("MIT License")


def _write(folder, rows):
    header = "env_step,rew,rew:shaded," + ",".join(f"rew:seed_{i}_x/test_rew.csv" for i in range(3))
    path = folder / "InvertedPendulum-v2" / "sac" / "test_rew_10seeds.csv"
    path.parent.mkdir(parents=True)
    lines = [header] + [",".join(map(str, [step, np.mean(r), 0.0, *r])) for step, r in rows]
    path.write_text("\n".join(lines) + "\n")


def test_the_anchors_are_the_first_logged_steps_plus_the_warm_up(tmp_path, monkeypatch):
    # the mean passes 950 at 5000 logged steps, every seed at 10000, every seed balances at 15000
    _write(tmp_path, [(0, (10, 20, 30)), (5000, (1000, 1000, 900)), (10000, (960, 1000, 999)),
                      (15000, (1000, 1000, 1000))])
    monkeypatch.setattr(anchors, "ANCHOR_DIR", tmp_path)
    row = anchors.anchor_rows({"pendulum": 950.0}, algos=("sac",))[0]
    warm = anchors.WARM_UP["sac"]
    assert (row["mean_reached"], row["every_seed_reached"], row["every_seed_balanced"]) == \
        (5000 + warm, 10000 + warm, 15000 + warm)
    assert row["seeds"] == 3 and row["final_mean_return"] == 1000.0


def test_the_thresholds_are_gymnasiums():
    import gymnasium

    assert REWARD_THRESHOLD == {robot: gymnasium.spec(env).reward_threshold for robot, env in ROBOTS.items()}
    assert set(REWARD_THRESHOLD) == set(anchors.ENVS)


def test_the_double_pendulums_largest_reward_is_gymnasiums_alive_bonus():
    import gymnasium

    from lwprfq.experiments import control

    env = gymnasium.make(ROBOTS["double_pendulum"])
    assert env.unwrapped._healthy_reward == control.ALIVE_BONUS and control.largest_q(0.95) == pytest.approx(200.0)
