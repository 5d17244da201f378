"""The detectors take what users hold (numpy, Open3D clouds, rosbags messages, tuples) and find the same people."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from lsn.errors import InputError
from lsn.io.bag import read_messages, write_pointclouds, write_scans
from lsn.io.inputs import as_points, as_scan
from lsn.laser.detector import LaserLegDetector
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.scan import LaserScan
from lsn.sim.analytic_laser import Scene2D, cast

REFUSED = ([[0.0, 0.0, 1.0]], "points.pcd", {"points": np.zeros((1, 3))})


def _message(path, topic: str):
    """The one message of ``topic``, as rosbags deserialises it from the bag."""
    ((_, msg),) = list(read_messages(path, topic))
    return msg


def _same(a: list, b: list) -> None:
    assert [d.to_json() for d in a] == [d.to_json() for d in b]


@pytest.fixture(scope="module")
def office():
    """The bench's simulated office (three people), its points float32-exact (PointCloud2 stores float32)."""
    from lsn.cli.bench_rgbd import simulated_frame

    frame, _ = simulated_frame()
    return frame.points.astype(np.float32).astype(np.float64), frame.pose


def test_rgbd_open3d_clouds_and_pointcloud2_give_the_numpy_people(office, tmp_path):
    cloud, pose = office
    det = SurfaceNormalDetector.default()
    base = det.detect(cloud, pose=pose)
    assert len(base) == 3
    flat = cloud.reshape(-1, 3)  # an Open3D cloud is unorganised; NaN points are kept
    legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(flat))
    tensor = o3d.t.geometry.PointCloud(o3d.core.Tensor(flat))
    write_pointclouds(tmp_path / "c.bag", "/cloud", [(1.5, cloud)])
    msg = _message(tmp_path / "c.bag", "/cloud")
    assert type(msg).__msgtype__ == "sensor_msgs/msg/PointCloud2"
    assert as_points(msg).shape == cloud.shape  # organised: (480, 640, 3)
    for given in (flat, legacy, tensor, msg):
        _same(det.detect(given, pose=pose), base)
    # the automatic floor takes the converted cloud too
    _same(det.detect(msg, auto_floor=True), det.detect(cloud, auto_floor=True))


@pytest.fixture(scope="module")
def scan() -> LaserScan:
    """Two people (four legs) in a room, float32-exact ranges and angles (LaserScan messages store float32)."""
    legs = [[2.0, -0.1, 0.06], [2.0, 0.1, 0.06], [3.0, 1.0, 0.06], [3.0, 1.2, 0.06]]
    walls = [[6, -6, 6, 6], [-6, 6, 6, 6], [-6, -6, 6, -6]]
    s, _ = cast(Scene2D(np.array(legs), np.array(walls, float)), noise=0.005, rng=np.random.default_rng(0))
    f32 = np.float32
    return LaserScan(s.ranges.astype(f32).astype(float), float(f32(s.angle_min)), float(f32(s.angle_increment)),
                     range_min=float(f32(s.range_min)), range_max=float(f32(s.range_max)))


def test_laser_messages_and_tuples_give_the_scan_people(scan, tmp_path):
    det = LaserLegDetector.default()
    base = det.detect(scan)
    assert len(base.people) >= 1
    write_scans(tmp_path / "s.bag", "/scan", [scan])
    msg = _message(tmp_path / "s.bag", "/scan")
    assert type(msg).__msgtype__ == "sensor_msgs/msg/LaserScan"
    as_tuple = (scan.ranges, scan.angle_min, scan.angle_increment)  # no range limits: inf is no return all the same
    for given in (msg, as_tuple, (list(scan.ranges), scan.angle_min, scan.angle_increment)):
        assert det.detect(given).to_json() == base.to_json()
    assert [d.to_json() for d in det.detect_batch([scan, msg, as_tuple])] == [base.to_json()] * 3


def test_voxel_open3d_clouds_give_the_numpy_people():
    pytest.importorskip("torch")
    from lsn.sim.analytic_voxel import SyntheticPerson, ceiling_sensors, render_frame
    from lsn.voxel.detector import VoxelCnnDetector

    poses = ceiling_sensors()
    people = [SyntheticPerson(0, 3.5, 5.0, 1.80), SyntheticPerson(1, 6.2, 4.2, 1.62)]
    clouds, _ = render_frame(people, poses, np.random.default_rng(11), camera=(256, 212, 70.6, 60.0))
    clouds = [np.asarray(c, dtype=np.float64).reshape(-1, 3) for c in clouds]
    det = VoxelCnnDetector.default()
    base = det.detect(clouds, poses)
    assert len(base) == 2
    legacy = [o3d.geometry.PointCloud(o3d.utility.Vector3dVector(c)) for c in clouds]
    tensor = [o3d.t.geometry.PointCloud(o3d.core.Tensor(c)) for c in clouds]
    _same(det.detect(legacy, poses), base)
    _same(det.detect(tensor, poses), base)
    _same(det.detect([legacy[0], tensor[1], *clouds[2:]], poses), base)  # sensor by sensor


@pytest.mark.parametrize("given", REFUSED, ids=["list", "str", "dict"])
def test_other_types_are_refused_naming_what_is_accepted(given, scan):
    name = type(given).__name__
    with pytest.raises(InputError, match=rf"cloud: got {name}; accepted: numpy.ndarray .*open3d.geometry.PointCloud, "
                                         r"open3d.t.geometry.PointCloud, a rosbags sensor_msgs/msg/PointCloud2 message"):
        SurfaceNormalDetector.default().detect(given, pose=np.eye(4))
    with pytest.raises(InputError, match=rf"scan: got {name}; accepted: lsn.scan.LaserScan, "
                                         r"a rosbags sensor_msgs/msg/LaserScan message, a tuple \(ranges"):
        LaserLegDetector.default().detect(given)
    pytest.importorskip("torch")
    from lsn.voxel.detector import VoxelCnnDetector

    with pytest.raises(InputError, match=rf"clouds\[1\]: got {name}; accepted: numpy.ndarray"):
        VoxelCnnDetector.default().detect([np.zeros((1, 3)), given], [np.eye(4), np.eye(4)])


def test_a_wrong_message_or_tuple_is_refused(scan, tmp_path):
    write_scans(tmp_path / "s.bag", "/scan", [scan])
    with pytest.raises(InputError, match="cloud: got a sensor_msgs/msg/LaserScan message; accepted"):
        as_points(_message(tmp_path / "s.bag", "/scan"))
    with pytest.raises(InputError, match=r"a tuple must be \(ranges, angle_min, angle_increment\), got 2 items"):
        as_scan((scan.ranges, 0.0))
    with pytest.raises(InputError, match="must be numbers"):
        as_scan((scan.ranges, "left", 0.1))
    empty = o3d.t.geometry.PointCloud()
    assert as_points(empty).shape == (0, 3) and as_points(o3d.geometry.PointCloud()).shape == (0, 3)
