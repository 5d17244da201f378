"""What a simulated sensor returns: the measurement plus its ground truth.

A depth camera returns the package's one labelled RGB-D frame, :class:`lsn.io.frames.RGBDFrame`
(re-exported here), filled with the truth below; a 2D laser a :class:`LaserFrame`; a rig of
fixed depth sensors a :class:`MultiDepthFrame`.

Every frame carries, per point or beam, the person id (-1 for none) and the
:class:`~lsn.sim.scene.ObjectClass` value (-1 where nothing was measured, or
for a *mixed* measurement, see below) of the surface that produced it, the
sensor->world pose, the ground truth of every person in the scene, and the
fraction of each person's body the sensor saw.

Mixed measurements (a laser beam or a ToF pixel straddling an edge, whose
range lies between the foreground and the background) lie on no surface: they
carry person id -1 and class -1 although they are valid returns; ``mixed``
marks them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.geometry import transform_points
from lsn.io.frames import RGBDFrame  # the one RGB-D frame
from lsn.scan import LaserScan
from lsn.sim.scene import PersonTruth


@dataclass(frozen=True)
class LaserFrame:
    """One simulated 2D laser scan with ground truth.

    Attributes
    ----------
    scan : LaserScan
        Ranges in the laser frame (x forward, y left, z up); no-return beams hold the sensor's
        configured ``no_return_value`` (see :class:`~lsn.sim.laser.LaserConfig`).
    person_id : ndarray of shape (n_beams,), int32
        Person id of the surface each beam measured, -1 for none, no return or mixed.
    object_class : ndarray of shape (n_beams,), int32
        ObjectClass value of that surface, -1 for no return or mixed.
    pose : ndarray of shape (4, 4)
        Laser -> world (floor frame).
    people : list of PersonTruth
    visible_fraction : dict of int to float
        Per person id: beams whose line of sight reaches that person within range, divided by
        the same count with every other object removed.
    stamp : float
    mixed : ndarray of shape (n_beams,), bool
        Valid beams whose range lies between a foreground and a background surface.
    """

    scan: LaserScan
    person_id: np.ndarray
    object_class: np.ndarray
    pose: np.ndarray
    people: list[PersonTruth]
    visible_fraction: dict[int, float]
    stamp: float = 0.0
    mixed: np.ndarray | None = None

    def points_world(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The valid returns in the world frame with their labels: (n, 3), (n,), (n,)."""
        ok = self.scan.valid()
        xy = self.scan.points(only_valid=True)
        pts = np.column_stack([xy, np.zeros(len(xy))])
        return transform_points(pts, self.pose), self.person_id[ok], self.object_class[ok]


@dataclass(frozen=True)
class MultiDepthFrame:
    """Several fixed depth sensors at the same instant.

    Attributes
    ----------
    frames : list of RGBDFrame
        One organized frame per sensor, each with its own pose and visible fractions.
    people : list of PersonTruth
    stamp : float
    """

    frames: list[RGBDFrame]
    people: list[PersonTruth]
    stamp: float = 0.0

    @property
    def points(self) -> list[np.ndarray]:
        """The organized cloud of each sensor, each (height, width, 3), in its own optical frame."""
        return [f.points for f in self.frames]

    @property
    def poses(self) -> list[np.ndarray]:
        """Sensor -> world pose of each sensor, each (4, 4)."""
        return [f.pose for f in self.frames]

    @property
    def visible_fraction(self) -> dict[int, float]:
        """Per person id, the largest visible fraction over the sensors."""
        out: dict[int, float] = {}
        for f in self.frames:
            for k, v in f.visible_fraction.items():
                out[k] = max(out.get(k, 0.0), v)
        return out

    def merged(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every sensor's valid points in the world frame with labels: (n, 3), (n,), (n,)."""
        parts = [f.points_world() for f in self.frames]
        if not parts:
            return np.zeros((0, 3)), np.zeros(0, np.int32), np.zeros(0, np.int32)
        pts, pid, cls = (np.concatenate([p[i] for p in parts]) for i in range(3))
        return pts, pid, cls
