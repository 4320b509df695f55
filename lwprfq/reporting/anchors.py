"""The anchors the field uses: Tianshou's MuJoCo benchmark, ten seeds per algorithm, beside our growing batch.

Tianshou (Weng et al. 2022, thu-ml/tianshou) published per-seed learning
curves of its MuJoCo benchmark as ``examples/mujoco/benchmark/<env>/<algo>/
test_rew_10seeds.csv``: per logged step, each seed's mean return over 10
test episodes.  We keep the files of the commit below for the pendulums
(``data/anchors/tianshou``, MIT licence beside them) and read the anchors
from them here, so that every number quoted is computed.

What differs from our runs: continuous force (ours: a few levels), the v2
environments of mujoco-py (ours: v5 on MuJoCo's own bindings), 10 test
episodes per seed (ours: 20 per run), and the logged steps of the
off-policy algorithms leave out the random warm-up their scripts collect
before training (``--start-timesteps``), which :data:`WARM_UP` adds back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["ANCHOR_DIR", "TIANSHOU", "WARM_UP", "anchor_rows", "tianshou_curves"]

#: the files kept, as they were at this commit of thu-ml/tianshou (removed from the repository by the next)
TIANSHOU = {"repo": "thu-ml/tianshou", "commit": "beab227d14950610f459174670e8be77f788638a",
            "path": "examples/mujoco/benchmark/{env}/{algo}/test_rew_10seeds.csv"}
ANCHOR_DIR = Path(__file__).resolve().parents[2] / "data" / "anchors" / "tianshou"
#: random environment steps each script collects before its logged steps begin (``--start-timesteps`` of
#: examples/mujoco/mujoco_<algo>.py at that commit; PPO has none)
WARM_UP = {"sac": 10_000, "td3": 25_000, "ppo": 0}
#: our robots' names for Tianshou's environments, and the most a return can be where it is plain (1 a step)
ENVS = {"pendulum": "InvertedPendulum-v2", "double_pendulum": "InvertedDoublePendulum-v2"}
BALANCED_RETURN = {"pendulum": 1000.0}


def tianshou_curves(robot: str, algo: str) -> tuple[np.ndarray, np.ndarray]:
    """Tianshou's logged steps and each seed's mean test return there: arrays (steps,) and (steps, seeds).

    Examples
    --------
    >>> steps, returns = tianshou_curves("pendulum", "sac")
    >>> returns.shape[1], int(steps[0]), float(returns[0].mean().round(2))
    (10, 0, 10.32)
    """
    path = ANCHOR_DIR / ENVS[robot] / algo / "test_rew_10seeds.csv"
    header = path.read_text().splitlines()[0].split(",")
    seeds = [i for i, name in enumerate(header) if name.startswith("rew:seed_")]
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return table[:, 0], table[:, seeds]


def _first(steps: np.ndarray, reached: np.ndarray) -> float | None:
    hit = np.flatnonzero(reached)
    return float(steps[hit[0]]) if hit.size else None


def anchor_rows(thresholds: dict, algos=("sac", "td3", "ppo")) -> list[dict]:
    """Per robot and algorithm: the environment steps (logged plus warm-up) at which the seeds' mean return first
    reached ``thresholds[robot]`` (gymnasium's ``reward_threshold``), at which every seed did, and where a return
    says that every test episode lasted 1000 steps (the pendulum's 1 a step), at which every seed balanced.

    Examples
    --------
    >>> row = anchor_rows({"pendulum": 950.0}, algos=("sac",))[0]
    >>> row["algorithm"], row["warm_up"], row["every_seed_balanced"]
    ('SAC', 10000, 20000.0)
    """
    rows = []
    for robot, threshold in thresholds.items():
        for algo in algos:
            steps, returns = tianshou_curves(robot, algo)
            total = steps + WARM_UP[algo]
            balanced = BALANCED_RETURN.get(robot)
            rows.append({"robot": robot, "env": ENVS[robot], "algorithm": algo.upper(), "seeds": returns.shape[1],
                         "warm_up": WARM_UP[algo], "threshold": threshold,
                         "mean_reached": _first(total, returns.mean(axis=1) >= threshold),
                         "every_seed_reached": _first(total, (returns >= threshold).all(axis=1)),
                         "every_seed_balanced": None if balanced is None else
                         _first(total, (returns >= balanced).all(axis=1)),
                         "final_mean_return": float(returns[-1].mean()),
                         "logged_steps": float(steps[-1]),
                         "source": TIANSHOU["path"].format(env=ENVS[robot], algo=algo)})
    return rows
