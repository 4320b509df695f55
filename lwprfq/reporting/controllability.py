"""What a robot's force levels allow: the reference controller's table (notebook 08)."""

from __future__ import annotations

import numpy as np

from ..experiments.control import GROWING_STEPS
from ..experiments.controllability import ACTION_SETS, REWARD_THRESHOLD, action_set
from ..experiments.robots import ROBOTS
from .stats import interval_text, proportion_interval


def controllability_rows(records) -> list[dict]:
    """Per robot and action set: the starts the reference controller balances for the 1000 steps (with an exact
    interval), its shortest and mean balancing time, and its mean return against gymnasium's threshold.

    Examples
    --------
    >>> record = {"setting": {"robot": "pendulum", "levels": "3"},
    ...           "result": {"lengths": [1000, 420], "returns": [1000.0, 420.0]}}
    >>> row = controllability_rows([record])[0]
    >>> row["levels"], row["balanced"], row["shortest"], row["solved"]
    ('-3, 0, 3', '1 of 2', 420, False)
    """
    rows = []
    order = {(robot, name): i for i, (robot, name) in enumerate((r, n) for r in ROBOTS for n in ACTION_SETS)}
    for record in sorted(records, key=lambda r: order[(r["setting"]["robot"], r["setting"]["levels"])]):
        robot, name = record["setting"]["robot"], record["setting"]["levels"]
        lengths, returns = np.asarray(record["result"]["lengths"]), np.asarray(record["result"]["returns"])
        balanced = int((lengths >= GROWING_STEPS[robot]).sum())
        levels = action_set(robot, name)
        rows.append({"robot": ROBOTS[robot], "action_set": name,
                     "levels": "continuous" if levels is None else ", ".join(f"{v:g}" for v in levels),
                     "balanced": f"{balanced} of {lengths.size}",
                     "balanced_ci": interval_text(*proportion_interval(balanced, lengths.size)),
                     "shortest": int(lengths.min()), "mean_length": float(lengths.mean()),
                     "mean_return": float(returns.mean()), "threshold": REWARD_THRESHOLD[robot],
                     "solved": bool(returns.mean() >= REWARD_THRESHOLD[robot])})
    return rows


def controllability_reading(rows) -> str:
    """The numbers the notebook's reading quotes, in sentences printed from the rows of
    :func:`controllability_rows`."""
    out = []
    for key, robot in ROBOTS.items():
        mine = {r["action_set"]: r for r in rows if r["robot"] == robot}
        three, free = mine["3"], mine["continuous"]
        enough = next((name for name in ("3", "5", "7", "9") if mine[name]["shortest"] >= GROWING_STEPS[key]), None)
        out.append(f"{robot}: the force itself balances {free['balanced']} starts (mean return "
                   f"{free['mean_return']:.0f}); three levels ({three['levels']}) {three['balanced']} (shortest "
                   f"{three['shortest']} steps, mean return {three['mean_return']:.0f} against "
                   f"{three['threshold']:.0f}); "
                   + (f"the fewest even levels that balance every start: {enough} ({mine[enough]['levels']})"
                      if enough else "no even set of up to nine levels balances every start"))
    return "\n".join(out)


def probe_rows(records) -> list[dict]:
    """Per probe of the double pendulum's growing batch (inputs, d): the runs, their best and last rounds'
    balancing time, the transitions gathered, and the reference controller's balancing time at the same levels as
    the ceiling (the episodes' limit: it balances every start there).

    Examples
    --------
    >>> rounds = [{"mean_length": m, "n_transitions": n} for m, n in ((8, 100), (14, 900), (12, 2000))]
    >>> record = {"setting": {"inputs": "state", "d": 1.0, "levels": "5"}, "meta": {"seconds": 9.0},
    ...           "result": {"rounds": rounds, "first_success": None, "n_transitions": 2000}}
    >>> row = probe_rows([record])[0]
    >>> row["best_balancing_time"], row["final_balancing_time"], row["transitions"], row["solved"]
    (14.0, 12.0, 2000.0, '0/1')
    """
    groups = {}
    for r in records:
        s = r["setting"]
        groups.setdefault((s["inputs"], s["d"], s["levels"]), []).append(r)
    rows = []
    for (inputs, d, levels), runs in sorted(groups.items()):
        best = [max(x["mean_length"] for x in r["result"]["rounds"]) for r in runs]
        final = [r["result"]["rounds"][-1] for r in runs]
        last = [x["mean_length"] for x in final]
        solved = sum(r["result"]["first_success"] is not None for r in runs)
        rows.append({"inputs": inputs, "d": d, "levels": levels, "runs": len(runs), "solved": f"{solved}/{len(runs)}",
                     "best_balancing_time": float(np.mean(best)), "final_balancing_time": float(np.mean(last)),
                     "transitions": float(np.mean([r["result"]["n_transitions"] for r in runs])),
                     "final_fields": float(np.mean([sum(x.get("n_rfs", [np.nan])) for x in final])),
                     "final_uncovered": float(np.mean([x.get("uncovered", np.nan) for x in final])),
                     "reference_controller": GROWING_STEPS["double_pendulum"],
                     "seconds_per_run": float(np.mean([r["meta"]["seconds"] for r in runs]))})
    return rows
