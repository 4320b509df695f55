"""The paper's experiments, run as seeded, resumable joblib tasks."""

from .paper import mountain_car, table1, table2
from .runner import run_tasks, seed_sequence, setting_key

EXPERIMENTS = {"table1": table1, "mountain_car": mountain_car, "table2": table2}

__all__ = ["EXPERIMENTS", "mountain_car", "run_tasks", "seed_sequence", "setting_key", "table1", "table2"]
