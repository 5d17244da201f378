"""The ``lsn`` command line: ``lsn VERB [TARGET] ...``.

Each command module (``lsn.cli.rgbd``, ``lsn.cli.voxel``, ...) exposes a list
``COMMANDS`` of :class:`Command`. This module only assembles them; lsn.cli is the
one place in lsn that prints.

Start-up stays fast (``lsn --help`` well under half a second): the command modules
import only the standard library and ``lsn.cli`` / ``lsn.errors`` / ``lsn.config`` at
the top; detectors, the simulator, Open3D, scikit-learn, scipy, torch and matplotlib
are imported inside the run functions (``tests/core/test_cli_startup.py`` checks it).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from lsn import __version__
from lsn.errors import LsnError

# Modules that define commands, in the order their verbs appear in --help.
COMMAND_MODULES: tuple[str, ...] = (
    "lsn.cli.demo",
    "lsn.cli.sim",
    "lsn.cli.rgbd",
    "lsn.cli.laser",
    "lsn.cli.voxel",
    "lsn.cli.track",
    "lsn.cli.io",
    "lsn.cli.experiment",
)

VERBS: dict[str, str] = {
    "demo": "simulate an office with people, detect them, and draw the result",
    "simulate": "write a simulated sequence (clouds or scans, labels, manifest) to a folder",
    "detect": "find people in a recording",
    "train": "train a detector's classifier",
    "eval": "evaluate a trained classifier on labelled data",
    "experiment": "run one of the papers' studies, writing results/NAME/",
    "plot": "redraw the figures of a results folder from its saved tables",
    "bench": "measure a detector's speed (frames/s, ms per stage, peak memory)",
    "track": "follow people over time in a recording (ids, velocities)",
}


@dataclass(frozen=True)
class Command:
    """One CLI command: ``lsn VERB TARGET`` (``target`` None for ``lsn VERB``)."""

    verb: str
    target: str | None
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _commands() -> list[Command]:
    out: list[Command] = []
    for name in COMMAND_MODULES:
        out.extend(importlib.import_module(name).COMMANDS)
    return out


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of every ``lsn`` command.

    With ``argv``, only the command it names (``lsn VERB [TARGET]``) gets its arguments; the
    others are listed by name and help only, so that ``lsn --help`` runs no command's
    ``add_arguments``. Without, every command gets its arguments.
    """
    words = [a for a in argv if not a.startswith("-")][:2] if argv is not None else None  # lsn's own options take no value

    def wanted(cmd: Command) -> bool:
        return words is None or (words[:1] == [cmd.verb] and (cmd.target is None or words[1:2] == [cmd.target]))

    parser = argparse.ArgumentParser(prog="lsn", description="Finding people in range data.")
    parser.add_argument("--version", action="version", version=f"lsn {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    verbs = parser.add_subparsers(dest="verb", metavar="COMMAND")
    by_verb: dict[str, list[Command]] = {}
    for cmd in _commands():
        by_verb.setdefault(cmd.verb, []).append(cmd)
    for verb, cmds in by_verb.items():
        if len(cmds) == 1 and cmds[0].target is None:
            sub = verbs.add_parser(verb, help=cmds[0].help, description=cmds[0].help)
            if wanted(cmds[0]):
                cmds[0].add_arguments(sub)
            sub.set_defaults(_run=cmds[0].run)
            continue
        vp = verbs.add_parser(verb, help=VERBS.get(verb, ""), description=VERBS.get(verb, ""))
        targets = vp.add_subparsers(dest="target", metavar="TARGET", required=True)
        for cmd in cmds:
            sub = targets.add_parser(cmd.target, help=cmd.help, description=cmd.help)
            if wanted(cmd):
                cmd.add_arguments(sub)
            sub.set_defaults(_run=cmd.run)
    return parser


# A comma-separated list of numbers whose first one is negative (``-0.01,0.99,0.1,1.2``).
_NEGATIVE_NUMBER_LIST = re.compile(r"^-\d*\.?\d+(?:[eE][-+]?\d+)?(?:,[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)+$")


def join_number_lists(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--opt -0.01,0.99,0.1,1.2`` joined into ``--opt=-0.01,0.99,0.1,1.2``.

    argparse reads a value that starts with ``-`` as an option unless it is a single number, so
    ``--floor-plane -0.01,0.99,0.1,1.2`` would fail with "expected one argument". No option name
    looks like a list of numbers, so joining such a value to the option before it changes nothing
    else (an option that takes no value then says so).
    """
    out: list[str] = []
    for arg in argv:
        if out and _NEGATIVE_NUMBER_LIST.match(arg) and out[-1].startswith("--") and "=" not in out[-1]:
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``lsn``; returns the process exit status."""
    argv = join_number_lists(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    parser.set_defaults(_run=None)
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if args._run is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except LsnError as exc:
        print(f"lsn: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("lsn: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
