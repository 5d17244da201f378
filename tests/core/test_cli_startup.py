"""`lsn --help` and every `lsn VERB [TARGET] --help` start without the heavy libraries.

Start-up time is what a user waits for before any help text; the command modules import
detectors, the simulator, Open3D, scikit-learn, scipy, torch and matplotlib only inside their
run functions. Asserted on the modules imported (a timing would depend on the machine's load).
"""

from __future__ import annotations

import json
import subprocess
import sys

import lsn.cli as cli

HEAVY = ("open3d", "torch", "sklearn", "scipy", "matplotlib")
LSN_HEAVY = ("lsn.rgbd", "lsn.laser", "lsn.voxel", "lsn.sim", "lsn.tracking")  # the detectors and the simulator

# One fresh interpreter runs every help in turn and prints, after each, what has been imported
# that should not be: a module shows up at the first command whose help imports it.
_PROBE = """
import contextlib, io, json, sys
from lsn.cli import build_parser, main

heavy = {heavy!r}
lsn_heavy = {lsn_heavy!r}

def loaded():
    return sorted(m for m in sys.modules
                  if m.split(".")[0] in heavy or any(m == p or m.startswith(p + ".") for p in lsn_heavy))

for argv in {argvs!r}:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(argv)
        except SystemExit:
            pass
    print(json.dumps([" ".join(argv), loaded()]))
build_parser()  # every command's arguments at once
print(json.dumps(["build_parser()", loaded()]))
"""


def _help_argvs() -> list[list[str]]:
    argvs = [["--help"]]
    verbs: dict[str, list[str | None]] = {}
    for cmd in cli._commands():
        verbs.setdefault(cmd.verb, []).append(cmd.target)
    for verb, targets in verbs.items():
        argvs.append([verb, "--help"])
        argvs.extend([verb, t, "--help"] for t in targets if t is not None)
    return argvs


def test_help_of_every_command_imports_no_heavy_module():
    argvs = _help_argvs()
    assert ["detect", "voxel", "--help"] in argvs and ["bench", "sim", "--help"] in argvs and len(argvs) > 20
    code = _PROBE.format(heavy=HEAVY, lsn_heavy=LSN_HEAVY, argvs=argvs)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    imported = dict(json.loads(line) for line in out.splitlines())
    assert len(imported) == len(argvs) + 1
    assert all(not mods for mods in imported.values()), {k: v for k, v in imported.items() if v}


def test_the_help_of_a_command_lists_its_options(capsys):
    # Only the command named on the command line gets its arguments; its help still lists them all.
    for argv, option in ((["detect", "rgbd"], "--floor-plane"), (["detect", "laser"], "--topic"),
                         (["bench", "voxel"], "--threads"), (["simulate"], "--sensor")):
        try:
            cli.main([*argv, "--help"])
        except SystemExit as exc:
            assert exc.code == 0
        assert option in capsys.readouterr().out, argv
    parser = cli.build_parser()  # without argv: every command, as the tests of each command use it
    args = parser.parse_args(["detect", "laser", "x.bag", "--topic", "/scan2"])
    assert args.topic == "/scan2"
