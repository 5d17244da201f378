"""Floor and sensor pose: transforms, planes of either sign, the floor found under a table, the floor over a sequence."""

import numpy as np
import pytest

from lsn.errors import InputError, NoFloorError, NotFittedError
from lsn.geometry import invert_pose, transform_points
from lsn.rgbd.floor import FloorConfig, FloorTracker, estimate_floor, pose_from_plane, sensor_axes
from lsn.sim.analytic_rgbd import AnalyticScene, Box, Camera, Cylinder, render


def _camera_plane(height: float, pitch_deg: float) -> np.ndarray:
    cam = Camera(height=height, pitch_deg=pitch_deg)
    pose = cam.pose()
    n = pose[2, :3]  # floor normal in the camera frame
    return np.array([*n, pose[2, 3]])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_pose_from_plane_puts_the_floor_at_zero_either_sign(sign):
    plane = _camera_plane(1.3, 20.0) * sign
    pose = pose_from_plane(plane)
    assert pose[2, 3] == pytest.approx(1.3)  # sensor height
    # a point on the floor, 2 m ahead in the floor frame, maps to z = 0
    cam = Camera(height=1.3, pitch_deg=20.0)
    floor_pt = np.array([[2.0, 0.5, 0.0]])
    in_cam = transform_points(floor_pt, invert_pose(cam.pose()))
    assert transform_points(in_cam, pose)[0, 2] == pytest.approx(0.0, abs=1e-9)
    # x of the floor frame is the camera's forward axis projected on the floor
    assert pose[0, :3] @ np.array([0, 0, 1.0]) > 0.9


def test_a_zero_plane_normal_is_refused():
    with pytest.raises(InputError, match="normal"):
        pose_from_plane([0.0, 0.0, 0.0, 1.0])


def test_floor_found_under_a_table_top_not_the_table():
    # a big table top fills half of the view; the floor is visible in front of it
    scene = AnalyticScene(boxes=[Box((2.0, -1.5, 0.0), (3.5, 1.5, 0.75))])
    cam = Camera(height=1.4, pitch_deg=30.0, scale=0.25)
    cloud, _, pose = render(scene, cam)
    world = transform_points(cloud.reshape(-1, 3), pose)
    assert np.mean(world[:, 2] > 0.74) > 0.1  # the table top is a large competing horizontal plane
    plane = estimate_floor(cloud.reshape(-1, 3))
    assert plane[3] == pytest.approx(1.4, abs=0.02)  # the floor, 1.4 m below; the table is 0.65 m below
    np.testing.assert_allclose(plane[:3], pose[2, :3], atol=0.02)


def test_floor_ignores_walls_and_errors_without_floor():
    # a wall straight ahead and nothing else: no floor
    wall = np.stack(np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40)), -1).reshape(-1, 2)
    pts = np.c_[wall, np.full(len(wall), 3.0)]
    with pytest.raises(NoFloorError, match="no floor"):  # an InputError the caller can tell from a bad cloud
        estimate_floor(pts, FloorConfig(min_points=50))
    with pytest.raises(InputError):
        estimate_floor(np.full((100, 3), np.nan))


# ---------------------------------------------------------------- a high camera over a sequence
# A camera 2.4 m up, pitched 27 deg down and rolled 11 deg, over a lab with two rows of desks
# (the fixed camera): people walk in, then two stand right under it.
LAB = [Box((2.2, -2.5, 0.0), (3.0, -0.5, 0.75)), Box((2.2, 0.5, 0.0), (3.0, 2.5, 0.75)),
       Box((4.0, -2.5, 0.0), (4.8, -0.5, 0.75)), Box((4.0, 0.5, 0.0), (4.8, 2.5, 0.75)),
       Box((6.0, -4.0, 0.0), (6.2, 4.0, 2.6))]
UNDER = [Cylinder(0.6, -0.3, 0.28, 1.9, person_id=0), Cylinder(0.7, 0.3, 0.28, 1.85, person_id=1)]


def _lab_frame(people=(), height=2.4, boxes=LAB, roll_deg=11.0):
    """An organised (240, 320, 3) cloud of the lab, its person ids and the true floor plane (camera frame)."""
    cloud, pid, pose = render(AnalyticScene(list(boxes), list(people)), Camera(height=height, pitch_deg=27.0, scale=0.5))
    a = np.deg2rad(roll_deg)
    rot = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])  # about the optical axis
    roll = np.eye(4)
    roll[:3, :3] = rot
    pose = pose @ invert_pose(roll)
    return cloud @ rot.T, pid, np.array([*pose[2, :3], pose[2, 3]])


def _height_and_angle(plane, truth):
    return plane[3], np.degrees(np.arccos(np.clip(plane[:3] @ truth[:3], -1.0, 1.0)))


def test_the_fit_rejects_the_head_and_shoulders_of_people_right_under_a_high_camera():
    cloud, pid, truth = _lab_frame(UNDER)
    assert (pid[int(0.6 * len(pid)):] >= 0).mean() > 0.8  # they cover most of the bottom of the image
    height, angle = _height_and_angle(estimate_floor(cloud.reshape(-1, 3)), truth)
    assert height == pytest.approx(2.4, abs=0.02) and angle < 1.0  # not their heads, 0.5 m below the camera
    # a plane the sensor is not min_height-max_height above is never the floor
    with pytest.raises(InputError, match="2.40 m from the sensor, outside 0.2-2 m"):
        estimate_floor(_lab_frame(boxes=[])[0].reshape(-1, 3), FloorConfig(max_height=2.0))


def test_the_tracker_keeps_the_floor_under_people_and_without_floor_and_refits_a_moved_camera():
    wall = [Box((0.8, -4.0, 0.0), (1.0, 4.0, 3.0))]  # a wall right in front: no floor in view
    frames = [
        _lab_frame(),
        _lab_frame([Cylinder(3.5, 0.0, 0.22, 1.8, person_id=0)]),
        _lab_frame([Cylinder(1.5, 0.0, 0.22, 1.8, person_id=0)]),
        _lab_frame(UNDER),
        _lab_frame(boxes=LAB + wall),
        _lab_frame(),
        _lab_frame(height=1.5),  # the camera moved down
        _lab_frame([Cylinder(2.5, 0.0, 0.22, 1.8, person_id=0)], height=1.5),
        _lab_frame(height=2.0, roll_deg=0.0),  # moved up and turned
    ]
    tracker = FloorTracker()
    seen = []
    for cloud, _, truth in frames:
        plane = tracker.update(cloud)
        seen.append((tracker.status_, *_height_and_angle(plane, truth)))
    statuses = [s for s, _, _ in seen]
    assert statuses == ["fit", "checked", "checked", "checked", "kept", "checked", "refit", "checked", "refit"], seen
    true_heights = [2.4] * 6 + [1.5, 1.5, 2.0]
    for k, (status, height, angle) in enumerate(seen):
        assert height == pytest.approx(true_heights[k], abs=0.02), (k, seen)  # the frame without floor: the last good one
        assert angle < 1.0 or status == "kept", (k, seen)
    assert (tracker.n_frames_, tracker.n_fits_, tracker.n_kept_) == (9, 4, 1)  # fitted only when the check failed


def test_the_check_fails_when_the_camera_moves():
    cloud, _, truth = _lab_frame()
    tracker = FloorTracker()
    tracker.update(cloud)
    assert tracker.check(cloud)
    for height in (2.3, 2.5):  # 10 cm lower (nothing on the old floor) and higher (the floor below it)
        assert not tracker.check(_lab_frame(height=height)[0])
    assert not tracker.check(_lab_frame(roll_deg=16.0)[0])  # rolled 5 deg more: half the floor below the old plane
    assert not tracker.check(np.full((10, 10, 3), np.nan))
    with pytest.raises(NotFittedError):
        FloorTracker().check(cloud)
    with pytest.raises(InputError, match="no floor"):  # no floor in the first frame: nothing to keep
        FloorTracker().update(_lab_frame(boxes=[Box((0.8, -4.0, 0.0), (1.0, 4.0, 3.0))])[0])


def test_the_detector_takes_the_tracker(analytic_detector):
    cloud, _, truth = _lab_frame()
    tracker = analytic_detector.floor_tracker()
    assert tracker.config == analytic_detector.config.floor
    for _ in range(3):
        analytic_detector.detect(cloud, floor_tracker=tracker)
        assert analytic_detector.last_pose_[2, 3] == pytest.approx(2.4, abs=0.02)
    assert (tracker.n_frames_, tracker.n_fits_) == (3, 1)
    with pytest.raises(InputError, match="exactly one"):
        analytic_detector.detect(cloud, auto_floor=True, floor_tracker=tracker)


# ---------------------------------------------------------------- the frame the cloud comes in
# optical (x right, y down, z forward) -> camera_link (x forward, y left, z up), as ROS drivers publish both
TO_LINK = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def test_an_optical_frame_image_gives_exactly_the_default_axes(real_file):
    cfg = FloorConfig()
    for cloud in (_lab_frame()[0], _lab_frame(height=1.2, roll_deg=0.0)[0]):
        got = sensor_axes(cloud, cfg)
        assert (got.down, got.forward) == (cfg.down, cfg.forward)
    from lsn.io.cloud import read_cloud

    real = read_cloud(real_file("rgbd/pcl/office1.pcd"), organized=True).points  # a real Kinect
    assert real.shape == (480, 640, 3)
    got = sensor_axes(real, cfg)
    assert got is not cfg  # read off the image, not left as configured
    assert (got.down, got.forward) == (cfg.down, cfg.forward)


def test_a_camera_link_cloud_finds_the_same_floor_and_people(analytic_detector):
    cloud, _, truth = _lab_frame([Cylinder(3.5, 0.4, 0.22, 1.8, person_id=0)], roll_deg=0.0)
    link = cloud @ TO_LINK.T
    got = sensor_axes(link, FloorConfig())
    assert got.down == (0.0, 0.0, -1.0) and got.forward == (1.0, 0.0, 0.0)
    plane = estimate_floor(link)  # an organised cloud: its image says where down is
    np.testing.assert_allclose(plane[:3], TO_LINK @ truth[:3], atol=0.02)
    assert plane[3] == pytest.approx(2.4, abs=0.02)
    # the defaults on the flattened cloud look for a floor along camera_link's y: a wall, or nothing
    with pytest.raises(InputError, match=r"up direction \(0.0, -1.0, 0.0\).*\[floor\] down"):
        estimate_floor(link.reshape(-1, 3), FloorConfig(min_points=5000))
    det = analytic_detector
    base = det.detect(cloud, auto_floor=True)
    assert len(base) >= 1
    for kwargs in ({"auto_floor": True}, {"floor_tracker": det.floor_tracker()},
                   {"floor_plane": np.r_[TO_LINK @ truth[:3], truth[3]]}):
        people = det.detect(link, **kwargs)
        assert len(people) == len(base), kwargs
        for a, b in zip(people, base):  # the same floor frame; positions in the caller's frame
            np.testing.assert_allclose(a.floor_position, b.floor_position, atol=0.03)
            np.testing.assert_allclose(a.position, TO_LINK @ b.position, atol=0.03)


def test_given_axes_and_what_is_no_cameras_image_keep_the_configured_axes():
    link = _lab_frame(roll_deg=0.0)[0] @ TO_LINK.T
    given = FloorConfig(axes="given")
    assert sensor_axes(link, given) is given
    with pytest.raises(InputError, match="no floor"):
        estimate_floor(link, FloorConfig(axes="given", min_points=5000))
    # an unorganised camera_link cloud works with the axes set
    plane = estimate_floor(link.reshape(-1, 3), FloorConfig(down=(0.0, 0.0, -1.0), forward=(1.0, 0.0, 0.0)))
    assert plane[3] == pytest.approx(2.4, abs=0.02)
    rng = np.random.default_rng(0)
    cfg = FloorConfig()
    for cloud in (rng.normal(size=(48, 64, 3)),  # points that do not fan out with the pixels
                  np.full((48, 64, 3), np.nan), link[:4], link.reshape(-1, 3), link[:, :1]):
        assert sensor_axes(cloud, cfg) is cfg
    for bad in ((0.0, 0.0, 0.0), (np.nan, 1.0, 0.0)):
        with pytest.raises(InputError, match="FloorConfig.down"):
            FloorConfig(down=bad)
    with pytest.raises(InputError, match="axes"):
        FloorConfig(axes="optical")


def test_a_far_real_floor_does_not_wander_with_the_ransac_sample(real_file):
    """office1.pcd: a Kinect 1.38 m up sees its floor only 3.5-5 m away, 5 % of the pixels, in depth steps of 4-6 cm.
    The plane fitted to a few hundred sampled points wandered with the seed (1.30-1.39 m, and once a 45 deg slope
    beside a chair base); refitted to the whole cloud it is one plane."""
    import dataclasses

    from lsn.io.cloud import read_cloud

    cloud = read_cloud(real_file("rgbd/pcl/office1.pcd"), organized=True).points
    planes = np.array([estimate_floor(cloud, dataclasses.replace(FloorConfig(), seed=s)) for s in range(8)])
    assert np.ptp(planes[:, 3]) < 0.01, planes[:, 3]
    mean = planes[:, :3].mean(axis=0) / np.linalg.norm(planes[:, :3].mean(axis=0))
    assert np.degrees(np.arccos(np.clip(planes[:, :3] @ mean, -1, 1))).max() < 0.2
    assert planes[0, 3] == pytest.approx(1.38, abs=0.02)


def test_a_floor_rolled_beyond_max_roll_is_no_floor():
    """The floor of a camera rolled 20 deg about its optical axis is found; rolled 35 deg it is refused as a floor
    (a slope or a furniture face seen sideways) unless max_roll_deg allows it."""
    for roll, cfg, found in ((20.0, FloorConfig(), True), (35.0, FloorConfig(), False),
                             (35.0, FloorConfig(max_roll_deg=40.0), True)):
        cloud, _, truth = _lab_frame(roll_deg=roll)
        if not found:
            with pytest.raises(InputError, match="rolled at most 25 deg"):
                estimate_floor(cloud.reshape(-1, 3), cfg)
            continue
        height, angle = _height_and_angle(estimate_floor(cloud.reshape(-1, 3), cfg), truth)
        assert height == pytest.approx(2.4, abs=0.02) and angle < 1.0, roll
    with pytest.raises(InputError, match="max_roll_deg"):
        FloorConfig(max_roll_deg=0.0)


def test_the_floor_bench_counts_the_fits_that_found_no_floor():
    from lsn.cli.bench_floor import floor_stability

    wall = np.stack(np.meshgrid(np.linspace(-1, 1, 60), np.linspace(-1, 1, 60), [3.0]), -1).reshape(-1, 3)  # no floor
    out = floor_stability(wall, seeds=2)
    assert out["fits"] == 2 and out["failed"] == 2 and "no floor found" in out["first_failure"]
    assert "height_median" not in out
