"""Tables and figures of the robots with redundant inputs (notebook 07), from the records of ``robots``.

The robot's Table II: per robot, noise inputs, method and data size, the
greedy policy's balancing time and the share of episodes that reach the
limit (t intervals over runs), the LWPR models' fields per action, the share
of their PLS directions on the robot's own inputs, and the share of visited
states outside every field's cover (see
:func:`lwprfq.experiments.robots.uncovered_share`).
"""

from __future__ import annotations

import numpy as np

from ..experiments.robots import LWPR_METHODS, METHODS, ROBOT_INPUTS, ROBOTS
from .baselines import METHOD_NAMES
from .common import extrapolated_seconds, group_by, markdown, mean_columns, seconds_per_run
from .relevance import pooled
from .stats import mean_interval

TIME_LIMIT = 1000  #: both robots' own limit (gymnasium's max_episode_steps)


def real_share(records) -> float:
    """The data-weighted share of the robot's own inputs in the PLS directions of the records' fields (pooled)."""
    robot = records[0]["setting"]["robot"]
    _, _, mean = pooled(records, "directions")
    return float(mean[:ROBOT_INPUTS[robot]].sum())


#: the names of each robot's own inputs, in gymnasium's order
INPUT_NAMES = {"pendulum": ["cart", "angle", "cart_speed", "angle_speed"],
               "double_pendulum": ["cart", "sin_1", "sin_2", "cos_1", "cos_2", "cart_speed", "speed_1", "speed_2",
                                   "constraint"]}


def input_shares(records, robot: str = "pendulum", n_trajectories: int | None = None) -> list[dict]:
    """Per noise count and LWPR method, each input's share in the fields' PLS directions (pooled, data-weighted).

    The robot's Table II read input by input, as notebook 03 reads Table II's: the robot's own inputs by name, then
    ``noise_1``, ``noise_2``, ...; ``n_trajectories`` defaults to the largest size.
    """
    sel = [r for r in records if r["setting"]["robot"] == robot and r["setting"]["method"] in LWPR_METHODS]
    size = n_trajectories or max(r["setting"]["n_trajectories"] for r in sel)
    rows = []
    for (k, method), runs in sorted(group_by([r for r in sel if r["setting"]["n_trajectories"] == size],
                                             ("n_noise", "method")).items(),
                                    key=lambda kv: (kv[0][0], LWPR_METHODS.index(kv[0][1]))):
        names = INPUT_NAMES[robot] + [f"noise_{i + 1}" for i in range(k)]
        _, _, mean = pooled(runs, "directions")
        rows.append({"n_noise": k, "method": method, **{n: float(v) for n, v in zip(names, mean)}})
    return rows


def robot_rows(records) -> list[dict]:
    """One row per robot, noise inputs, method and data size (robots and methods in their constants' order)."""
    rows = []
    key = ("robot", "n_noise", "method", "n_trajectories")
    ordered = sorted(group_by(records, key).items(),
                     key=lambda kv: (list(ROBOTS).index(kv[0][0]), kv[0][1], METHODS.index(kv[0][2]), kv[0][3]))
    for (robot, k, method, size), runs in ordered:
        res = [r["result"] for r in runs]
        n_in = ROBOT_INPUTS[robot] + k
        row = {"robot": robot, "n_noise": k, "method": method, "n_trajectories": size, "runs": len(runs),
               "transitions": int(np.mean([x["n_transitions"] for x in res])),
               **mean_columns("balancing_time", [x["mean_length"] for x in res], (0, TIME_LIMIT)),
               **mean_columns("success", [x["success"] for x in res], (0, 1)),
               "rfs_per_action": None, "real_share": None, "uniform_share": ROBOT_INPUTS[robot] / n_in,
               "uncovered": None, "seconds_per_run": seconds_per_run(runs)}
        if method in LWPR_METHODS:
            row["rfs_per_action"] = float(np.mean([np.mean(x["n_rfs"]) for x in res]))
            row["real_share"] = real_share(runs)
            row["uncovered"] = float(np.mean([x["uncovered"] for x in res]))
        rows.append(row)
    return rows


def d_sweep_rows(records) -> list[dict]:
    """Constant D on the noiseless pendulum against the initial metric d (the records of ``robots_d``)."""
    rows = []
    for (d,), runs in sorted(group_by(records, ("d",)).items()):
        res = [r["result"] for r in runs]
        rows.append({"d": d, "n_trajectories": runs[0]["setting"]["n_trajectories"], "runs": len(runs),
                     **mean_columns("balancing_time", [x["mean_length"] for x in res], (0, TIME_LIMIT)),
                     "rfs_per_action": float(np.mean([np.mean(x["n_rfs"]) for x in res])),
                     "uncovered": float(np.mean([x["uncovered"] for x in res]))})
    return rows


def robot_heuristic_rows(heuristic, grid) -> list[dict]:
    """Section VI's heuristic on the robots beside the grid's constant D = ROBOT_D (same data, same size).

    ``heuristic`` are the records of ``robots_heuristic``, ``grid`` those of ``robots``: per robot and noise count,
    the grid's row, then one row per factor.
    """
    rows = []
    for (robot, k), runs in sorted(group_by(heuristic, ("robot", "n_noise")).items()):
        size = runs[0]["setting"]["n_trajectories"]
        base = [r for r in grid if r["setting"] == {"robot": robot, "n_noise": k, "method": "constant_D",
                                                    "n_trajectories": size}]
        parts = [(f"d = {base[0]['protocol']['d']:g} (swept)", base)] if base else []
        parts += [(f"heuristic x{f:g}", fr) for (f,), fr in sorted(group_by(runs, ("factor",)).items())]
        for name, part in parts:
            res = [r["result"] for r in part]
            rows.append({"robot": robot, "n_noise": k, "d": name, "runs": len(part),
                         **mean_columns("balancing_time", [x["mean_length"] for x in res], (0, TIME_LIMIT)),
                         "rfs_per_action": float(np.mean([np.mean(x["n_rfs"]) for x in res]))})
    return rows


def plot_robot_noise(records, axes=None, robot: str = "pendulum"):
    """The robot's Table II: balancing time against the noise inputs, a line per method, a panel per data size."""
    import matplotlib.pyplot as plt

    groups = group_by([r for r in records if r["setting"]["robot"] == robot], ("method", "n_trajectories"))
    sizes = sorted({size for _, size in groups})
    if axes is None:
        _, axes = plt.subplots(1, len(sizes), figsize=(5.5 * len(sizes), 4), sharey=True, squeeze=False)
        axes = axes[0]
    for ax, size in zip(axes, sizes):
        for i, method in enumerate(METHODS):
            per_k = sorted(group_by(groups.get((method, size), []), "n_noise").items())
            if not per_k:
                continue
            times = [[r["result"]["mean_length"] for r in runs] for _, runs in per_k]
            y = np.array([np.mean(t) for t in times])
            low, high = np.array([mean_interval(t, bounds=(0, TIME_LIMIT)) for t in times]).T
            ax.errorbar(np.array([k for k, _ in per_k]) + (i - 2) * 0.06, y, yerr=[y - low, high - y], marker="o",
                        capsize=3, color=f"C{i}", ls="-" if method in LWPR_METHODS else "--",
                        label=METHOD_NAMES[method])
        ax.set(xlabel="irrelevant inputs appended", title=f"{robot}: {size} random episodes", yscale="log",
               xticks=sorted({r["setting"]["n_noise"] for runs in groups.values() for r in runs}))
    axes[0].set_ylabel(f"balancing time (steps of {TIME_LIMIT}; 95 % t interval over runs)")
    axes[0].legend(fontsize=8)
    return axes


def plot_robot_relevance(rows, ax=None, robot: str = "pendulum"):
    """The share of the PLS directions on the robot's own inputs against the noise inputs, per LWPR method."""
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["robot"] == robot and r["method"] in LWPR_METHODS]
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4))
    size = max(r["n_trajectories"] for r in rows)
    for i, method in enumerate(LWPR_METHODS):
        sel = sorted((r for r in rows if r["method"] == method and r["n_trajectories"] == size),
                     key=lambda r: r["n_noise"])
        ax.plot([r["n_noise"] for r in sel], [r["real_share"] for r in sel], marker="o", color=f"C{i}",
                label=METHOD_NAMES[method])
    ks = sorted({r["n_noise"] for r in rows})
    ax.plot(ks, [ROBOT_INPUTS[robot] / (ROBOT_INPUTS[robot] + k) for k in ks], "k:", label="uniform over inputs")
    ax.set(xlabel="irrelevant inputs appended", ylabel="share of the robot's inputs in the PLS directions",
           title=f"{robot}, {size} episodes: what the fields follow", xticks=ks, ylim=(0, 1.05))
    ax.legend(fontsize=8)
    return ax


def write_robots(load, save_table, save_figure) -> None:
    """The robots' tables and their figure (balancing time and relevance against the noise inputs)."""
    import matplotlib.pyplot as plt

    records = load("robots")
    if not records:
        return
    rows = robot_rows(records)
    save_table("robots", rows)
    if load("robots_d"):
        save_table("robots_d", d_sweep_rows(load("robots_d")))
    if load("robots_heuristic"):
        save_table("robots_heuristic", robot_heuristic_rows(load("robots_heuristic"), records))
    sizes = sorted({r["n_trajectories"] for r in rows if r["robot"] == "pendulum"})
    fig, axes = plt.subplots(1, len(sizes) + 1, figsize=(5.5 * (len(sizes) + 1), 4.2))
    plot_robot_noise(records, axes[:-1])
    plot_robot_relevance(rows, axes[-1])
    save_figure(fig, "robots")


ROW_COLUMNS = ["robot", "n_noise", "method", "n_trajectories", "runs", "balancing_time", "balancing_time_95ci",
               "success", "success_95ci", "rfs_per_action", "real_share", "uniform_share", "uncovered"]


def readme_lines(load) -> list[str]:
    """README lines for notebook 07."""
    records = load("robots")
    if not records:
        return []
    return ["**Robots with redundant inputs** (`notebooks/07_robots.ipynb`; MuJoCo's InvertedPendulum-v5 with 0, 2, 4 "
            "noise inputs and InvertedDoublePendulum-v5; balancing time of 1000 over 20 episodes, `success` the share "
            "that reach 1000, `real_share` the share of the LWPR fields' PLS directions on the robot's own inputs "
            "beside `uniform_share`, `uncovered` the share of visited states outside every field):", "",
            markdown(robot_rows(records), ROW_COLUMNS), "", "![robots](paper_figures/robots.png)", "",
            f"The full scale (`robots.ROBOTS_FULL`: 3000 episodes besides, 20 runs a setting) is not computed: about "
            f"{full_scale_seconds(records) / 3600:.0f} hours of task time, extrapolated linearly in the episodes from "
            "the committed runs' times; its command: "
            '`python -c "from lwprfq.experiments import robots; robots.robots(**robots.ROBOTS_FULL)"`.', ""]


def full_scale_seconds(records, full=None) -> float:
    """The task-seconds of ``full`` (default :data:`~lwprfq.experiments.robots.ROBOTS_FULL`), from the records' times:
    per robot, noise count and method, extrapolated linearly in the episodes (:func:`extrapolated_seconds`)."""
    from ..experiments.robots import ROBOTS_FULL

    full = ROBOTS_FULL if full is None else full
    return extrapolated_seconds(records, ("robot", "n_noise", "method"), full["sizes"], full["n_runs"])


def coverage_correlation(records, robot: str = "pendulum") -> tuple[float, float, int]:
    """Spearman's rank correlation of the LWPR runs' balancing time with their uncovered share: (rho, p, runs)."""
    from scipy import stats as sps

    runs = [r["result"] for r in records if r["setting"]["robot"] == robot and r["setting"]["method"] in LWPR_METHODS]
    test = sps.spearmanr([x["uncovered"] for x in runs], [x["mean_length"] for x in runs])
    return float(test.statistic), float(test.pvalue), len(runs)
