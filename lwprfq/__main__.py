"""Command line of lwprfq.

``python -m lwprfq bench``               LWPR and Fitted-Q benchmarks
``python -m lwprfq reproduce``           compute the records not yet on disk, then the figures
``python -m lwprfq reproduce --check``   recompute committed records elsewhere and compare
``python -m lwprfq figures``             rewrite paper_figures/ from the records (seconds)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command == "bench":
        return _bench(args)
    from .experiments import EXPERIMENTS
    from .experiments.records import RecordError

    if args.command == "reproduce":
        names = args.experiments or list(EXPERIMENTS)
        unknown = set(names) - set(EXPERIMENTS)
        if unknown:
            parser.error(f"unknown experiment(s) {sorted(unknown)}; choose from {sorted(EXPERIMENTS)}")
        if args.sample is not None and not args.check:
            parser.error("--sample goes with --check")
        if args.check:
            return _check(names, args)
        if args.fresh:
            _require_fresh_folder(parser, args.results)
        print(_reproduce(names, args.n_jobs, args.results, args.recompute_stale), flush=True)
    try:
        return _figures(EXPERIMENTS, args.results, args.out)
    except RecordError as err:
        print(f"figures not written: {err}", file=sys.stderr)
        return 1


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m lwprfq", description="Fitted-Q iteration with LWPR")
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench", help="LWPR accuracy and throughput, Fitted-Q timings")
    bench.add_argument("tasks", nargs="*", help="LWPR tasks, fitted_q, learning_d, trees or trees_iterations "
                       "(default: all but trees_iterations, which runs minutes of Fitted-Q)")
    bench.add_argument("--seeds", type=int, default=5, help="number of seeds (default 5)")
    for name, text in (("reproduce", "compute the records not yet on disk (or check them), then write the figures"),
                       ("figures", "write tables and figures from the records")):
        p = sub.add_parser(name, help=text)
        p.add_argument("--results", default=None, help="records folder (default data/results)")
        p.add_argument("--out", default="paper_figures", help="output folder (default paper_figures)")
        if name == "reproduce":
            p.add_argument("experiments", nargs="*", help="experiments to run (default: all)")
            p.add_argument("--n-jobs", type=int, default=2, help="joblib workers (default 2)")
            p.add_argument("--check", action="store_true", help="recompute the records into a scratch folder and "
                           "compare them with those in --results; exit 1 if any differ")
            p.add_argument("--sample", type=int, default=None, metavar="K",
                           help="with --check: K records per experiment, a seeded choice")
            p.add_argument("--fresh", action="store_true", help="recompute everything into --results, which must be "
                           "a new or empty folder other than the committed records'")
            p.add_argument("--recompute-stale", action="store_true", help="recompute the records made under other "
                           "protocol constants (the old ones are kept beside, renamed *.stale)")
    return parser


def _bench(args) -> int:
    from . import bench as b

    others = ("fitted_q", "learning_d", "trees", "trees_iterations")
    lwpr_tasks = [t for t in args.tasks if t not in others]
    if lwpr_tasks or not args.tasks:
        print(b.format_results(b.run(lwpr_tasks, range(args.seeds))))
    if "fitted_q" in args.tasks or not args.tasks:
        print(b.format_fitted_q(b.fitted_q_benchmark()))
    if "learning_d" in args.tasks or not args.tasks:
        print(b.format_learning_d(b.learning_d_benchmark()))
    if "trees" in args.tasks or not args.tasks:
        print(b.format_trees(b.trees_benchmark()))
    if "trees_iterations" in args.tasks:
        from .report import markdown

        print(markdown(b.trees_iterations(), digits=3))
    return 0


def _require_fresh_folder(parser, results) -> None:
    from .experiments.records import DEFAULT_RESULTS

    if results is None or Path(results).resolve() == DEFAULT_RESULTS.resolve():
        parser.error("--fresh needs --results naming a folder other than the committed records' (data/results)")
    if list(Path(results).glob("*/*/run_*.json")):
        parser.error(f"--fresh needs a new or empty folder; {results} already holds records")


def _reproduce(names, n_jobs, results_dir, recompute_stale=False) -> str:
    """Run the named experiments' tasks in one schedule; the summary of what it found and what it cost."""
    from .experiments import experiment_groups, run_groups

    groups = experiment_groups(names)
    stats = {}
    run_groups(groups, results_dir, n_jobs, stats=stats, recompute_stale=recompute_stale, announce=True)
    wall = stats.pop("wall")
    rows = [f"{'experiment':<36}{'found':>7}{'stale':>7}{'damaged':>9}{'computed':>10}{'task s':>9}{'done at s':>11}"]
    for experiment, e in stats.items():
        rows.append(f"{experiment:<36}{e['found']:>7}{e['stale']:>7}{e['damaged']:>9}{e['computed']:>10}"
                    f"{e['task_seconds']:>9.0f}{e['finished']:>11.0f}")
    busy = sum(e["task_seconds"] for e in stats.values())
    if not any(e["computed"] for e in stats.values()):
        rows.append("nothing was computed: every record was found on disk. To rerun and compare with them: "
                    "python -m lwprfq reproduce --check [--sample K]")
    rows.append(f"total: {wall:.0f} s of wall time on {n_jobs} workers; task time / wall time = "
                f"{busy / wall if wall > 0 else 0.0:.2f}")
    return "\n".join(rows)


def _check(names, args) -> int:
    from .experiments import experiment_groups
    from .experiments.audit import check

    groups = experiment_groups(names)
    report = check(groups, args.results, args.sample, args.n_jobs)
    print("\n".join(report.lines()), flush=True)
    return 0 if report.ok else 1


def _figures(experiments, results_dir, out) -> int:
    from .experiments.audit import stale_records
    from .figures import update_readme, write_all

    written = write_all(results_dir, out)
    print(f"wrote {len(written)} files to {out}/")
    for name, experiment in experiments.items():
        for folder, paths in stale_records(experiment.groups(), results_dir).items():
            print(f"note: {len(paths)} record(s) of {folder} were made under other protocol constants than this "
                  f"code's; `python -m lwprfq reproduce --recompute-stale {name}` recomputes them", file=sys.stderr)
    if out == "paper_figures" and update_readme("README.md", results_dir):
        print("updated the results section of README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
