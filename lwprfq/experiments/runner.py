"""Running an experiment: one joblib task per (setting, run), one record each.

Every task draws all its randomness from
``SeedSequence(entropy=ENTROPY, spawn_key=(crc32(experiment), crc32(setting), run))``
and writes its record, atomically, as soon as it finishes:
``<results_dir>/<experiment>/<setting>/run_<r>.json``, with the protocol
constants it ran with and their fingerprint.  A rerun skips the sound
records already on disk, so an interrupted experiment resumes where it
stopped and a finished one reloads at once (a damaged record is moved aside
and recomputed, a stale one reported: see :mod:`.records`); no record
depends on how many workers made it, nor on the BLAS's threads.  The
tasks still to run are handed out longest first (by the times of the
committed records), so that the workers stay busy to the end.  The joblib
backend is never fixed here:
``with joblib.parallel_config(backend="dask"): ...`` runs the same tasks on a
Dask cluster.

With ``LWPRFQ_REQUIRE_RECORDS=1`` in the environment, the default results
folder must already hold every record asked of it: a missing one raises
:class:`MissingRecordsError` (naming them and the command that computes
them) instead of being computed.  The test-suite runs the notebooks so,
against a copy of the committed records.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import sys
import time
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from joblib import Parallel, delayed
from threadpoolctl import threadpool_limits

from .._version import __version__
from ..utils.exceptions import QRangeWarning
from ..utils.io import atomic_write
from ..utils.openblas import check_kernels, pin_kernels
from .records import DEFAULT_RESULTS, RecordError, default_results_dir, is_stale, move_aside, read_record, setting_key

#: Fixed entropy of the project's seed tree; every run's seed derives from it.
ENTROPY = 20_091_119

#: The environment variable that forbids computing records missing from the default folder.
REQUIRE_RECORDS = "LWPRFQ_REQUIRE_RECORDS"


class MissingRecordsError(RuntimeError):
    """Records asked for but absent, where :data:`REQUIRE_RECORDS` forbids computing them."""

    def __init__(self, paths, results_dir):
        self.paths = [Path(p) for p in paths]
        self.results_dir = Path(results_dir)
        shown = ", ".join(str(p.relative_to(self.results_dir)) for p in self.paths[:5])
        more = f" and {len(self.paths) - 5} more" if len(self.paths) > 5 else ""
        experiments = sorted({p.relative_to(self.results_dir).parts[0] for p in self.paths})
        super().__init__(
            f"{len(self.paths)} record(s) missing from {self.results_dir} ({', '.join(experiments)}): {shown}{more}; "
            f"{REQUIRE_RECORDS} forbids computing them here. `python -m lwprfq reproduce --results "
            f"{self.results_dir}` computes every missing record (and only those)")


def _require_records() -> bool:
    return os.environ.get(REQUIRE_RECORDS, "") not in ("", "0")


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


def seed_sequence(experiment: str, setting: dict, run: int) -> np.random.SeedSequence:
    """The seed of one run, from stable hashes of its experiment and setting."""
    key = (zlib.crc32(experiment.encode()), zlib.crc32(setting_key(setting).encode()), int(run))
    return np.random.SeedSequence(entropy=ENTROPY, spawn_key=key)


def record_path(results_dir, task: Task) -> Path:
    return Path(results_dir) / task.experiment / task.key / f"run_{task.run:03d}.json"


def _quiet() -> bool:
    return bool(os.environ.get("CI")) or bool(os.environ.get("LWPRFQ_QUIET"))


@dataclass(frozen=True)
class Prefix:
    """How the quick tier checks a long run by its first steps (rounds, iterations) instead of the whole run.

    The group's ``run_fn`` takes ``steps=k`` and then computes the run's
    first ``k`` steps only, drawing exactly what the whole run draws for
    them, so that those steps' part of its result is the whole run's.

    ``weights(result)`` gives each step of a whole run's result a weight
    proportional to its expected cost (how the quick tier shares a record's
    time among its steps to fit its budget); ``part(result, k)`` is what the
    first ``k`` steps determine of a result (compared between the committed
    record and the recomputed prefix).  At least ``min_steps`` steps are
    checked whatever the budget.

    Examples
    --------
    >>> rounds = Prefix(weights=lambda r: r["sizes"], part=lambda r, k: r["sizes"][:k], unit="rounds")
    >>> rounds.part({"sizes": [10, 20, 40]}, 2)
    [10, 20]
    """

    weights: Callable
    part: Callable
    min_steps: int = 1
    unit: str = "steps"


@dataclass(frozen=True)
class Group:
    """The runs of one experiment: ``run_fn(setting, rng)`` for every setting, ``n_runs`` times.

    ``seed_of(setting) -> (experiment, setting)`` makes the runs use the
    seeds of that other experiment's setting, hence the same data (how the
    baselines share the transitions of the LWPR runs they sit beside).
    """

    experiment: str
    run_fn: Callable
    settings: tuple
    n_runs: int
    seed_of: Callable | None = None
    protocol: dict = field(default_factory=dict)  #: the constants the runs use (iterations, sizes, d, ...)
    #: the setting keys whose every value takes its own code path (the quick check covers each; see
    #: :func:`lwprfq.experiments.audit.quick_selection`); the other keys only size or tune a run
    kinds: tuple = ("method", "variant", "problem", "version")
    #: how the quick tier checks a run by its first steps (None: it recomputes the whole run)
    prefix: Prefix | None = None

    @property
    def fingerprint(self) -> str:
        """A short hash of ``protocol``: records made with other constants carry another."""
        return fingerprint(self.protocol)

    def tasks(self) -> list[Task]:
        def task(setting, run):
            other = None if self.seed_of is None else self.seed_of(setting)
            shared = None if other is None else (other[0], tuple(sorted(other[1].items())))
            return Task(self.experiment, tuple(sorted(setting.items())), run, shared)

        return [task(s, r) for s in self.settings for r in range(self.n_runs)]


def experiment(build):
    """An experiment from ``build(**grid) -> list[Group]``.

    The result runs the groups with :func:`run_groups` and returns their
    records; ``build`` stays reachable as ``.groups`` so that ``python -m
    lwprfq reproduce`` can schedule the tasks of every experiment together.
    """

    @functools.wraps(build)
    def run(*args, n_jobs: int = 2, results_dir=None, progress=None, **kwargs) -> list[dict]:
        return run_groups(build(*args, **kwargs), results_dir, n_jobs, progress)

    run.groups = build
    return run


def run_tasks(experiment: str, run_fn, settings: list[dict], n_runs: int, results_dir=None, n_jobs: int = 2,
              progress=None, seed_of=None) -> list[dict]:
    """Run ``run_fn(setting, rng) -> dict`` for every setting and run; return all records.

    The one-group case of :func:`run_groups` (see :class:`Group` for
    ``seed_of``).
    """
    return run_groups([Group(experiment, run_fn, tuple(settings), n_runs, seed_of)], results_dir, n_jobs, progress)


def run_groups(groups, results_dir=None, n_jobs: int = 2, progress=None, stats=None, recompute_stale: bool = False,
               log=None, select=None, announce: bool = False, prefixes=None) -> list[dict]:
    """Run every task of ``groups`` without a sound record, longest first; return all records in group order.

    Parameters
    ----------
    groups : list of :class:`Group`
    results_dir : path, default=None
        Defaults to :func:`default_results_dir`.
    n_jobs : int, default=2
        Parallel workers (joblib); results do not depend on it.
    progress : bool or None, default=None
        Show a progress bar with the time left; None shows one unless the
        ``CI`` or ``LWPRFQ_QUIET`` environment variable is set.
    stats : dict, default=None
        Filled with the schedule's figures: ``wall`` seconds, and per
        experiment the records ``found`` (of which ``stale``), those
        ``damaged``, the tasks ``computed``, the sum of their
        ``task_seconds`` and the wall time at which the last one ``finished``.
    recompute_stale : bool, default=False
        Recompute the records made under other protocol constants (their
        fingerprint differs) instead of keeping them.
    log : callable, default=None
        Where notices go (damaged and stale records); defaults to stderr.
    select : callable, default=None
        ``select(task) -> bool``: only these tasks (how ``reproduce --check``
        recomputes a sample).
    announce : bool, default=False
        Log, per experiment, the records found and the runs to compute
        before computing them.
    prefixes : dict, default=None
        ``task -> (steps, expected seconds)``: compute only these tasks'
        first steps (their group's :class:`Prefix`; how ``reproduce --check
        --quick`` checks a long run), scheduled by the expected seconds.

    With ``results_dir`` left to its default and ``LWPRFQ_REQUIRE_RECORDS=1``
    in the environment, a task without a sound record raises
    :class:`MissingRecordsError` instead of running.

    A damaged record (see :func:`lwprfq.experiments.records.read_record`) is
    moved aside to ``<name>.damaged`` and recomputed; a stale one is
    reported, and kept unless ``recompute_stale``.  The tasks are handed to
    the workers in decreasing order of their expected duration
    (:func:`expected_seconds`), so that no long run is left to finish alone
    while the other workers idle.
    """
    required = results_dir is None and _require_records()
    results_dir = Path(results_dir) if results_dir is not None else default_results_dir()
    log = log if log is not None else (lambda text: print(text, file=sys.stderr, flush=True))
    run_fn = {g.experiment: g.run_fn for g in groups}
    protocol = {g.experiment: g.protocol for g in groups}
    summary = {g.experiment: {"found": 0, "stale": 0, "damaged": 0, "computed": 0, "task_seconds": 0.0,
                              "finished": 0.0} for g in groups}
    tasks, todo = _survey(groups, results_dir, select, recompute_stale, summary, log)
    _report_survey(summary, todo, recompute_stale, announce, log)
    if required and todo:
        raise MissingRecordsError([record_path(results_dir, t) for t in todo], results_dir)
    prefixes = prefixes or {}
    expected = {t: prefixes[t][1] if t in prefixes else expected_seconds(t) for t in todo}
    todo.sort(key=expected.__getitem__, reverse=True)  # stable: equal estimates keep their order
    t0 = time.perf_counter()
    if todo:
        pin_kernels()  # the workers started from here load the records' OpenBLAS kernels
        steps = {t: prefixes[t][0] for t in todo if t in prefixes}
        _execute_all(todo, run_fn, protocol, results_dir, n_jobs, progress, summary, t0, len(tasks), expected, steps)
    if stats is not None:
        stats.update(summary)
        stats["wall"] = time.perf_counter() - t0
    return [read_record(record_path(results_dir, t)) for t in tasks]


def _survey(groups, results_dir, select, recompute_stale, summary, log) -> tuple[list, list]:
    """The tasks asked for (all, or those ``select`` keeps), and those of them without a sound record."""
    tasks, todo = [], []
    for group in groups:
        for task in group.tasks():
            if select is not None and not select(task):
                continue
            tasks.append(task)
            if not _sound(task, group, results_dir, recompute_stale, summary[group.experiment], log):
                todo.append(task)
    return tasks, todo


def _report_survey(summary, todo, recompute_stale, announce, log) -> None:
    """Log the stale records kept and, if asked, per experiment what was found and what is to compute."""
    for experiment, entry in summary.items():
        if entry["stale"] and not recompute_stale:
            log(f"{experiment}: {entry['stale']} record(s) made under other protocol constants than this code's "
                f"(another fingerprint); kept: `python -m lwprfq reproduce --recompute-stale` recomputes them")
    if announce:
        for experiment, entry in summary.items():
            to_compute = sum(t.experiment == experiment for t in todo)
            log(f"{experiment}: {entry['found']} record(s) found, {to_compute} to compute")


def _sound(task, group, results_dir, recompute_stale, entry, log) -> bool:
    """Whether the task's record on disk can be used; a damaged (or, if asked, stale) one is moved aside."""
    path = record_path(results_dir, task)
    if not path.exists():
        return False
    try:
        record = read_record(path)
    except RecordError as err:
        entry["damaged"] += 1
        log(f"{err}; moved to {move_aside(path, 'damaged').name} and recomputed")
        return False
    if is_stale(record, group.fingerprint):
        if recompute_stale:
            entry["stale"] += 1
            log(f"stale record {path}: recomputed (the old one is kept as {move_aside(path, 'stale').name})")
            return False
        entry["stale"] += 1
    entry["found"] += 1
    return True


def _execute_all(todo, run_fn, protocol, results_dir, n_jobs, progress, summary, t0, n_tasks, expected, steps) -> None:
    """Run the tasks on joblib's workers (``steps[task]`` of a task's first steps only), with a bar whose time left
    weighs each task by its ``expected`` duration."""
    from tqdm import tqdm

    show = (not _quiet()) if progress is None else progress
    # a notebook or log is no terminal: update the bar every few seconds only
    interval = 0.1 if sys.stderr.isatty() else 5.0
    desc = ", ".join(summary)
    fmt = "{desc}: {percentage:3.0f}%|{bar}|{postfix} [{elapsed}<{remaining}]"
    with tqdm(total=sum(expected.values()), desc=desc, disable=not show, mininterval=interval, bar_format=fmt) as bar:
        done = n_tasks - len(todo)
        bar.set_postfix_str(f"{done}/{n_tasks} runs", refresh=False)
        jobs = (delayed(execute)(run_fn[t.experiment], t, results_dir, protocol[t.experiment], steps.get(t))
                for t in todo)
        for task, record in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(jobs):
            done += 1
            bar.set_postfix_str(f"{done}/{n_tasks} runs", refresh=False)
            bar.update(expected[task])
            entry = summary[task.experiment]
            entry["computed"] += 1
            entry["task_seconds"] += record["meta"]["seconds"]
            entry["finished"] = time.perf_counter() - t0


def expected_seconds(task: Task) -> float:
    """How long ``task`` should take: the median time of its setting in the committed records.

    Falls back to the median of its experiment's records, then to one
    second (a folder without records keeps the given order).  Only the
    order of the estimates matters, for scheduling.
    """
    by_setting, by_experiment = recorded_seconds(str(DEFAULT_RESULTS))
    return by_setting.get((task.experiment, task.key), by_experiment.get(task.experiment, 1.0))


@functools.lru_cache(maxsize=4)
def recorded_seconds(folder: str) -> tuple[dict, dict]:
    """Median ``meta.seconds`` per (experiment, setting key) and per experiment of the records in ``folder``."""
    per_setting, per_experiment = {}, {}
    for path in Path(folder).glob("*/*/run_*.json"):
        try:
            seconds = float(json.loads(path.read_text())["meta"]["seconds"])
        except (OSError, ValueError, KeyError, TypeError):
            continue  # an unreadable record only costs the schedule its estimate
        experiment, key = path.parent.parent.name, path.parent.name
        per_setting.setdefault((experiment, key), []).append(seconds)
        per_experiment.setdefault(experiment, []).append(seconds)
    med = lambda d: {k: float(np.median(v)) for k, v in d.items()}  # noqa: E731
    return med(per_setting), med(per_experiment)


def fingerprint(protocol: dict) -> str:
    """The first 16 hex digits of the SHA-256 of ``protocol`` as canonical JSON."""
    text = json.dumps(protocol, sort_keys=True, default=_json_default, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def execute(run_fn, task: Task, results_dir, protocol=None, steps: int | None = None) -> tuple[Task, dict]:
    """Run one task and write its record atomically; return the task and its record.

    The record names what made it: the experiment, setting, run and seed,
    the protocol's constants with their fingerprint, and lwprfq's version.
    With ``steps``, only the run's first steps are computed
    (``run_fn(setting, rng, steps=steps)``, see :class:`Prefix`), and the
    record's ``meta`` says so.
    """
    kwargs = {} if steps is None else {"steps": steps}
    seed = task.seed()
    protocol = dict(protocol or {})
    t0 = time.perf_counter()
    # One BLAS thread whatever the backend, and the records' kernels: a
    # threaded BLAS splits its sums by thread count, other kernels round
    # differently, and LSPI's policies flip with the last digit.
    check_kernels()
    # the records keep what a diverging run did (v_min, v_max where it matters); a warning per run would bury
    # the run's own messages
    with threadpool_limits(limits=1, user_api="blas"), warnings.catch_warnings():
        warnings.simplefilter("ignore", QRangeWarning)
        result = run_fn(dict(task.setting), np.random.default_rng(seed), **kwargs)
    record = {
        "experiment": task.experiment,
        "setting": dict(task.setting),
        "run": task.run,
        "seed": {"entropy": seed.entropy, "spawn_key": list(seed.spawn_key)},
        "protocol": protocol,
        "fingerprint": fingerprint(protocol),
        "result": result,
        "meta": {"seconds": time.perf_counter() - t0, "lwprfq_version": __version__, **_prefix_meta(steps)},
    }
    text = _dumps(record)
    atomic_write(record_path(results_dir, task), lambda fh: fh.write(text.encode()))
    return task, record


def _prefix_meta(steps) -> dict:
    return {} if steps is None else {"prefix_steps": steps}


_NUMBER_LIST = re.compile(r"\[\s*(-?[0-9][^\[\]{}\"]*?)\s*\]")


def _dumps(record: dict) -> str:
    """Indented JSON with each list of numbers on one line (per-field arrays stay readable and small)."""
    text = json.dumps(record, indent=1, default=_json_default)
    return _NUMBER_LIST.sub(lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
