"""The two check tiers, and what the suite no longer recomputes: notebooks against the committed records.

``test_the_check_tier_recomputes_its_records_bit_for_bit`` is the one test
that recomputes committed records: the quick tier (``reproduce --check
--quick``, a few minutes; long runs by their first steps), or every record
with ``LWPRFQ_FULL_CHECK=1`` (about 8 hours on 2 workers), as ``.ci/run``
documents.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from lwprfq.__main__ import CHECKOUT, main
from lwprfq.experiments import EXPERIMENTS, audit, experiment_groups, left_out, runner
from lwprfq.experiments.records import DEFAULT_RESULTS

FULL = os.environ.get("LWPRFQ_FULL_CHECK") == "1"


def test_the_check_tier_recomputes_its_records_bit_for_bit():
    tier = [] if FULL else ["--quick"]
    env = dict(os.environ, LWPRFQ_QUIET="1")
    env.pop("LWPRFQ_REQUIRE_RECORDS", None)
    proc = subprocess.run([sys.executable, "-m", "lwprfq", "reproduce", "--check", *tier, "--results",
                           str(DEFAULT_RESULTS)], capture_output=True, text=True, env=env, cwd=CHECKOUT)
    print(proc.stdout, proc.stderr)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = dict(line.split(": ", 1) for line in proc.stdout.splitlines() if " identical, " in line)
    folders = {g.experiment for g in experiment_groups(list(EXPERIMENTS))}
    assert set(lines) == folders and all(not text.startswith("0 identical") for text in lines.values())
    assert "every record identical" in proc.stdout


def test_the_quick_selection_covers_every_kind_of_run_at_its_cheapest():
    groups = experiment_groups(list(EXPERIMENTS))
    chosen = audit.quick_selection(groups, DEFAULT_RESULTS)
    # a fixed choice: the same in other processes, whose string hashes (and so set orders) differ
    probe = ("from lwprfq.experiments import EXPERIMENTS, audit, experiment_groups\n"
             "from lwprfq.experiments.records import DEFAULT_RESULTS\n"
             "for t in audit.quick_selection(experiment_groups(list(EXPERIMENTS)), DEFAULT_RESULTS): print(repr(t))")
    mine = [repr(t) for t in chosen]
    for hash_seed in ("1", "2"):
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                             env=dict(os.environ, PYTHONHASHSEED=hash_seed)).stdout.splitlines()
        assert out == mine
    seconds = lambda t: json.loads(runner.record_path(DEFAULT_RESULTS, t).read_text())["meta"]["seconds"]  # noqa: E731
    for group in groups:
        present = [t for t in group.tasks() if runner.record_path(DEFAULT_RESULTS, t).exists()]
        kind = lambda t: (tuple(sorted(dict(t.setting))),  # noqa: E731
                          tuple(dict(t.setting).get(k) for k in group.kinds))
        mine = {kind(t): t for t in chosen if t in group.tasks()}
        # every sweep (its set of setting keys) and every value of the kind keys (method, variant, ...)
        assert mine and {kind(t) for t in present} == set(mine), group.experiment
        for t in present:  # nothing of the same kind is cheaper
            assert seconds(t) >= seconds(mine[kind(t)])
    assert {dict(t.setting)["n_noise"] for t in chosen if t.experiment == "table2"} == {1, 2, 3, 4}


def toy_run(setting, rng):
    return {"draw": float(rng.standard_normal()), "x": setting["x"]}


def toy_groups():
    return [runner.Group("toy", toy_run, tuple({"method": m, "x": x} for m in ("a", "b") for x in (1, 2)), 2)]


def test_the_quick_tier_fails_when_a_committed_result_is_altered(tmp_path):
    committed = tmp_path / "committed"
    runner.run_groups(toy_groups(), committed, n_jobs=1, progress=False)
    chosen = audit.quick_selection(toy_groups(), committed)
    assert sorted(dict(t.setting)["method"] for t in chosen) == ["a", "b"]
    ok = audit.check(toy_groups(), committed, n_jobs=1, scratch=tmp_path / "s1", progress=False, quick=True)
    assert ok.ok and ok.identical == {"toy": 2}
    path = runner.record_path(committed, chosen[1])
    record = json.loads(path.read_text())
    record["result"]["draw"] = -record["result"]["draw"]
    path.write_text(json.dumps(record))
    bad = audit.check(toy_groups(), committed, n_jobs=1, scratch=tmp_path / "s2", progress=False, quick=True)
    assert not bad.ok and bad.differ["toy"][0][0] == path and bad.differ["toy"][0][1].startswith("result.draw")


def test_a_check_that_compares_nothing_fails_and_says_so(tmp_path, capsys):
    report = audit.check(toy_groups(), tmp_path / "empty", n_jobs=1, scratch=tmp_path / "s", progress=False)
    assert not report.ok and report.compared == 0
    assert any(line.startswith("nothing compared: no committed record") for line in report.lines())
    (tmp_path / "empty").mkdir()
    assert main(["reproduce", "--check", "table1", "--results", str(tmp_path / "empty")]) == 1
    assert "nothing compared" in capsys.readouterr().out


@pytest.mark.parametrize("argv, says", [
    (["reproduce", "--check", "--sample", "0", "table1"], "--sample 0: give a positive number"),
    (["reproduce", "--check", "--sample", "-3"], "--sample -3"),
    (["reproduce", "--n-jobs", "0"], "--n-jobs 0"),
    (["reproduce", "--quick"], "go with --check"),
    (["reproduce", "--check", "--quick", "--sample", "2"], "two ways"),
    (["reproduce", "--check", "--fresh", "--results", "."], "--check only reads"),
    (["reproduce", "--check", "--results", "/no/such/folder"], "no such folder"),
    (["figures", "--results", "/no/such/folder"], "no such folder"),
    (["reproduce", "table3"], "unknown experiment(s) ['table3']"),
    (["bench", "--seeds", "0"], "--seeds 0"),
    (["reproduce", "--results", "README.md", "table1"], "--results README.md: a file, not a folder"),
    (["reproduce", "--check", "--results", "README.md"], "--results README.md: a file, not a folder"),
    (["figures", "--out", "README.md"], "--out README.md: a file, not a folder"),
    (["reproduce", "--scratch", "x", "table1"], "--scratch goes with --check"),
    (["reproduce", "--check", "--scratch", "README.md"], "--scratch README.md: a file, not a folder"),
    (["reproduce", "--check", "--scratch", "lwprfq"], "--scratch lwprfq: give a new or empty folder"),
    (["bench", "nosuchbench"], "unknown task(s) ['nosuchbench']"),
    (["reproduce", "table1", "--results", ""], "--results '': an empty path"),
    (["figures", "--out", " "], "--out ' ': an empty path"),
    (["reproduce", "table1", "--results", "."], "--results .: that is the checkout itself"),
    (["reproduce", "table1", "--results", "lwprfq/.."], "--results lwprfq/..: that is the checkout itself"),
    (["figures", "--out", "."], "--out .: that is the checkout itself"),
    (["figures", "--out", "data/results/"], "--out data/results/: that is the committed records' folder"),
    (["reproduce", "--check", "--scratch", "data/../data/results"], "that is the committed records' folder"),
])
def test_the_command_line_refuses_nonsense_in_one_line(argv, says, capsys, monkeypatch):
    monkeypatch.chdir(CHECKOUT)
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and says in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def digest(*roots) -> dict:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for root in roots
            for p in ([root] if root.is_file() else sorted(root.rglob("*"))) if p.is_file()}


def test_a_run_on_another_folder_or_some_experiments_leaves_the_repository_alone(tmp_path, monkeypatch, capsys):
    scratch = tmp_path / "results"
    shutil.copytree(DEFAULT_RESULTS / "table1", scratch / "table1")
    before = digest(CHECKOUT / "README.md", CHECKOUT / "paper_figures", DEFAULT_RESULTS)
    assert main(["reproduce", "table1", "--results", str(scratch)]) == 0  # finds every record: computes nothing
    assert (scratch / "paper_figures" / "table1.md").exists() and "updated the results" not in capsys.readouterr().out
    assert main(["figures", "--results", str(scratch)]) == 0
    monkeypatch.delenv("LWPRFQ_RESULTS")  # the committed records themselves, one experiment of them
    assert main(["reproduce", "table1"]) == 0
    assert "figures not written: this run covered some experiments only" in capsys.readouterr().out
    assert digest(CHECKOUT / "README.md", CHECKOUT / "paper_figures", DEFAULT_RESULTS) == before


def test_missing_optional_parts_are_named_with_their_records_and_install(monkeypatch):
    import lwprfq.experiments as experiments
    import lwprfq.fitted_q.baselines

    assert left_out() == []
    monkeypatch.setattr(lwprfq.fitted_q.baselines, "trees_available", lambda: False)
    monkeypatch.setattr(experiments, "find_spec", lambda name: None)
    trees = len(list(DEFAULT_RESULTS.glob("*/*method=trees*/run_*.json")))
    gym = sum(len(list((DEFAULT_RESULTS / name).glob("*/run_*.json"))) for name in ("acrobot", "mountain_car_versions"))
    mujoco = ("robots", "robots_d", "robots_heuristic", "growing", "growing_choices", "growing_heuristic",
              "controllability", "second_robot_probes", "reference_data", "second_robot")
    robots = sum(len(list((DEFAULT_RESULTS / name).glob("*/run_*.json"))) for name in mujoco)
    sklearn_line, gym_line, mujoco_line = left_out()
    assert f"the tree-based baselines, {trees} record(s) (" in sklearn_line and "table1_baselines 30" in sklearn_line
    assert sklearn_line.endswith("pip install scikit-learn")
    assert gym_line.startswith(f"left out: acrobot, mountain_car_versions, {gym} record(s)")
    assert gym_line.endswith("pip install gymnasium")
    assert robots > 0 and mujoco_line == (f"left out: {', '.join(mujoco)}, {robots} record(s), since MuJoCo is not "
                                          'installed: pip install "lwprfq[mujoco]"')
    monkeypatch.setattr(experiments, "find_spec", lambda name: None if name == "mujoco" else object())
    assert left_out()[1:] == [mujoco_line]  # gymnasium without MuJoCo


def test_missing_records_are_refused_by_name_where_they_must_exist(tmp_path, monkeypatch):
    group = runner.Group("toy", toy_run, ({"x": 1},), 2)
    monkeypatch.setenv("LWPRFQ_RESULTS", str(tmp_path))
    monkeypatch.setenv("LWPRFQ_REQUIRE_RECORDS", "1")
    with pytest.raises(runner.MissingRecordsError) as err:
        runner.run_groups([group], n_jobs=1, progress=False)
    assert "2 record(s) missing" in str(err.value) and "toy/x=1/run_001.json" in str(err.value)
    assert f"python -m lwprfq reproduce --results {tmp_path}" in str(err.value)
    assert not list(tmp_path.rglob("*.json"))
    runner.run_groups([group], tmp_path, n_jobs=1, progress=False)  # a folder given explicitly is computed
    assert len(runner.run_groups([group], n_jobs=1, progress=False)) == 2  # and then found


def test_a_notebook_that_needs_a_missing_record_fails_naming_it(tmp_path, monkeypatch):
    results = tmp_path / "results"
    shutil.copytree(DEFAULT_RESULTS / "table1", results / "table1")
    missing = results / "table1" / "n_trajectories=100_variant=online" / "run_007.json"
    missing.unlink()
    monkeypatch.setenv("LWPRFQ_RESULTS", str(results))
    monkeypatch.setenv("LWPRFQ_REQUIRE_RECORDS", "1")
    nb = nbformat.read(CHECKOUT / "notebooks" / "01_table1_inverted_pendulum.ipynb", as_version=4)
    nb.cells = [c for c in nb.cells if c.cell_type == "code"][:1]  # the cell that loads Table I's records
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    with pytest.raises(CellExecutionError) as err:
        client.execute()
    assert "MissingRecordsError" in str(err.value)
    assert "n_trajectories=100_variant=online/run_007.json" in str(err.value)
    assert not missing.exists()  # not silently recomputed


@pytest.mark.parametrize("argv", [["reproduce", "--check", "--quick"], ["figures"]])
def test_without_a_checkout_the_command_line_says_where_the_records_live(argv, tmp_path, monkeypatch, capsys):
    # as installed from a wheel: no data/results beside the package (here: the default folder points nowhere)
    monkeypatch.setenv("LWPRFQ_RESULTS", str(tmp_path / "data" / "results"))
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and len(err.strip().splitlines()) == 1
    assert "checkout" in err and "--results DIR" in err and str(tmp_path) in err


def stepped_run(setting, rng, steps=None):
    """A toy run of five steps, each a draw; with ``steps``, its first steps only (as a growing batch's rounds)."""
    draws = [float(rng.standard_normal()) for _ in range(5 if steps is None else steps)]
    return {"steps": draws} if steps is not None else {"steps": draws, "total": sum(draws)}


def stepped_groups():
    prefix = runner.Prefix(weights=lambda result: [1, 2, 4, 8, 16], part=lambda result, k: result["steps"][:k],
                           min_steps=2)
    return [runner.Group("toy", stepped_run, ({"method": "a"},), 2, prefix=prefix)]


def test_the_quick_tier_checks_a_long_run_by_its_first_steps_and_finds_a_change_there(tmp_path):
    committed = tmp_path / "committed"
    runner.run_groups(stepped_groups(), committed, n_jobs=1, progress=False)
    (task, steps), = audit.quick_plan(stepped_groups(), committed, budget=1e-12).items()
    assert steps[0] == 2  # no step fits the budget: the prefix's least
    assert audit.quick_plan(stepped_groups(), committed) == {task: None}  # all fit the default: whole
    quick = dict(n_jobs=1, progress=False, quick=True, prefix_seconds=1e-12)
    ok = audit.check(stepped_groups(), committed, scratch=tmp_path / "s1", **quick)
    assert ok.ok and ok.prefixes == {"toy": [(2, 5)]}
    assert ok.lines()[0] == "toy: 1 identical, 0 differ (1 by their first steps only: 2 to 2, 40% to 40% of each run's)"
    path = runner.record_path(committed, task)
    original = path.read_text()
    for step, found_by_quick in ((1, True), (2, False)):  # inside the checked prefix, and after it
        record = json.loads(original)
        record["result"]["steps"][step] += 1.0
        path.write_text(json.dumps(record))
        report = audit.check(stepped_groups(), committed, scratch=tmp_path / f"q{step}", **quick)
        assert report.ok is not found_by_quick
        if found_by_quick:
            assert report.differ["toy"] == [(path, report.differ["toy"][0][1])]
            assert report.differ["toy"][0][1].startswith("result[1]: ")
        full = audit.check(stepped_groups(), committed, scratch=tmp_path / f"f{step}", n_jobs=1, progress=False)
        assert not full.ok and full.differ["toy"][0][1].startswith(f"result.steps[{step}]")


def test_a_tampered_growing_batch_record_is_found_by_its_first_rounds(tmp_path):
    from lwprfq.experiments import control

    groups = control.growing.groups(grid={("table1", 0): ("constant_D",)})
    (task, steps), = audit.quick_plan(groups, DEFAULT_RESULTS).items()
    committed = runner.record_path(tmp_path, task)
    committed.parent.mkdir(parents=True)
    record = json.loads(runner.record_path(DEFAULT_RESULTS, task).read_text())
    n_rounds = len(record["result"]["rounds"])
    assert steps is not None and 2 <= steps[0] < n_rounds
    length = record["result"]["rounds"][1]["lengths"][3]
    record["result"]["rounds"][1]["lengths"][3] = length + 1  # the first refit's evaluation, inside the prefix
    committed.write_text(json.dumps(record))
    report = audit.check(groups, tmp_path, n_jobs=1, scratch=tmp_path / "scratch", progress=False, quick=True)
    assert not report.ok
    assert report.differ["growing"] == [(committed, f"result[1].lengths[3]: {length + 1} != {length}")]
    assert report.prefixes == {"growing": [(steps[0], n_rounds)]}
