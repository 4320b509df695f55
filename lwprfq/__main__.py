"""Command line of lwprfq.

``python -m lwprfq bench``       LWPR and Fitted-Q benchmarks
``python -m lwprfq reproduce``   recompute the experiments' records, then the figures
``python -m lwprfq figures``     rewrite paper_figures/ from the records (seconds)
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lwprfq", description="Fitted-Q iteration with LWPR")
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench", help="LWPR accuracy and throughput, Fitted-Q timings")
    bench.add_argument("tasks", nargs="*", help="LWPR tasks, fitted_q, trees or trees_iterations (default: all "
                       "but trees_iterations, which runs minutes of Fitted-Q)")
    bench.add_argument("--seeds", type=int, default=5, help="number of seeds (default 5)")
    for name, text in (("reproduce", "run the experiments (resuming), then write the figures"),
                       ("figures", "write tables and figures from the records")):
        p = sub.add_parser(name, help=text)
        p.add_argument("--results", default=None, help="records folder (default data/results)")
        p.add_argument("--out", default="paper_figures", help="output folder (default paper_figures)")
        if name == "reproduce":
            p.add_argument("experiments", nargs="*", help="experiments to run (default: all)")
            p.add_argument("--n-jobs", type=int, default=2, help="joblib workers (default 2)")
    args = parser.parse_args(argv)
    if args.command == "bench":
        from . import bench as b

        others = ("fitted_q", "trees", "trees_iterations")
        lwpr_tasks = [t for t in args.tasks if t not in others]
        if lwpr_tasks or not args.tasks:
            print(b.format_results(b.run(lwpr_tasks, range(args.seeds))))
        if "fitted_q" in args.tasks or not args.tasks:
            print(b.format_fitted_q(b.fitted_q_benchmark()))
        if "trees" in args.tasks or not args.tasks:
            print(b.format_trees(b.trees_benchmark()))
        if "trees_iterations" in args.tasks:
            from .report import markdown

            print(markdown(b.trees_iterations(), digits=3))
        return 0
    if args.command == "reproduce":
        from .experiments import EXPERIMENTS

        names = args.experiments or list(EXPERIMENTS)
        unknown = set(names) - set(EXPERIMENTS)
        if unknown:
            parser.error(f"unknown experiment(s) {sorted(unknown)}; choose from {sorted(EXPERIMENTS)}")
        print(_reproduce(EXPERIMENTS, names, args.n_jobs, args.results), flush=True)
    from .report import update_readme, write_all

    written = write_all(args.results, args.out)
    print(f"wrote {len(written)} files to {args.out}/")
    if args.out == "paper_figures" and update_readme("README.md", args.results):
        print("updated the results section of README.md")
    return 0


def _reproduce(experiments, names, n_jobs, results_dir) -> str:
    """Run the named experiments' tasks in one schedule; the summary of what it cost."""
    from .experiments.runner import run_groups

    groups = [g for name in names for g in experiments[name].groups()]
    stats = {}
    run_groups(groups, results_dir, n_jobs, stats=stats)
    wall = stats.pop("wall")
    rows = [f"{'experiment':<36}{'computed':>9}{'task s':>10}{'done at s':>11}"]
    for experiment, entry in stats.items():
        rows.append(f"{experiment:<36}{entry['computed']:>9}{entry['task_seconds']:>10.0f}{entry['finished']:>11.0f}")
    busy = sum(e["task_seconds"] for e in stats.values())
    rows.append(f"total: {wall:.0f} s of wall time on {n_jobs} workers; task time / wall time = "
                f"{busy / wall if wall > 0 else 0.0:.2f}")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
