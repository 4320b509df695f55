"""Command line of lwprfq.

``python -m lwprfq reproduce``                   compute the records not yet on disk, then the figures
``python -m lwprfq reproduce --check --quick``   recompute one record of every kind of run and compare (minutes)
``python -m lwprfq reproduce --check``           recompute every committed record and compare (hours)
``python -m lwprfq reproduce --dask ADDRESS ...`` either, on a Dask cluster
``python -m lwprfq figures``                     rewrite paper_figures/ and the README's results (seconds)
``python -m lwprfq bench``                       LWPR and Fitted-Q benchmarks

The command line pins OpenBLAS's kernels (see :mod:`lwprfq.utils.openblas`)
before anything loads numpy, so that LSPI's records come out as committed;
a plain ``import lwprfq`` leaves the process alone.
"""

from __future__ import annotations

from .utils.openblas import pin_kernels

pin_kernels()  # before numpy loads: this process and the workers it starts use the records' kernels

import argparse  # noqa: E402
import sys  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from importlib.util import find_spec  # noqa: E402
from pathlib import Path  # noqa: E402

#: The checkout this package lives in: its committed figures and README.
CHECKOUT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command == "bench":
        return _bench(args)
    from .experiments import EXPERIMENTS, left_out
    from .experiments.records import RecordError

    _validate(parser, args, EXPERIMENTS)
    for line in left_out(args.results):
        print(line, file=sys.stderr)
    names = getattr(args, "experiments", None) or list(EXPERIMENTS)
    if args.command == "reproduce":
        with _backend(args.dask):
            if args.check:
                return _check(names, args)
            if args.fresh:
                _require_fresh_folder(parser, args.results)
            print(_reproduce(names, args.n_jobs, args.results, args.recompute_stale), flush=True)
    out, readme = _figures_target(args, names, EXPERIMENTS)
    if out is None:
        print("figures not written: this run covered some experiments only, and the committed figures are drawn "
              "from all of them; `python -m lwprfq figures` rewrites them, or give --out DIR")
        return 0
    try:
        return _figures(EXPERIMENTS, args.results, out, readme)
    except RecordError as err:
        print(f"figures not written: {err}", file=sys.stderr)
        return 1


class _Parser(argparse.ArgumentParser):
    """argparse, with a refusal in one line (``python -m lwprfq reproduce: error: ...``) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (--help lists the options)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m lwprfq", description="Fitted-Q iteration with LWPR")
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench", help="LWPR accuracy and throughput, Fitted-Q timings")
    bench.add_argument("tasks", nargs="*", help="LWPR tasks, fitted_q, learning_d, trees, files (the C library's "
                       "formats), derivatives (Jacobians, one-row calls) or trees_iterations "
                       "(default: all but trees_iterations, which runs minutes of Fitted-Q)")
    bench.add_argument("--seeds", type=int, default=5, help="number of seeds (default 5)")
    bench.add_argument("--c-library", default=None, metavar="PATH",
                       help="with derivatives: time the C library's one-row calls too (its liblwpr.so, built from "
                            "ipab-slmc/lwpr)")
    for name, text in (("reproduce", "compute the records not yet on disk (or check them), then write the figures"),
                       ("figures", "write tables and figures from the records")):
        p = sub.add_parser(name, help=text)
        p.add_argument("--results", default=None, help="records folder (default data/results)")
        p.add_argument("--out", default=None, help="output folder (default: paper_figures/ for the committed "
                       "records, <results>/paper_figures for another folder)")
        if name == "reproduce":
            p.add_argument("experiments", nargs="*", help="experiments to run (default: all)")
            p.add_argument("--n-jobs", type=int, default=2, help="joblib workers (default 2; -1: one per core)")
            p.add_argument("--check", action="store_true", help="recompute the records into a scratch folder and "
                           "compare them with those in --results; exit 1 if any differ or none was compared")
            p.add_argument("--quick", action="store_true", help="with --check: one record of every kind of run, "
                           "at its cheapest setting (the tier CI runs; minutes)")
            p.add_argument("--sample", type=int, default=None, metavar="K",
                           help="with --check: K records per experiment, a seeded choice")
            p.add_argument("--fresh", action="store_true", help="recompute everything into --results, which must be "
                           "a new or empty folder other than the committed records'")
            p.add_argument("--recompute-stale", action="store_true", help="recompute the records made under other "
                           "protocol constants (the old ones are kept beside, renamed *.stale)")
            p.add_argument("--dask", default=None, metavar="ADDRESS",
                           help="run the tasks on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; "
                                "pip install \"lwprfq[cluster]\"): --results, and --scratch for --check, must be "
                                "folders every worker sees")
            p.add_argument("--scratch", default=None, metavar="DIR",
                           help="with --check: where the recomputed records go (default: a new temporary folder)")
    return parser


def _validate(parser, args, experiments) -> None:
    """Refuse, with one line and exit status 2, arguments that make no sense together or alone."""
    problem = _folder_problem(args) or (_reproduce_problem(args, experiments) if args.command == "reproduce" else None)
    if problem:
        parser.error(problem)


def _folder_problem(args) -> str | None:
    """What is wrong with --results, --out and --scratch, if anything (paths compared resolved)."""
    from .experiments.records import DEFAULT_RESULTS

    reads_only = args.command == "figures" or args.check
    folders = (("--results", args.results), ("--out", args.out), ("--scratch", getattr(args, "scratch", None)))
    for flag, value in folders:
        if value is not None and not value.strip():
            return f"{flag} {value!r}: an empty path; give a folder"
        if value is not None and Path(value).exists() and not Path(value).is_dir():
            return f"{flag} {value}: a file, not a folder"
        writes = not (flag == "--results" and reads_only)
        if value is not None and writes and Path(value).resolve() == CHECKOUT.resolve():
            return (f"{flag} {value}: that is the checkout itself ({CHECKOUT}), where it would write beside the "
                    f"package; give a folder of its own (the committed records are {DEFAULT_RESULTS})")
    for flag, value in folders[1:]:
        if value is not None and Path(value).resolve() == DEFAULT_RESULTS.resolve():
            return f"{flag} {value}: that is the committed records' folder, which it would write into; give another"
    if args.results is not None and reads_only and not Path(args.results).is_dir():
        return f"--results {args.results}: no such folder"
    if args.results is None and reads_only and not _default_records().is_dir():
        return (f"no records in {_default_records()}: the committed records live in a checkout of lwprfq (its "
                "data/results), not beside an installed package; run from a clone (pip install -e .), or point at "
                "the records with --results DIR")
    return None


def _reproduce_problem(args, experiments) -> str | None:
    """What is wrong with the options of ``reproduce``, if anything."""
    unknown = sorted(set(args.experiments) - set(experiments))
    checks = [
        (unknown, f"unknown experiment(s) {unknown}; choose from {sorted(experiments)}"),
        (args.n_jobs == 0 or args.n_jobs < -1,
         f"--n-jobs {args.n_jobs}: give a positive number of workers, or -1 for one per core"),
        ((args.sample is not None or args.quick) and not args.check, "--sample and --quick go with --check"),
        (args.sample is not None and args.sample < 1,
         f"--sample {args.sample}: give a positive number of records per experiment"),
        (args.quick and args.sample is not None, "--quick and --sample choose the records two ways; give one"),
        (args.check and (args.fresh or args.recompute_stale),
         "--check only reads --results; --fresh and --recompute-stale write there"),
        (args.scratch is not None and not args.check, "--scratch goes with --check"),
        (args.scratch is not None and Path(args.scratch).is_dir() and any(Path(args.scratch).iterdir()),
         f"--scratch {args.scratch}: give a new or empty folder (the check compares what it computes there)"),
        (args.dask is not None and find_spec("distributed") is None,
         '--dask needs Dask\'s distributed scheduler: pip install "lwprfq[cluster]"'),
    ]
    return next((text for failed, text in checks if failed), None)


def _default_records() -> Path:
    """The records folder read when no --results is given: a checkout's data/results, or ``$LWPRFQ_RESULTS``."""
    from .experiments.records import default_results_dir

    return default_results_dir()


@contextmanager
def _backend(address):
    """The tasks' backend: joblib's default, or the Dask cluster whose scheduler is at ``address``."""
    if address is None:
        yield
        return
    from dask.distributed import Client
    from joblib import parallel_config

    with Client(address) as client, parallel_config(backend="dask"):
        print(f"on the Dask cluster at {address}: {len(client.scheduler_info()['workers'])} worker(s)", flush=True)
        yield


def _figures_target(args, names, experiments):
    """Where the figures go, and whether the README's results follow: (folder or None, bool).

    Only the committed records, every experiment of them, and the default
    output rewrite ``paper_figures/`` and the README.  Another results
    folder draws beside itself (or into ``--out``); a run of some
    experiments on the committed records draws nothing unless given
    ``--out``.
    """
    from .experiments.records import DEFAULT_RESULTS, default_results_dir

    results = Path(args.results) if args.results is not None else default_results_dir()
    committed = results.resolve() == DEFAULT_RESULTS.resolve()
    everything = set(names) == set(experiments)
    if args.out is not None:
        out = Path(args.out)
        return out, committed and everything and out.resolve() == (CHECKOUT / "paper_figures").resolve()
    if not committed:
        return results / "paper_figures", False
    if not everything:
        return None, False
    return CHECKOUT / "paper_figures", True


def _bench(args) -> int:
    from .experiments import bench as b

    others = ("fitted_q", "learning_d", "trees", "trees_iterations", "files", "derivatives")
    _check_bench(args, sorted(b.TASKS) + list(others))
    lwpr_tasks = [t for t in args.tasks if t not in others]
    if lwpr_tasks or not args.tasks:
        print(b.format_results(b.run(lwpr_tasks, range(args.seeds))))
    if "fitted_q" in args.tasks or not args.tasks:
        print(b.format_fitted_q(b.fitted_q_benchmark()))
    if "learning_d" in args.tasks or not args.tasks:
        print(b.format_learning_d(b.learning_d_benchmark()))
    if "trees" in args.tasks or not args.tasks:
        print(b.format_trees(b.trees_benchmark()))
    if "files" in args.tasks or not args.tasks:
        print(b.format_files(b.files_benchmark()))
    if "derivatives" in args.tasks or not args.tasks:
        print(b.format_derivatives(b.derivatives_benchmark(c_library=args.c_library)))
    if "trees_iterations" in args.tasks:
        from .reporting import markdown

        print(markdown(b.trees_iterations(), digits=3))
    return 0


def _check_bench(args, known) -> None:
    """Refuse, in one line with exit status 2, bench arguments that make no sense."""
    unknown = sorted(set(args.tasks) - set(known))
    problem = ((args.seeds < 1 and f"--seeds {args.seeds}: give a positive number of seeds")
               or (args.c_library is not None and not Path(args.c_library).is_file()
                   and f"--c-library {args.c_library}: no such file")
               or (unknown and f"unknown task(s) {unknown}; choose from {known}"))
    if problem:
        _parser().exit(2, f"python -m lwprfq bench: error: {problem}\n")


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
    found = sum(e["found"] for e in stats.values())
    computed = sum(e["computed"] for e in stats.values())
    rows.append(f"{found + computed} records of {len(names)} experiment(s): {found} found on disk, {computed} computed")
    if not computed:
        rows.append("nothing was computed: every record was found on disk. To rerun and compare with them: "
                    "python -m lwprfq reproduce --check [--quick]")
    rows.append(f"total: {wall:.0f} s of wall time on {n_jobs} workers; task time / wall time = "
                f"{busy / wall if wall > 0 else 0.0:.2f}")
    return "\n".join(rows)


def _check(names, args) -> int:
    from .experiments import experiment_groups
    from .experiments.audit import check

    groups = experiment_groups(names)
    report = check(groups, args.results, args.sample, args.n_jobs, scratch=args.scratch, quick=args.quick)
    print("\n".join(report.lines()), flush=True)
    return 0 if report.ok else 1


def _figures(experiments, results_dir, out, readme: bool) -> int:
    from .experiments.audit import stale_records
    from .reporting.files import update_readme, write_all

    written = write_all(results_dir, out)
    print(f"wrote {len(written)} files to {out}/")
    for name, experiment in experiments.items():
        for folder, paths in stale_records(experiment.groups(), results_dir).items():
            print(f"note: {len(paths)} record(s) of {folder} were made under other protocol constants than this "
                  f"code's; `python -m lwprfq reproduce --recompute-stale {name}` recomputes them", file=sys.stderr)
    if readme and update_readme(CHECKOUT / "README.md", results_dir):
        print("updated the results section of README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
