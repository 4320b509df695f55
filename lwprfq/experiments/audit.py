"""Checking records: recompute some and compare them, and find the stale ones.

``python -m lwprfq reproduce --check`` recomputes committed records into a
scratch folder and compares their results with the committed ones
(:func:`check`), in two tiers: every record (the full tier, hours on 2 workers),
or with ``--quick`` the fixed selection of :func:`quick_selection` (one
record of every kind of run, at its cheapest setting: a few minutes), which
the test-suite runs.  Of a long run whose group has a
:class:`~lwprfq.experiments.runner.Prefix` (the growing batch's rounds), the
quick tier recomputes only its first steps, as many as fit
:data:`PREFIX_SECONDS` of its record's time (:func:`quick_plan`), and
compares what they determine.  ``reproduce`` and
``figures`` report the records whose protocol fingerprint differs from the
running code's (:func:`stale_records`).
"""

from __future__ import annotations

import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .records import (
    RecordError,
    constraints_of,
    default_results_dir,
    is_stale,
    read_record,
    recorded_versions,
    version_differences,
)
from .runner import ENTROPY, record_path, run_groups

#: What a check compares: the record minus its wall time and versions.
COMPARED = ("experiment", "setting", "run", "seed", "result")
#: The quick tier's budget per kind of a run checked by its first steps: this many seconds of its record's time
#: (at least the prefix's ``min_steps`` steps)
PREFIX_SECONDS = 1.5


@dataclass
class CheckReport:
    """Per experiment, the records recomputed identical and those that differ (with the first difference)."""

    identical: dict = field(default_factory=dict)  #: experiment -> count
    differ: dict = field(default_factory=dict)  #: experiment -> [(path, first difference)]
    #: experiment -> [(steps checked, steps in the record)] of the records compared by their first steps only
    prefixes: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)  #: experiment -> what its steps are ("rounds")
    seconds: float = 0.0
    committed: Path | None = None  #: the folder compared against
    versions: list = field(default_factory=list)  #: where records differ: the packages not at the records' versions
    constraints: Path | None = None  #: the file those versions come from

    @property
    def compared(self) -> int:
        return sum(self.identical.values()) + sum(len(d) for d in self.differ.values())

    @property
    def ok(self) -> bool:
        """Every compared record identical, and at least one compared."""
        return self.compared > 0 and not any(self.differ.values())

    def lines(self) -> list[str]:
        out = []
        for experiment in self.identical:
            diffs = self.differ.get(experiment, [])
            out.append(f"{experiment}: {self.identical[experiment]} identical, {len(diffs)} differ"
                       + self._prefix_note(experiment))
            out += [f"  {path}: {what}" for path, what in diffs]
        if not self.compared:
            out.append(f"nothing compared: no committed record of these experiments in {self.committed}")
        else:
            verdict = "every record identical" if self.ok else "some records differ"
            out.append(f"checked {self.compared} record(s) in {self.seconds:.0f} s: {verdict}")
        if any(self.differ.values()):
            if self.versions:
                out.append(f"versions not those the records were made with ({self.constraints}): "
                           + "; ".join(self.versions) + " (pip install -c that file installs them)")
            else:
                out.append(f"every numerical package at the records' versions ({self.constraints}): the difference "
                           "comes from the code or the machine")
        return out

    def _prefix_note(self, experiment) -> str:
        steps = self.prefixes.get(experiment)
        if not steps:
            return ""
        shares = [k / n for k, n in steps]
        return (f" ({len(steps)} by their first {self.units[experiment]} only: {min(k for k, _ in steps)} to "
                f"{max(k for k, _ in steps)}, {min(shares):.0%} to {max(shares):.0%} of each run's)")


def check(groups, committed=None, sample=None, n_jobs: int = 2, scratch=None, progress=None,
          quick: bool = False, prefix_seconds: float = PREFIX_SECONDS) -> CheckReport:
    """Recompute the committed records of ``groups`` and compare them; the report says what differs.

    Parameters
    ----------
    groups : list of :class:`~lwprfq.experiments.runner.Group`
    committed : path, default=None
        The records to compare with, default :func:`default_results_dir`; only read.
    sample : int, default=None
        Recompute ``sample`` records per experiment, a seeded choice among
        those present (the same on every machine); default None: all.
    n_jobs : int, default=2
        joblib workers.
    scratch : path, default=None
        Where the recomputed records go; default a new temporary folder.
    progress : bool, default=None
        As for :func:`~lwprfq.experiments.runner.run_groups`.
    quick : bool, default=False
        Recompute :func:`quick_selection` instead (not with ``sample``): of
        a long run, its first steps only (:func:`quick_plan`).
    prefix_seconds : float, default=PREFIX_SECONDS
        With ``quick``: the budget of each long run's first steps.

    The report is not ``ok`` when a record differs, nor when no committed
    record was found to compare.
    """
    if quick and sample is not None:
        raise ValueError("quick and sample choose the records two ways; give one")
    if sample is not None and sample < 1:
        raise ValueError(f"sample must be a positive number of records per experiment, got {sample!r}")
    committed = Path(committed) if committed is not None else default_results_dir()
    scratch = Path(scratch) if scratch is not None else Path(tempfile.mkdtemp(prefix="lwprfq-check-"))
    plan = quick_plan(groups, committed, prefix_seconds) if quick else dict.fromkeys(
        _sampled(groups, committed, sample))
    prefixes = {task: part for task, part in plan.items() if part is not None}
    t0 = time.perf_counter()
    if plan:
        run_groups(groups, scratch, n_jobs, progress, select=plan.__contains__, prefixes=prefixes)
    report = CheckReport(seconds=time.perf_counter() - t0, committed=committed)
    for group in groups:
        report.identical.setdefault(group.experiment, 0)
        for task in (t for t in group.tasks() if t in plan):
            _tally(report, group, task, committed, scratch, prefixes[task][0] if task in prefixes else None)
    if any(report.differ.values()):
        report.constraints = constraints_of(committed)
        if report.constraints.is_file():
            report.versions = version_differences(recorded_versions(report.constraints))
    return report


def _tally(report: CheckReport, group, task, committed: Path, scratch: Path, steps) -> None:
    """Compare one task's committed record with its recomputation (its first ``steps`` only, if given)."""
    what, n_steps = _compare(group, read_record(record_path(committed, task)), read_record(record_path(scratch, task)),
                             steps)
    if steps is not None:
        report.prefixes.setdefault(group.experiment, []).append((steps, n_steps))
        report.units[group.experiment] = group.prefix.unit
    if what is None:
        report.identical[group.experiment] += 1
    else:
        report.differ.setdefault(group.experiment, []).append((record_path(committed, task), what))


def _compare(group, old: dict, new: dict, steps) -> tuple:
    """The first difference between a committed record and its recomputation (None if none), and the committed
    run's number of steps where only its first ``steps`` were recomputed."""
    old_part, new_part = ({k: record.get(k) for k in COMPARED} for record in (old, new))
    if steps is None:
        return first_difference(old_part, new_part), None
    for part in (old_part, new_part):  # what the first steps determine of each result
        part["result"] = group.prefix.part(part["result"], steps)
    return first_difference(old_part, new_part), len(group.prefix.weights(old["result"]))


def _sampled(groups, committed: Path, sample) -> list:
    """Every task with a committed record, or ``sample`` of them per experiment (a seeded choice)."""
    chosen = []
    for experiment, tasks in _present_tasks(groups, committed).items():
        if sample is not None and len(tasks) > sample:
            key = (zlib.crc32(experiment.encode()),)
            rng = np.random.default_rng(np.random.SeedSequence(ENTROPY, spawn_key=key))
            tasks = [tasks[i] for i in sorted(rng.choice(len(tasks), sample, replace=False))]
        chosen += tasks
    return chosen


def quick_selection(groups, committed=None) -> list:
    """The quick tier's records: one per kind of run of every experiment, at its cheapest setting (the tasks of
    :func:`quick_plan`).

    A kind is an experiment's folder, the set of keys of a setting (each
    sweep of a sensitivity experiment has its own) and the values of the
    group's :attr:`~lwprfq.experiments.runner.Group.kinds` keys (method,
    variant, problem, version; for Table II the number of noise problems).
    Of each kind it takes the committed record that took least time (its
    ``meta.seconds``; the first in the experiment's order on a tie).  The
    choice depends only on the committed records, so it is the same on
    every machine.
    """
    return [task for _, task, _ in _cheapest(groups, committed)]


def _cheapest(groups, committed=None) -> list:
    """``(group, task, record)`` of the quick tier's records, in the experiments' order."""
    committed = Path(committed) if committed is not None else default_results_dir()
    chosen = {}
    for group, task, path in _present(groups, committed):
        setting = dict(task.setting)
        values = tuple((k, setting[k]) for k in group.kinds if k in setting)
        kind = (task.experiment, tuple(sorted(setting)), values)
        record = read_record(path)
        seconds = record["meta"].get("seconds", float("inf"))
        if kind not in chosen or seconds < chosen[kind][0]:
            chosen[kind] = (seconds, (group, task, record))
    return [entry for _, entry in chosen.values()]


def quick_plan(groups, committed=None, budget: float = PREFIX_SECONDS) -> dict:
    """The quick tier's records (:func:`quick_selection`), each with ``(steps, expected seconds)`` of a run checked
    by its first steps, or None for one recomputed whole.

    A run whose group has a :class:`~lwprfq.experiments.runner.Prefix` is
    checked by as many first steps as fit ``budget`` seconds of its
    record's time, shared among its steps by the prefix's weights (at least
    its ``min_steps``); a run whose steps all fit is recomputed whole.  Like
    the selection, the plan depends only on the committed records.
    """
    return {task: None if group.prefix is None else _fitting(group.prefix, record, budget)
            for group, task, record in _cheapest(groups, committed)}


def _fitting(prefix, record: dict, budget: float):
    """``(steps, expected seconds)`` of the first steps of ``record``'s run that fit ``budget``; None if all do."""
    weights = np.asarray(prefix.weights(record["result"]), dtype=float)
    seconds = np.cumsum(weights) / weights.sum() * record["meta"]["seconds"]
    steps = max(prefix.min_steps, int(np.searchsorted(seconds, budget, side="right")))
    return None if steps >= len(weights) else (steps, float(seconds[steps - 1]))


def _present(groups, folder):
    """``(group, task, record path)`` for every task of ``groups`` whose record exists in ``folder``, in order."""
    for group in groups:
        for task in group.tasks():
            path = record_path(folder, task)
            if path.exists():
                yield group, task, path


def _present_tasks(groups, folder) -> dict:
    """Per experiment, its tasks whose record exists in ``folder``, in order."""
    out = {group.experiment: [] for group in groups}
    for group, task, _ in _present(groups, folder):
        out[group.experiment].append(task)
    return out


def first_difference(a, b, where: str = "") -> str | None:
    """The first place where two JSON values differ, e.g. ``result.n_rfs[2]: 101 != 102``; None if equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            found = first_difference(a.get(key), b.get(key), f"{where}.{key}" if where else key)
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} entries != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{where}[{i}]")
            if found:
                return found
        return None
    return None if a == b and type(a) is type(b) else f"{where}: {a!r} != {b!r}"


def stale_records(groups, results_dir=None) -> dict:
    """Per experiment, the records in ``results_dir`` made under other protocol constants than ``groups``'."""
    results_dir = Path(results_dir) if results_dir is not None else default_results_dir()
    out = {}
    for group, _, path in _present(groups, results_dir):
        try:
            record = read_record(path)
        except RecordError:
            continue  # damaged, not stale: figures and reproduce say so themselves
        if is_stale(record, group.fingerprint):
            out.setdefault(group.experiment, []).append(path)
    return out
