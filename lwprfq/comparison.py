"""LWPR beside the cited baselines, and the relevance of each input: tables and figures.

Like :mod:`lwprfq.report`, this only reads records.  Wall times are the
records' ``meta.seconds``: one run from drawing its data to its last
evaluation, on one core of this project's machine.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .experiments.paper import TABLE1_MAX_STEPS
from .report import PAPER_TABLE1, PAPER_TABLE2, VARIANT_NAMES, load_records, markdown, mean_columns, success_columns
from .stats import interval_text, median_interval

METHOD_NAMES = VARIANT_NAMES | {"trees": "Fitted-Q + extra trees (Ernst et al.)", "lspi": "LSPI, RBF features"}


def method_of(record) -> str:
    """``constant_D``/``learning_D``/``online`` for LWPR records, ``trees``/``lspi`` for baselines."""
    s = record["setting"]
    if "method" in s:
        return s["method"]
    if "variant" in s:
        return s["variant"]
    return "learning_D" if "penalty" in s else "constant_D"


def _seconds(records) -> float:
    return float(np.mean([r["meta"]["seconds"] for r in records]))


def _groups(records, key):
    groups = defaultdict(list)
    for r in records:
        groups[(method_of(r), r["setting"][key])].append(r)
    return groups


def _ordered(groups):
    order = list(METHOD_NAMES)
    return sorted(groups.items(), key=lambda kv: (order.index(kv[0][0]), kv[0][1]))


def table1_comparison(records) -> list[dict]:
    """Table I's successes of ten per method and size, with the mean wall time of a run."""
    rows = []
    for (method, size), runs in _ordered(_groups(records, "n_trajectories")):
        won = [r["result"]["iterations"] for r in runs if r["result"]["success"]]
        rows.append({"method": method, "n_trajectories": size, "successes": len(won), "runs": len(runs),
                     "paper": PAPER_TABLE1.get(method, {}).get(size),
                     **success_columns(len(won), len(runs), PAPER_TABLE1.get(method, {}).get(size)),
                     "median_iterations_to_success": float(np.median(won)) if won else None,
                     "seconds_per_run": _seconds(runs)})
    return rows


def mountain_car_comparison(records) -> list[dict]:
    """E[n], success and the Bellman residual per method and size (LWPR: figure 1's d = 25)."""
    records = [r for r in records if r["setting"].get("d", 25.0) == 25.0 and "penalty" not in r["setting"]]
    rows = []
    for (method, size), runs in _ordered(_groups(records, "n_trajectories")):
        res = [r["result"] for r in runs]
        en = np.array([x["E[n]"] for x in res], dtype=float)
        br = np.array([x["bellman_residual"] for x in res])
        rows.append({"method": method, "n_trajectories": size, "runs": len(runs),
                     **mean_columns("E[n]", en, (0, np.inf)),
                     "success": float(np.mean([x["success"] for x in res])),
                     "bellman_residual_median": float(np.median(br)),
                     "bellman_residual_median_95ci": interval_text(*median_interval(br)),
                     "bellman_residual_q25": float(np.quantile(br, 0.25)),
                     "bellman_residual_q75": float(np.quantile(br, 0.75)),
                     "iterations": float(np.mean([x["iterations"] for x in res])),
                     "seconds_per_run": _seconds(runs)})
    return rows


def table2_comparison(records) -> list[dict]:
    """Table II's average balance time per method and number of noise problems."""
    rows = []
    for (method, k), runs in _ordered(_groups(records, "n_noise")):
        lengths = [r["result"]["average_length"] for r in runs]
        rows.append({"method": method, "n_noise": k, **mean_columns("average_length", lengths, (0, TABLE1_MAX_STEPS)),
                     "runs": len(runs),
                     "paper": PAPER_TABLE2.get(k) if method == "constant_D" else None,
                     "seconds_per_run": _seconds(runs)})
    return rows


def plot_mountain_car_comparison(rows, axes=None):
    """E[n] (mean +- sd) and the Bellman residual (median, quartiles) against size, a curve per method."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4))
    for i, method in enumerate(dict.fromkeys(r["method"] for r in rows)):
        sel = sorted((r for r in rows if r["method"] == method), key=lambda r: r["n_trajectories"])
        x = [r["n_trajectories"] for r in sel]
        y, sd = np.array([r["E[n]"] for r in sel]), np.array([r["E[n]_sd"] for r in sel])
        axes[0].plot(x, y, color=f"C{i}", label=METHOD_NAMES[method])
        axes[0].fill_between(x, y - sd, y + sd, color=f"C{i}", alpha=0.15)
        axes[1].plot(x, [r["bellman_residual_median"] for r in sel], color=f"C{i}", label=METHOD_NAMES[method])
        axes[1].fill_between(x, [r["bellman_residual_q25"] for r in sel], [r["bellman_residual_q75"] for r in sel],
                             color=f"C{i}", alpha=0.15)
    axes[0].set(ylabel="E[n] (steps to the goal), mean +- sd", title="E[n]")
    axes[1].set(ylabel="Bellman residual, median and quartiles", yscale="log", title="Bellman residual")
    for ax in axes:
        ax.set(xscale="log", xlabel="training-set size (random trajectories)")
        ax.legend(fontsize=8)
    return axes


# ----------------------------------------------------------------------------
# relevance of the inputs (Table II's LWPR runs)


def relevance_rows(records, which: str = "directions") -> list[dict]:
    """Per number of noise problems, each input's share (see :mod:`lwprfq.relevance`).

    Fields of all actions and runs are pooled, weighted by their data;
    ``relevant`` is the pendulum's two inputs together, ``uniform`` the share
    a field treating all inputs alike would give each.
    """
    rows = []
    ks = sorted({r["setting"]["n_noise"] for r in records})
    for k in ks:
        shares, weights, mean = _pooled([r for r in records if r["setting"]["n_noise"] == k], which)
        row = {"n_noise": k, "of": which, "fields": int(shares.shape[0]), "uniform": 1.0 / shares.shape[1]}
        row |= dict.fromkeys(input_names(2 + max(ks)))  # the same columns for every problem
        row |= {name: float(v) for name, v in zip(input_names(shares.shape[1]), mean)}
        row["relevant"] = float(mean[:2].sum())
        row["fields_mostly_relevant"] = float(np.mean(shares[:, :2].sum(axis=1) > 0.9))
        rows.append(row)
    return rows


def input_names(n_in: int) -> list[str]:
    return ["theta", "theta_dot"] + [f"noise_{i + 1}" for i in range(n_in - 2)]


def _pooled(records, which):
    """All fields of all actions and runs: shares (K, n_in), data (K,), and their data-weighted mean (n_in,)."""
    parts = [(np.asarray(a[which], dtype=float).reshape(-1, 2 + r["setting"]["n_noise"]), np.asarray(a["n_data"], dtype=float))
             for r in records for a in r["result"]["relevance"]]
    shares, weights = np.vstack([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    return shares, weights, weights @ shares / weights.sum()


def plot_relevance(records, which: str = "directions", axes=None, title: str = ""):
    """Left: each input's share (``which``: ``directions`` or ``metric``), per problem; right: its spread over fields."""
    import matplotlib.pyplot as plt

    ks = sorted({r["setting"]["n_noise"] for r in records})
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    width = 0.8 / len(ks)
    for i, k in enumerate(ks):
        shares, weights, mean = _pooled([r for r in records if r["setting"]["n_noise"] == k], which)
        x = np.arange(shares.shape[1]) + (i - (len(ks) - 1) / 2) * width
        axes[0].bar(x, mean, width, color=f"C{i}", label=f"{k} noise problem{'s' if k > 1 else ''}")
        axes[0].hlines(1 / shares.shape[1], x[0] - width / 2, x[-1] + width / 2, color=f"C{i}", ls=":", lw=1)
        axes[1].hist(shares[:, :2].sum(axis=1), bins=np.linspace(0, 1, 41), weights=weights / weights.sum(),
                     histtype="step", color=f"C{i}", lw=1.5, label=f"k = {k}")
    names = input_names(2 + max(ks))
    place = {"directions": "PLS directions", "metric": "metric D"}[which]
    axes[0].set_xticks(np.arange(len(names)), names)
    axes[0].set(ylabel=f"share in the {place}", title=f"{title}each input's weight (dotted: uniform)")
    axes[0].legend(fontsize=8)
    axes[1].set(xlabel=f"share of theta and theta_dot in a field's {place}", ylabel="share of the fields' data",
                title=f"{title}per receptive field", yscale="log")
    axes[1].legend(fontsize=8, loc="upper left")
    return axes


# ----------------------------------------------------------------------------
# paper_figures/ and the README


def comparison_tables(results_dir, records=None) -> dict[str, list[dict]]:
    """Every comparison table whose records exist, by the name its files get in ``paper_figures/``.

    ``records(experiment)`` loads an experiment's records (default: from
    ``results_dir``); pass a cached loader to read each experiment once.
    """
    load = records or (lambda name: load_records(name, results_dir))
    tables = {}
    if load("table1_baselines"):
        tables["table1_baselines"] = table1_comparison(load("table1") + load("table1_baselines"))
    if load("mountain_car_baselines"):
        tables["mountain_car_baselines"] = mountain_car_comparison(load("mountain_car_constant_D")
                                                                   + load("mountain_car_baselines"))
    if load("table2_baselines"):
        tables["table2_baselines"] = table2_comparison(load("table2") + load("table2_baselines"))
    if _with_relevance(load("table2")):
        tables["relevance"] = relevance_rows(load("table2"))
    if load("relevance_learning_D"):
        learnt = load("relevance_learning_D")
        tables["relevance_learning_D"] = relevance_rows(learnt, "directions") + relevance_rows(learnt, "metric")
    return tables


def _with_relevance(records) -> bool:
    return bool(records) and all("relevance" in r["result"] for r in records)


def _cached_loader(results_dir):
    import functools

    return functools.lru_cache(maxsize=None)(lambda name: load_records(name, results_dir))


def write_comparisons(results_dir, save_table, save_figure) -> None:
    """The comparison tables, the baselines' mountain-car figure and the relevance figure."""
    import matplotlib.pyplot as plt

    load = _cached_loader(results_dir)
    tables = comparison_tables(results_dir, load)
    for name, rows in tables.items():
        save_table(name, rows)
    if "mountain_car_baselines" in tables:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        plot_mountain_car_comparison(tables["mountain_car_baselines"], axes)
        save_figure(fig, "mountain_car_baselines")
    if "relevance" in tables:
        learnt = load("relevance_learning_D")
        n_rows = 3 if learnt else 1
        fig, axes = plt.subplots(n_rows, 2, figsize=(12, 4.2 * n_rows), squeeze=False)
        plot_relevance(load("table2"), "directions", axes[0], "constant D: ")
        if learnt:
            plot_relevance(learnt, "directions", axes[1], "learnt D: ")
            plot_relevance(learnt, "metric", axes[2], "learnt D: ")
        save_figure(fig, "relevance")


def readme_lines(results_dir) -> list[str]:
    """README lines for the baselines beside LWPR and the relevance of the inputs."""
    tables = comparison_tables(results_dir, _cached_loader(results_dir))
    parts = []
    if "table1_baselines" in tables:
        parts += ["**Baselines, Table I** (same data as the constant-D runs; seconds per run on one core):", "",
                  markdown(tables["table1_baselines"], ["method", "n_trajectories", "successes", "runs", "success_95ci",
                                                        "median_iterations_to_success", "seconds_per_run"]), ""]
    if "mountain_car_baselines" in tables:
        parts += ["**Baselines, mountain car** (LWPR: constant D, d = 25; same data):", "",
                  markdown(tables["mountain_car_baselines"], ["method", "n_trajectories", "runs", "E[n]", "E[n]_95ci", "success",
                                                              "bellman_residual_median", "iterations",
                                                              "seconds_per_run"], digits=3), "",
                  "![baselines on mountain car](paper_figures/mountain_car_baselines.png)", ""]
    if "table2_baselines" in tables:
        parts += ["**Baselines, Table II** (same data):", "",
                  markdown(tables["table2_baselines"], ["method", "n_noise", "average_length", "average_length_sd",
                                                        "average_length_95ci", "runs", "seconds_per_run"], digits=4), ""]
    if "relevance" in tables:
        parts += ["**Relevance of the inputs** (Table II's LWPR models: share of each input in the PLS directions, "
                  "fields pooled and weighted by their data; `notebooks/03_table2_noisy_pendulum.ipynb`):", "",
                  markdown(tables["relevance"], ["n_noise", "uniform", "theta", "theta_dot", "relevant",
                                                 "fields_mostly_relevant"]), "",
                  "![relevance of the inputs](paper_figures/relevance.png)", ""]
    return parts
