"""Tables of the problems beyond the paper (notebook 06): gymnasium's Acrobot and two mountain cars."""

from __future__ import annotations

import numpy as np

from .baselines import METHOD_NAMES
from .common import group_by, mean_columns, seconds_per_run


def acrobot_rows(records) -> list[dict]:
    """Per method and size: return and success (t intervals over runs), goals in the data, V's range, seconds."""
    rows = []
    order = list(METHOD_NAMES)
    for (method, size), runs in sorted(group_by(records, ("method", "n_trajectories")).items(),
                                       key=lambda kv: (order.index(kv[0][0]), kv[0][1])):
        res = [r["result"] for r in runs]
        rows.append({"method": method, "n_trajectories": size, "runs": len(runs),
                     **mean_columns("mean_return", [x["mean_return"] for x in res], (-500, 0)),
                     **mean_columns("success", [x["success"] for x in res], (0, 1)),
                     "goals_in_data": "/".join(str(x["goals_in_data"]) for x in res),
                     "success_per_run": "/".join(f"{x['success']:.2f}" for x in res),
                     "v_min": float(min(x["v_min"] for x in res)), "v_max": float(max(x["v_max"] for x in res)),
                     "seconds_per_run": seconds_per_run(runs)})
    return rows


def mountain_car_versions_rows(records) -> list[dict]:
    """Per version of the mountain car: goals in the random data, and what the learnt policy does."""
    rows = []
    for (version,), runs in sorted(group_by(records, ("version",)).items()):
        res = [r["result"] for r in runs]
        rows.append({"version": version, "runs": len(runs), "time_limit": res[0]["time_limit"],
                     "transitions": int(np.mean([x["n_transitions"] for x in res])),
                     "goals_in_data": "/".join(str(x["goals_in_data"]) for x in res),
                     **mean_columns("success", [x["success"] for x in res], (0, 1)),
                     "mean_length": float(np.mean([x["mean_length"] for x in res])),
                     "mean_return": float(np.mean([x["mean_return"] for x in res]))})
    return rows
