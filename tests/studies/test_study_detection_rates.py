"""experiments/detection_rates.py --quick: Table 1's six cases, the occluded case really hidden, redraw."""

from __future__ import annotations

import pytest

from lsn.studies import experiment
from lsn.studies.experiment import read_csv

ONE_PERSON_CASES = ("standing", "sitting", "occluded", "not_moving", "running")


@pytest.mark.slow
def test_quick_detection_rates(tmp_path):
    out = tmp_path / "detection_rates"
    assert experiment.run("detection_rates", ["--quick", "--out", str(out), "--no-progress", "--no-cache"]) == 0
    rows = {r["case"]: r for r in read_csv(out / "table1.csv")}
    assert list(rows) == ["standing", "sitting", "occluded", "not_moving", "walking", "running"]
    assert all(int(r["frames"]) == 3 for r in rows.values())
    assert float(rows["standing"]["paper_pct"]) == 87.29
    # the occluded case hides at least 30 % of the body, as the paper's test asks
    assert float(rows["occluded"]["mean_hidden_pct"]) >= 30.0
    # the truth, known from the scenes: in five cases the subject is alone in the room and a frame
    # counts only when it is in sight, so each counted frame holds exactly one person; the quick
    # walking case (seed 0) draws a group whose members are in sight 5 times in its 3 frames
    subjects = {r["case"]: r for r in read_csv(out / "subjects.csv")}
    assert len(subjects) == 6
    for case in ONE_PERSON_CASES:
        assert int(subjects[case]["max_people_in_frame"]) == 1, case
        assert int(rows[case]["people"]) == int(rows[case]["frames"]) == 3, case
    assert int(rows["walking"]["people"]) == 5 and int(subjects["walking"]["max_people_in_frame"]) == 2
    # the shipped model on these known scenes: measured 20 of 20 people found, no false positive;
    # at most one miss per case and one false positive in all 18 frames
    for case, r in rows.items():
        assert int(r["detected"]) >= int(r["people"]) - 1, case
    assert sum(float(r["fp_per_frame"]) * int(r["frames"]) for r in rows.values()) <= 1.0
    assert float(rows["standing"]["detection_rate_pct"]) >= 2 / 3 * 100
    assert rows["walking"]["environments"] == "entrance"
    assert experiment.plot(out) == [out / "table1.png"]
