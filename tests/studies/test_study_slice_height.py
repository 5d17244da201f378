"""experiments/slice_height.py --quick: tables, figure, redraw, and the cupboard hiding the person's clusters."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lsn.studies import experiment, rgbd
from lsn.studies.experiment import read_csv


@pytest.mark.slow
def test_quick_slice_height(tmp_path):
    out = tmp_path / "slice_height"
    assert experiment.run("slice_height", ["--quick", "--out", str(out), "--no-progress", "--cache",
                                           str(tmp_path / "cache")]) == 0
    rows = read_csv(out / "errors.csv")
    assert {(float(r["slice_height"]), float(r["occlusion"])) for r in rows} == {
        (h, lv) for h in (0.25, 1.0) for lv in (0.0, 0.5, 0.7)}
    assert all(int(r["folds"]) == 3 and 0.0 <= float(r["balanced_error_pct"]) <= 100.0 for r in rows)
    pos = {(float(r["slice_height"]), float(r["occlusion"])): int(r["n_positive"]) for r in rows}
    # the same rooms and people at every level: the more the cupboard hides, the fewer person clusters
    # (the error itself is too noisy on 6 frames to test; the full preset's curves are in results/)
    assert pos[0.25, 0.0] > pos[0.25, 0.5] > pos[0.25, 0.7] > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["minimum"]["slice_height_m"] in (0.25, 1.0)
    assert json.loads((out / "config.json").read_text())["folds"] == 3
    (out / "slice_height.png").unlink()
    assert experiment.plot(out) == [out / "slice_height.png"] and (out / "slice_height.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_cupboard_against_the_person_makes_mixed_clusters_and_one_apart_does_not():
    # the same two rooms, people and 50 % cupboards, 1 m slices: only the cupboard in contact
    # (0-5 cm in front of the body) shares clusters with the person, as in the paper's Fig. 3
    args = (0.5, 0, 2, (1.0,), 0)
    apart = rgbd.slice_features(*args, setup="apart")[1.0]
    contact = rgbd.slice_features(*args, setup="contact")[1.0]
    contact_any = rgbd.slice_features(*args, setup="contact", labels="any")[1.0]
    assert apart[3].sum() == 0
    assert contact[3].sum() >= 2  # one at least per frame: the layer holding the cupboard's top and the torso
    # the paper's rule calls every cluster with person points a person, mixed ones included
    assert np.array_equal(contact_any[3], contact[3]) and np.all(contact_any[1][contact_any[3] == 1] == 1)
    assert contact_any[1].sum() >= contact[1].sum()
