"""The writer of every file: the tables and figures of ``paper_figures/`` and the README's results.

``python -m lwprfq figures`` calls :func:`write_all` and :func:`update_readme`;
this module gathers the other report modules of :mod:`lwprfq.reporting`.
"""

from __future__ import annotations

import functools
from pathlib import Path

from ..experiments.records import load_records
from . import baselines, control, controllability, paper, relevance, robots, sensitivity
from .beyond import acrobot_rows, mountain_car_versions_rows
from .claims import ledger
from .common import csv_text, markdown, use_style
from .controllability import write_second_robot


def cached_loader(results_dir):
    """``load(experiment)``: the experiment's records in ``results_dir``, each experiment read once."""
    return functools.lru_cache(maxsize=None)(lambda name: load_records(name, results_dir))


def write_all(results_dir=None, out_dir="paper_figures") -> list[Path]:
    """Rewrite every table (Markdown, CSV) and figure (PNG, PDF) from the records."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    use_style()

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    def save_table(name, rows):
        for suffix, text in ((".md", markdown(rows) + "\n"), (".csv", csv_text(rows))):
            path = out / f"{name}{suffix}"
            path.write_text(text)
            written.append(path)

    def save_figure(fig, name):
        fig.tight_layout()
        for suffix in (".png", ".pdf"):
            path = out / f"{name}{suffix}"
            fig.savefig(path, metadata={"CreationDate": None} if suffix == ".pdf" else None)
            written.append(path)
        plt.close(fig)

    _write_paper_tables(results_dir, save_table, save_figure)
    load = cached_loader(results_dir)
    baselines.write_comparisons(load, save_table, save_figure)
    relevance.write_relevance(load, save_table, save_figure)
    claims = ledger(results_dir)
    if claims:
        save_table("claims", claims)
    _write_sensitivity(results_dir, save_table, save_figure)
    acro, versions = load_records("acrobot", results_dir), load_records("mountain_car_versions", results_dir)
    if acro:
        save_table("acrobot", acrobot_rows(acro))
    if versions:
        save_table("mountain_car_versions", mountain_car_versions_rows(versions))
    robots.write_robots(load, save_table, save_figure)
    control.write_control(load, save_table, save_figure)
    write_second_robot(load, save_table, save_figure)
    _write_mountain_car_figures(results_dir, save_table, save_figure)
    return written


def _write_paper_tables(results_dir, save_table, save_figure) -> None:
    """Tables I and II, and section VI's heuristic: its tables and figure."""
    import matplotlib.pyplot as plt

    t1 = load_records("table1", results_dir)
    if t1:
        save_table("table1", paper.table1_rows(t1))
    t2 = load_records("table2", results_dir)
    if t2:
        save_table("table2", paper.table2_rows(t2))
    heur_mc = (load_records("d_heuristic_mountain_car", results_dir)
               + load_records("d_heuristic_mountain_car_learning", results_dir))
    heur_pend = load_records("d_heuristic_pendulum", results_dir)
    if heur_mc and heur_pend:
        sizes = {r["setting"]["n_trajectories"] for r in heur_mc}
        mc_rows = paper.heuristic_rows(heur_mc, load_records("mountain_car_constant_D", results_dir), sizes)
        pend_rows = paper.heuristic_rows(heur_pend)
        save_table("d_heuristic_mountain_car", mc_rows)
        save_table("d_heuristic_pendulum", pend_rows)
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
        paper.plot_heuristic(mc_rows, pend_rows, axes)
        save_figure(fig, "d_heuristic")


def _write_mountain_car_figures(results_dir, save_table, save_figure) -> None:
    """Figures 1 to 4 of the paper, and the tables of their E[n]."""
    import matplotlib.pyplot as plt

    for name, (experiment, parameter, criterion, title) in paper.FIGURES.items():
        records = load_records(experiment, results_dir)
        if not records:
            continue
        rows = paper.mountain_car_rows(records, parameter)
        if criterion == "E[n]":
            save_table(experiment, rows)
        fig, ax = plt.subplots()
        paper.plot_mountain_car(rows, parameter, criterion, ax, title)
        save_figure(fig, name)


README_START = "<!-- results:start -->"
README_END = "<!-- results:end -->"


def readme_block(results_dir=None) -> str:
    """The README's results section: both tables and the four figures."""
    parts = ["Intervals are 95 %: exact (Clopper-Pearson) for counts of successes, Student's t over runs for "
             "means (cut at the range a mean can take), a percentile bootstrap for medians; `fisher_p` is the "
             "two-sided Fisher exact test of our count against the paper's (`lwprfq.reporting.stats`).", ""]
    claims = ledger(results_dir)
    if claims:
        parts += ["**The claims ledger** (`paper_figures/claims.md`): each claim of the paper, our number with its "
                  "95 % interval, and a verdict by the rule its condition states (`lwprfq.reporting.claims`):", "",
                  markdown(claims, ["claim", "section", "paper", "ours (95 % interval)", "verdict", "condition"]), ""]
    t1 = load_records("table1", results_dir)
    if t1:
        parts += ["**Table I** (inverted pendulum; successful runs of ten; `paper` is the paper's number):", "",
                  markdown(paper.table1_rows(t1), ["variant", "n_trajectories", "successes", "runs", "success_95ci",
                                                   "paper", "fisher_p", "median_iterations_to_success"]), ""]
    t2 = load_records("table2", results_dir)
    if t2:
        parts += ["**Table II** (pendulum with k noise problems; average balance time of 3000):", "",
                  markdown(paper.table2_rows(t2), ["n_noise", "average_length", "average_length_sd",
                                                   "average_length_95ci", "runs", "paper", "rfs_per_action"], digits=4),
                  ""]
    load = cached_loader(results_dir)
    parts += baselines.readme_lines(load) + relevance.readme_lines(load)
    parts += _sensitivity_lines(results_dir) + _beyond_lines(results_dir) + robots.readme_lines(load)
    parts += control.readme_lines(load) + controllability.readme_lines(load)
    figs = [f"![{title}](paper_figures/{name}.png)" for name, (_, _, _, title) in paper.FIGURES.items()
            if load_records(paper.FIGURES[name][0], results_dir)]
    if load_records("d_heuristic_pendulum", results_dir):
        figs.append("![D-initialisation heuristic](paper_figures/d_heuristic.png)")
    if figs:
        parts += ["**Figures 1 to 4** (mountain car; E[n] with the share of successful starts in "
                  "`notebooks/02_mountain_car_figures.ipynb`) and the D-initialisation heuristic of "
                  "section VI (`notebooks/04_d_initialisation_heuristic.ipynb`):", "", " ".join(figs), ""]
    return "\n".join(parts)


def update_readme(path="README.md", results_dir=None) -> bool:
    """Replace the README's block between the results markers; False if it has none."""
    path = Path(path)
    if not path.exists():
        return False
    text = path.read_text()
    if README_START not in text or README_END not in text:
        return False
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    path.write_text(head + README_START + "\n" + readme_block(results_dir) + README_END + tail)
    return True


def _sensitivity_lines(results_dir) -> list[str]:
    """README lines for notebook 05: Table I's best d, the 200-iteration curves, Table II against d."""
    load = lambda name: load_records(name, results_dir)  # noqa: E731
    parts = []
    sweep, t1 = [r for r in load("sensitivity_table1_d") if "penalty" not in r["setting"]], load("table1")
    if sweep and t1:
        parts += ["**Table I against d** (`notebooks/05_sensitivity.ipynb`; successes of 30 over the three sizes; "
                  "`d_as_paper`: the d at which no size differs from the paper's count, Fisher exact test):", "",
                  markdown(sensitivity.best_d(sensitivity.table1_by_d(sweep, t1))), ""]
    curves = load("sensitivity_convergence")
    if curves:
        parts += ["**200 iterations without stopping** (Table I's data; runs that reach 3000 steps, and those that "
                  "lose it by the 200th iteration, with its exact interval):", "",
                  markdown(sensitivity.convergence_rows(curves), ["variant", "n_trajectories", "runs", "reached_goal",
                                                      "median_first_iteration", "lost_it_by_the_end", "lost_95ci"]), ""]
    t2s, t2 = load("sensitivity_table2"), load("table2")
    if t2s and t2:
        parts += ["**Table II against d and the data** (4 runs each):", "",
                  markdown(sensitivity.table2_sensitivity_rows(t2s, t2),
                           ["n_noise", "d", "n_trajectories", "average_length", "average_length_95ci",
                            "rfs_per_action"], digits=4), ""]
    return parts


def _beyond_lines(results_dir) -> list[str]:
    """README lines for notebook 06: Acrobot-v1, and the two mountain cars."""
    parts = []
    acro = load_records("acrobot", results_dir)
    if acro:
        parts += ["**Gymnasium's Acrobot-v1** (`notebooks/06_beyond_the_paper.ipynb`; random episodes from its reset; "
                  "`goals_in_data` per run decides the outcome, `v_min`/`v_max` against the possible [-100, 0]):", "",
                  markdown(acrobot_rows(acro), ["method", "n_trajectories", "runs", "mean_return", "mean_return_95ci",
                                                "success_per_run", "goals_in_data", "v_min", "v_max"]), ""]
    versions = load_records("mountain_car_versions", results_dir)
    if versions:
        parts += ["**The paper's mountain car and gymnasium's MountainCar-v0** (constant D, 100 random episodes):", "",
                  markdown(mountain_car_versions_rows(versions), ["version", "time_limit", "goals_in_data", "success",
                                                                  "success_95ci", "mean_length"]), ""]
    return parts


def _write_sensitivity(results_dir, save_table, save_figure) -> None:
    """Notebook 05's tables and figures."""
    import matplotlib.pyplot as plt

    load = lambda name: load_records(name, results_dir)  # noqa: E731
    t1, sweep = load("table1"), load("sensitivity_table1_d")
    if t1 and sweep:
        rows = sensitivity.table1_by_d([r for r in sweep if "penalty" not in r["setting"]], t1)
        save_table("sensitivity_table1_d", rows)
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
        sensitivity.plot_table1_by_d(rows, axes)
        save_figure(fig, "sensitivity_table1_d")
    for name, rows_of, plot in (("sensitivity_convergence", sensitivity.convergence_rows, sensitivity.plot_convergence),
                                ("sensitivity_bellman", sensitivity.bellman_rows, sensitivity.plot_bellman)):
        records = load(name)
        if records:
            save_table(name, rows_of(records))
            fig, ax = plt.subplots(figsize=(8, 4.2))
            plot(records, ax)
            save_figure(fig, name)
    t2s, t2 = load("sensitivity_table2"), load("table2")
    if t2s and t2:
        save_table("sensitivity_table2", sensitivity.table2_sensitivity_rows(t2s, t2))
