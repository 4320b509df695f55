"""Checking records: recompute some and compare them, and find the stale ones.

``python -m lwprfq reproduce --check`` recomputes committed records into a
scratch folder and compares their results with the committed ones
(:func:`check`); ``reproduce`` and ``figures`` report the records whose
protocol fingerprint differs from the running code's (:func:`stale_records`).
"""

from __future__ import annotations

import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .records import RecordError, default_results_dir, is_stale, read_record
from .runner import ENTROPY, record_path, run_groups

#: What a check compares: the record minus its wall time and versions.
COMPARED = ("experiment", "setting", "run", "seed", "result")


@dataclass
class CheckReport:
    """Per experiment, the records recomputed identical and those that differ (with the first difference)."""

    identical: dict = field(default_factory=dict)  #: experiment -> count
    differ: dict = field(default_factory=dict)  #: experiment -> [(path, first difference)]
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not any(self.differ.values())

    def lines(self) -> list[str]:
        out = []
        for experiment in self.identical:
            diffs = self.differ.get(experiment, [])
            out.append(f"{experiment}: {self.identical[experiment]} identical, {len(diffs)} differ")
            out += [f"  {path}: {what}" for path, what in diffs]
        out.append(f"checked in {self.seconds:.0f} s: " + ("every record identical" if self.ok else "some records differ"))
        return out


def check(groups, committed=None, sample=None, n_jobs: int = 2, scratch=None, progress=None) -> CheckReport:
    """Recompute the committed records of ``groups`` (all, or ``sample`` per experiment) and compare.

    The sample is a seeded choice among the records present, the same on
    every machine.  The recomputed records go to ``scratch`` (a new
    temporary folder by default); the committed ones are only read.
    """
    committed = Path(committed) if committed is not None else default_results_dir()
    scratch = Path(scratch) if scratch is not None else Path(tempfile.mkdtemp(prefix="lwprfq-check-"))
    chosen = set()
    for experiment, tasks in _present_tasks(groups, committed).items():
        if sample is not None and len(tasks) > sample:
            rng = np.random.default_rng(np.random.SeedSequence(ENTROPY, spawn_key=(zlib.crc32(experiment.encode()),)))
            tasks = [tasks[i] for i in sorted(rng.choice(len(tasks), sample, replace=False))]
        chosen.update(tasks)
    t0 = time.perf_counter()
    run_groups(groups, scratch, n_jobs, progress, select=chosen.__contains__)
    report = CheckReport(seconds=time.perf_counter() - t0)
    for group in groups:
        report.identical.setdefault(group.experiment, 0)
        for task in group.tasks():
            if task not in chosen:
                continue
            old, new = read_record(record_path(committed, task)), read_record(record_path(scratch, task))
            what = first_difference({k: old.get(k) for k in COMPARED}, {k: new.get(k) for k in COMPARED})
            if what is None:
                report.identical[group.experiment] += 1
            else:
                report.differ.setdefault(group.experiment, []).append((record_path(committed, task), what))
    return report


def _present_tasks(groups, folder) -> dict:
    """Per experiment, its tasks whose record exists in ``folder``, in order."""
    out = {}
    for group in groups:
        tasks = out.setdefault(group.experiment, [])
        tasks += [t for t in group.tasks() if record_path(folder, t).exists()]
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
    for group in groups:
        for task in group.tasks():
            path = record_path(results_dir, task)
            if not path.exists():
                continue
            try:
                record = read_record(path)
            except RecordError:
                continue  # damaged, not stale: figures and reproduce say so themselves
            if is_stale(record, group.fingerprint):
                out.setdefault(group.experiment, []).append(path)
    return out
