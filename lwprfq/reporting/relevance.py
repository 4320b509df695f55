"""The relevance of each input to Table II's LWPR models (notebook 03), from their records.

Each record of ``table2`` and ``relevance_learning_D`` carries, per action
and field, the share of each input in the field's PLS directions (and, for
learnt metrics, in its metric D): see :mod:`lwprfq.lwpr.relevance`.
"""

from __future__ import annotations

import numpy as np

from .common import markdown


def relevance_rows(records, which: str = "directions") -> list[dict]:
    """Per number of noise problems, each input's share (see :mod:`lwprfq.lwpr.relevance`).

    Fields of all actions and runs are pooled, weighted by their data;
    ``relevant`` is the pendulum's two inputs together, ``uniform`` the share
    a field treating all inputs alike would give each.
    """
    rows = []
    ks = sorted({r["setting"]["n_noise"] for r in records})
    for k in ks:
        shares, weights, mean = pooled([r for r in records if r["setting"]["n_noise"] == k], which)
        row = {"n_noise": k, "of": which, "fields": int(shares.shape[0]), "uniform": 1.0 / shares.shape[1]}
        row |= dict.fromkeys(input_names(2 + max(ks)))  # the same columns for every problem
        row |= {name: float(v) for name, v in zip(input_names(shares.shape[1]), mean)}
        row["relevant"] = float(mean[:2].sum())
        row["fields_mostly_relevant"] = float(np.mean(shares[:, :2].sum(axis=1) > 0.9))
        rows.append(row)
    return rows


def input_names(n_in: int) -> list[str]:
    """The names of the noisy pendulum's inputs: ``theta``, ``theta_dot``, then ``noise_1``, ``noise_2``, ...."""
    return ["theta", "theta_dot"] + [f"noise_{i + 1}" for i in range(n_in - 2)]


def pooled(records, which: str = "directions"):
    """All fields of all actions and runs: shares (K, n_in), data (K,), and their data-weighted mean (n_in,)."""
    parts = [(np.asarray(a[which], dtype=float).reshape(-1, _n_inputs(r)),
              np.asarray(a["n_data"], dtype=float)) for r in records for a in r["result"]["relevance"]]
    shares, weights = np.vstack([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    return shares, weights, weights @ shares / weights.sum()


def _n_inputs(record) -> int:
    """The inputs of a record's models: the robots' records say so; Table II's have the pendulum's 2 and the noise."""
    return record["result"].get("n_inputs", 2 + record["setting"]["n_noise"])


def plot_relevance(records, which: str = "directions", axes=None, title: str = ""):
    """Left: each input's share (``which``: ``directions`` or ``metric``) per problem; right: its spread over fields."""
    import matplotlib.pyplot as plt

    ks = sorted({r["setting"]["n_noise"] for r in records})
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    width = 0.8 / len(ks)
    for i, k in enumerate(ks):
        shares, weights, mean = pooled([r for r in records if r["setting"]["n_noise"] == k], which)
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


def with_relevance(records) -> bool:
    """Whether every record carries the relevance of its fields (Table II's records do)."""
    return bool(records) and all("relevance" in r["result"] for r in records)


def relevance_tables(load) -> dict[str, list[dict]]:
    """The relevance tables whose records exist, by the name of their files; ``load(experiment)`` gives records."""
    tables = {}
    if with_relevance(load("table2")):
        tables["relevance"] = relevance_rows(load("table2"))
    if load("relevance_learning_D"):
        learnt = load("relevance_learning_D")
        tables["relevance_learning_D"] = relevance_rows(learnt, "directions") + relevance_rows(learnt, "metric")
    return tables


def write_relevance(load, save_table, save_figure) -> None:
    """The relevance tables and the figure of the inputs' shares."""
    import matplotlib.pyplot as plt

    tables = relevance_tables(load)
    for name, rows in tables.items():
        save_table(name, rows)
    if "relevance" in tables:
        learnt = load("relevance_learning_D")
        n_rows = 3 if learnt else 1
        fig, axes = plt.subplots(n_rows, 2, figsize=(12, 4.2 * n_rows), squeeze=False)
        plot_relevance(load("table2"), "directions", axes[0], "constant D: ")
        if learnt:
            plot_relevance(learnt, "directions", axes[1], "learnt D: ")
            plot_relevance(learnt, "metric", axes[2], "learnt D: ")
        save_figure(fig, "relevance")


def readme_lines(load) -> list[str]:
    """README lines for the relevance of the inputs."""
    tables = relevance_tables(load)
    if "relevance" not in tables:
        return []
    return ["**Relevance of the inputs** (Table II's LWPR models: share of each input in the PLS directions, "
            "fields pooled and weighted by their data; `notebooks/03_table2_noisy_pendulum.ipynb`):", "",
            markdown(tables["relevance"], ["n_noise", "uniform", "theta", "theta_dot", "relevant",
                                           "fields_mostly_relevant"]), "",
            "![relevance of the inputs](paper_figures/relevance.png)", ""]
