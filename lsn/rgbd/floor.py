"""The floor and the sensor pose: from a transform, from a plane, or found in the cloud.

Detectors work in the *floor frame*: z up, the floor at z = 0. A sensor pose is the
4x4 homogeneous transform ``T`` with ``p_floor = T[:3, :3] @ p_sensor + T[:3, 3]``.

Three ways to get it:

* a given 4x4 sensor-to-floor transform, checked by :func:`lsn.geometry.validate_pose`;
* :func:`pose_from_plane` builds one from a floor plane ``a x + b y + c z + d = 0`` given in
  the sensor frame (either sign of the normal: the side the sensor is on is "up");
* :func:`estimate_floor` finds the floor plane in a cloud by a RANSAC whose hypotheses are
  restricted to planes roughly perpendicular to the sensor's "down" direction, and picks the
  *lowest* well-supported one (the floor, not a table top; walls are never hypotheses).

The floor frame built from a plane has its origin below the sensor, x along the sensor's
forward axis projected onto the floor, y to the left, z up (the ROS base-frame convention).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FloorConfig:
    """Automatic floor estimation (RANSAC restricted to near-horizontal planes)."""

    down: tuple[float, float, float] = field(
        (0.0, 1.0, 0.0), description="the sensor's rough 'down' direction in its own frame (camera: +y)"
    )
    forward: tuple[float, float, float] = field(
        (0.0, 0.0, 1.0), description="the sensor's viewing direction in its own frame (camera: +z)"
    )
    max_tilt_deg: float = field(60.0, description="largest angle between the floor normal and -down (deg)")
    inlier_distance: float = field(0.03, description="RANSAC inlier distance to the plane (m)")
    n_hypotheses: int = field(400, description="RANSAC plane hypotheses per round")
    n_sample: int = field(6000, description="points sampled from the cloud for the RANSAC (speed)")
    max_planes: int = field(4, description="horizontal planes extracted (floor, table tops, ...) before choosing")
    min_support: float = field(0.02, description="fraction of the sampled points a floor plane must hold")
    min_points: int = field(100, description="least sampled points a floor plane must hold")
    parallel_deg: float = field(10.0, description="planes within this angle of the best-supported one compete for the floor")
    max_range: float = field(6.0, description="points farther than this from the sensor are not used (noisy depth)")
    seed: int = field(0, description="seed of the RANSAC sampling (results are deterministic)")


def pose_from_plane(
    plane: np.ndarray | tuple[float, float, float, float],
    forward: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> np.ndarray:
    """Sensor-to-floor transform from a floor plane in the sensor frame.

    Parameters
    ----------
    plane : array of shape (4,)
        ``a, b, c, d`` with ``a x + b y + c z + d = 0`` in the sensor frame; either sign.
        The normal is turned so that the sensor lies on its positive side (z up).
    forward : (3,) tuple
        The sensor's viewing axis; its projection on the floor becomes the floor frame's x.

    Returns
    -------
    ndarray of shape (4, 4)
    """
    try:
        pl = np.asarray(plane, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):  # a string, a ragged list, None
        raise InputError(f"floor plane must be 4 finite numbers a,b,c,d, got {plane!r}") from None
    if pl.shape != (4,) or not np.isfinite(pl).all():
        raise InputError(f"floor plane must be 4 finite numbers a,b,c,d, got {plane!r}")
    norm = np.linalg.norm(pl[:3])
    if norm < 1e-9:
        raise InputError("floor plane normal (a, b, c) is zero")
    n, d = pl[:3] / norm, pl[3] / norm
    if d < 0:  # the sensor (origin) must be above the floor: n . 0 + d = height > 0
        n, d = -n, -d
    if d == 0:
        raise InputError("the sensor lies on the floor plane (d = 0): cannot tell up from down")
    f = np.asarray(forward, dtype=np.float64)
    x = f - (f @ n) * n
    if np.linalg.norm(x) < 1e-6:  # looking straight down: pick any horizontal axis
        x = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    t = np.eye(4)
    t[0, :3], t[1, :3], t[2, :3] = x, y, n
    t[2, 3] = d  # the sensor is d above the floor; x, y origin below the sensor
    return t


def plane_of_pose(pose: np.ndarray) -> np.ndarray:
    """The floor plane ``a, b, c, d`` (sensor frame, sensor on the positive side) of a pose."""
    pose = np.asarray(pose, dtype=np.float64)
    n = pose[2, :3]
    return np.array([n[0], n[1], n[2], pose[2, 3]])


def estimate_floor(points: np.ndarray, config: FloorConfig = FloorConfig()) -> np.ndarray:
    """Find the floor plane in a cloud given in the sensor frame.

    Repeatedly fits the best-supported plane whose normal lies within ``max_tilt_deg`` of
    the sensor's up direction (RANSAC on a subsample, then a least-squares refit), removes
    its inliers, and finally returns the lowest of those planes (largest sensor height) that
    holds at least ``min_support`` of the points. Walls are never hypotheses; table tops
    lose to the floor because they are higher.

    Parameters
    ----------
    points : ndarray of shape (n, 3)
        Sensor-frame points; non-finite rows are ignored.

    Returns
    -------
    ndarray of shape (4,)
        ``a, b, c, d`` with unit normal pointing up (towards the sensor) and ``d`` the sensor height.

    Raises
    ------
    InputError
        No near-horizontal plane with enough support (no floor in view).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore", over="ignore"):
        p = p[np.einsum("ij,ij->i", p, p) <= config.max_range**2]  # NaN / inf fail too
    rng = np.random.default_rng(config.seed)
    if len(p) < max(3, config.min_points):
        raise InputError(f"no floor found: only {len(p)} finite points within {config.max_range:g} m, need {config.min_points}")
    sample = p[rng.choice(len(p), size=min(config.n_sample, len(p)), replace=False)]
    down = np.asarray(config.down, dtype=np.float64)
    up = -down / np.linalg.norm(down)
    cos_tilt = np.cos(np.deg2rad(config.max_tilt_deg))
    need = max(config.min_points, int(config.min_support * len(sample)))
    planes: list[tuple[np.ndarray, int]] = []
    rest = sample
    for _ in range(config.max_planes):
        if len(rest) < need:
            break
        plane = _ransac_horizontal(rest, up, cos_tilt, config, rng)
        if plane is None:
            break
        inl = _distance(rest, plane) < config.inlier_distance
        if inl.sum() < need:
            break
        for _ in range(2):
            fit = _refit(rest[inl], up)
            if fit[:3] @ up < cos_tilt:  # the band caught a steep face: keep the hypothesis
                break
            plane = fit
            inl = _distance(rest, plane) < config.inlier_distance
        planes.append((plane, int(inl.sum())))
        rest = rest[~inl]
    if not planes:
        raise InputError(
            f"no floor found: no plane within {config.max_tilt_deg:g} deg of the sensor's up direction "
            f"holds {need} of {len(sample)} sampled points; give --floor-plane or --pose"
        )
    # The best-supported plane fixes "horizontal"; the floor is the lowest plane parallel to it
    # (the one the sensor is highest above). A stray plane through clutter or through the
    # depth-quantisation steps of a far wall is not parallel and cannot win.
    ref = planes[0][0][:3]
    cos_par = np.cos(np.deg2rad(config.parallel_deg))
    below = [pl for pl in planes if pl[0][3] > 0 and pl[0][:3] @ ref >= cos_par]
    if not below:
        raise InputError(f"no floor found: every near-horizontal plane lies above the sensor ({[pl[0].round(3).tolist() for pl in planes]})")
    best = max(below, key=lambda pl: pl[0][3])
    log.debug("floor planes %s; chose %s", [(pl[0].round(3).tolist(), pl[1]) for pl in planes], best[0])
    return best[0]


def _ransac_horizontal(
    p: np.ndarray, up: np.ndarray, cos_tilt: float, config: FloorConfig, rng: np.random.Generator
) -> np.ndarray | None:
    """Best-supported plane among local triplets whose normal is near ``up`` (vectorised).

    Each triplet is a random point and two of its 16 nearest sampled neighbours: a plane
    holding a few percent of the points is still hit by many hypotheses (a uniform triplet
    would need all three points on it).
    """
    from scipy.spatial import cKDTree

    first = rng.integers(0, len(p), size=config.n_hypotheses)
    k = min(16, len(p))
    _, nb = cKDTree(p).query(p[first], k=k)
    nb = nb.reshape(len(first), k)
    if k < 3:
        return None
    pick = np.stack([rng.integers(1, k, size=len(first)), rng.integers(1, k - 1, size=len(first))], axis=1)
    pick[:, 1] += pick[:, 1] >= pick[:, 0]  # two distinct neighbours, never the point itself
    a = p[first]
    b = p[nb[np.arange(len(first)), pick[:, 0]]]
    c = p[nb[np.arange(len(first)), pick[:, 1]]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12
    n = n[ok] / norm[ok, None]
    a = a[ok]
    # turn each normal towards the sensor (the origin on its positive side, d > 0): a floor
    # seen from above then points up, while a wall or a box face seen by a camera pitched
    # down points back towards the camera and fails the tilt test
    d = -np.einsum("ij,ij->i", n, a)
    flip = np.where(d < 0, -1.0, 1.0)
    n *= flip[:, None]
    d *= flip
    keep = n @ up >= cos_tilt
    n, d = n[keep], d[keep]
    if len(n) == 0:
        return None
    # support of every hypothesis over a fixed subset (enough to rank them)
    sub = p[: min(len(p), 2000)]
    dist = sub[:, 0, None] * n[:, 0] + sub[:, 1, None] * n[:, 1] + sub[:, 2, None] * n[:, 2] + d  # no BLAS threads
    support = (np.abs(dist) < config.inlier_distance).sum(axis=0)
    best = int(np.argmax(support))
    return np.array([n[best, 0], n[best, 1], n[best, 2], d[best]])


def _distance(p: np.ndarray, plane: np.ndarray) -> np.ndarray:
    return np.abs(p[:, 0] * plane[0] + p[:, 1] * plane[1] + p[:, 2] * plane[2] + plane[3])


def _refit(p: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Least-squares plane through ``p``, normal towards the sensor (the origin)."""
    cols = [np.ascontiguousarray(p[:, j]) for j in range(3)]
    mu = np.array([c.mean() for c in cols])
    d = [c - m for c, m in zip(cols, mu)]
    cov = np.array([[np.dot(d[a], d[b]) for b in range(3)] for a in range(3)])  # 1-D dots: no BLAS threads
    _, vecs = np.linalg.eigh(cov)
    n = vecs[:, 0]
    if n @ mu > 0:  # sensor (origin) on the positive side: d = -n . mu > 0
        n = -n
    return np.array([n[0], n[1], n[2], -n @ mu])
