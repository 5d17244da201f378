"""The package-level commands: ``lsn experiment NAME`` and ``lsn plot RESULTS_DIR``."""

from __future__ import annotations

import argparse

from lsn.cli import Command


def _experiment_args(p: argparse.ArgumentParser) -> None:
    from lsn.studies import experiment  # lazy: keeps lsn --help fast (only `lsn experiment --help` lists the studies)

    p.add_argument("name", help=f"the study to run (one of: {', '.join(experiment.available()) or 'none yet'})")
    p.add_argument("args", nargs=argparse.REMAINDER, help="options passed to the study, e.g. --quick --jobs 2")


def _experiment(args: argparse.Namespace) -> int:
    import sys

    from lsn.studies import experiment  # lazy: keeps lsn --help fast

    out = experiment.quick_out(args.name, args.args)
    if out is not None:
        print(f"lsn experiment {args.name} --quick: writing {out} (results/{args.name} keeps the full run; "
              "--out DIR to choose)", file=sys.stderr)
    return experiment.run(args.name, args.args)


def _plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("results_dir", help="a results folder written by `lsn experiment`, e.g. results/slice_height")


def _plot(args: argparse.Namespace) -> int:
    from lsn.studies import experiment  # lazy: keeps lsn --help fast

    for path in experiment.plot(args.results_dir):
        print(path)
    return 0


COMMANDS = [
    Command("experiment", None, "run one of the papers' studies, writing results/NAME/", _experiment_args, _experiment),
    Command("plot", None, "redraw a results folder's figures from its saved tables", _plot_args, _plot),
]
