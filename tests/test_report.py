"""Tables and figures are rebuilt from records alone."""

from __future__ import annotations

import json

from lwprfq import reporting as report
from lwprfq.__main__ import main
from lwprfq.experiments.records import load_records
from lwprfq.reporting import files as figures


def write(root, experiment, setting, run, result):
    key = "_".join(f"{k}={v}" for k, v in sorted(setting.items()))
    path = root / experiment / key / f"run_{run:03d}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"experiment": experiment, "setting": setting, "run": run,
                                "seed": {"entropy": 0, "spawn_key": [0, 0, run]}, "result": result,
                                "meta": {"seconds": 1.0}}))


def fake_records(root):
    for v in ("constant_D", "online"):
        for n in (50, 200):
            for r in range(3):
                write(root, "table1", {"variant": v, "n_trajectories": n}, r,
                      {"success": r < 2, "iterations": 4 + r, "n_transitions": 9 * n})
    for d in (1.0, 5.0):
        for n in (10, 100):
            for r in range(2):
                write(root, "mountain_car_constant_D", {"d": d, "n_trajectories": n}, r,
                      {"E[n]": 50.0 + r, "success": 0.9, "bellman_residual": 1e-4, "bellman_residual_zero_q": 1e-2})


def test_tables_summarise_the_records(tmp_path):
    fake_records(tmp_path)
    rows = report.table1_rows(load_records("table1", tmp_path))
    assert [(r["variant"], r["n_trajectories"], r["successes"], r["runs"], r["paper"]) for r in rows] == [
        ("constant_D", 50, 2, 3, 0), ("constant_D", 200, 2, 3, 6), ("online", 50, 2, 3, 2), ("online", 200, 2, 3, 9)]
    mc = report.mountain_car_rows(load_records("mountain_car_constant_D", tmp_path), "d")
    assert mc[0]["E[n]"] == 50.5 and mc[0]["E[n]_sd"] == 0.5 and len(mc) == 4
    text = report.markdown(rows)
    assert text.splitlines()[0].startswith("| variant | n_trajectories") and "| online | 200 | 2 | 3 | 9 |" in text


def test_figures_command_writes_every_available_output(tmp_path):
    fake_records(tmp_path / "results")
    out = tmp_path / "figs"
    assert main(["figures", "--results", str(tmp_path / "results"), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["claims.csv", "claims.md", "figure1.pdf", "figure1.png", "figure3.pdf", "figure3.png",
                     "mountain_car_constant_D.csv", "mountain_car_constant_D.md", "table1.csv", "table1.md"]
    assert (out / "table1.csv").read_text().startswith("variant,n_trajectories,successes")


def test_readme_results_block_is_rewritten(tmp_path):
    fake_records(tmp_path / "results")
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- results:start -->\nold numbers\n<!-- results:end -->\noutro\n")
    assert figures.update_readme(readme, tmp_path / "results")
    text = readme.read_text()
    assert "old numbers" not in text and "| constant_D | 50 | 2 | 3 | [0.0943, 0.992] | 0 | 0.0385 |" in text
    assert text.startswith("intro\n") and text.endswith("outro\n") and "figure1.png" in text
    assert not figures.update_readme(tmp_path / "missing.md", tmp_path / "results")


def test_heuristic_rows_put_the_grid_beside_the_heuristic(tmp_path):
    for r in range(2):
        write(tmp_path, "d_heuristic_pendulum", {"problem": "pendulum", "method": "local", "factor": 1.5,
                                                 "n_trajectories": 200}, r, {"success": True, "n_rfs": [5, 5, 5]})
        for d in (5.0, 25.0):
            write(tmp_path, "d_heuristic_pendulum", {"problem": "pendulum", "method": "grid", "d": d,
                                                     "n_trajectories": 200}, r, {"success": r == 0, "n_rfs": [3, 3, 3]})
    rows = report.heuristic_rows(load_records("d_heuristic_pendulum", tmp_path))
    assert [(r["method"], r["successes"]) for r in rows] == [("grid d = 5", 1), ("grid d = 25", 1), ("local (x1.5)", 2)]


def test_markdown_shows_every_column_of_rows_that_differ():
    text = report.markdown([{"a": 1, "b": 2.5}, {"a": 3, "c": "x"}])
    assert text.splitlines()[0] == "| a | b | c |" and "| 3 | - | x |" in text


def test_the_published_outputs_are_what_the_committed_records_give(tmp_path):
    """paper_figures/ (tables, the claims ledger, figures) and the README's results block, regenerated from the
    committed records into a scratch folder, are the committed bytes: a change to reporting/ or claims.py that moves
    a published number fails here until `python -m lwprfq figures` has rewritten them."""
    from lwprfq.__main__ import CHECKOUT
    from lwprfq.experiments.records import DEFAULT_RESULTS

    written = figures.write_all(DEFAULT_RESULTS, tmp_path / "figures")
    committed = sorted(p.name for p in (CHECKOUT / "paper_figures").iterdir())
    assert sorted(p.name for p in written) == committed
    stale = [p.name for p in written if p.read_bytes() != (CHECKOUT / "paper_figures" / p.name).read_bytes()]
    assert not stale, f"paper_figures/ is stale: {stale}; `python -m lwprfq figures` rewrites it"
    readme = tmp_path / "README.md"
    readme.write_text((CHECKOUT / "README.md").read_text())
    assert figures.update_readme(readme, DEFAULT_RESULTS)
    assert readme.read_text() == (CHECKOUT / "README.md").read_text(), "the README's results block is stale"
