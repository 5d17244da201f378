"""Region of interest: the points near enough and low enough to belong to a person.

The paper keeps ``0.5 m <= depth <= 5.0 m`` and ``0 <= height <= 2.0 m``. Here "distance"
is, by default, the *horizontal* distance from the sensor measured on the floor plane
(``distance = "horizontal"``): it does not change when the sensor is tilted, and it is what a
robot means by "how far is that person". ``distance = "range"`` uses the Euclidean range from
the sensor instead, and ``"depth"`` the sensor's own z axis (the Kinect depth the paper meant).
Height is the floor frame's z. Non-finite points (NaN, inf) are always dropped.
"""

from __future__ import annotations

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


def crop(points: np.ndarray, pose: np.ndarray, config: RoiConfig = RoiConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Keep the finite points inside the region of interest, moved into the floor frame.

    Parameters
    ----------
    points : ndarray of shape (n, 3)
        Points in the sensor frame; NaN / inf rows allowed (dropped).
    pose : ndarray of shape (4, 4)
        Sensor-to-floor transform.
    config : RoiConfig

    Returns
    -------
    kept : ndarray of shape (k, 3)
        The kept points in the floor frame (C-contiguous float64).
    index : ndarray of shape (k,) int64
        Row of each kept point in ``points``.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"crop: points must have shape (n, 3), got {p.shape}")
    t = np.asarray(pose, dtype=np.float64)
    r, s = t[:3, :3], t[:3, 3]
    # Column arithmetic, not (n, 3) @ (3, 3): numpy's small-matrix BLAS path and axis-0
    # reductions over 3 columns are an order of magnitude slower on this data.
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    with np.errstate(invalid="ignore", over="ignore"):
        fz = x * r[2, 0] + y * r[2, 1] + z * r[2, 2] + s[2]  # NaN / inf fail every bound below
        mask = fz >= config.min_height
        mask &= fz <= config.max_height
        if config.distance == "horizontal":
            dx = x * r[0, 0] + y * r[0, 1] + z * r[0, 2]  # minus the sensor: its offset cancels
            dy = x * r[1, 0] + y * r[1, 1] + z * r[1, 2]
            d2 = dx * dx
            d2 += dy * dy
        elif config.distance == "range":
            d2 = x * x + y * y + z * z
        else:
            d2 = z * np.abs(z)  # signed: points behind the sensor fail min_distance
        mask &= d2 >= config.min_distance**2
        mask &= d2 <= config.max_distance**2
    index = np.flatnonzero(mask)
    kx, ky, kz = np.take(x, index), np.take(y, index), np.take(z, index)
    kept = np.empty((len(index), 3))
    for j in range(3):
        kept[:, j] = kx * r[j, 0] + ky * r[j, 1] + kz * r[j, 2] + s[j]
    return kept, index
