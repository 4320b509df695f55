"""The paper's experiments, run as seeded, resumable joblib tasks."""

from importlib.util import find_spec

from . import baselines, beyond, sensitivity
from .paper import d_heuristic, mountain_car, table1, table2
from .relevance import relevance_learning_D
from .runner import run_tasks, seed_sequence, setting_key

EXPERIMENTS = {
    "table1": table1,
    "mountain_car": mountain_car,
    "table2": table2,
    "d_heuristic": d_heuristic,
    "table1_baselines": baselines.table1,
    "mountain_car_baselines": baselines.mountain_car,
    "table2_baselines": baselines.table2,
    "relevance_learning_D": relevance_learning_D,
    "sensitivity_table1": sensitivity.table1_d,
    "sensitivity_convergence": sensitivity.convergence,
    "sensitivity_bellman": sensitivity.bellman_readings,
    "sensitivity_table2": sensitivity.table2_sensitivity,
}
if find_spec("gymnasium") is not None:  # the problems beyond the paper need the [gym] extra
    EXPERIMENTS |= {"acrobot": beyond.acrobot, "mountain_car_versions": beyond.mountain_car_versions}

__all__ = ["EXPERIMENTS", "baselines", "beyond", "sensitivity", "d_heuristic", "mountain_car", "relevance_learning_D", "run_tasks", "seed_sequence", "setting_key", "table1", "table2"]
