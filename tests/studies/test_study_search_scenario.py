"""experiments/search_scenario.py --quick: one apartment run, every person either found or missed once."""

from __future__ import annotations

import json

import pytest

from lsn.studies import experiment
from lsn.studies.experiment import read_csv


@pytest.mark.slow
def test_quick_search_scenario(tmp_path):
    out = tmp_path / "search_scenario"
    assert experiment.run("search_scenario", ["--quick", "--out", str(out), "--no-progress", "--no-cache"]) == 0
    rows = read_csv(out / "table2.csv")
    assert [r["run"] for r in rows] == ["1", "total"]
    r = rows[0]
    # the apartment holds five people, two of them sitting (make_apartment(n_people=5, n_sitting=2));
    # each is counted once, found or missed
    assert int(r["n_standing"]) == 3 and int(r["n_sitting"]) == 2
    assert int(r["tp_standing"]) + int(r["fn_standing"]) == 3
    assert int(r["tp_sitting"]) + int(r["fn_sitting"]) == 2
    # the quick run (seed 0, 16 frames): measured 2 standing and 2 sitting found, no false positive
    assert int(r["tp_standing"]) >= 1 and int(r["tp_standing"]) + int(r["tp_sitting"]) >= 3
    assert int(r["fp"]) <= 1 and int(r["frames"]) > 5
    # one run: the total row is that run
    assert {k: v for k, v in rows[1].items() if k != "run"} == {k: v for k, v in r.items() if k != "run"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["paper"]["tp_standing"] == 26 and summary["paper"]["fp"] == 16
    assert len(read_csv(out / "paper_table2.csv")) == 10
    assert experiment.plot(out) == [out / "table2.png"]
