"""The labelled RGB-D frame: one depth-camera cloud, its sensor pose, and what each point lies on.

One type serves every producer and consumer: the simulated camera returns it
(:meth:`lsn.sim.camera.DepthCamera.render`, with the full ground truth), the detector trains
on it (:meth:`lsn.rgbd.SurfaceNormalDetector.fit`, which reads ``points``, ``pose`` and
``person_id``), and the studies evaluate on it. A frame of a recording, or one built by hand,
needs only the first three fields::

    RGBDFrame(points, pose, person_id)        # (h, w, 3) or (n, 3), (4, 4), (h, w) or (n,)

Mixed measurements (a ToF pixel straddling an edge, whose range lies between the foreground
and the background) lie on no surface: they carry person id -1 and class -1 although they
are valid returns; ``mixed`` marks them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lsn.geometry import CameraIntrinsics, transform_points

__all__ = ["RGBDFrame"]


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One depth-camera frame, with per-point labels and, when simulated, its ground truth.

    Compared by identity (it holds arrays).

    Attributes
    ----------
    points : ndarray of shape (height, width, 3) or (n, 3), float
        Points in the sensor (camera optical) frame (x right, y down, z forward), metres,
        NaN where nothing was seen.
    pose : ndarray of shape (4, 4)
        Sensor -> floor (world) frame, z up, floor at z = 0.
    person_id : ndarray of shape points.shape[:-1], int, or None
        Person id of the surface each point lies on, -1 for none (and for NaN or mixed
        points); None for an unlabelled frame.
    object_class : ndarray of shape points.shape[:-1], int, or None
        :class:`lsn.sim.scene.ObjectClass` value of that surface, -1 where nothing was measured
        or the point is mixed (simulated frames).
    intrinsics : CameraIntrinsics or None
        The camera's pinhole intrinsics (:class:`lsn.geometry.CameraIntrinsics`), when known.
    people : list of PersonTruth
        Every person in the scene (:class:`lsn.sim.scene.PersonTruth`), empty when unknown.
    visible_fraction : dict of int to float
        Per person id: pixels on which the sensor's line of sight reaches that person's body
        within the range limits, divided by the same count with every other object removed
        (0.0 for a person outside the field of view). Noise dropouts do not count as occlusion.
        Empty when not computed.
    stamp : float
        Time (s).
    colors : ndarray of shape (height, width, 3), uint8, or None
        A class-coloured, shaded image (people by id), black where nothing was seen.
    mixed : ndarray of shape points.shape[:-1], bool, or None
        Valid points that lie between two surfaces (flying pixels).
    """

    points: np.ndarray
    pose: np.ndarray
    person_id: np.ndarray | None = None
    object_class: np.ndarray | None = None
    intrinsics: CameraIntrinsics | None = None
    people: list[Any] = field(default_factory=list)
    visible_fraction: dict[int, float] = field(default_factory=dict)
    stamp: float = 0.0
    colors: np.ndarray | None = None
    mixed: np.ndarray | None = None

    @property
    def valid(self) -> np.ndarray:
        """Points with a measurement, shape points.shape[:-1]."""
        return np.isfinite(self.points[..., 2])

    def depth(self) -> np.ndarray:
        """The depth (z, m) of every point, NaN where nothing was seen: the depth image of an organised frame."""
        return self.points[..., 2].copy()

    def instance_mask(self, person_id: int) -> np.ndarray:
        """Points measured on person ``person_id``, shape points.shape[:-1], bool."""
        return self._per_point(self.person_id) == person_id

    def points_world(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The valid points in the world frame with their labels (-1 where the frame has none).

        Returns
        -------
        points : ndarray of shape (n, 3)
        person_id : ndarray of shape (n,)
        object_class : ndarray of shape (n,)
        """
        ok = self.valid
        return transform_points(self.points[ok], self.pose), self._per_point(self.person_id)[ok], self._per_point(self.object_class)[ok]

    def _per_point(self, labels: np.ndarray | None) -> np.ndarray:
        return np.full(self.points.shape[:-1], -1, dtype=np.int32) if labels is None else labels
