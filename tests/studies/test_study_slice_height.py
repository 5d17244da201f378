"""experiments/slice_height.py --quick: tables, figure, redraw, and the cupboard hiding the person's clusters."""

from __future__ import annotations

import json

import pytest

from lsn.studies import experiment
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
