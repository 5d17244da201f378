"""The documented command-line forms: negative floor-plane coefficients, presets by name, help lists."""

from __future__ import annotations

import re

import pytest

import lsn.cli as cli
from lsn.config import PIPELINES_DIR, load_toml, pipeline_names, pipeline_path
from lsn.errors import ConfigError


def test_a_number_list_starting_with_a_minus_is_the_option_value():
    plane = [-0.01, 0.99, 0.1, 1.2]
    for argv in (["--floor-plane", "-0.01,0.99,0.1,1.2"], ["--floor-plane=-0.01,0.99,0.1,1.2"]):
        full = ["detect", "rgbd", "cloud.pcd", *argv, "--json"]
        args = cli.build_parser(full).parse_args(cli.join_number_lists(full))
        assert args.floor_plane == plane and args.json and args.file.name == "cloud.pcd"
    assert cli.join_number_lists(["--x", "-1e-3,2E+1,.5"]) == ["--x=-1e-3,2E+1,.5"]
    # a single negative number, a positive list, or a word that follows no option are left alone
    assert cli.join_number_lists(["--x", "-1", "--y", "0.1,-2", "-v", "-1,2"]) == ["--x", "-1", "--y", "0.1,-2", "-v", "-1,2"]


def test_a_bad_floor_plane_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["detect", "rgbd", "cloud.pcd", "--floor-plane", "-0.01,0.99,0.1"])
    assert exc.value.code == 2 and "4 numbers" in capsys.readouterr().err


def test_presets_by_name_or_path():
    from lsn.rgbd.config import SurfaceNormalConfig

    assert pipeline_path("rgbd_fast") == PIPELINES_DIR / "rgbd_fast.toml"
    assert pipeline_path("rgbd_fast.toml") == PIPELINES_DIR / "rgbd_fast.toml"
    by_path = PIPELINES_DIR / "rgbd_paper.toml"
    assert pipeline_path(by_path) == by_path and pipeline_path(str(by_path)) == by_path
    assert load_toml(SurfaceNormalConfig, pipeline_path("rgbd_fast")).input.pixel_stride == 2
    assert pipeline_names("rgbd_") == ["rgbd_default", "rgbd_fast", "rgbd_paper"]
    with pytest.raises(ConfigError, match="rgbd_default, rgbd_fast, rgbd_paper"):
        pipeline_path("rgbd_fastest", prefix="rgbd_")
    with pytest.raises(ConfigError, match="no such pipeline file"):
        pipeline_path("no/such/file.toml")


@pytest.mark.parametrize(
    ("argv", "listed"),
    [
        (["detect", "rgbd", "cloud.pcd", "--pipeline", "rgbd_nope"], "rgbd_default, rgbd_fast, rgbd_paper"),
        (["detect", "laser", "run.bag", "--pipeline", "laser_nope"], "laser_adaboost, laser_adaptive, laser_default"),
        (["detect", "voxel", "--simulate", "1", "--pipeline", "voxel_nope"], "voxel_either_view, voxel_paper"),
    ],
)
def test_an_unknown_preset_lists_the_available_ones(argv, listed, capsys):
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "no such pipeline file or preset" in err and listed in err


def test_the_help_lists_match_the_values_checked():
    from lsn.cli.sim import SCENE_HELP, SENSOR_HELP
    from lsn.cli.voxel import PRESET_HELP
    from lsn.sim.sequence import SCENE_KINDS, SENSORS
    from lsn.voxel.cnn import PRESETS

    assert re.findall(r"\w+", SCENE_HELP.replace(" or ", ", ")) == list(SCENE_KINDS)
    assert re.findall(r"(\w+) \(", SENSOR_HELP) == list(SENSORS)
    assert sorted(re.findall(r"(\w+) \(", PRESET_HELP)) == sorted(PRESETS)


def test_an_unknown_scene_or_preset_names_the_choices(tmp_path, capsys):
    assert cli.main(["simulate", "--out", str(tmp_path / "s"), "--scene", "castle"]) == 1
    assert "office" in capsys.readouterr().err
    assert cli.main(["train", "voxel-images", str(tmp_path), "--out", str(tmp_path / "m"), "--preset", "huge"]) == 1
    assert "native" in capsys.readouterr().err
