"""Running an experiment: one joblib task per (setting, run), one record each.

Every task draws all its randomness from
``SeedSequence(entropy=ENTROPY, spawn_key=(crc32(experiment), crc32(setting), run))``
and writes its record, atomically, as soon as it finishes:
``<results_dir>/<experiment>/<setting>/run_<r>.json``.  A rerun skips the
records already on disk, so an interrupted experiment resumes where it
stopped and a finished one reloads at once; no record depends on how many
workers made it.  The joblib backend is never fixed here:
``with joblib.parallel_config(backend="dask"): ...`` runs the same tasks on a
Dask cluster.
"""

from __future__ import annotations

import json
import os
import re
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from .._io import atomic_write
from .._version import __version__

#: Fixed entropy of the project's seed tree; every run's seed derives from it.
ENTROPY = 20_091_119

#: Where records go unless told otherwise: ``data/results`` of the checkout.
DEFAULT_RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"


def default_results_dir() -> Path:
    """``$LWPRFQ_RESULTS`` if set (the test-suite points it at an empty folder), else DEFAULT_RESULTS."""
    env = os.environ.get("LWPRFQ_RESULTS")
    return Path(env) if env else DEFAULT_RESULTS


@dataclass(frozen=True)
class Task:
    experiment: str
    setting: tuple  #: sorted (name, value) pairs
    run: int
    seed_of: tuple | None = None  #: (experiment, sorted setting) whose seed this task shares

    @property
    def key(self) -> str:
        return setting_key(dict(self.setting))

    def seed(self) -> np.random.SeedSequence:
        experiment, setting = self.seed_of or (self.experiment, self.setting)
        return seed_sequence(experiment, dict(setting), self.run)


def setting_key(setting: dict) -> str:
    """A readable, file-system-safe name of a setting, e.g. ``d=5_n_trajectories=50``."""
    return "_".join(f"{k}={_fmt(v)}" for k, v in sorted(setting.items()))


def _fmt(value) -> str:
    if isinstance(value, float):
        return repr(value).replace("+", "")
    return str(value)


def seed_sequence(experiment: str, setting: dict, run: int) -> np.random.SeedSequence:
    """The seed of one run, from stable hashes of its experiment and setting."""
    key = (zlib.crc32(experiment.encode()), zlib.crc32(setting_key(setting).encode()), int(run))
    return np.random.SeedSequence(entropy=ENTROPY, spawn_key=key)


def record_path(results_dir, task: Task) -> Path:
    return Path(results_dir) / task.experiment / task.key / f"run_{task.run:03d}.json"


def _quiet() -> bool:
    return bool(os.environ.get("CI")) or bool(os.environ.get("LWPRFQ_QUIET"))


def run_tasks(experiment: str, run_fn, settings: list[dict], n_runs: int, results_dir=None, n_jobs: int = 2,
              progress=None, seed_of=None) -> list[dict]:
    """Run ``run_fn(setting, rng) -> dict`` for every setting and run; return all records.

    Parameters
    ----------
    run_fn : picklable callable
        One run; its result must be JSON-serialisable.
    results_dir : path, optional
        Defaults to :func:`default_results_dir`.
    n_jobs : int
        Parallel workers (joblib); results do not depend on it.
    progress : bool or None
        Show a progress bar; None shows one unless the ``CI`` or
        ``LWPRFQ_QUIET`` environment variable is set.
    seed_of : callable, optional
        ``seed_of(setting) -> (experiment, setting)``: run with the seeds of
        that other experiment's setting, hence on the same data (how the
        baselines share the transitions of the LWPR runs they sit beside).
    """
    results_dir = Path(results_dir) if results_dir is not None else default_results_dir()

    def task(setting, run):
        other = None if seed_of is None else seed_of(setting)
        shared = None if other is None else (other[0], tuple(sorted(other[1].items())))
        return Task(experiment, tuple(sorted(setting.items())), run, shared)

    tasks = [task(s, r) for s in settings for r in range(n_runs)]
    todo = [t for t in tasks if not record_path(results_dir, t).exists()]
    if todo:
        show = (not _quiet()) if progress is None else progress
        from tqdm import tqdm

        # a notebook or log is no terminal: update the bar every few seconds only
        interval = 0.1 if sys.stderr.isatty() else 5.0
        with tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=experiment, disable=not show,
                  mininterval=interval) as bar:
            jobs = (delayed(execute)(run_fn, t, results_dir) for t in todo)
            for _ in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(jobs):
                bar.update()
    return [load_record(record_path(results_dir, t)) for t in tasks]


def execute(run_fn, task: Task, results_dir) -> dict:
    """Run one task and write its record atomically."""
    seed = task.seed()
    t0 = time.perf_counter()
    result = run_fn(dict(task.setting), np.random.default_rng(seed))
    record = {
        "experiment": task.experiment,
        "setting": dict(task.setting),
        "run": task.run,
        "seed": {"entropy": seed.entropy, "spawn_key": list(seed.spawn_key)},
        "result": result,
        "meta": {"seconds": time.perf_counter() - t0, "lwprfq_version": __version__},
    }
    text = _dumps(record)
    atomic_write(record_path(results_dir, task), lambda fh: fh.write(text.encode()))
    return record


_NUMBER_LIST = re.compile(r"\[\s*(-?[0-9][^\[\]{}\"]*?)\s*\]")


def _dumps(record: dict) -> str:
    """Indented JSON with each list of numbers on one line (per-field arrays stay readable and small)."""
    text = json.dumps(record, indent=1, default=_json_default)
    return _NUMBER_LIST.sub(lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def load_record(path) -> dict:
    return json.loads(Path(path).read_text())


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
