"""The paper's experiments, run as seeded, resumable joblib tasks."""

from .paper import d_heuristic, mountain_car, table1, table2
from .runner import run_tasks, seed_sequence, setting_key

EXPERIMENTS = {"table1": table1, "mountain_car": mountain_car, "table2": table2, "d_heuristic": d_heuristic}

__all__ = ["EXPERIMENTS", "d_heuristic", "mountain_car", "run_tasks", "seed_sequence", "setting_key", "table1", "table2"]
