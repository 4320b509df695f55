"""Records on disk: reading them, and telling a sound record from a damaged or stale one.

A record is ``<results_dir>/<experiment>/<setting>/run_<r>.json``, written
atomically by :func:`lwprfq.experiments.runner.execute`.  A file there can
still be wrong: cut off by a full disk or an interrupted copy, edited by
hand, moved to another setting's folder, or made under other protocol
constants than the running code's.  :func:`read_record` says which, naming
the file; nothing here deletes a record: a damaged one is moved aside.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

#: Where records go unless told otherwise: ``data/results`` of the checkout.
DEFAULT_RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"

#: The versions the committed records were made with: the pip constraints the test command installs.
CONSTRAINTS = DEFAULT_RESULTS.parent / "constraints.txt"

#: The installed packages whose versions can move a record's numbers: the library's compiled and numerical
#: dependencies (the others draw, print or schedule).
RESULT_PACKAGES = ("numpy", "scipy", "numba", "llvmlite", "scikit-learn", "gymnasium", "mujoco", "joblib",
                   "threadpoolctl")

#: The fields every record has.
REQUIRED = ("experiment", "setting", "run", "seed", "result", "meta")
_RUN_FILE = re.compile(r"run_(\d+)\.json")


def default_results_dir() -> Path:
    """``$LWPRFQ_RESULTS`` if set (the test-suite points it at a scratch copy of the records), else DEFAULT_RESULTS."""
    env = os.environ.get("LWPRFQ_RESULTS")
    return Path(env) if env else DEFAULT_RESULTS


def setting_key(setting: dict) -> str:
    """A readable, file-system-safe name of a setting, e.g. ``d=5_n_trajectories=50``."""
    return "_".join(f"{k}={_fmt(v)}" for k, v in sorted(setting.items()))


def _fmt(value) -> str:
    if isinstance(value, float):
        return repr(value).replace("+", "")
    return str(value)


class RecordError(ValueError):
    """A record file that cannot be used, with its path and the reason."""

    def __init__(self, path, reason: str):
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"damaged record {self.path}: {reason}")


def read_record(path) -> dict:
    """The record at ``path``, checked against the place it is stored in.

    Raises :class:`RecordError` when the file is not JSON, lacks a field of
    :data:`REQUIRED`, or names another experiment, setting or run than its
    path does.
    """
    path = Path(path)
    try:
        record = json.loads(path.read_text())
    except UnicodeDecodeError:
        raise RecordError(path, "not text") from None
    except json.JSONDecodeError as err:
        raise RecordError(path, f"not valid JSON ({err.msg} at line {err.lineno}, column {err.colno})") from None
    if not isinstance(record, dict):
        raise RecordError(path, f"a JSON {type(record).__name__}, not an object")
    missing = [name for name in REQUIRED if name not in record]
    if missing:
        raise RecordError(path, f"missing field(s) {', '.join(missing)}")
    if not isinstance(record["setting"], dict):
        raise RecordError(path, "its setting is not an object")
    where = _RUN_FILE.fullmatch(path.name)
    expected = (path.parent.parent.name, path.parent.name, int(where.group(1)) if where else None)
    found = (record["experiment"], setting_key(record["setting"]), record["run"])
    for what, want, got in zip(("experiment", "setting", "run"), expected, found):
        if want is not None and want != got:
            raise RecordError(path, f"it is a record of {what} {got!r}, stored where {what} {want!r} belongs")
    return record


def is_stale(record: dict, fingerprint: str) -> bool:
    """Whether ``record`` was made under other protocol constants (or before records had a fingerprint)."""
    return record.get("fingerprint") != fingerprint


def move_aside(path, label: str) -> Path:
    """Rename ``path`` to ``<path>.<label>`` (``.<label>.1`` and so on if taken); return the new path."""
    path = Path(path)
    target = path.with_name(f"{path.name}.{label}")
    n = 0
    while target.exists():
        n += 1
        target = path.with_name(f"{path.name}.{label}.{n}")
    os.replace(path, target)
    return target


def load_records(experiment: str, results_dir=None) -> list[dict]:
    """Every record of an experiment found on disk (no computation); a damaged one raises :class:`RecordError`."""
    root = Path(results_dir if results_dir is not None else default_results_dir()) / experiment
    return [read_record(p) for p in sorted(root.glob("*/run_*.json"))]


def constraints_of(results_dir) -> Path:
    """The constraints file of a records folder: ``constraints.txt`` beside it, else the checkout's."""
    beside = Path(results_dir).parent / "constraints.txt"
    return beside if beside.is_file() else CONSTRAINTS


def recorded_versions(path) -> dict[str, str]:
    """``{package: version}`` of a pip constraints file (``name==version`` lines; names lower-cased)."""
    out = {}
    for line in Path(path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==", 1)
            out[name.strip().lower().replace("_", "-")] = version.strip()
    return out


def version_differences(recorded: dict[str, str], packages=RESULT_PACKAGES) -> list[str]:
    """``"numpy 2.2.6 here, 2.4.6 for the records"`` for each of ``packages`` whose running version differs, and
    ``"... not in the records' constraints"`` for one the constraints do not pin (it is never compared otherwise)."""
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in packages:
        try:
            running = version(name)
        except PackageNotFoundError:
            running = "not installed"
        if name not in recorded:
            out.append(f"{name} {running} here, not in the records' constraints")
        elif running != recorded[name]:
            out.append(f"{name} {running} here, {recorded[name]} for the records")
    return out
