"""Far from a Kinect the surface is a stack of flat depth planes: the 5x5x5 shell pairs, the far normals
that see through the stack, and the detector that finds a person 4.6 m from a level camera."""

import math

import numpy as np
import pytest

from lsn.rgbd.clustering import ClusteringConfig, cluster_layers
from lsn.rgbd.config import KINECT_V1_DEPTH_STEP
from lsn.rgbd.normals import NormalsConfig, estimate_normals
from lsn.voxel_grid import VoxelGrid, shell_pairs


def _brute_shell(cells: np.ndarray, select: np.ndarray) -> set[tuple[int, int]]:
    cheb = np.abs(cells[:, None, :] - cells[None, :, :]).max(-1)
    out = set()
    for a in np.flatnonzero(select):
        for b in np.flatnonzero(cheb[a] == 2):
            out.add((min(a, b), max(a, b)))
    return out


def test_shell_pairs_are_the_voxels_two_cells_away_of_the_selected_ones_each_pair_once():
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 0.3, (400, 3))
    grid = VoxelGrid()
    vox = grid(pts)
    select = rng.random(len(vox.centroids)) < 0.3
    sp = shell_pairs(vox.centroids, vox.cells, select)
    got = [(min(a, b), max(a, b)) for a, b in zip(sp.i.tolist(), sp.j.tolist())]
    assert len(got) == len(set(got))  # once
    assert set(got) == _brute_shell(vox.cells, select)
    assert select[sp.i].all()  # i is always a selected voxel
    np.testing.assert_allclose(sp.d, vox.centroids[sp.j] - vox.centroids[sp.i])
    np.testing.assert_allclose(sp.d2, (sp.d**2).sum(1))
    assert grid.shell_pairs(vox, select).i.tolist() == sp.i.tolist()  # the grid's reused table gives the same
    empty = shell_pairs(vox.centroids, vox.cells, np.zeros(len(vox.centroids), dtype=bool))
    assert len(empty.i) == 0 and empty.d.shape == (0, 3)


def _quantised_slope(distance: float, slope_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """A vertical board 0.5 m wide, turned ``slope_deg`` from facing the sensor at the origin, ``distance`` m
    away along x, its depth rounded to a Kinect v1's disparity steps there; and its true normal."""
    t = math.radians(slope_deg)
    s, z = np.meshgrid(np.linspace(-0.25, 0.25, 120), np.arange(0.0, 0.5, 0.005))
    x = distance + s * math.sin(t)
    y = s * math.cos(t)
    step = KINECT_V1_DEPTH_STEP * distance**2
    x = np.round(x / step) * step
    normal = np.array([-math.cos(t), math.sin(t), 0.0])  # towards the sensor
    return np.stack([x, y, z], -1).reshape(-1, 3), normal


@pytest.mark.parametrize(("slope", "within"), [(35.0, 25.0), (45.0, 10.0), (55.0, 10.0), (70.0, 10.0)])
def test_far_normals_see_the_slope_through_the_depth_planes(slope, within):
    """At 4.6 m the 3x3x3 block holds one depth plane: its normals face the sensor whatever the board's
    slope; with the range step the 5x5x5 block spans the planes and the median normal is the board's
    (at 35 deg the planes' edges are 8.6 cm apart, more than the 7.5 cm radius: only part of the way)."""
    pts, normal = _quantised_slope(4.6, slope)
    grid = VoxelGrid()
    vox = grid(pts)
    sensor = np.zeros(3)
    pairs = grid.pairs(vox)
    plain = estimate_normals(vox.centroids, sensor, NormalsConfig(method="grid"), pairs=pairs)
    far_cfg = NormalsConfig(method="grid", range_step=KINECT_V1_DEPTH_STEP)
    far = estimate_normals(vox.centroids, sensor, far_cfg, pairs=pairs, cells=vox.cells)

    def angle(n):
        ok = np.linalg.norm(n, axis=1) > 0.5
        return np.degrees(np.arccos(np.clip(np.median(n[ok] @ normal), -1, 1)))

    assert angle(plain) > slope - 5  # faces the sensor, not the board
    assert angle(far) < within
    # the shared shell pairs give the same normals as computing them here
    sel = KINECT_V1_DEPTH_STEP * (vox.centroids**2).sum(1) > far_cfg.far_step
    shared = estimate_normals(vox.centroids, sensor, far_cfg, pairs=pairs, shell=shell_pairs(vox.centroids, vox.cells, sel))
    np.testing.assert_allclose(shared, far)


def test_near_normals_are_unchanged_by_the_range_step():
    pts, _ = _quantised_slope(2.5, 40.0)
    far_pts, _ = _quantised_slope(4.8, 40.0)
    pts = np.concatenate([pts, far_pts + [0.0, 1.0, 0.0]])
    grid = VoxelGrid()
    vox = grid(pts)
    pairs = grid.pairs(vox)
    sensor = np.zeros(3)
    plain = estimate_normals(vox.centroids, sensor, NormalsConfig(method="grid"), pairs=pairs)
    far = estimate_normals(vox.centroids, sensor, NormalsConfig(method="grid", range_step=KINECT_V1_DEPTH_STEP),
                           pairs=pairs, cells=vox.cells)
    near = KINECT_V1_DEPTH_STEP * (vox.centroids**2).sum(1) <= NormalsConfig().far_step
    assert near.sum() > 100 and (~near).sum() > 100
    np.testing.assert_array_equal(far[near], plain[near])  # bit for bit
    assert not np.allclose(far[~near], plain[~near])


def test_far_normals_need_cells_or_shell_pairs():
    pts, _ = _quantised_slope(4.6, 40.0)
    grid = VoxelGrid()
    vox = grid(pts)
    with pytest.raises(ValueError, match="cells"):
        estimate_normals(vox.centroids, np.zeros(3), NormalsConfig(method="grid", range_step=KINECT_V1_DEPTH_STEP),
                         pairs=grid.pairs(vox))
    with pytest.raises(ValueError, match="far_step"):
        NormalsConfig(range_step=-1.0)


def test_clustering_with_shared_shell_pairs_equals_its_own():
    pts, _ = _quantised_slope(4.6, 50.0)
    grid = VoxelGrid()
    vox = grid(pts)
    layers = (vox.centroids[:, 2] // 0.25).astype(int)
    cfg = ClusteringConfig(0.06, min_size=3, method="grid", range_step=KINECT_V1_DEPTH_STEP)
    own = cluster_layers(vox.centroids, layers, cfg, pairs=grid.pairs(vox), origin=np.zeros(3), cells=vox.cells)
    everyone = np.ones(len(vox.centroids), dtype=bool)  # a superset of the far voxels
    shared = cluster_layers(vox.centroids, layers, cfg, pairs=grid.pairs(vox), origin=np.zeros(3),
                            shell=shell_pairs(vox.centroids, vox.cells, everyone))
    assert own[1] == shared[1] >= 2
    np.testing.assert_array_equal(own[0], shared[0])


def test_the_shipped_detector_finds_a_person_46_m_from_a_level_camera():
    """The case the far rules are for: a simulated person alone 4.6 m in front of a level Kinect v1,
    1.2 m high (with the 3x3x3 normals the shipped detector of before found 2 of 12 such frames)."""
    from lsn.rgbd.detector import SurfaceNormalDetector
    from lsn.sim.camera import DepthCamera, robot_camera_pose
    from lsn.sim.people import make_person, random_pose_kwargs, sample_body
    from lsn.sim.scene import Scene

    det = SurfaceNormalDetector.default()
    assert det.config.normals.range_step == det.config.clustering.range_step == KINECT_V1_DEPTH_STEP
    camera = DepthCamera()
    found = 0
    for seed in range(100, 108):
        rng = np.random.default_rng(seed)
        scene = Scene(kind="far person")
        yaw = float(rng.uniform(-math.pi, math.pi))
        objs, truth = make_person(0, sample_body(rng), "standing", (4.6, 0.0), yaw, **random_pose_kwargs("standing", rng))
        scene.add_person(objs, truth)
        frame = camera.render(scene, robot_camera_pose(0.0, 0.0, 0.0, height=1.2, tilt=0.0), rng, visibility=False)
        people = det.detect(frame.points, pose=frame.pose)
        assert len(people) <= 1  # never two people of one body
        found += any(np.linalg.norm(p.floor_position[:2] - [4.6, 0.0]) < 0.3 for p in people)
    assert found >= 7
