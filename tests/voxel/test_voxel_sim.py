"""The simulation study of the voxel detector runs end to end on a reduced configuration (lsn.sim, six Kinect v2)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from lsn.studies import experiment

pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there


@pytest.mark.slow
def test_voxel_sim_quick(tmp_path):
    script = experiment.experiments_dir() / "voxel_sim.py"
    out = subprocess.run([sys.executable, str(script), "--quick", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((tmp_path / "results.json").read_text())
    acc = res["accuracy"]
    # Standing people in the open, seen by six ceiling sensors: all found, within a voxel or two.
    assert acc["detected"] == acc["people"] == 2 and acc["counts"]["tp"] == 2
    assert acc["mean_abs_error_xy_axes"] <= 0.06
    assert abs(acc["height_error_mean"]) <= 0.06
    # The quick sequence (seed 0): two frames, nobody yet at t = 0 s, four people at t = 0.5 s.
    seq = res["sequence"]
    assert seq["frames"] == 2 and seq["frames_by_people"] == [1, 0, 0, 0, 1, 0]
    assert [f["n_people"] for f in seq["per_frame"]] == [0, 4]
    c = seq["counts"]
    assert c["tp"] + c["fn"] == 4 and c["tp"] >= 3  # measured 3 of 4 (one merged with its neighbour)
    # every miss is put down to one cause, every false positive to the object class it lies on
    assert sum(seq["failures"].values()) == c["fn"]
    assert sum(seq["false_positives_by_object_class"].values()) == c["fp"]
    # With the static background removed, the structures (door frames, shelves) are never detected.
    bg = res["sequence_background_removed"]["counts"]
    assert bg["fp"] == 0 and bg["tp"] + bg["fn"] == 4 and bg["tp"] >= c["tp"]


@pytest.mark.slow
def test_voxel_sim_sequence_reaches_four_people():
    # The study's sequence (issue 5: zero to four people entering and leaving): its schedule alone, no rendering.
    from lsn.sim.motion import PeopleTrack
    from lsn.sim.rooms import make_scene

    voxel_sim = experiment.load("voxel_sim")
    rng = np.random.default_rng(0)
    base = make_scene("laboratory_empty", rng, size=(8.0, 8.0))
    track = PeopleTrack(voxel_sim.sequence_agents(base, rng, 40.0))
    counts = np.array([len(track.scene_at(base, 0.5 * k).people) for k in range(80)])
    assert counts.max() == 4 and counts.min() == 0
    assert np.sum(counts == 4) >= 10  # four at once for a good part of it, not a single frame
    assert counts[0] == 0 and counts[-1] == 0  # everyone enters and leaves
