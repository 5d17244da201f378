"""The simulation study of the voxel detector runs end to end on a reduced configuration (lsn.sim, six Kinect v2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there
REPO = Path(__file__).resolve().parents[2]


def test_voxel_sim_quick(tmp_path):
    out = subprocess.run([sys.executable, str(REPO / "experiments" / "voxel_sim.py"), "--quick", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((tmp_path / "results.json").read_text())
    acc = res["accuracy"]
    # Standing people in the open, seen by six ceiling sensors: all found, within a voxel or two.
    assert acc["detected"] == acc["people"] == 2
    assert acc["mean_abs_error_xy_axes"] <= 0.06
    assert abs(acc["height_error_mean"]) <= 0.06
    seq = res["sequence"]
    assert seq["frames"] == 2 and sum(seq["frames_by_people"]) == 2
    c = seq["counts"]
    assert c["tp"] + c["fn"] == sum(f["n_people"] for f in seq["per_frame"])
    assert sum(seq["failures"].values()) == c["fn"]
    assert sum(seq["false_positives_by_object_class"].values()) == c["fp"]
    # With the static background removed, the structures (door frames, shelves) are never detected.
    bg = res["sequence_background_removed"]
    assert bg["counts"]["fp"] == 0 and bg["counts"]["tp"] >= c["tp"] - 1


def test_voxel_sim_sequence_reaches_four_people():
    # The study's sequence (issue 5: zero to four people entering and leaving): its schedule alone, no rendering.
    import numpy as np

    sys.path.insert(0, str(REPO / "experiments"))
    try:
        import voxel_sim
    finally:
        sys.path.pop(0)
    from lsn.sim.motion import PeopleTrack
    from lsn.sim.rooms import make_scene

    rng = np.random.default_rng(0)
    base = make_scene("laboratory_empty", rng, size=(8.0, 8.0))
    track = PeopleTrack(voxel_sim.sequence_agents(base, rng, 40.0))
    counts = np.array([len(track.scene_at(base, 0.5 * k).people) for k in range(80)])
    assert counts.max() == 4 and counts.min() == 0
    assert np.sum(counts == 4) >= 10  # four at once for a good part of it, not a single frame
    assert counts[0] == 0 and counts[-1] == 0  # everyone enters and leaves
