"""experiments/detection_rates.py --quick: Table 1's six cases, the occluded case really hidden, redraw."""

from __future__ import annotations

from lsn.studies import experiment
from lsn.studies.experiment import read_csv


def test_quick_detection_rates(tmp_path):
    out = tmp_path / "detection_rates"
    assert experiment.run("detection_rates", ["--quick", "--out", str(out), "--no-progress", "--no-cache"]) == 0
    rows = {r["case"]: r for r in read_csv(out / "table1.csv")}
    assert list(rows) == ["standing", "sitting", "occluded", "not_moving", "walking", "running"]
    assert all(int(r["frames"]) == 3 for r in rows.values())
    assert float(rows["standing"]["paper_pct"]) == 87.29
    # the occluded case hides at least 30 % of the body, as the paper's test asks
    assert float(rows["occluded"]["mean_hidden_pct"]) >= 30.0
    # the shipped model finds the standing subject; every person counted is either detected or missed
    assert float(rows["standing"]["detection_rate_pct"]) >= 2 / 3 * 100
    assert all(int(r["detected"]) <= int(r["people"]) for r in rows.values())
    assert rows["walking"]["environments"] == "entrance"
    assert len(read_csv(out / "subjects.csv")) == 6
    assert experiment.plot(out) == [out / "table1.png"]
