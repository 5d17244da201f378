"""Simulated people rendered into real people-free depth clouds (composite frames).

A real organised cloud of a room with nobody in it (:class:`Background`: the points of a real
Kinect or Xtion, NaN where it saw nothing) supplies the clutter and the sensor; the simulator
supplies people (and what comes with them: a sitter's chair, an occluding cupboard) with their
ground truth. :func:`composite` renders the inserted objects with :class:`~lsn.sim.camera.DepthCamera`
(its noise, depth quantisation and dropouts) from the background's own camera pose and merges the
two depth images pixel by pixel, as a z-buffer:

* where both saw something, the nearer depth wins (a desk in front of a person hides the person,
  a person in front of a wall hides the wall);
* where the real sensor saw nothing (NaN) but a simulated person stands, the person's depth is
  taken: a real sensor returns the person there (the background is missing for reasons of its
  own: too far, too dark, a shadow), so the person is never cut by the background's holes;
* where the simulated render has no return (nothing inserted there, or the simulated sensor
  dropped the pixel) the real measurement, or its absence, stays.

The background's floor is estimated once (:func:`lsn.rgbd.floor.estimate_floor`) and gives the
camera -> floor pose; the simulated objects stand in that floor frame (z up, floor at 0), so a
person's feet meet the real floor. :func:`free_positions` finds the floor cells where a person
can stand: the real floor was seen there and no real point 0.1-2 m high is within reach.

The merged frame is an :class:`~lsn.io.frames.RGBDFrame` whose ``person_id`` marks the pixels
a person won, whose ``object_class`` gives the inserted objects' classes (-1 for the real
background) and whose ``visible_fraction`` is the simulated one times the share of the person's
pixels that the real background did not hide, so that
:meth:`lsn.sim.camera.DepthCamera.in_sight_fraction` applies as to a simulated frame.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsn.errors import InputError
from lsn.geometry import KINECT_V1, CameraIntrinsics, transform_points, validate_pose
from lsn.io.cloud import read_cloud
from lsn.io.frames import RGBDFrame
from lsn.rgbd.floor import FloorConfig, estimate_floor, pose_from_plane
from lsn.sim.camera import DepthCamera
from lsn.sim.scene import Scene

log = logging.getLogger(__name__)

__all__ = ["Background", "composite", "free_positions", "load_background"]


@dataclass(frozen=True, eq=False)
class Background:
    """A real people-free organised depth cloud and its camera -> floor pose.

    Attributes
    ----------
    name : str
        Where it came from (a file name).
    points : ndarray of shape (h, w, 3)
        Sensor-frame points (camera optical frame: x right, y down, z forward), metres, NaN where
        the sensor saw nothing.
    pose : ndarray of shape (4, 4)
        Camera -> floor frame (z up, floor at 0), estimated once from the cloud.
    intrinsics : CameraIntrinsics
        The pinhole model the cloud's pixels follow.
    """

    name: str
    points: np.ndarray
    pose: np.ndarray
    intrinsics: CameraIntrinsics = KINECT_V1

    def __post_init__(self) -> None:
        p = self.points
        intr = self.intrinsics
        if p.ndim != 3 or p.shape != (intr.height, intr.width, 3):
            raise InputError(f"Background {self.name}: points must be organised ({intr.height}, {intr.width}, 3), got {p.shape}")
        validate_pose(self.pose, f"Background {self.name} pose")

    @property
    def camera_height(self) -> float:
        """Height of the camera above the floor (m)."""
        return float(self.pose[2, 3])

    def floor_points(self) -> np.ndarray:
        """The valid points in the floor frame, shape (n, 3)."""
        p = self.points.reshape(-1, 3)
        ok = np.isfinite(p).all(axis=1)
        return transform_points(p[ok], self.pose)


def load_background(path: str | Path, *, name: str | None = None, plane: np.ndarray | None = None) -> Background:
    """Read a real people-free organised cloud (.pcd/.ply/.npz) and estimate its floor once.

    Parameters
    ----------
    path : str or Path
    name : str, optional
        Default: the file name.
    plane : ndarray of shape (4,), optional
        The floor plane ``a, b, c, d`` in the sensor frame, if known; default: estimated
        (:func:`lsn.rgbd.floor.estimate_floor`).

    Raises
    ------
    InputError
        The cloud is not organised like a 640x480 Kinect image.
    """

    path = Path(path)
    points = np.asarray(read_cloud(path, organized=True).points, dtype=np.float64)
    if points.ndim != 3:
        raise InputError(f"{path}: a background must be an organised (h, w, 3) cloud, got {points.shape}")
    intr = KINECT_V1 if points.shape[:2] == (KINECT_V1.height, KINECT_V1.width) else None
    if intr is None:
        raise InputError(f"{path}: a background must be a {KINECT_V1.width}x{KINECT_V1.height} Kinect cloud, got {points.shape}")
    cfg = FloorConfig()
    if plane is None:
        plane = estimate_floor(points.reshape(-1, 3), cfg)
    pose = pose_from_plane(plane, cfg.forward)
    log.info("background %s: camera %.2f m above its floor", path.name, pose[2, 3])
    return Background(name or path.name, points, pose, intr)


def free_positions(
    background: Background,
    *,
    cell: float = 0.1,
    clearance: float = 0.3,
    obstacle_height: tuple[float, float] = (0.1, 2.0),
    floor_band: float = 0.04,
    min_distance: float = 0.8,
) -> np.ndarray:
    """Floor cells where a person can stand in the background.

    A cell counts when the real floor was measured in it (a point within ``floor_band`` of
    z = 0) and no real point ``obstacle_height`` high lies within ``clearance`` of its centre
    (furniture, walls), at least ``min_distance`` from the camera on the floor.

    Returns
    -------
    ndarray of shape (k, 2)
        Floor-frame (x, y) of the free cell centres.
    """
    p = background.floor_points()
    floor = p[np.abs(p[:, 2]) <= floor_band]
    obst = p[(p[:, 2] >= obstacle_height[0]) & (p[:, 2] <= obstacle_height[1])]
    if len(floor) == 0:
        return np.zeros((0, 2))
    cells = np.unique(np.floor(floor[:, :2] / cell).astype(np.int64), axis=0)
    centres = (cells + 0.5) * cell
    if len(obst):
        from scipy.spatial import cKDTree

        d, _ = cKDTree(obst[:, :2]).query(centres, k=1, distance_upper_bound=clearance)
        centres = centres[~np.isfinite(d)]
    cam = background.pose[:2, 3]
    return centres[np.linalg.norm(centres - cam, axis=1) >= min_distance]


def composite(
    background: Background,
    scene: Scene,
    rng: np.random.Generator,
    *,
    camera: DepthCamera | None = None,
    visibility: bool = True,
) -> RGBDFrame:
    """Render ``scene`` (the inserted objects, floor frame) into ``background`` with a per-pixel z-buffer.

    Parameters
    ----------
    background : Background
    scene : Scene
        People and any objects that come with them, in the background's floor frame; no floor or
        walls (the real ones are in the background).
    rng : numpy.random.Generator
        Source of the simulated sensor's noise.
    camera : DepthCamera, optional
        The simulated sensor (default: Kinect v1 with the background's intrinsics).
    visibility : bool
        Compute ``visible_fraction`` (the simulated one times the share not hidden by the background).

    Returns
    -------
    RGBDFrame
        Organised (h, w, 3) points in the background's sensor frame, ``pose`` the background's,
        ``person_id`` / ``object_class`` of the inserted objects (-1 on the real background),
        the scene's ``people``.
    """
    if camera is None:
        camera = DepthCamera()
    if camera.config.intrinsics != background.intrinsics:
        raise InputError(f"composite: the camera's intrinsics {camera.config.intrinsics} differ from the background's")
    sim = camera.render(scene, background.pose, rng, visibility=visibility)
    bg = background.points
    z_bg = bg[..., 2]
    z_sim = sim.points[..., 2]
    with np.errstate(invalid="ignore"):
        take = np.isfinite(z_sim) & ~(z_bg <= z_sim)  # nearer wins; a missing background pixel loses
    points = np.where(take[..., None], sim.points, bg)
    person_id = np.where(take, sim.person_id, -1).astype(np.int32)
    object_class = np.where(take, sim.object_class, -1).astype(np.int32)
    vis: dict[int, float] = {}
    if visibility:
        for pid, frac in sim.visible_fraction.items():
            before = int(np.count_nonzero(sim.person_id == pid))
            after = int(np.count_nonzero(person_id == pid))
            vis[pid] = float(frac) * (after / before if before else 0.0)
    colors = None
    if sim.colors is not None:
        grey = np.nan_to_num(np.clip(255.0 * (1.0 - z_bg / 6.0), 30, 220), nan=0.0).astype(np.uint8)
        colors = np.where(take[..., None], sim.colors, grey[..., None])
    return RGBDFrame(
        points=points,
        pose=background.pose.copy(),
        person_id=person_id,
        object_class=object_class,
        intrinsics=background.intrinsics,
        people=list(scene.people),
        visible_fraction=vis,
        stamp=sim.stamp,
        colors=colors,
        mixed=np.where(take, sim.mixed, False) if sim.mixed is not None else None,
    )
