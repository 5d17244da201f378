"""A small ray-cast multi-Kinect scene with an analytic answer, for the voxel detector's tests.

An analytic stand-in for the project simulator (:mod:`lsn.sim`, which ``lsn detect voxel
--simulate`` and ``lsn bench voxel`` use): the floor, axis-
aligned boxes (machines, crates) and people built of ellipsoids (legs, torso, arms,
head), seen by ideal Kinect v2 depth cameras (512 x 424 pixels, 70.6 x 60 deg field of
view) with range-dependent depth noise. Every pixel also carries the id of the person
it hit (-1 otherwise), so segmentation and classification can be scored.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lsn.geometry import validate_pose

KINECT_V2 = (512, 424, 70.6, 60.0)
"""Width, height (px) and horizontal, vertical field of view (deg) of the Kinect v2 depth camera."""


@dataclass(frozen=True)
class Ellipsoid:
    """An axis-aligned ellipsoid: ``center`` (3,), semi-axes ``radii`` (3,), ``person_id`` (-1: not a person)."""

    center: tuple[float, float, float]
    radii: tuple[float, float, float]
    person_id: int = -1


@dataclass(frozen=True)
class Box:
    """An axis-aligned box between ``lo`` and ``hi`` (3,), ``person_id`` -1 (a structure) or a carrier's id."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    person_id: int = -1


@dataclass(frozen=True)
class SyntheticPerson:
    """Ground truth of a synthetic person: floor position (x, y), height (m), id."""

    person_id: int
    x: float
    y: float
    height: float
    carrying: bool = False


def person_parts(p: SyntheticPerson, yaw: float = 0.0) -> list[Ellipsoid | Box]:
    """Ellipsoids (and a carried box) approximating a standing person of height ``p.height``.

    The body's highest point is exactly ``p.height`` above the floor, its lowest the floor.
    """
    s = p.height / 1.75
    c, si = np.cos(yaw), np.sin(yaw)

    def at(dx: float, dy: float) -> tuple[float, float]:  # body frame (x forward, y left) -> floor
        return p.x + c * dx - si * dy, p.y + si * dx + c * dy

    rot_r = (0.12 * s, 0.2 * s) if abs(c) > abs(si) else (0.2 * s, 0.12 * s)  # torso radii along x, y
    leg_r = (0.075 * s, 0.075 * s)
    parts: list[Ellipsoid | Box] = []
    head_r = 0.11 * s
    parts.append(Ellipsoid((p.x, p.y, p.height - head_r), (0.09 * s, 0.09 * s, head_r), p.person_id))
    parts.append(Ellipsoid((p.x, p.y, 1.22 * s), (rot_r[0], rot_r[1], 0.33 * s), p.person_id))
    for side in (-1.0, 1.0):
        lx, ly = at(0.0, side * 0.1 * s)
        parts.append(Ellipsoid((lx, ly, 0.45 * s), (leg_r[0], leg_r[1], 0.45 * s), p.person_id))
        ax, ay = at(0.0, side * 0.27 * s)
        parts.append(Ellipsoid((ax, ay, 1.15 * s), (0.05 * s, 0.05 * s, 0.3 * s), p.person_id))
    if p.carrying:
        bx, by = at(0.35 * s, 0.0)
        parts.append(Box((bx - 0.15, by - 0.15, 0.9 * s), (bx + 0.15, by + 0.15, 1.2 * s), p.person_id))
    return parts


def look_at(eye: Sequence[float], target: Sequence[float]) -> np.ndarray:
    """The 4x4 sensor->floor pose of a camera (x right, y down, z forward) at ``eye`` looking at ``target``."""
    eye_a, tgt = np.asarray(eye, float), np.asarray(target, float)
    z = tgt - eye_a
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:  # looking straight down: pick x along world x
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, y, z])
    pose[:3, 3] = eye_a
    return pose


def ceiling_sensors(
    n: int = 6, center: tuple[float, float] = (5.0, 5.0), radius: float = 4.0, height: float = 3.5, aim_radius: float = 1.0
) -> list[np.ndarray]:
    """Poses of ``n`` ceiling-mounted sensors on a ring round ``center``, tilted to look across the cell."""
    poses = []
    for k in range(n):
        a = 2 * np.pi * k / n
        eye = (center[0] + radius * np.cos(a), center[1] + radius * np.sin(a), height)
        tgt = (center[0] - aim_radius * np.cos(a), center[1] - aim_radius * np.sin(a), 0.0)
        poses.append(look_at(eye, tgt))
    return poses


def camera_rays(width: int, height: int, hfov_deg: float, vfov_deg: float) -> np.ndarray:
    """Pixel rays (height, width, 3) float32 of a pinhole camera, scaled to z = 1."""
    fx = (width / 2) / np.tan(np.deg2rad(hfov_deg / 2))
    fy = (height / 2) / np.tan(np.deg2rad(vfov_deg / 2))
    u = (np.arange(width) + 0.5 - width / 2) / fx
    v = (np.arange(height) + 0.5 - height / 2) / fy
    uu, vv = np.meshgrid(u, v)
    return np.stack([uu, vv, np.ones_like(uu)], axis=-1).astype(np.float32)


def render(
    pose: np.ndarray,
    parts: Sequence[Ellipsoid | Box],
    rng: np.random.Generator | None = None,
    camera: tuple[int, int, float, float] = KINECT_V2,
    max_range: float = 8.0,
    noise: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Ray cast one depth camera.

    Parameters
    ----------
    pose : ndarray of shape (4, 4)
        Sensor->floor pose.
    parts : sequence of Ellipsoid / Box
        The scene besides the floor (z = 0, unbounded).
    rng : numpy.random.Generator, optional
        Depth noise (Kinect v2-like, sigma = 1 mm + 0.4 mm * depth**2); None with ``noise`` False.
    camera : (width, height, hfov, vfov)
    max_range : float
        Depths beyond this return nothing.

    Returns
    -------
    cloud : ndarray of shape (height, width, 3), float32
        Points in the camera frame; NaN where nothing returned.
    person_id : ndarray of shape (height, width), int32
        Id of the person hit, -1 otherwise.
    """
    pose = validate_pose(pose)
    rays = camera_rays(*camera)
    h, w = rays.shape[:2]
    d_cam = rays.reshape(-1, 3)
    d = d_cam @ pose[:3, :3].T.astype(np.float32)
    o = pose[:3, 3].astype(np.float32)
    t = np.full(len(d), np.inf, dtype=np.float32)
    pid = np.full(len(d), -1, dtype=np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        tf = np.where(d[:, 2] < 0, -o[2] / d[:, 2], np.inf)
    t = np.minimum(t, tf.astype(np.float32))
    width, height, hfov, vfov = camera
    fx = (width / 2) / np.tan(np.deg2rad(hfov / 2))
    fy = (height / 2) / np.tan(np.deg2rad(vfov / 2))
    rot_t = pose[:3, :3].T
    for part in parts:
        window = _pixel_window(part, pose[:3, 3], rot_t, fx, fy, width, height)
        if window is None:
            continue
        sel = (slice(window[0], window[1]), slice(window[2], window[3]))
        flat = np.ravel_multi_index(np.mgrid[sel].reshape(2, -1), (h, w))
        th = _intersect(part, o, d[flat])
        closer = th < t[flat]
        t[flat[closer]] = th[closer]
        pid[flat[closer]] = part.person_id
    depth = t  # rays have z = 1 in the camera frame, so t is the depth
    if noise:
        rng = rng or np.random.default_rng(0)
        depth = depth + rng.normal(0.0, 1.0, len(depth)).astype(np.float32) * (0.001 + 0.0004 * depth**2)
    ok = np.isfinite(depth) & (depth > 0) & (depth <= max_range)
    cloud = np.full((len(d), 3), np.nan, dtype=np.float32)
    cloud[ok] = d_cam[ok] * depth[ok, None]
    pid[~ok] = -1
    return cloud.reshape(h, w, 3), pid.reshape(h, w)


def _pixel_window(
    part: Ellipsoid | Box, eye: np.ndarray, rot_t: np.ndarray, fx: float, fy: float, width: int, height: int
) -> tuple[int, int, int, int] | None:
    """Rows and columns (r0, r1, c0, c1) of the pixels whose rays may hit ``part``; None if none can."""
    if isinstance(part, Ellipsoid):
        center, radius = np.asarray(part.center, float), float(max(part.radii))
    else:
        lo, hi = np.asarray(part.lo, float), np.asarray(part.hi, float)
        center, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    c = rot_t @ (center - eye)
    if c[2] + radius <= 0:
        return None  # behind the camera
    if c[2] - radius <= 0.05:
        return 0, height, 0, width  # around the camera: test every ray
    # Bounding sphere -> a conservative pixel rectangle.
    half = radius / np.sqrt(max(c[2] ** 2 - radius**2, 1e-12))
    u0, u1 = (c[0] / c[2] - half * 1.5) * fx + width / 2, (c[0] / c[2] + half * 1.5) * fx + width / 2
    v0, v1 = (c[1] / c[2] - half * 1.5) * fy + height / 2, (c[1] / c[2] + half * 1.5) * fy + height / 2
    c0, c1 = max(0, int(np.floor(u0)) - 1), min(width, int(np.ceil(u1)) + 1)
    r0, r1 = max(0, int(np.floor(v0)) - 1), min(height, int(np.ceil(v1)) + 1)
    if c0 >= c1 or r0 >= r1:
        return None
    return r0, r1, c0, c1


def _intersect(part: Ellipsoid | Box, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Ray parameter (n,) of the first hit of rays ``o + t d`` with ``part``; inf where missed."""
    if isinstance(part, Ellipsoid):
        r = np.asarray(part.radii, dtype=np.float32)
        oc = (o - np.asarray(part.center, dtype=np.float32)) / r
        dd = d / r
        a = np.einsum("ij,ij->i", dd, dd)
        b = 2 * dd @ oc
        cc = float(oc @ oc) - 1.0
        disc = b * b - 4 * a * cc
        hit = disc >= 0
        th = np.full(len(d), np.inf, dtype=np.float32)
        th[hit] = (-b[hit] - np.sqrt(disc[hit])) / (2 * a[hit])
    else:
        lo, hi = np.asarray(part.lo, np.float32), np.asarray(part.hi, np.float32)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1, t2 = (lo - o) * inv, (hi - o) * inv
            tmin = np.nanmax(np.minimum(t1, t2), axis=1)
            tmax = np.nanmin(np.maximum(t1, t2), axis=1)
        th = np.where((tmax >= tmin) & (tmin > 0), tmin, np.inf).astype(np.float32)
    return np.where(th > 0, th, np.inf).astype(np.float32)


def cell_structures() -> list[Box]:
    """Static boxes of a 10 x 10 m robot cell: two machine blocks and a low crate."""
    return [
        Box((1.0, 7.5, 0.0), (2.5, 9.0, 1.6)),
        Box((7.6, 1.2, 0.0), (8.8, 2.2, 2.4)),
        Box((6.0, 7.0, 0.0), (6.8, 7.6, 0.4)),
    ]


def render_frame(
    people: Sequence[SyntheticPerson],
    poses: Sequence[np.ndarray],
    rng: np.random.Generator,
    structures: Sequence[Box] | None = None,
    camera: tuple[int, int, float, float] = KINECT_V2,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Clouds (h, w, 3) and person ids (h, w) of every sensor for one frame of ``people`` in the cell."""
    parts: list[Ellipsoid | Box] = list(cell_structures() if structures is None else structures)
    for p in people:
        parts.extend(person_parts(p, yaw=float(rng.uniform(0, np.pi))))
    clouds, ids = [], []
    for pose in poses:
        c, i = render(pose, parts, rng, camera=camera)
        clouds.append(c)
        ids.append(i)
    return clouds, ids


def random_people(n: int, rng: np.random.Generator, area: tuple[float, float, float, float] = (2.5, 2.5, 7.5, 7.5),
                  min_gap: float = 0.9) -> list[SyntheticPerson]:
    """``n`` people at random, at least ``min_gap`` apart, inside ``area`` (x0, y0, x1, y1), heights 1.55-1.95 m."""
    out: list[SyntheticPerson] = []
    tries = 0
    while len(out) < n and tries < 1000:
        tries += 1
        x, y = rng.uniform(area[0], area[2]), rng.uniform(area[1], area[3])
        if all(np.hypot(x - q.x, y - q.y) >= min_gap for q in out):
            out.append(SyntheticPerson(len(out), float(x), float(y), float(rng.uniform(1.55, 1.95))))
    return out
