"""lsn.scan.scan_geometry and `lsn info` on a LaserScan bag: a scanner's beams, field of view, step, limits, no-return codes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import lsn.cli as cli
from lsn.errors import InputError
from lsn.io.bag import write_scans
from lsn.scan import LaserScan, scan_geometry


def _hokuyo_like(n_beams: int = 541) -> LaserScan:
    r = np.full(n_beams, 2.0)
    r[:10] = 0.0  # ten no-return codes of each kind
    r[10:20] = np.inf
    r[20:30] = np.nan
    r[30:40] = 0.001  # Hokuyo's error code, below range_min
    r[40:50] = 50.0  # beyond range_max
    r[50] = 0.5
    return LaserScan(r, -math.radians(135.0), math.radians(270.0) / (n_beams - 1), range_min=0.1, range_max=30.0)


def test_geometry_of_a_270_deg_scanner_with_every_no_return_code():
    g = scan_geometry([_hokuyo_like(), _hokuyo_like()])
    assert g["scans"] == 2 and g["beams"] == [541]
    assert g["fov_deg"] == pytest.approx(270.0) and g["step_deg"] == pytest.approx(0.5)
    assert g["angle_min_deg"] == pytest.approx(-135.0) and g["angle_max_deg"] == pytest.approx(135.0)
    assert (g["range_min"], g["range_max"]) == (0.1, 30.0)
    for code in ("zero", "inf", "nan", "below_min", "above_max"):
        assert g[code] == pytest.approx(10 / 541)
    assert g["no_return"] == pytest.approx(50 / 541)
    assert (g["returns_min"], g["returns_median"], g["returns_max"]) == (0.5, 2.0, 2.0)
    assert math.isnan(g["rate_hz"])  # both stamped 0: no time
    timed = [dataclasses.replace(_hokuyo_like(), stamp=k / 40.0) for k in range(5)]
    assert scan_geometry(timed)["rate_hz"] == pytest.approx(40.0)
    with pytest.raises(InputError):
        scan_geometry([])


def test_lsn_info_prints_the_scanner_of_a_laserscan_topic(tmp_path, monkeypatch, capsys):
    bag = write_scans(tmp_path / "h.bag", "/scan", [_hokuyo_like(1081)] * 3)
    monkeypatch.setattr(cli, "COMMAND_MODULES", ("lsn.cli.io",))
    assert cli.main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "1081 beams, 270.0 deg field of view" in out and "step 0.250 deg" in out and "ranges 0.1..30 m" in out
    assert "no return 4.6 %" in out and "below min 0.9 %" in out and "nan 0.9 %" in out
    assert "stamps do not advance" in out
    timed = write_scans(tmp_path / "t.bag", "/scan", [dataclasses.replace(_hokuyo_like(), stamp=10 + k / 40) for k in range(4)])
    assert cli.main(["info", str(timed)]) == 0
    assert "40.0 scans/s" in capsys.readouterr().out
