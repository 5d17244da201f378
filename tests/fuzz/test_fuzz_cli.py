"""The command line on hostile arguments and output paths.

Every failure is one line ``lsn: error: ...`` on stderr and a non-zero status (argparse's own
usage errors: status 2, no traceback); no command replaces an existing file or writes into a
non-empty folder without ``--overwrite``; a closed pipe ends the command quietly; a ``--quick``
study never writes into ``results/``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fuzz_support import CASES
from hypothesis import given
from hypothesis import strategies as st

from lsn import cli
from lsn.io.cloud import write_cloud


def _command(argv: list) -> str:
    """``lsn VERB [TARGET]`` of an argument list, for the case counts; ``lsn (random arguments)`` otherwise."""
    targets = {c.verb: set() for c in cli._commands()}
    for c in cli._commands():
        if c.target is not None:
            targets[c.verb].add(c.target)
    words = [str(a) for a in argv]
    if not words or words[0] not in targets:
        return "lsn (random arguments)"
    if targets[words[0]]:
        return f"lsn {words[0]} {words[1]}" if len(words) > 1 and words[1] in targets[words[0]] else "lsn (random arguments)"
    return f"lsn {words[0]}"


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """(status, stdout, stderr) of ``lsn ARGV`` in this process; a traceback fails the test."""
    try:
        status = cli.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse: usage errors
        status = exc.code if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    CASES[_command(argv), {0: "result", 2: "usage error"}.get(status, "LsnError")] += 1
    assert "Traceback" not in err and "Traceback" not in out, err
    if status not in (0, 2):
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert lines and lines[-1].startswith("lsn: error: "), err
        assert sum(ln.startswith("lsn: error: ") for ln in lines) == 1, err
    return status, out, err


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    from lsn.sim.analytic_rgbd import AnalyticScene, Camera, Cylinder, render

    d = tmp_path_factory.mktemp("cli")
    cloud, _, pose = render(AnalyticScene([], [Cylinder(2.5, 0.0, 0.2, 1.7, person_id=0)]), Camera(scale=0.25))
    out = {"cloud": write_cloud(d / "c.pcd", cloud), "dir": d / "folder", "existing": d / "existing.png"}
    out["dir"].mkdir()
    (out["dir"] / "keep.txt").write_text("keep")
    out["existing"].write_bytes(b"an earlier image")
    out["under_file"] = out["existing"] / "x.png"
    np.save(d / "pose.npy", pose)
    out["pose"] = d / "pose.npy"
    return out


def _unchanged(files: dict[str, Path]) -> None:
    assert files["existing"].read_bytes() == b"an earlier image"
    assert sorted(p.name for p in files["dir"].iterdir()) == ["keep.txt"]


@pytest.mark.parametrize("target", ["existing", "dir", "under_file"])
def test_outputs_are_checked_before_any_work_and_never_replaced(files, capsys, target):
    t = files[target]
    cases = [
        ["detect", "rgbd", files["cloud"], "--plot", t if target != "dir" else t],
        ["train", "laser", "--out", t.with_suffix(".npz") if target == "under_file" else t],
        ["train", "rgbd", "--out", t, "--negative-frames", "1", "--positive-frames", "1"],
        ["train", "voxel-images", files["dir"], "--out", t],
        ["simulate", "--out", t, "--frames", "1"],
        ["demo", "--out", t if target != "dir" else files["existing"]],
        ["track", "rgbd", files["dir"], "--pose", files["pose"], "--plot", t.with_suffix(".gif")],
    ]
    for argv in cases:
        status, _, err = run(argv, capsys)
        assert status == 1, (argv, err)
        _unchanged(files)


def test_train_voxel_images_does_not_replace_a_model(tmp_path, capsys):
    (tmp_path / "m.npz").write_bytes(b"old tensors")
    (tmp_path / "m.json").write_text("{}")
    status, _, err = run(["train", "voxel-images", tmp_path, "--out", tmp_path / "m"], capsys)
    assert status == 1 and "exists; pass --overwrite" in err
    assert (tmp_path / "m.npz").read_bytes() == b"old tensors"


@pytest.mark.parametrize(
    "argv",
    [
        ["bench", "rgbd", "--repeat", "0"], ["bench", "laser", "--repeat", "-1"], ["bench", "sim", "--repeat", "0"],
        ["bench", "io", "--repeat", "0"], ["bench", "voxel", "--repeats", "0"], ["bench", "voxel", "--sensors", "100000"],
        ["detect", "laser", "x.bag", "--batch", "0"], ["simulate", "--out", "x", "--frames", "0"],
        ["detect", "voxel", "--simulate", "10000000"], ["detect", "rgbd", "c.pcd", "--floor-plane", "a,b,c,d"],
        ["bench", "rgbd", "--warmup", "-3"], ["demo", "--seed", "-1"],
        ["eval", "rgbd", "--groups", "-1"], ["eval", "rgbd", "--placements", "-2"], ["eval", "rgbd", "--seed", "-1"],
        ["train", "rgbd", "--seed", "-5", "--out", "m.npz"], ["track", "rgbd", "x", "--rate", "nan"],
        ["track", "rgbd", "x", "--rate", "inf"], ["detect", "voxel", "--max-people", "21"],
    ],
)
def test_bad_numbers_are_usage_errors(capsys, argv):
    status, _, err = run(argv, capsys)
    assert status == 2 and "error: argument" in err


def test_pipeline_folder_pose_shapes_and_bombs(files, tmp_path, capsys):
    cloud = files["cloud"]
    status, _, err = run(["detect", "rgbd", cloud, "--pipeline", tmp_path], capsys)
    assert status == 1 and "a folder, not a pipeline file" in err
    for text in ("[1, 2, 3]", "[[1, 0], [0, 1]]", '{"pose": 1}', "[" * 100_000 + "]" * 100_000, "nan", '"x"',
                 "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0]]", "[" + ",".join(["1e999"] * 16) + "]"):
        (tmp_path / "pose.json").write_text(text)
        status, _, err = run(["detect", "rgbd", cloud, "--pose", tmp_path / "pose.json"], capsys)
        assert status == 1, (text[:40], err)
    (tmp_path / "pose.npy").write_bytes(b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (100000000000,), }"
                                        .ljust(128, b" ") + b"\n")
    status, _, err = run(["detect", "rgbd", cloud, "--pose", tmp_path / "pose.npy"], capsys)
    assert status == 1
    from test_fuzz_images import png

    (tmp_path / "bomb.png").write_bytes(png(100_000, 100_000))
    status, _, err = run(["info", tmp_path / "bomb.png"], capsys)
    assert status == 1 and "refused" in err


@given(st.lists(st.sampled_from(["detect", "rgbd", "laser", "voxel", "info", "train", "--json", "--pose", "--floor",
                                 "auto", "--pipeline", "rgbd_fast", "--model", "x.npz", "--topic", "/scan", "--out",
                                 "--floor-plane", "0,-1,0,1", "-0.01,0.99,0.1", "--plot", "nowhere/x.png", "--repeat",
                                 "0", "1e9", "--", "-v", "nosuch.pcd", "nosuch.bag"]), max_size=7))
def test_random_argument_lists(capsys, argv):
    run(argv, capsys)


def test_a_closed_pipe_ends_quietly(files):
    code = "import sys; from lsn.cli import main; sys.exit(main())"
    proc = subprocess.Popen([sys.executable, "-c", code, "info", *[str(files["cloud"])] * 400],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "PYTHONUNBUFFERED": ""})
    proc.stdout.read(10)
    proc.stdout.close()  # `lsn info ... | head -c 10`
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err, err
    assert proc.returncode == 0


def test_a_quick_study_never_writes_into_results(tmp_path, monkeypatch, capsys):
    from lsn.studies import experiment

    scripts = tmp_path / "experiments"
    scripts.mkdir()
    (scripts / "tiny.py").write_text(
        "import argparse, json, pathlib\n"
        "def main(argv):\n"
        "    p = argparse.ArgumentParser(); p.add_argument('--quick', action='store_true'); p.add_argument('--out')\n"
        "    a = p.parse_args(argv); out = pathlib.Path(a.out or 'results/tiny'); out.mkdir(parents=True, exist_ok=True)\n"
        "    (out / 'table.json').write_text(json.dumps({'quick': a.quick})); return 0\n"
    )
    monkeypatch.setenv("LSN_EXPERIMENTS_DIR", str(scripts))
    monkeypatch.chdir(tmp_path)
    status, _, err = run(["experiment", "tiny", "--quick"], capsys)
    assert status == 0 and "results_quick" in err
    assert not (tmp_path / "results").exists()
    assert json.loads((experiment.quick_results_root() / "tiny" / "table.json").read_text()) == {"quick": True}
    assert experiment.quick_out("tiny", ["--quick", "--out", "x"]) is None and experiment.quick_out("tiny", []) is None


def test_settings_and_list_files_that_are_not_what_they_say(files, tmp_path, capsys):
    # each refused in one line before any work: a binary list, a config sizing huge images, a folder
    (tmp_path / "bin.txt").write_bytes(b"\xff\xfe\x00 not text")
    (tmp_path / "Human").mkdir()
    (tmp_path / "NotHuman").mkdir()
    (tmp_path / "huge.toml").write_text("[camera.intrinsics]\nwidth = 100000\nheight = 100000\n")
    (tmp_path / "deep.toml").write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    cases = [
        (["train", "voxel-images", tmp_path, "--out", tmp_path / "m", "--list", tmp_path / "bin.txt"], "UTF-8"),
        (["eval", "voxel-images", tmp_path, "--list", tmp_path / "bin.txt"], "UTF-8"),
        (["simulate", "--out", tmp_path / "s", "--config", tmp_path / "huge.toml"], "bound"),
        (["simulate", "--out", tmp_path / "s", "--config", tmp_path / "deep.toml"], "TOML"),
        (["simulate", "--out", tmp_path / "s", "--config", tmp_path], "a folder"),
        (["track", "voxel", tmp_path / "none.npz", "--tracking", tmp_path / "bin.txt"], ""),
        (["train", "rgbd", "--out", tmp_path / "m.npz", "--training", tmp_path / "huge.toml"], "unknown key"),
    ]
    for argv, match in cases:
        status, _, err = run(argv, capsys)
        assert status == 1 and match in err, (argv, err)
    assert not (tmp_path / "s").exists() and not (tmp_path / "m.npz").exists()
