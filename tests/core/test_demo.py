import json

import pytest

from lsn.cli import main
from lsn.errors import DataFileError


@pytest.mark.slow
def test_demo_finds_the_three_simulated_people(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    summary = json.loads((out / "detections.json").read_text())
    # The fixed office (seed 0) holds three people: a standing, a walking and a sitting one.
    assert len(summary["truth_world_xy"]) == 3
    assert summary["matched"] == 3
    assert summary["false_positives"] == 0
    assert (out / "demo.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "3 of 3 true people matched" in printed
    # The time printed is the detector's end-to-end time of detections.json, not that plus its stages.
    timings = summary["timings_ms"]
    stages = sum(v for k, v in timings.items() if k != "total")
    assert stages <= timings["total"] * 1.01 + 0.1
    assert f"detection took {timings['total']:.0f} ms" in printed
    # A second run does not overwrite the first one's output without being asked.
    from lsn.cli.demo import run_demo

    with pytest.raises(DataFileError, match="overwrite"):
        run_demo(out)
    assert main(["demo", "--out", str(out), "--overwrite"]) == 0
