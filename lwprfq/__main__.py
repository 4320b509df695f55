"""Command line: ``python -m lwprfq bench``."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lwprfq", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    bench = sub.add_parser("bench", help="LWPR accuracy and throughput benchmarks")
    bench.add_argument("tasks", nargs="*", help="LWPR tasks, or fitted_q (default: all)")
    bench.add_argument("--seeds", type=int, default=5, help="number of seeds (default 5)")
    args = parser.parse_args(argv)
    if args.command == "bench":
        from . import bench as b

        lwpr_tasks = [t for t in args.tasks if t != "fitted_q"]
        if lwpr_tasks or not args.tasks:
            print(b.format_results(b.run(lwpr_tasks, range(args.seeds))))
        if "fitted_q" in args.tasks or not args.tasks:
            print(b.format_fitted_q(b.fitted_q_benchmark()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
