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
from lsn.errors import InputError, LsnError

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
        status = int(args._run(args) or 0)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
        return status
    except BrokenPipeError:  # the reader (`lsn info x | head`) stopped listening: stop quietly
        _quiet_stdout()
        return 0
    except LsnError as exc:
        return _error(str(exc))
    except KeyboardInterrupt:
        print("lsn: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a file lsn writes or reads outside its readers: disk full, no permission ...
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return _error(f"{where}{exc.strerror or exc}")
    except MemoryError:
        return _error("out of memory")
    except Exception as exc:  # a bug of lsn: one line (the traceback with -v), never a traceback by default
        if args.verbose:
            logging.getLogger("lsn").error("unexpected error", exc_info=True)
        hint = "" if args.verbose else " (a bug of lsn; -v shows the traceback)"
        return _error(f"unexpected {type(exc).__name__}: {exc}{hint}")


def _error(message: str) -> int:
    """Print ``lsn: error: MESSAGE`` as one line to stderr; the exit status 1."""
    line = " ".join(message.split())
    try:
        print(f"lsn: error: {line}", file=sys.stderr)
    except (BrokenPipeError, OSError):
        pass
    return 1


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush of a closed pipe prints nothing."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no real stdout (a test's capture): nothing to silence
        pass


def check_score(option: str, value: float | None) -> None:
    """Raise :class:`InputError` naming ``option`` when ``value`` (None: not given) is no score in [0, 1]."""
    if value is not None and not 0.0 <= value <= 1.0:
        raise InputError(f"{option} must lie in [0, 1] (a score), got {value}")


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return value


def int_between(low: int, high: int) -> Callable[[str], int]:
    """argparse type: an integer in ``low..high``."""

    def parse(text: str) -> int:
        return _int_at_least(text, low, high)

    parse.__name__ = f"integer {low}..{high}"
    return parse


def _int_at_least(text: str, low: int, high: int | None = None) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < low or (high is not None and value > high):
        raise argparse.ArgumentTypeError(f"expected an integer {'>= ' + str(low) if high is None else f'in {low}..{high}'}, got {value}")
    return value


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
