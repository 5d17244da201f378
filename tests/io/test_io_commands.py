"""``lsn info`` (lsn.cli.io) through the CLI entry point."""

from __future__ import annotations

import numpy as np
import pytest

from lsn import cli
from lsn.io.cloud import write_cloud


@pytest.fixture
def io_cli(monkeypatch):
    monkeypatch.setattr(cli, "COMMAND_MODULES", ("lsn.cli.io",))
    return cli.main


def test_info_on_a_bag_and_a_cloud(io_cli, capsys, real_file, tmp_path):
    bag = real_file("laser", "leg_tracker", "negative_2.bag")
    labels = np.array([-1, 0, 0, 3])
    cloud = write_cloud(tmp_path / "c.pcd", np.arange(12.0).reshape(4, 3), labels=labels)
    assert io_cli(["info", str(bag), str(cloud)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{bag}: ROS bag, 3 topics"
    assert "  /right_scan  sensor_msgs/msg/LaserScan  434 messages" in out
    assert f"{cloud}: point cloud, 4 x 1 (unorganized), 4 points, 4 finite, 0 NaN/inf" in out
    assert "  colours: no; labels: [-1, 0, 3]" in out
    assert "  extent: x 0.000..9.000, y 1.000..10.000, z 2.000..11.000 m" in out


def test_info_on_a_bad_file_is_one_clear_error(io_cli, capsys, tmp_path):
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"\x00" * 64)
    assert io_cli(["info", str(junk)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"lsn: error: {junk}: not a ROS bag") and "Traceback" not in err
    other = tmp_path / "notes.txt"
    other.write_text("hello")
    assert io_cli(["info", str(other)]) == 1
    assert "lsn reads bags" in capsys.readouterr().err


def test_info_says_which_way_an_organised_clouds_camera_looks(io_cli, capsys, tmp_path):
    from lsn.sim.analytic_rgbd import AnalyticScene, Camera, Cylinder, render

    optical, _, _ = render(AnalyticScene([], [Cylinder(2.5, 0.0, person_id=0)]), Camera(scale=0.25, pitch_deg=10.0))
    link = optical @ np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]).T  # x forward, y left, z up
    files = [write_cloud(tmp_path / f"{n}.pcd", p) for n, p in (("optical", optical), ("link", link))]
    noise = write_cloud(tmp_path / "noise.pcd", np.random.default_rng(0).normal(size=(30, 40, 3)))
    assert io_cli(["info", *map(str, files), str(noise)]) == 0
    out = capsys.readouterr().out
    assert "camera axes from the image: down (0, 1, 0), forward (0, 0, 1): the optical frame" in out
    assert "camera axes from the image: down (0, 0, -1), forward (1, 0, 0): camera_link" in out
    assert "camera axes: not read off the image" in out


def test_info_gives_an_organised_clouds_pixel_step_beside_the_shipped_models(io_cli, capsys, tmp_path):
    from lsn.sim.analytic_rgbd import AnalyticScene, Camera, Cylinder, render

    scene = AnalyticScene([], [Cylinder(2.5, 0.0, person_id=0)])
    full = write_cloud(tmp_path / "full.pcd", render(scene, Camera(scale=1.0))[0])
    half = write_cloud(tmp_path / "half.pcd", render(scene, Camera(scale=0.5))[0])
    assert io_cli(["info", str(full), str(half)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "pixel step" in ln]
    assert len(lines) == 2
    assert "as the shipped RGB-D model learnt from" in lines[0] and "1.0" in lines[0]
    assert "coarser than the shipped RGB-D model learnt from" in lines[1] and "(2.0" in lines[1]
