"""The paper's experiments, run as seeded, resumable joblib tasks."""

from . import baselines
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
}

__all__ = ["EXPERIMENTS", "baselines", "d_heuristic", "mountain_car", "relevance_learning_D", "run_tasks", "seed_sequence", "setting_key", "table1", "table2"]
