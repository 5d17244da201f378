"""The floor and the sensor pose: from a transform, from a plane, or found in the cloud.

Detectors work in the *floor frame*: z up, the floor at z = 0. A sensor pose is the
4x4 homogeneous transform ``T`` with ``p_floor = T[:3, :3] @ p_sensor + T[:3, 3]``.

Three ways to get it:

* a given 4x4 sensor-to-floor transform, checked by :func:`lsn.geometry.validate_pose`;
* :func:`pose_from_plane` builds one from a floor plane ``a x + b y + c z + d = 0`` given in
  the sensor frame (either sign of the normal: the side the sensor is on is "up");
* :func:`estimate_floor` finds the floor plane in a cloud by a RANSAC whose hypotheses are
  restricted to planes roughly perpendicular to the sensor's "down" direction, and picks the
  *lowest* well-supported one (the floor, not a table top; walls are never hypotheses). A plane
  whose inliers form a small patch (a head, shoulders, a small table top seen from above) or
  that lies outside a plausible sensor height is never the floor.

Over a sequence of one camera, :class:`FloorTracker` fits the floor once, checks it cheaply on
each later frame (a sparse lattice of the frame's points: some must lie on the floor, hardly
any below it) and fits again only when it no longer fits; a frame whose fit fails (no floor in
view, a person right under the camera) keeps the last good floor.

The floor frame built from a plane has its origin below the sensor, x along the sensor's
forward axis projected onto the floor, y to the left, z up (the ROS base-frame convention).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError, NoFloorError, NotFittedError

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
    axes: Literal["image", "given"] = field(
        "image",
        description="image: an organised (h, w, 3) cloud's own rows and columns say which way the sensor's down and "
        "forward point (sensor_axes), so a cloud in any frame fixed to the sensor -- the optical frame, or camera_link's "
        "x forward, z up -- finds its floor; unorganised clouds, and 'given', use down and forward as set",
    )
    max_tilt_deg: float = field(60.0, description="largest angle between the floor normal and -down (deg)")
    max_roll_deg: float = field(
        25.0, description="largest roll of the sensor about its forward axis (deg): a plane whose normal leans further "
        "sideways in the image is no floor (a slope beside a chair base seen 45 deg rolled)")
    inlier_distance: float = field(0.03, description="RANSAC inlier distance to the plane (m)")
    n_hypotheses: int = field(400, description="RANSAC plane hypotheses per round")
    n_sample: int = field(6000, description="points sampled from the cloud for the RANSAC (speed)")
    max_planes: int = field(4, description="horizontal planes extracted (floor, table tops, ...) before choosing")
    min_support: float = field(0.02, description="fraction of the sampled points a floor plane must hold")
    min_points: int = field(100, description="least sampled points a floor plane must hold")
    parallel_deg: float = field(10.0, description="planes within this angle of the best-supported one compete for the floor")
    max_range: float = field(6.0, description="points farther than this from the sensor are not used (noisy depth)")
    seed: int = field(0, description="seed of the RANSAC sampling (results are deterministic)")
    min_height: float = field(0.2, description="the sensor is at least this high above a floor plane (m)")
    max_height: float = field(4.0, description="the sensor is at most this high above a floor plane (m)")
    min_extent: float = field(
        0.4,
        description="a floor plane's inliers spread at least this far (m, 5-95 % along their narrower in-plane axis): "
        "a head, shoulders or a small table top seen from above do not; metres on the plane, so the same at any range",
    )
    max_below: float = field(
        0.01,
        description="fraction of the points that may lie below a floor plane, beyond the depth noise (nothing is seen "
        "through a floor: a head, a table top or a plane slanting through the room has the floor or more below it)",
    )
    depth_noise: float = field(
        0.003,
        description="depth noise per squared metre of range (m/m^2; Kinect v1 depth step 2.9 mm at 1 m): across a plane "
        "it widens the 'below' and the tracker's 'on the floor' bands beyond inlier_distance",
    )
    check_points: int = field(3000, description="FloorTracker: points of each later frame (a sparse lattice) that check the floor")
    check_min_support: float = field(
        0.01, description="FloorTracker: fraction of the checked points that must lie on the tracked floor"
    )

    def __post_init__(self) -> None:
        numbers = {name: getattr(self, name) for name in (
            "max_tilt_deg", "max_roll_deg", "inlier_distance", "n_hypotheses", "n_sample", "max_planes", "min_support", "min_points",
            "parallel_deg", "max_range", "min_height", "max_height", "min_extent", "max_below", "depth_noise",
            "check_points", "check_min_support")}
        bad = [f"{k}={v!r}" for k, v in numbers.items()
               if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v)]
        if bad:
            raise InputError(f"FloorConfig: settings must be finite numbers, got {', '.join(bad)}")
        if not (0.0 < self.max_tilt_deg <= 90.0 and 0.0 <= self.parallel_deg <= 90.0 and 0.0 < self.max_roll_deg <= 90.0):
            raise InputError(f"FloorConfig: need 0 < max_tilt_deg <= 90, 0 < max_roll_deg <= 90 and 0 <= parallel_deg "
                             f"<= 90, got {self.max_tilt_deg}, {self.max_roll_deg}, {self.parallel_deg}")
        if not (self.inlier_distance > 0 and self.max_range > 0 and self.depth_noise >= 0):
            raise InputError("FloorConfig: inlier_distance and max_range must be > 0, depth_noise >= 0")
        if self.n_hypotheses < 1 or self.n_sample < 3 or self.max_planes < 1 or self.min_points < 1:
            raise InputError("FloorConfig: need n_hypotheses >= 1, n_sample >= 3, max_planes >= 1 and min_points >= 1")
        if not 0.0 <= self.min_support <= 1.0:
            raise InputError(f"FloorConfig.min_support is a fraction in [0, 1], got {self.min_support}")
        if not 0.0 < self.min_height < self.max_height:
            raise InputError(f"FloorConfig: need 0 < min_height < max_height, got {self.min_height}, {self.max_height}")
        if self.min_extent < 0 or self.check_points < 1:
            raise InputError("FloorConfig: min_extent must be >= 0 and check_points >= 1")
        if not (0.0 <= self.check_min_support <= 1.0 and 0.0 <= self.max_below <= 1.0):
            raise InputError("FloorConfig: check_min_support and max_below are fractions in [0, 1]")
        if self.axes not in ("image", "given"):
            raise InputError(f"FloorConfig.axes must be 'image' or 'given', got {self.axes!r}")
        for name in ("down", "forward"):
            v = np.asarray(getattr(self, name), dtype=np.float64)
            if v.shape != (3,) or not np.isfinite(v).all() or np.linalg.norm(v) < 1e-9:
                raise InputError(f"FloorConfig.{name} must be 3 finite numbers, not all 0, got {getattr(self, name)!r}")


# sensor_axes: an axis of the image within this angle of a coordinate axis is that axis (the frames
# people record in are axis-aligned to the camera: optical, camera_link), so such clouds take exactly
# the directions they would be given
_SNAP_COS = float(np.cos(np.deg2rad(20.0)))
_AXES_SAMPLES = 2000  # pixels of an organised cloud the axis fit reads


def sensor_axes(points: np.ndarray, config: FloorConfig = FloorConfig()) -> FloorConfig:
    """``config`` with ``down`` and ``forward`` read off an organised cloud's image (``axes="image"``).

    A depth camera's pixel (row r, column c) sees along a ray whose direction changes linearly with r and c
    near the image centre, whatever frame its points are given in, as long as that frame is fixed to the
    sensor (its origin at the optical centre): the optical frame (x right, y down, z forward) or camera_link
    (x forward, y left, z up), as ROS drivers publish them. A least-squares fit of the
    points' unit directions to ``a + b r + c c`` over a lattice of the pixels gives the viewing direction
    ``a`` (the centre ray) and the image's down ``b``; a direction within 20 deg of a coordinate axis is
    taken as that axis (an optical-frame cloud gets exactly the defaults).

    The given ``config`` comes back unchanged for an unorganised cloud, for ``axes="given"``, and when the
    image does not look like one camera's (fewer than 100 valid pixels on the lattice, rays that do not
    fan out over rows and columns, down not across forward, or a poor fit: a 360-degree lidar's rings).
    """
    a = np.asarray(points)
    if config.axes != "image" or a.ndim != 3 or a.shape[2] != 3 or min(a.shape[:2]) < 8:
        return config
    h, w = a.shape[:2]
    step = max(1, int(np.sqrt(h * w / _AXES_SAMPLES)))
    rows, cols = np.mgrid[0:h:step, 0:w:step]
    p = np.asarray(a[::step, ::step], dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore", over="ignore"):
        n = np.sqrt(np.einsum("ij,ij->i", p, p))
        ok = np.isfinite(n) & (n > 1e-6)
    if np.count_nonzero(ok) < 100:
        return config
    u = p[ok] / n[ok, None]
    r = (rows.reshape(-1)[ok] - (h - 1) / 2.0) / h
    c = (cols.reshape(-1)[ok] - (w - 1) / 2.0) / w
    if r.std() < 0.05 or c.std() < 0.05:  # the valid pixels fill a line, not an image
        return config
    design = np.stack([np.ones_like(r), r, c], axis=1)
    coef, *_ = np.linalg.lstsq(design, u, rcond=None)
    resid = u - design @ coef
    fwd, down, right = coef
    nf, nd, nr = (float(np.linalg.norm(v)) for v in (fwd, down, right))
    if min(nf, nd, nr) < 0.1 or float(np.sqrt(np.mean(np.einsum("ij,ij->i", resid, resid)))) > 0.1:
        return config
    fwd, down, right = fwd / nf, down / nd, right / nr
    if max(abs(fwd @ down), abs(fwd @ right), abs(down @ right)) > 0.3:
        return config
    return dataclasses.replace(config, down=_snap(down), forward=_snap(fwd), axes="given")


def _snap(v: np.ndarray) -> tuple[float, float, float]:
    """``v`` (unit) as a tuple, or the signed coordinate axis it lies within 20 deg of."""
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) >= _SNAP_COS:
        out = [0.0, 0.0, 0.0]
        out[k] = float(np.sign(v[k]))
        return (out[0], out[1], out[2])
    return (float(v[0]), float(v[1]), float(v[2]))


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
    the sensor's up direction and leans sideways in its image by at most ``max_roll_deg``
    (RANSAC on a subsample, then least-squares refits to the sample and to the whole cloud), removes
    its inliers, and finally returns the lowest of those planes (largest sensor height) that
    holds at least ``min_support`` of the points. Walls are never hypotheses; table tops
    lose to the floor because they are higher. A plane is never the floor (nor the plane that
    fixes "horizontal") when the sensor is not ``min_height``-``max_height`` above it, when more
    than ``max_below`` of the points lie below it beyond the depth noise (nothing is seen through
    a floor: the head and shoulders of a person right under a high camera, a table top or a
    plane slanting through the room have the floor below them), or when its inliers spread less
    than ``min_extent`` along their narrower axis on the plane (a small patch near the sensor
    holds many points but is no floor).

    Parameters
    ----------
    points : ndarray of shape (n, 3) or (h, w, 3)
        Sensor-frame points; non-finite rows are ignored. An organised cloud's image gives the
        sensor's down direction (:func:`sensor_axes`), an unorganised one takes ``config.down``.

    Returns
    -------
    ndarray of shape (4,)
        ``a, b, c, d`` with unit normal pointing up (towards the sensor) and ``d`` the sensor height.

    Raises
    ------
    NoFloorError
        No near-horizontal plane with enough support (no floor in view); an :class:`~lsn.errors.InputError`.
    """
    config = sensor_axes(points, config)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore", over="ignore"):
        p = p[np.einsum("ij,ij->i", p, p) <= config.max_range**2]  # NaN / inf fail too
    rng = np.random.default_rng(config.seed)
    if len(p) < max(3, config.min_points):
        raise NoFloorError(f"no floor found: only {len(p)} finite points within {config.max_range:g} m, need {config.min_points}")
    sample = p[rng.choice(len(p), size=min(config.n_sample, len(p)), replace=False)]
    lattice = p[:: max(1, len(p) // _POLISH_POINTS)]  # what each plane found is refitted to
    upright = _Upright.of(config)
    up = upright.up
    need = max(config.min_points, int(config.min_support * len(sample)))
    planes: list[tuple[np.ndarray, int, float]] = []  # (plane, inliers, area leaning towards up: see below)
    rejected: list[str] = []
    rest = sample
    for _ in range(2 * config.max_planes):  # rejected patches do not count towards max_planes
        if len(planes) == config.max_planes or len(rest) < need:
            break
        hypotheses = _ransac_horizontal(rest, upright, config, rng, sample)
        if not len(hypotheses):
            break
        # a far floor's best hypotheses are tilted by a few degrees (triplets of noisy points): each of the
        # best few is refitted to the points in its band, and the one that then holds the most wins
        plane, inl = hypotheses[0], np.zeros(0, dtype=bool)
        for h in hypotheses:
            h, h_inl = _refit_in_band(rest, h, upright, config)
            if h_inl.sum() > inl.sum():
                plane, inl = h, h_inl
        if inl.sum() < need:
            break
        # refitted to the whole cloud before it is judged: a floor hypothesis tilted by a few degrees had
        # points below it and was thrown out with the floor's points
        plane = _polish(lattice, plane, up, config)
        inl = _band(rest, plane, config)[0]
        why, tilted = _not_a_floor(plane, rest[inl], sample, config)
        if not why and not upright.ok(plane[:3]):
            why = f"a plane {plane[3]:.2f} m from the sensor tilted beyond max_tilt_deg or max_roll_deg once refitted"
        if why:
            rejected.append(why)
            if tilted:  # points below it: a tilted floor, whose points stay for the next hypotheses
                continue
        else:
            on = rest[inl]  # its area (pixels weighted by their squared range), leaning towards the sensor's up
            planes.append((plane, int(inl.sum()), float(np.einsum("ij,ij->", on, on)) * float(plane[:3] @ up)))
        rest = rest[~inl]
    if not planes:
        if rejected:
            raise NoFloorError(f"no floor found: no plausible floor plane ({'; '.join(rejected)}); give --floor-plane or --pose")
        raise NoFloorError(
            f"no floor found: no plane within {config.max_tilt_deg:g} deg of the sensor's up direction "
            f"{tuple(round(float(v), 3) + 0.0 for v in up)}, rolled at most {config.max_roll_deg:g} deg, holds {need} of "
            f"{len(sample)} sampled points; give --floor-plane "
            "or --pose (an unorganised cloud not in the camera's optical frame, x right, y down, z forward: set the "
            "pipeline's [floor] down and forward)"
        )
    # The plausible plane of the largest area fixes "horizontal" (its inliers weighted by their
    # squared range, the area a pixel covers, times the cosine of its tilt from the sensor's up: a
    # floor 4 m away holds fewer pixels than a slanted surface at 3 m, and a 45 deg slope beside
    # an office chair's base in office1.pcd won on pixels); the floor is the lowest plane
    # parallel to it (the one the sensor is highest above). A stray plane through clutter or
    # through the depth-quantisation steps of a far wall is not parallel and cannot win.
    ref = max(planes, key=lambda pl: pl[2])[0][:3]
    cos_par = np.cos(np.deg2rad(config.parallel_deg))
    below = [pl for pl in planes if pl[0][:3] @ ref >= cos_par]
    best = max(below, key=lambda pl: pl[0][3])
    log.debug("floor planes %s; rejected %s; chose %s", [(pl[0].round(3).tolist(), pl[1], round(pl[2])) for pl in planes],
              rejected, best[0])
    return best[0]


_REFITS = 3  # least-squares refits of a RANSAC hypothesis to the points in its noise band
_N_BEST = 5  # RANSAC hypotheses refitted in each round
_POLISH_POINTS = 20_000  # points of the cloud (a lattice) the chosen floor is refitted to
_POLISH_ROUNDS = 4


def _polish(q: np.ndarray, plane: np.ndarray, up: np.ndarray, config: FloorConfig) -> np.ndarray:
    """``plane`` refitted to the points of ``q`` (n, 3), a lattice of the whole cloud, in its band.

    The RANSAC ranks its hypotheses on a few thousand sampled points; a floor seen 3.5-5 m away
    (a Kinect 1.3 m up, looking across a room) holds a few hundred of them, spread over a depth
    quantisation of 4-6 cm along the rays, and a pitch of 1 deg moves it by 7 cm under the camera,
    so the plane wandered with the sample. Refitted a few times to the points of the lattice
    within ``inlier_distance + depth_noise * range * height`` of it, each weighted by the inverse
    square of that band (far points are noisier), it settles on the same plane from any sample.
    A refit that turns more than ``parallel_deg`` away from ``plane`` is not taken.
    """
    cos_par = np.cos(np.deg2rad(config.parallel_deg))
    return _settle(q, plane, up, config, _POLISH_ROUNDS, config.min_points, lambda n: n @ plane[:3] >= cos_par)[0]


def _settle(p: np.ndarray, plane: np.ndarray, up: np.ndarray, config: FloorConfig, rounds: int, min_inliers: int,
            keep: Callable[[np.ndarray], Any]) -> tuple[np.ndarray, np.ndarray]:
    """``plane`` refitted up to ``rounds`` times to the points of ``p`` (n, 3) in its noise band (weighted least
    squares, :func:`_refit`), while the band holds ``min_inliers`` and ``keep`` accepts the refit's normal; returns
    it and which points lie in its band."""
    x, y, z = (np.ascontiguousarray(p[:, j]) for j in range(3))
    r2 = x * x + y * y + z * z
    for _ in range(rounds):
        dist, tol = _signed_distance(x, y, z, r2, plane, config)
        inl = np.abs(dist) <= tol
        if np.count_nonzero(inl) < min_inliers:
            break
        fit = _refit(p[inl], up, tol[inl])
        if not keep(fit[:3]):
            break
        plane = fit
    dist, tol = _signed_distance(x, y, z, r2, plane, config)
    return plane, np.abs(dist) <= tol


@dataclass(frozen=True)
class _Upright:
    """Which plane normals a floor may have: within ``max_tilt_deg`` of the sensor's up, and rolled sideways in its
    image (about its forward axis) by at most ``max_roll_deg``."""

    up: np.ndarray
    right: np.ndarray
    cos_tilt: float
    tan_roll: float

    @classmethod
    def of(cls, config: FloorConfig) -> _Upright:
        down = np.asarray(config.down, dtype=np.float64)
        down = down / np.linalg.norm(down)
        right = np.cross(down, np.asarray(config.forward, dtype=np.float64))  # optical: y x z = x
        norm = np.linalg.norm(right)
        right = right / norm if norm > 1e-9 else np.zeros(3)  # forward along down: no roll to tell
        return cls(-down, right, float(np.cos(np.deg2rad(config.max_tilt_deg))),
                   float(np.tan(np.deg2rad(min(config.max_roll_deg, 89.9)))))

    def ok(self, n: np.ndarray) -> np.ndarray:
        """Unit normals ``n`` (k, 3) or (3,) that a floor may have."""
        along = n @ self.up
        return (along >= self.cos_tilt) & (np.abs(n @ self.right) <= self.tan_roll * along)


def _refit_in_band(p: np.ndarray, plane: np.ndarray, upright: _Upright, config: FloorConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``plane`` refitted a few times to the points of ``p`` in its noise band, while the refit stays a plane a floor
    may be (the band caught a steep face: the hypothesis is kept); returns it and its inliers."""
    return _settle(p, plane, upright.up, config, _REFITS, 3, upright.ok)


def _band(p: np.ndarray, plane: np.ndarray, config: FloorConfig) -> tuple[np.ndarray, np.ndarray]:
    """Which of the points ``p`` (n, 3) lie on ``plane`` within their noise band, and each one's band (m)."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    dist, tol = _signed_distance(x, y, z, x * x + y * y + z * z, plane, config)
    return np.abs(dist) <= tol, tol



FloorStatus = Literal["fit", "checked", "refit", "kept"]


class FloorTracker:
    """The floor of one camera over a sequence: fitted once, checked on each frame, re-fitted when it no longer fits.

    :meth:`update` takes the frames in order. The first frame is fitted (:func:`estimate_floor`).
    Each later frame is first checked against the tracked plane (:meth:`check`: a sparse lattice
    of ``check_points`` of its points, a fraction of a millisecond); only when the check fails
    (the camera moved, or the floor is hidden) is the frame fitted again. When that fit fails
    too (no plausible floor in view: a person right under the camera, a view of desks only),
    the last good floor is kept, :attr:`status_` says ``"kept"`` and a warning is logged.

    Parameters
    ----------
    config : FloorConfig
        The fit's and the check's settings (``check_*``).

    Attributes
    ----------
    plane_ : ndarray of shape (4,)
        The tracked floor ``a, b, c, d`` (sensor frame, unit normal up, ``d`` the sensor height).
    status_ : {"fit", "checked", "refit", "kept"}
        What the last :meth:`update` did: the first fit, the tracked floor still fits, fitted
        anew after a failed check, or kept after a failed check and a failed fit.
    n_frames_, n_fits_, n_kept_ : int
        Frames seen, fits run (the first included), frames that kept the last good floor.
    forward_ : tuple of 3 floats
        The sensor's viewing direction of the last fit (``config.forward``, or read off an organised
        cloud's image: :func:`sensor_axes`), for :func:`pose_from_plane`.

    Examples
    --------
    >>> tracker = FloorTracker(detector.config.floor)       # doctest: +SKIP
    >>> for cloud in clouds:                                # doctest: +SKIP
    ...     people = detector.detect(cloud, floor_tracker=tracker)
    """

    def __init__(self, config: FloorConfig = FloorConfig()) -> None:
        self.config = config

    def reset(self) -> FloorTracker:
        """Forget the tracked floor (the next :meth:`update` fits again); returns ``self``."""
        for name in ("plane_", "status_", "n_frames_", "n_fits_", "n_kept_", "forward_"):
            vars(self).pop(name, None)
        return self

    def check(self, points: np.ndarray) -> bool:
        """Whether the tracked floor still fits the sensor-frame ``points`` of shape (n, 3) (NaN allowed).

        Of a lattice of about ``check_points`` finite points within ``max_range``, at least
        ``check_min_support`` must lie within ``inlier_distance + depth_noise * range * height`` of
        the plane (the depth noise, ``depth_noise * range^2`` along the ray, across the plane) and
        at most ``max_below`` farther below it (nothing is seen through a floor: a camera
        raised or tilted sees its floor below the old plane; one lowered sees none on it).
        """
        if "plane_" not in vars(self):
            raise NotFittedError("FloorTracker.check: no floor yet; call update() first")
        c = self.config
        p = np.asarray(points).reshape(-1, 3)
        sub = p[:: max(1, len(p) // c.check_points)]
        x, y, z = (np.asarray(sub[:, j], dtype=np.float64) for j in range(3))
        r2 = x * x + y * y + z * z
        with np.errstate(invalid="ignore"):
            use = r2 <= c.max_range**2  # NaN fails too
        n = int(np.count_nonzero(use))
        if n < c.min_points:
            return False
        dist, tol = _signed_distance(x[use], y[use], z[use], r2[use], self.plane_, c)
        on = int(np.count_nonzero(np.abs(dist) <= tol))
        below = int(np.count_nonzero(dist < -tol))
        return on >= c.check_min_support * n and below <= c.max_below * n

    def update(self, points: np.ndarray) -> np.ndarray:
        """The floor of the next frame of the sequence.

        Parameters
        ----------
        points : ndarray of shape (n, 3) or (h, w, 3)
            Sensor-frame points; NaN / inf allowed.

        Returns
        -------
        ndarray of shape (4,)
            ``a, b, c, d``, unit normal up, ``d`` the sensor height (as :func:`estimate_floor`).

        Raises
        ------
        InputError
            No floor was found in this frame nor in any frame before it.
        """
        p = np.asarray(points).reshape(-1, 3)  # (the check reads the points, whatever their frame)
        self.n_frames_ = vars(self).get("n_frames_", 0) + 1
        self.n_fits_ = vars(self).get("n_fits_", 0)
        self.n_kept_ = vars(self).get("n_kept_", 0)
        first = "plane_" not in vars(self)
        if not first and self.check(p):
            self.status_ = "checked"
            return self.plane_
        self.n_fits_ += 1
        cfg = sensor_axes(points, self.config)
        try:
            plane = estimate_floor(p, cfg)
        except NoFloorError as exc:
            if first:
                raise
            self.n_kept_ += 1
            self.status_ = "kept"
            log.warning("frame %d: the floor no longer fits and none was found (%s); kept the last good floor, %.2f m below",
                        self.n_frames_, exc, self.plane_[3])
            return self.plane_
        self.plane_ = plane
        self.forward_ = cfg.forward
        self.status_ = "fit" if first else "refit"
        if not first:
            log.info("frame %d: the floor no longer fit; fitted anew, %.2f m below the sensor", self.n_frames_, plane[3])
        return plane

def _not_a_floor(plane: np.ndarray, inliers: np.ndarray, sample: np.ndarray, config: FloorConfig) -> tuple[str, bool]:
    """Why the plane ``plane`` with ``inliers`` (k, 3) of the sampled points ``sample`` (n, 3) cannot be the floor ("" when
    it can), and whether its points may still be the floor's (it is refused for points below it: a tilted floor)."""
    if not config.min_height <= plane[3] <= config.max_height:
        return f"a plane {plane[3]:.2f} m from the sensor, outside {config.min_height:g}-{config.max_height:g} m", False
    below = _below(sample, plane, config)
    if below > config.max_below * len(sample):
        return f"a plane {plane[3]:.2f} m from the sensor with {100 * below / len(sample):.0f} % of the points below it", True
    if config.min_extent <= 0:
        return "", False
    # the inliers' spread on the plane, along the narrower of their two principal axes
    n = plane[:3]
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    uv = np.stack([inliers @ e1, inliers @ e2], axis=1)
    uv -= uv.mean(axis=0)
    _, vecs = np.linalg.eigh(uv.T @ uv)
    minor = uv @ vecs[:, 0]
    lo, hi = np.percentile(minor, [5.0, 95.0])
    if hi - lo < config.min_extent:
        return f"a patch {hi - lo:.2f} m across {plane[3]:.2f} m from the sensor (min_extent {config.min_extent:g} m)", False
    return "", False



def _signed_distance(x: np.ndarray, y: np.ndarray, z: np.ndarray, r2: np.ndarray, plane: np.ndarray,
                     config: FloorConfig) -> tuple[np.ndarray, np.ndarray]:
    """Signed distances of points (columns, ``r2`` their squared ranges) to ``plane`` (+ on the sensor's side) and each one's tolerance.

    The depth noise grows with range^2 along the ray; across the plane that is r^2 |u . n| =
    r |p . n|, about r times the sensor's height d above the plane.
    """
    a, b, c, d = plane
    return x * a + y * b + z * c + d, config.inlier_distance + config.depth_noise * d * np.sqrt(r2)


def _below(p: np.ndarray, plane: np.ndarray, config: FloorConfig) -> int:
    """How many of the points ``p`` (n, 3) lie below ``plane`` beyond their noise."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    dist, tol = _signed_distance(x, y, z, x * x + y * y + z * z, plane, config)
    return int(np.count_nonzero(dist < -tol))

def _ransac_horizontal(
    p: np.ndarray, upright: _Upright, config: FloorConfig, rng: np.random.Generator,
    everything: np.ndarray | None = None,
) -> np.ndarray:
    """The best-supported planes (at most ``_N_BEST``, best first, shape (k, 4)) among local triplets whose normal
    is near ``up`` (vectorised).

    With ``everything`` (all sampled points), only hypotheses with at most ``max_below`` of them
    below the plane compete (none may be left).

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
        return np.zeros((0, 4))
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
    keep = upright.ok(n)
    n, d = n[keep], d[keep]
    if len(n) == 0:
        return np.zeros((0, 4))
    # support of every hypothesis over a fixed subset (enough to rank them)
    sub = p[: min(len(p), 2000)]
    dist = sub[:, 0, None] * n[:, 0] + sub[:, 1, None] * n[:, 1] + sub[:, 2, None] * n[:, 2] + d  # no BLAS threads
    r = np.sqrt(np.einsum("ij,ij->i", sub, sub))
    support = (np.abs(dist) <= config.inlier_distance + config.depth_noise * r[:, None] * d).sum(axis=0)
    if everything is not None:  # a floor has (almost) nothing below it: a plane slanting through the room does
        e = everything[: min(len(everything), 2000)]
        x, y, z = e[:, 0, None], e[:, 1, None], e[:, 2, None]
        dist_all, tol = _signed_distance(x, y, z, x * x + y * y + z * z, (n[:, 0], n[:, 1], n[:, 2], d), config)
        support = np.where((dist_all < -tol).sum(axis=0) <= config.max_below * len(e), support, -1)
    best = np.argsort(-support, kind="stable")[:_N_BEST]
    best = best[support[best] >= 0]
    return np.stack([n[best, 0], n[best, 1], n[best, 2], d[best]], axis=1)


def _refit(p: np.ndarray, up: np.ndarray, band: np.ndarray | None = None) -> np.ndarray:
    """Least-squares plane through ``p``, normal towards the sensor (the origin); with ``band`` (each point's noise
    band, m) weighted by its inverse square."""
    cols = [np.ascontiguousarray(p[:, j]) for j in range(3)]
    w = np.ones(len(p)) if band is None else 1.0 / np.asarray(band, dtype=np.float64) ** 2
    w = w / w.sum()
    mu = np.array([np.dot(w, c) for c in cols])
    d = [c - m for c, m in zip(cols, mu)]
    wd = [w * v for v in d]
    cov = np.array([[np.dot(wd[a], d[b]) for b in range(3)] for a in range(3)])  # 1-D dots: no BLAS threads
    _, vecs = np.linalg.eigh(cov)
    n = vecs[:, 0]
    if n @ mu > 0:  # sensor (origin) on the positive side: d = -n . mu > 0
        n = -n
    return np.array([n[0], n[1], n[2], -n @ mu])
