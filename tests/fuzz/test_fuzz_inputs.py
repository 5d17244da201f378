"""The detectors' entry points: degenerate and extreme clouds, poses, floor planes, scans, pipelines.

Besides "an LsnError or a result", the results are checked for the silent wrong answers the
issue found: a cloud without a handful of finite points, a cloud in millimetres, a scan whose
range limits are swapped or in millimetres must be refused, not answered with "0 people".
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

from lsn.config import load_toml, to_dict
from lsn.errors import InputError, LsnError
from lsn.scan import LaserScan


@pytest.fixture(scope="module")
def rgbd():
    from lsn.rgbd.detector import SurfaceNormalDetector
    from lsn.sim.analytic_rgbd import AnalyticScene, Box, Camera, Cylinder, render

    people = [Cylinder(2.2, -0.9, 0.2, 1.75, person_id=0), Cylinder(3.0, 0.2, 0.2, 1.65, person_id=1)]
    scene = AnalyticScene([Box((3.5, -2.0, 0.0), (4.3, -1.2, 0.75))], people)
    cloud, _, pose = render(scene, Camera(scale=0.25))
    return SurfaceNormalDetector.default(), cloud, pose


def _finite_points(cloud: np.ndarray) -> int:
    c = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    return int(np.isfinite(c).all(axis=1).sum())


def _check_people(people) -> None:
    for p in people:
        assert 0.0 <= p.score <= 1.0 and np.isfinite(p.position).all() and np.isfinite(p.floor_position).all()


@st.composite
def clouds(draw, base: np.ndarray) -> np.ndarray:
    kind = draw(st.sampled_from(["base", "empty", "one", "few", "nan", "inf", "mixed", "scaled", "huge", "dtype", "shape"]))
    if kind == "empty":
        return np.zeros((0, 3))
    if kind == "one":
        return np.array([[0.0, 0.0, draw(st.floats(-10, 10))]])
    if kind == "few":
        return base.reshape(-1, 3)[np.isfinite(base.reshape(-1, 3)).all(1)][: draw(st.integers(2, 12))]
    if kind == "nan":
        return np.full(base.shape, np.nan)
    if kind == "inf":
        return np.full(base.shape, draw(st.sampled_from([np.inf, -np.inf])))
    if kind == "mixed":
        c = base.copy()
        mask = np.random.default_rng(draw(st.integers(0, 99))).uniform(size=c.shape[:-1]) < draw(st.floats(0, 1))
        c[mask] = draw(st.sampled_from([np.nan, np.inf, 1e300, -1e300, 0.0]))
        return c
    if kind == "scaled":
        return base * draw(st.sampled_from([1000.0, 100.0, 10.0, 0.001, -1.0]))
    if kind == "huge":
        return np.full((draw(st.integers(1, 400)), 3), draw(st.sampled_from([1e300, 1e30, -1e308, 5e-324])))
    if kind == "dtype":
        return base.astype(draw(st.sampled_from([np.float32, np.float16, np.int32, np.bool_, np.complex64, object])))
    if kind == "shape":
        return draw(st.sampled_from([np.zeros((5, 2)), np.zeros(6), np.zeros((2, 3, 3, 3)), np.zeros((3, 0)),
                                     base[..., :2], [[1.0, 2.0, 3.0]] * 20, "cloud.pcd", None]))
    return base


POSES = st.sampled_from(["good", "nan", "shape", "ragged", "scale", "string", "reflect", "none"])
PLANES = st.one_of(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=6),
                   st.sampled_from(["0,1,0,1", (0, 0, 0, 1), (0, -1, 0, 0), (0.0, -1.0, 0.0, 1.0), None]))


@given(st.data())
def test_rgbd_detect(rgbd, data):
    det, base, good_pose = rgbd
    cloud = data.draw(clouds(base))
    how = data.draw(st.sampled_from(["pose", "plane", "auto"]))
    kwargs: dict = {}
    if how == "pose":
        p = data.draw(POSES)
        kwargs["pose"] = {"good": good_pose, "nan": np.full((4, 4), np.nan), "shape": np.eye(3), "ragged": [[1, 0], [0]],
                          "scale": good_pose * 2, "string": "eye", "reflect": np.diag([1.0, 1.0, -1.0, 1.0]),
                          "none": None}[p]
        if kwargs["pose"] is None:
            kwargs = {}
    elif how == "plane":
        kwargs["floor_plane"] = data.draw(PLANES)
    else:
        kwargs["auto_floor"] = True
    people, err = clean(det.detect, cloud, **kwargs)
    if err is None:
        _check_people(people)
        arr = np.asarray(cloud, dtype=np.float64)
        assert _finite_points(arr) >= 10, "a cloud without a handful of finite points gave a result"
        finite = arr.reshape(-1, 3)[np.isfinite(arr.reshape(-1, 3)).all(1)]
        assert np.median(np.abs(finite).max(axis=1)) <= det.config.input.max_coordinate, "a cloud not in metres passed"


def test_degenerate_clouds_raise_and_millimetres_are_reported_before_the_floor(rgbd):
    det, base, pose = rgbd
    for cloud in (np.zeros((0, 3)), np.full((30, 40, 3), np.nan), np.full((30, 40, 3), np.inf), np.array([[0, 0, 2.0]])):
        for kwargs in ({"pose": pose}, {"auto_floor": True}, {"floor_plane": (0, -1, 0, 1.2)}):
            with pytest.raises(InputError, match="finite point"):
                det.detect(cloud, **kwargs)
    for scale in (1000.0, 100.0):
        with pytest.raises(InputError, match="millimetres"):
            det.detect(base * scale, auto_floor=True)
    with pytest.raises(InputError, match="4 finite numbers"):
        det.detect(base, floor_plane="0,1,0,1")


# ------------------------------------------------------------------ laser


@pytest.fixture(scope="module")
def laser():
    from lsn.laser.detector import LaserLegDetector
    from lsn.sim.analytic_laser import Scene2D, cast

    legs = np.array([[2.0, -0.1, 0.06], [2.0, 0.1, 0.06], [3.0, 1.0, 0.06], [3.0, 1.2, 0.06]])
    walls = np.array([[6, -6, 6, 6], [-6, 6, 6, 6], [-6, -6, 6, -6]], float)
    scan = cast(Scene2D(legs, walls), noise=0.005, rng=np.random.default_rng(0))[0]
    return LaserLegDetector.default(), scan


@given(st.data())
def test_laser_detect(laser, data):
    det, base = laser
    scale = data.draw(st.sampled_from([1.0, 1.0, 1000.0, 0.001]))
    ranges = base.ranges * scale
    n = data.draw(st.sampled_from([base.n_beams, 0, 1, 2, 5]))
    ranges = ranges[:n] if n < base.n_beams else ranges
    if data.draw(st.booleans()):
        ranges = ranges.copy()
        ranges[: data.draw(st.integers(0, max(1, len(ranges))))] = data.draw(st.sampled_from([np.nan, np.inf, 0.0, -1.0]))
    rmin = data.draw(st.sampled_from([base.range_min, 0.0, 20.0, 5600.0, -1.0]))
    rmax = data.draw(st.sampled_from([base.range_max, 5600.0, 0.0, 0.01, np.inf, 1e-9]))
    inc = data.draw(st.sampled_from([base.angle_increment, -base.angle_increment, 1e-12, 10.0]))
    form = data.draw(st.sampled_from(["scan", "scan", "tuple", "bad"]))
    if form == "scan":
        try:
            scan = LaserScan(ranges, base.angle_min, inc, rmin, rmax)
        except LsnError:
            return
    elif form == "tuple":
        scan = (ranges, base.angle_min, inc)
    else:
        scan = data.draw(st.sampled_from([(ranges,), ("a", "b", "c"), ranges, None, (ranges, "x", 1.0)]))
    found, err = clean(det.detect, scan)
    if err is None:
        assert np.all((found.leg_scores >= 0) & (found.leg_scores <= 1))
        if form == "scan":
            assert rmin < rmax, "swapped or empty range limits gave a result"
            assert rmin <= 10.0, "range limits in millimetres gave a result"
        finite = ranges[np.isfinite(ranges) & (ranges > 0)]
        assert not (finite.size and np.median(finite) > 1000.0), "ranges in millimetres gave a result"


# ------------------------------------------------------------------ pipelines


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else "-inf" if value == -math.inf else repr(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return str(value)


EXTREME_VALUES = [-1e6, 1e6, 0, -1, 1e-300, 1e300, 10**15, -(10**15), 0.0, float("inf"), float("-inf"), float("nan"),
                  "x", True, [1, 2], [10**9, 10**9, 10**9], []]
EXTREMES = st.sampled_from(EXTREME_VALUES)


def _leaves(tree: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for k, v in tree.items():
        out += _leaves(v, prefix + (k,)) if isinstance(v, dict) else [prefix + (k,)]
    return out


def _write_toml(tree: dict, prefix: tuple = ()) -> list[str]:
    lines = [f"[{'.'.join(prefix)}]"] if prefix else []
    lines += [f"{k} = {_toml(v)}" for k, v in tree.items() if not isinstance(v, dict)]
    for k, v in tree.items():
        if isinstance(v, dict):
            lines += _write_toml(v, prefix + (k,))
    return lines


@st.composite
def pipeline_files(draw, defaults: dict) -> str:
    """A pipeline TOML of the default settings with one or two values replaced by extreme ones."""
    tree = json_copy(defaults)
    leaves = _leaves(tree)
    for _ in range(draw(st.integers(1, 2))):
        path = draw(st.sampled_from(leaves))
        node = tree
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = draw(EXTREMES)
    return "\n".join(_write_toml(tree)) + "\n"


def json_copy(tree: dict) -> dict:
    return {k: json_copy(v) if isinstance(v, dict) else v for k, v in tree.items()}


@given(st.data())
def test_rgbd_pipelines(tmp_path_factory, rgbd, data):
    from lsn.rgbd.config import FEATURE_SECTIONS, SurfaceNormalConfig
    from lsn.rgbd.detector import SurfaceNormalDetector

    det, cloud, pose = rgbd
    text = data.draw(pipeline_files(to_dict(det.config)))
    tomllib.loads(text)  # the strategy writes valid TOML
    path = tmp_path_factory.mktemp("pipe") / "p.toml"
    path.write_text(text)
    cfg, err = clean(load_toml, SurfaceNormalConfig, path)
    if cfg is None:
        return
    cfg = dataclasses.replace(cfg, **{s: getattr(det.config, s) for s in FEATURE_SECTIONS})  # the model's features
    d = SurfaceNormalDetector(cfg)
    d.classifier_, d.feature_names_, d.training_ = det.classifier_, det.feature_names_, {}
    people, _ = clean(d.detect, cloud, pose=pose)
    if people is not None:
        _check_people(people)
    clean(d.detect, cloud, auto_floor=True)


def test_an_extreme_roi_is_refused_when_loaded(tmp_path):
    from lsn.rgbd.config import SurfaceNormalConfig

    path = tmp_path / "roi.toml"
    path.write_text("[roi]\nmin_height = -1e6\n")
    with pytest.raises(LsnError, match="layers, more than 200"):
        load_toml(SurfaceNormalConfig, path)
    with pytest.raises(LsnError, match="a folder, not a pipeline file"):
        load_toml(SurfaceNormalConfig, tmp_path)


@given(st.data())
def test_laser_and_voxel_pipelines(tmp_path_factory, laser, data):
    from lsn.laser.detector import DEFAULT_MODEL, LaserDetectorConfig, LaserLegDetector
    from lsn.voxel.detector import VoxelDetectorConfig

    det, scan = laser
    text = data.draw(pipeline_files(to_dict(det.config)))
    path = tmp_path_factory.mktemp("pipe") / "p.toml"
    path.write_text(text)
    cfg, _ = clean(load_toml, LaserDetectorConfig, path)
    if cfg is not None:
        d, _ = clean(LaserLegDetector.load, DEFAULT_MODEL, cfg)
        if d is not None:
            clean(d.detect, scan)
    text = data.draw(pipeline_files(to_dict(VoxelDetectorConfig())))
    path.write_text(text)
    clean(load_toml, VoxelDetectorConfig, path)
