"""Region of interest: the points near enough and low enough to belong to a person.

The paper keeps ``0.5 m <= depth <= 5.0 m`` and ``0 <= height <= 2.0 m``. Here "distance"
is, by default, the *horizontal* distance from the sensor measured on the floor plane
(``distance = "horizontal"``): it does not change when the sensor is tilted, and it is what a
robot means by "how far is that person". ``distance = "range"`` uses the Euclidean range from
the sensor instead, and ``"depth"`` the sensor's own z axis (the Kinect depth the paper meant).
Height is the floor frame's z. Non-finite points (NaN, inf) are always dropped.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError


@dataclass(frozen=True)
class RoiConfig:
    """Bounds of the region of interest (floor frame)."""

    min_distance: float = field(0.5, description="nearest kept distance from the sensor (m)")
    max_distance: float = field(5.0, description="farthest kept distance from the sensor (m)")
    min_height: float = field(0.0, description="lowest kept height above the floor (m)")
    max_height: float = field(2.0, description="highest kept height above the floor (m)")
    distance: Literal["horizontal", "range", "depth"] = field(
        "horizontal", description="what distance means: on the floor plane, Euclidean range, or sensor z"
    )

    def __post_init__(self) -> None:
        if not 0 <= self.min_distance < self.max_distance:
            raise InputError(f"RoiConfig: need 0 <= min_distance < max_distance, got {self.min_distance}, {self.max_distance}")
        if not self.min_height < self.max_height:
            raise InputError(f"RoiConfig: need min_height < max_height, got {self.min_height}, {self.max_height}")


# below this many points a second thread costs more than it saves
_SPLIT_MIN = 50_000


def crop(
    points: np.ndarray, pose: np.ndarray, config: RoiConfig = RoiConfig(), *, pool: Executor | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Keep the finite points inside the region of interest, moved into the floor frame.

    Parameters
    ----------
    points : ndarray of shape (n, 3), float32 or float64
        Points in the sensor frame; NaN / inf rows allowed (dropped).
    pose : ndarray of shape (4, 4)
        Sensor-to-floor transform.
    config : RoiConfig
    pool : concurrent.futures.Executor, optional
        With a thread pool, the second half of a large cloud is cropped there while the calling
        thread crops the first (numpy releases the GIL: about 1.6x on two cores); same result.

    Returns
    -------
    kept : ndarray of shape (k, 3)
        The kept points in the floor frame (float64, Fortran order: each coordinate contiguous,
        as the voxel grid reads them).
    index : ndarray of shape (k,) int64
        Row of each kept point in ``points``.
    """
    p = np.asarray(points)
    if p.dtype != np.float32:
        p = np.asarray(p, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"crop: points must have shape (n, 3), got {p.shape}")
    if pool is not None and len(p) >= _SPLIT_MIN:
        half = len(p) // 2
        second = pool.submit(crop, p[half:], pose, config)
        (a, ia), (b, ib) = crop(p[:half], pose, config), second.result()
        out = np.empty((len(ia) + len(ib), 3), order="F")
        out[: len(ia)], out[len(ia) :] = a, b
        return out, np.concatenate([ia, ib + half])
    t = np.asarray(pose, dtype=np.float64)
    r, s = t[:3, :3], t[:3, 3]
    # Column arithmetic, not (n, 3) @ (3, 3): numpy's small-matrix BLAS path and axis-0
    # reductions over 3 columns are an order of magnitude slower on this data.
    # The bounds are tested in float32 on contiguous coordinate rows (about 3x faster than
    # float64 column views of the (n, 3) array); the kept points are then moved in float64.
    # |a - centre| <= half-width tests both bounds in one comparison; NaN / inf fail it.
    x, y, z = np.array(p.T, dtype=np.float32, order="C")
    rf = r.astype(np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        hz = x * rf[2, 0]  # height relative to the sensor
        hz += y * rf[2, 1]
        hz += z * rf[2, 2]
        lo, hi = config.min_height - s[2], config.max_height - s[2]
        mask = np.abs(hz - np.float32((lo + hi) / 2)) <= np.float32((hi - lo) / 2)
        if config.distance == "depth":
            d2 = z * np.abs(z)  # signed: points behind the sensor fail min_distance
        else:
            d2 = x * x
            d2 += y * y
            d2 += z * z
            if config.distance == "horizontal":  # |p|^2 = horizontal^2 + vertical^2 (R is a rotation)
                d2 -= hz * hz
        lo2, hi2 = config.min_distance**2, config.max_distance**2
        mask &= np.abs(d2 - np.float32((lo2 + hi2) / 2)) <= np.float32((hi2 - lo2) / 2)
    index = np.flatnonzero(mask)
    # Move the kept points from the contiguous float32 rows (float32 holds 5 m to 0.5 um);
    # the height was computed above.
    out = np.empty((len(index), 3), order="F")
    xk, yk, zk = np.take(x, index), np.take(y, index), np.take(z, index)
    for j in range(2):
        out[:, j] = xk * r[j, 0] + yk * r[j, 1] + zk * r[j, 2] + s[j]
    out[:, 2] = np.take(hz, index) + s[2]
    return out, index
