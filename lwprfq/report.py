"""Tables and figures of the paper, from the experiments' records.

Nothing here computes an experiment: everything reads the records under the
results folder (see :mod:`lwprfq.experiments.runner`), so regenerating
``paper_figures/`` takes seconds.  One matplotlib style for every figure is
set by :func:`style`.
"""

from __future__ import annotations

import csv
import io
import re
from collections import defaultdict

import numpy as np

from .experiments.paper import TABLE1_MAX_STEPS
from .experiments.records import load_records  # noqa: F401  (the records the tables read)
from .stats import fisher_p, interval_text, mean_interval, median_interval, number_text, proportion_interval

#: The paper's published numbers, for the columns beside ours.
PAPER_TABLE1 = {
    "constant_D": {50: 0, 100: 0, 200: 6},
    "learning_D": {50: 0, 100: 2, 200: 5},
    "online": {50: 2, 100: 5, 200: 9},
}
PAPER_TABLE2 = {3: 1791, 4: 1757}
PAPER_FIGURES = {
    "E[n]": "40 to 60 steps (constant D); unstable with learnt D",
    "bellman_residual": "around 1e-6 (constant D); unstable with learnt D",
}
VARIANT_NAMES = {"constant_D": "LWPR + Fitted-Q, constant D", "learning_D": "LWPR + Fitted-Q, D learning", "online": "Online version"}

STYLE = {
    "figure.figsize": (6.0, 4.0),
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.frameon": False,
    "lines.marker": "o",
    "lines.markersize": 4,
}


def use_style() -> None:
    """Switch matplotlib to the project's one style (notebooks call this first).

    It updates the global parameters rather than using ``rc_context``, whose
    exit also restores the backend and stops Jupyter showing later figures.
    """
    import matplotlib

    matplotlib.rcParams.update(STYLE)


# ----------------------------------------------------------------------------
# tables


def table1_rows(records) -> list[dict]:
    """Successes out of runs, per variant and training-set size, beside the paper's."""
    groups = defaultdict(list)
    for r in records:
        groups[(r["setting"]["variant"], r["setting"]["n_trajectories"])].append(r["result"])
    rows = []
    for variant in PAPER_TABLE1:
        for size in sorted({s for v, s in groups if v == variant}):
            runs = groups[(variant, size)]
            won = [x for x in runs if x["success"]]
            rows.append({
                "variant": variant,
                "n_trajectories": size,
                "successes": len(won),
                "runs": len(runs),
                "paper": PAPER_TABLE1[variant].get(size),
                **success_columns(len(won), len(runs), PAPER_TABLE1[variant].get(size)),
                "median_iterations_to_success": float(np.median([x["iterations"] for x in won])) if won else None,
                "mean_transitions": float(np.mean([x["n_transitions"] for x in runs])),
            })
    return rows


def success_columns(successes: int, runs: int, paper: int | None, paper_runs: int = 10) -> dict:
    """The exact 95 % interval of the success probability and, beside a paper's count, Fisher's p."""
    out = {"success_95ci": interval_text(*proportion_interval(successes, runs))}
    if paper is not None:
        out["fisher_p"] = fisher_p(successes, runs, paper, paper_runs)
    return out


def mean_columns(name: str, values, bounds=None) -> dict:
    """Mean and standard deviation of ``values`` over runs; with ``bounds``, the t interval too.

    The columns are ``name``, ``name_sd`` and ``name_95ci``; ``bounds`` is the
    range the mean can take (see :func:`lwprfq.stats.mean_interval`).
    """
    x = np.asarray(values, dtype=float)
    ok = x[np.isfinite(x)]
    out = {name: float(ok.mean()) if ok.size else float("nan"), name + "_sd": float(ok.std()) if ok.size else float("nan")}
    if bounds is not None:
        out[name + "_95ci"] = interval_text(*mean_interval(ok, bounds=bounds))
    return out


def table2_rows(records) -> list[dict]:
    """Table II's average balance time per number of noise problems: mean, sd, t interval, paper."""
    groups = defaultdict(list)
    for r in records:
        groups[r["setting"]["n_noise"]].append(r["result"])
    return [
        {
            "n_noise": k,
            **mean_columns("average_length", [x["average_length"] for x in groups[k]], (0, TABLE1_MAX_STEPS)),
            "runs": len(groups[k]),
            "paper": PAPER_TABLE2.get(k),
            "rfs_per_action": float(np.mean([np.mean(x["n_rfs"]) for x in groups[k]])),
        }
        for k in sorted(groups)
    ]


def mountain_car_rows(records, parameter: str) -> list[dict]:
    """Mean and spread of E[n], success and Bellman residual per (parameter, size)."""
    groups = defaultdict(list)
    for r in records:
        groups[(r["setting"][parameter], r["setting"]["n_trajectories"])].append(r["result"])
    rows = []
    for (value, size), runs in sorted(groups.items()):
        en = np.array([x["E[n]"] for x in runs], dtype=float)
        row = {parameter: value, "n_trajectories": size, "runs": len(runs)}
        for name, arr, bounds in (
            ("E[n]", en, (0, np.inf)),
            ("success", np.array([x["success"] for x in runs]), (0, 1)),
            ("bellman_residual", np.array([x["bellman_residual"] for x in runs]), None),
            ("bellman_residual_zero_q", np.array([x["bellman_residual_zero_q"] for x in runs]), None),
        ):
            row |= mean_columns(name, arr, bounds)
            if name == "bellman_residual":  # heavy-tailed: the interval is its median's
                ok = arr[np.isfinite(arr)]
                row[name + "_median"] = float(np.median(ok)) if ok.size else float("nan")
                row[name + "_median_95ci"] = interval_text(*median_interval(ok))
                row[name + "_q25"] = float(np.quantile(ok, 0.25)) if ok.size else float("nan")
                row[name + "_q75"] = float(np.quantile(ok, 0.75)) if ok.size else float("nan")
                # a residual above 1 means Q left the range of the returns (|Q| <= 1)
                row["diverged"] = int(np.sum(arr > 1.0))
        rows.append(row)
    return rows


def heuristic_label(setting: dict) -> str:
    """How a run of the heuristic experiment (or of the d grid) initialised D."""
    method = setting.get("method", "grid")
    if method == "grid":
        return f"grid d = {setting['d']:g}"
    if method == "learning_local_nearest":
        return f"learning D, local -> nearest (x{setting['factor']:g})"
    return f"{method} (x{setting['factor']:g})"


def heuristic_rows(records, grid_records=(), sizes=None) -> list[dict]:
    """The heuristic beside the constant-d grid, per method and training-set size.

    Mountain-car records give E[n], success and the Bellman residual;
    pendulum records the successes of ten (Table I's test).
    """
    groups = defaultdict(list)
    for r in list(grid_records) + list(records):
        size = r["setting"]["n_trajectories"]
        if sizes is None or size in sizes:
            groups[(heuristic_label(r["setting"]), size)].append(r["result"])
    rows = []
    for (label, size), runs in groups.items():
        row = {"method": label, "n_trajectories": size, "runs": len(runs),
               "rfs_per_action": float(np.mean([np.mean(x["n_rfs"]) for x in runs]))}
        if "E[n]" in runs[0]:
            en = np.array([x["E[n]"] for x in runs], dtype=float)
            row["E[n]"] = float(np.nanmean(en)) if np.isfinite(en).any() else float("nan")
            row["E[n]_95ci"] = interval_text(*mean_interval(en, bounds=(0, np.inf)))
            success = [x["success"] for x in runs]
            row["success"] = float(np.mean(success))
            row["success_95ci"] = interval_text(*mean_interval(success, bounds=(0, 1)))
            row["bellman_residual_median"] = float(np.median([x["bellman_residual"] for x in runs]))
        else:
            row["successes"] = sum(x["success"] for x in runs)
            row["success_95ci"] = interval_text(*proportion_interval(row["successes"], len(runs)))
        rows.append(row)
    order = {"grid": 0, "global": 1, "local": 2, "learning": 3}

    def value(label):  # d or factor, for a numeric order within a method
        numbers = re.findall(r"[0-9.]+(?:e-?[0-9]+)?", label)
        return float(numbers[-1]) if numbers else 0.0

    return sorted(rows, key=lambda r: (r["n_trajectories"], order[r["method"].split()[0]], value(r["method"])))


def plot_heuristic(mc_rows, pend_rows, axes=None):
    """Success of each initialisation: mountain car (share of starts) and pendulum (runs of 10)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    sizes = sorted({r["n_trajectories"] for r in mc_rows})
    labels = list(dict.fromkeys(r["method"] for r in mc_rows))
    width = 0.8 / len(sizes)
    for i, size in enumerate(sizes):
        by = {r["method"]: r for r in mc_rows if r["n_trajectories"] == size}
        x = np.arange(len(labels)) + (i - (len(sizes) - 1) / 2) * width
        axes[0].bar(x, [by[m]["success"] if m in by else np.nan for m in labels], width, label=f"{size} trajectories")
    axes[0].set_xticks(np.arange(len(labels)), labels, rotation=40, ha="right")
    axes[0].set(ylabel="share of starts reaching the goal", title="mountain car", ylim=(0, 1.05))
    axes[0].legend()
    plabels = [r["method"] for r in pend_rows]
    axes[1].bar(np.arange(len(plabels)), [r["successes"] for r in pend_rows], 0.6, color="C2")
    axes[1].set_xticks(np.arange(len(plabels)), plabels, rotation=40, ha="right")
    axes[1].set(ylabel="successful runs of 10", title=f"pendulum, {pend_rows[0]['n_trajectories']} trajectories", ylim=(0, 10.5))
    return axes


def markdown(rows: list[dict], columns: list[str] | None = None, digits: int = 3) -> str:
    """A Markdown table of rows (dicts), numbers rounded to ``digits`` significant figures."""
    if not rows:
        return "(no records)"
    columns = columns or list(dict.fromkeys(k for r in rows for k in r))  # rows may differ in their keys

    def cell(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return number_text(v, digits)
        return str(v)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def csv_text(rows: list[dict]) -> str:
    if not rows:
        return ""
    buf = io.StringIO()
    columns = list(dict.fromkeys(k for r in rows for k in r))  # rows may differ, e.g. in their inputs
    writer = csv.DictWriter(buf, fieldnames=columns, restval="")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


# ----------------------------------------------------------------------------
# figures


def plot_mountain_car(rows: list[dict], parameter: str, criterion: str, ax=None, label=None):
    """One of figures 1 to 4: a criterion against training-set size, a curve per parameter value."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    symbol = {"d": "d", "penalty": "P"}[parameter]
    robust = criterion == "bellman_residual"
    for value in sorted({r[parameter] for r in rows}):
        sel = sorted((r for r in rows if r[parameter] == value), key=lambda r: r["n_trajectories"])
        x = [r["n_trajectories"] for r in sel]
        if robust:
            # a few runs diverge by tens of orders of magnitude: median and quartiles
            y = np.array([r[criterion + "_median"] for r in sel])
            lo = np.array([r[criterion + "_q25"] for r in sel])
            hi = np.array([r[criterion + "_q75"] for r in sel])
        else:
            y = np.array([r[criterion] for r in sel])
            sd = np.array([r[criterion + "_sd"] for r in sel])
            lo, hi = y - sd, y + sd
        ax.plot(x, y, label=f"{symbol} = {value:g}")
        ax.fill_between(x, lo, hi, alpha=0.15)
    if robust:
        sizes = sorted({r["n_trajectories"] for r in rows})
        zero = [np.mean([r["bellman_residual_zero_q"] for r in rows if r["n_trajectories"] == n]) for n in sizes]
        ax.plot(sizes, zero, color="grey", ls="--", marker="", label="Q = 0 (mean)")
        ax.set_yscale("log")
    ax.set_xscale("log")
    ax.set_xlabel("training-set size (random trajectories)")
    ax.set_ylabel({"E[n]": "E[n] (steps to the goal), mean +- sd",
                   "bellman_residual": "Bellman residual, median and quartiles"}[criterion])
    ax.set_title(label or "")
    ax.legend()
    return ax


def rf_ellipse(center, D, w: float = 0.1, n: int = 100) -> np.ndarray:
    """Points (n, 2) of the contour where a 2-D receptive field's activation is ``w``."""
    radius = np.sqrt(-2.0 * np.log(w))
    vals, vecs = np.linalg.eigh(np.asarray(D)[:2, :2])
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return (vecs @ (circle * (radius / np.sqrt(vals))[:, None])).T + np.asarray(center)[:2]


def plot_receptive_fields(model, ax=None, w: float = 0.1, output: int = 0, **line):
    """Draw each receptive field of a 2-D LWPR model as its activation-``w`` ellipse."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    rfs = model.receptive_fields(output)
    opts = {"color": "C3", "lw": 0.8, "marker": ""} | line
    for c, D in zip(rfs.center, rfs.D):
        pts = rf_ellipse(c, D, w)
        ax.plot(pts[:, 0], pts[:, 1], **opts)
    ax.plot(rfs.center[:, 0], rfs.center[:, 1], "+", color=opts["color"], ms=5, lw=0)
    ax.set_aspect("equal")
    return ax


FIGURES = {
    "figure1": ("mountain_car_constant_D", "d", "E[n]", "Fig. 1 - constant D: E[n]"),
    "figure2": ("mountain_car_learning_D", "penalty", "E[n]", "Fig. 2 - learning D: E[n]"),
    "figure3": ("mountain_car_constant_D", "d", "bellman_residual", "Fig. 3 - constant D: Bellman residual"),
    "figure4": ("mountain_car_learning_D", "penalty", "bellman_residual", "Fig. 4 - learning D: Bellman residual"),
}
