"""Records that cannot be silently wrong: damaged, foreign and stale records; interrupted and concurrent runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zlib

import numpy as np
import pytest

from lwprfq.__main__ import main
from lwprfq.experiments import audit, records, runner


def toy_run(setting, rng):
    return {"draw": float(rng.standard_normal()), "x": setting["x"]}


def group(protocol=None):
    return runner.Group("toy", toy_run, ({"x": 1}, {"x": 2}), 2, protocol=protocol or {"iterations": 10})


def path_of(root, x, run):
    return root / "toy" / f"x={x}" / f"run_{run:03d}.json"


def test_a_record_cut_off_is_reported_moved_aside_and_recomputed(tmp_path):
    first = runner.run_groups([group()], tmp_path, n_jobs=1, progress=False)
    damaged = path_of(tmp_path, 2, 1)
    damaged.write_bytes(damaged.read_bytes()[:40])
    with pytest.raises(records.RecordError, match="run_001.json: not valid JSON"):
        records.load_records("toy", tmp_path)
    notices = []
    again = runner.run_groups([group()], tmp_path, n_jobs=1, progress=False, log=notices.append)
    assert [r["result"] for r in again] == [r["result"] for r in first]
    assert len(notices) == 1 and str(damaged) in notices[0] and "not valid JSON" in notices[0]
    assert damaged.with_name("run_001.json.damaged").exists()  # nothing is deleted


@pytest.mark.parametrize("tamper, reason", [
    (lambda rec: rec.pop("result"), "missing field(s) result"),
    (lambda rec: rec.update(setting={"x": 1}), "a record of setting 'x=1', stored where setting 'x=2' belongs"),
    (lambda rec: rec.update(experiment="other"), "a record of experiment 'other'"),
    (lambda rec: rec.update(run=0), "a record of run 0"),
])
def test_a_foreign_or_incomplete_record_names_its_path_and_the_reason(tmp_path, tamper, reason):
    runner.run_groups([group()], tmp_path, n_jobs=1, progress=False)
    path = path_of(tmp_path, 2, 1)
    rec = json.loads(path.read_text())
    tamper(rec)
    path.write_text(json.dumps(rec))
    with pytest.raises(records.RecordError) as err:
        records.read_record(path)
    assert str(path) in str(err.value) and reason in str(err.value)


def test_a_stale_record_is_reported_kept_or_recomputed_on_request(tmp_path):
    runner.run_groups([group({"iterations": 10})], tmp_path, n_jobs=1, progress=False)
    newer = group({"iterations": 20})
    assert audit.stale_records([newer], tmp_path) == {"toy": [path_of(tmp_path, x, r) for x in (1, 2) for r in (0, 1)]}
    notices, stats = [], {}
    kept = runner.run_groups([newer], tmp_path, n_jobs=1, progress=False, log=notices.append, stats=stats)
    assert stats["toy"]["stale"] == 4 and stats["toy"]["computed"] == 0
    assert "4 record(s) made under other protocol constants" in notices[0] and "--recompute-stale" in notices[0]
    assert all(r["protocol"] == {"iterations": 10} for r in kept)
    fresh = runner.run_groups([newer], tmp_path, n_jobs=1, progress=False, recompute_stale=True, log=notices.append)
    assert all(r["protocol"] == {"iterations": 20} and r["fingerprint"] == newer.fingerprint for r in fresh)
    assert path_of(tmp_path, 1, 0).with_name("run_000.json.stale").exists()
    assert audit.stale_records([newer], tmp_path) == {}


def test_figures_refuse_a_damaged_record_with_its_path(tmp_path, capsys):
    from lwprfq.experiments import paper

    paper.table1(variants=("constant_D",), sizes=(20,), n_runs=1, results_dir=tmp_path, progress=False)
    (path,) = tmp_path.glob("table1/*/run_000.json")
    path.write_text(path.read_text()[:200])
    assert main(["figures", "--results", str(tmp_path), "--out", str(tmp_path / "figs")]) == 1
    err = capsys.readouterr().err
    assert "figures not written: damaged record" in err and str(path) in err and "Traceback" not in err


def test_check_reports_identical_records_and_the_first_difference(tmp_path):
    committed = tmp_path / "committed"
    runner.run_groups([group()], committed, n_jobs=1, progress=False)
    report = audit.check([group()], committed, sample=3, n_jobs=1, scratch=tmp_path / "a", progress=False)
    assert report.ok and report.identical == {"toy": 3}
    path = path_of(committed, 1, 1)
    rec = json.loads(path.read_text())
    rec["result"]["draw"] += 1.0
    rec["meta"]["seconds"] = 1e9  # wall times are not compared
    path.write_text(json.dumps(rec))
    report = audit.check([group()], committed, n_jobs=1, scratch=tmp_path / "b", progress=False)
    assert not report.ok and report.identical == {"toy": 3}
    ((where, what),) = report.differ["toy"]
    assert where == path and what.startswith("result.draw: ")
    assert "toy: 3 identical, 1 differ" in report.lines()


SAMPLE = textwrap.dedent("""
    import sys
    from lwprfq.experiments import audit, runner
    toy = lambda setting, rng: {"draw": float(rng.standard_normal()), "x": setting["x"]}
    group = runner.Group("toy", toy, ({"x": 1}, {"x": 2}), 2, protocol={"iterations": 10})
    folder, scratch = sys.argv[1:]
    audit.check([group], folder, sample=2, n_jobs=1, scratch=scratch, progress=False)
""")


def test_the_check_sample_is_the_same_seeded_choice_in_every_process(tmp_path):
    runner.run_groups([group()], tmp_path / "c", n_jobs=1, progress=False)
    chosen = []
    for i, hash_seed in enumerate(("1", "2")):  # other processes, other string hashes and set orders
        subprocess.run([sys.executable, "-c", SAMPLE, str(tmp_path / "c"), str(tmp_path / f"s{i}")], check=True,
                       env=dict(os.environ, PYTHONHASHSEED=hash_seed, LWPRFQ_QUIET="1"))
        chosen.append(sorted(str(p.relative_to(tmp_path / f"s{i}")) for p in (tmp_path / f"s{i}").rglob("*.json")))
    # the choice SeedSequence(ENTROPY, spawn_key=(crc32("toy"),)) makes of the experiment's 4 records, in task order
    rng = np.random.default_rng(np.random.SeedSequence(runner.ENTROPY, spawn_key=(zlib.crc32(b"toy"),)))
    tasks = ["toy/x=1/run_000.json", "toy/x=1/run_001.json", "toy/x=2/run_000.json", "toy/x=2/run_001.json"]
    assert chosen[0] == chosen[1] == [tasks[i] for i in sorted(rng.choice(4, 2, replace=False))]


# --- interrupted and concurrent runs of a real (small) experiment ------------------

SCRIPT = textwrap.dedent("""
    import sys
    from lwprfq.experiments import paper
    paper.table1(variants=("constant_D", "online"), sizes=(20,), n_runs=4, n_jobs=2, results_dir=sys.argv[1],
                 progress=False)
""")


def run_script(folder):
    return subprocess.Popen([sys.executable, "-c", SCRIPT, str(folder)], env=dict(os.environ, LWPRFQ_QUIET="1"))


def results_of(folder):
    out = {}
    for path in sorted(folder.rglob("run_*.json")):
        rec = records.read_record(path)  # raises if torn
        out[str(path.relative_to(folder))] = (rec["seed"], rec["result"])
    return out


def test_a_killed_run_loses_nothing_finished_and_resumes_to_the_same_records(tmp_path):
    reference = tmp_path / "reference"
    assert run_script(reference).wait(timeout=300) == 0
    interrupted = tmp_path / "interrupted"
    proc = run_script(interrupted)
    deadline = time.monotonic() + 240
    while len(list(interrupted.rglob("run_*.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    time.sleep(1.0)  # orphaned workers, if any, finish or die; what they leave must still be sound
    partial = results_of(interrupted)
    assert 2 <= len(partial) < len(results_of(reference))
    assert run_script(interrupted).wait(timeout=300) == 0
    assert results_of(interrupted) == results_of(reference)
    assert not list(interrupted.rglob("*.tmp"))


def test_two_runs_on_one_folder_leave_no_torn_or_mixed_record(tmp_path):
    reference = tmp_path / "reference"
    assert run_script(reference).wait(timeout=300) == 0
    shared = tmp_path / "shared"
    procs = [run_script(shared) for _ in range(2)]
    assert [p.wait(timeout=300) for p in procs] == [0, 0]
    assert results_of(shared) == results_of(reference)
    assert not list(shared.rglob("*.tmp"))


def test_a_check_that_finds_a_difference_names_the_versions_not_the_records(tmp_path):
    import numpy

    committed = tmp_path / "data" / "results"
    runner.run_groups([group()], committed, n_jobs=1, progress=False)
    (tmp_path / "data" / "constraints.txt").write_text("# the records' versions\nnumpy==0.0.1\nscipy==99\n")
    report = audit.check([group()], committed, n_jobs=1, scratch=tmp_path / "a", progress=False)
    assert report.ok and not any("versions" in line for line in report.lines())  # said only where records differ
    path = path_of(committed, 2, 0)
    rec = json.loads(path.read_text())
    rec["result"]["draw"] += 1.0
    path.write_text(json.dumps(rec))
    report = audit.check([group()], committed, n_jobs=1, scratch=tmp_path / "b", progress=False)
    (line,) = [line for line in report.lines() if "versions not those" in line]
    assert f"numpy {numpy.__version__} here, 0.0.1 for the records" in line and "scipy" in line
    assert str(tmp_path / "data" / "constraints.txt") in line
    assert "numba" in line and "not in the records' constraints" in line  # a package the file does not pin is named


def test_the_lock_pins_every_package_a_record_depends_on_at_the_running_version():
    # the lock is this venv's (the test command installs with it): every package whose version can move a record
    locked = records.recorded_versions(records.CONSTRAINTS)
    assert set(records.RESULT_PACKAGES) <= set(locked), set(records.RESULT_PACKAGES) - set(locked)
    assert records.version_differences(locked) == []
