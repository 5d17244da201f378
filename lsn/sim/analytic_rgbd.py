"""Analytic RGB-D scenes: a pinhole depth camera ray-cast against a floor, boxes and cylinders.

A small, dependency-free stand-in for the full simulator (:mod:`lsn.sim`), used by the
tests and as the fallback frame of ``lsn bench rgbd``: a person is a vertical cylinder
(radius ~0.2 m, ~1.7 m tall) with a sphere for a head, furniture and walls are axis-aligned
boxes. The camera follows the Kinect conventions (x right, y down, z forward; fx = fy = 525
at 640x480) and returns an organised cloud with NaN where no surface is within range, the
per-pixel person id (-1 none), and the sensor-to-floor pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lsn.geometry import KINECT_V1, CameraIntrinsics


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder (a person stand-in when ``person_id >= 0``), optional head sphere on top."""

    x: float
    y: float
    radius: float = 0.2
    height: float = 1.7
    z0: float = 0.0
    person_id: int = -1
    head: bool = True


@dataclass(frozen=True)
class Box:
    """An axis-aligned box (table, cupboard, wall)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


@dataclass
class AnalyticScene:
    """Floor at z = 0 plus boxes and cylinders (floor frame)."""

    boxes: list[Box] = field(default_factory=list)
    cylinders: list[Cylinder] = field(default_factory=list)


@dataclass(frozen=True)
class Camera:
    """Pinhole depth camera with the Kinect v1 intrinsics; ``scale`` shrinks the 640x480 image (0.25 -> 160x120)."""

    x: float = 0.0
    y: float = 0.0
    height: float = 1.2
    pitch_deg: float = 10.0
    yaw_deg: float = 0.0
    scale: float = 1.0
    max_range: float = 8.0
    noise: float = 0.0

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """:data:`lsn.geometry.KINECT_V1` scaled by ``scale``."""
        return KINECT_V1.scaled(self.scale)

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` of the image."""
        return self.intrinsics.shape

    def pose(self) -> np.ndarray:
        """Sensor-to-floor transform (camera x right, y down, z forward)."""
        pitch, yaw = np.deg2rad(self.pitch_deg), np.deg2rad(self.yaw_deg)
        fwd = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)])
        right = np.array([np.sin(yaw), -np.cos(yaw), 0.0])
        down = np.cross(fwd, right)
        t = np.eye(4)
        t[:3, 0], t[:3, 1], t[:3, 2] = right, down, fwd
        t[:3, 3] = [self.x, self.y, self.height]
        return t


def render(scene: AnalyticScene, camera: Camera, rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ray-cast ``scene``.

    Returns
    -------
    cloud : ndarray of shape (h, w, 3)
        Camera-frame points, NaN where nothing within ``max_range``.
    person_id : ndarray of shape (h, w) int64
    pose : ndarray of shape (4, 4)
        Sensor-to-floor transform.
    """
    intrinsics = camera.intrinsics
    h, w = intrinsics.shape
    dirs_c = intrinsics.ray_directions().reshape(-1, 3)
    pose = camera.pose()
    d = dirs_c @ pose[:3, :3].T  # floor frame; z-component of camera ray = 1 -> t is depth
    o = pose[:3, 3]
    best = np.full(len(d), np.inf)
    pid = np.full(len(d), -1, dtype=np.int64)
    # floor
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[:, 2] < 0, -o[2] / d[:, 2], np.inf)
    _take(best, pid, t, -1)
    for box in scene.boxes:
        _take(best, pid, _ray_box(o, d, np.asarray(box.lo), np.asarray(box.hi)), -1)
    for cyl in scene.cylinders:
        _take(best, pid, _ray_cylinder(o, d, cyl), cyl.person_id)
        if cyl.head:
            r = 0.55 * cyl.radius
            centre = np.array([cyl.x, cyl.y, cyl.z0 + cyl.height + r * 0.8])
            _take(best, pid, _ray_sphere(o, d, centre, r), cyl.person_id)
    miss = ~(best < 1e3)  # no hit, or a grazing hit beyond any range
    depth = np.where(miss, 0.0, best)
    if camera.noise > 0 and rng is not None:
        depth = depth + rng.normal(0.0, 1.0, len(depth)) * camera.noise * depth**2
    miss |= depth * np.linalg.norm(dirs_c, axis=1) > camera.max_range
    cloud = dirs_c * depth[:, None]
    cloud[miss] = np.nan
    pid[miss] = -1
    return cloud.reshape(h, w, 3), pid.reshape(h, w), pose


def _take(best: np.ndarray, pid: np.ndarray, t: np.ndarray, label: int) -> None:
    closer = (t > 1e-6) & (t < best)
    best[closer] = t[closer]
    pid[closer] = label


def _ray_box(o: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (lo - o) * inv
        t2 = (hi - o) * inv
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tmax >= tmin) & (tmax > 0)
    t = np.where(tmin > 0, tmin, tmax)
    return np.where(hit, t, np.inf)


def _ray_cylinder(o: np.ndarray, d: np.ndarray, c: Cylinder) -> np.ndarray:
    ox, oy = o[0] - c.x, o[1] - c.y
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (ox * d[:, 0] + oy * d[:, 1])
    cc = ox * ox + oy * oy - c.radius**2
    disc = b * b - 4 * a * cc
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (-b - np.sqrt(disc)) / (2 * a)
    z = o[2] + t * d[:, 2]
    side = np.where((disc >= 0) & (z >= c.z0) & (z <= c.z0 + c.height), t, np.inf)
    # top cap
    with np.errstate(divide="ignore", invalid="ignore"):
        tc = (c.z0 + c.height - o[2]) / d[:, 2]
    px, py = ox + tc * d[:, 0], oy + tc * d[:, 1]
    cap = np.where((px * px + py * py <= c.radius**2) & (tc > 0), tc, np.inf)
    return np.minimum(np.nan_to_num(side, nan=np.inf), np.nan_to_num(cap, nan=np.inf))


def _ray_sphere(o: np.ndarray, d: np.ndarray, centre: np.ndarray, r: float) -> np.ndarray:
    oc = o - centre
    a = np.einsum("ij,ij->i", d, d)
    b = 2 * d @ oc
    cc = oc @ oc - r * r
    disc = b * b - 4 * a * cc
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / (2 * a)
    return np.where(disc >= 0, t, np.inf)


def random_scene(
    rng: np.random.Generator,
    n_people: int,
    *,
    n_boxes: int = 3,
    camera: Camera | None = None,
    min_separation: float = 0.6,
) -> tuple[AnalyticScene, Camera]:
    """A random room in front of the camera: ``n_people`` cylinders and ``n_boxes`` pieces of furniture."""
    cam = camera or Camera(height=float(rng.uniform(0.8, 1.6)), pitch_deg=float(rng.uniform(0, 25)))
    boxes = [Box((6.0, -4.0, 0.0), (6.2, 4.0, 2.6)), Box((0.0, 3.0, 0.0), (6.0, 3.2, 2.6))]
    taken: list[tuple[float, float, float]] = []
    for _ in range(n_boxes):
        for _try in range(20):
            x, y = rng.uniform(1.2, 5.0), rng.uniform(-2.0, 2.0)
            sx, sy = rng.uniform(0.3, 1.4), rng.uniform(0.3, 1.0)
            if all(np.hypot(x - a, y - b) > r + max(sx, sy) for a, b, r in taken):
                break
        kind = rng.integers(3)
        top = [rng.uniform(0.7, 0.8), rng.uniform(0.4, 0.5), rng.uniform(1.0, 2.0)][kind]
        boxes.append(Box((x - sx / 2, y - sy / 2, 0.0), (x + sx / 2, y + sy / 2, top)))
        taken.append((x, y, max(sx, sy) / 2))
    cyls = []
    for pid in range(n_people):
        for _try in range(50):
            x, y = rng.uniform(1.0, 4.8), rng.uniform(-1.8, 1.8)
            if all(np.hypot(x - a, y - b) > r + min_separation for a, b, r in taken):
                break
        cyls.append(Cylinder(x, y, float(rng.uniform(0.15, 0.25)), float(rng.uniform(1.5, 1.9)), person_id=pid))
        taken.append((x, y, 0.25))
    return AnalyticScene(boxes, cyls), cam
