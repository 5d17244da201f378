"""Occlusion on demand: a cupboard placed between a sensor and a person.

:func:`occlude_person` puts a box of class ``OCCLUDER`` on the floor between the
sensor and the person and searches its size so that a chosen fraction of the
person's visible lines of sight is hidden. For a depth camera the cupboard rises
from the floor and its height is searched (it hides the body from below, as in
Fig. 3 of the local-surface-normals paper); for a 2D laser, whose scan plane a
cupboard either cuts or not, a full-height cupboard is slid in from the side.
Every candidate is verified by ray casting the sensor's own rays.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Literal

import numpy as np

from lsn.errors import InputError
from lsn.sim.camera import DepthCamera
from lsn.sim.laser import Laser2D
from lsn.sim.raycast import RangeSensor, RayCaster, person_sight_counts
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject

log = logging.getLogger(__name__)

_BOX_TRIANGLES = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    dtype=np.int32,
)


def _cupboard(centre_xy: np.ndarray, yaw: float, width: float, depth: float, z0: float, z1: float) -> Mesh:
    """A box ``width`` (along the local y) x ``depth`` (along the local x), from z0 to z1, turned by ``yaw``."""
    hx, hy = depth / 2, width / 2
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = math.cos(yaw), math.sin(yaw)
    xy = local @ np.array([[c, s], [-s, c]]) + centre_xy
    v = np.vstack([np.column_stack([xy, np.full(4, z0)]), np.column_stack([xy, np.full(4, z1)])])
    return Mesh(v, _BOX_TRIANGLES)


def hidden_fraction(scene: Scene | RayCaster, person_id: int, sensor: RangeSensor, sensor_pose: np.ndarray,
                    occluder: Mesh) -> float:
    """Fraction of the person's currently visible lines of sight that ``occluder`` would hide."""
    caster = scene if isinstance(scene, RayCaster) else RayCaster(scene)
    idx, t_p, t_o = person_sight_counts(caster, sensor, sensor_pose, person_id)
    vis = np.flatnonzero(np.isfinite(t_p) & (t_p < t_o))
    if not len(vis):
        raise InputError(f"person {person_id} is not visible to the sensor")
    origin, dirs = sensor.sight_rays(sensor_pose)
    occ = RayCaster([SceneObject("occluder", ObjectClass.OCCLUDER, occluder)])
    t_c = occ.cast(origin, dirs[idx[vis]]).t
    return float(np.mean(t_c < t_p[vis]))


def occlude_person(
    scene: Scene,
    person_id: int,
    sensor_pose: np.ndarray,
    fraction: float,
    rng: np.random.Generator,
    *,
    sensor: RangeSensor | None = None,
    mode: Literal["auto", "below", "side"] = "auto",
    depth: float = 0.45,
    clearance: tuple[float, float] = (0.25, 0.6),
    tolerance: float = 0.03,
) -> Scene:
    """A copy of ``scene`` with a cupboard that hides ``fraction`` of person ``person_id`` from the sensor.

    Parameters
    ----------
    scene : Scene
        Not modified.
    person_id : int
    sensor_pose : ndarray of shape (4, 4)
        Sensor -> world pose.
    fraction : float
        Fraction (0..1) of the person's lines of sight visible in ``scene`` that the cupboard hides.
    rng : numpy.random.Generator
        Draws the gap between cupboard and person (within ``clearance``) and, for "side", the side.
    sensor : RangeSensor or None
        The sensor whose rays count (default: a Kinect v1 :class:`DepthCamera`).
    mode : {"auto", "below", "side"}
        "below": a cupboard rising from the floor, its height searched; "side": a full-height
        cupboard slid in sideways; "auto": "side" for a :class:`Laser2D`, else "below".
    depth : float
        Depth of the cupboard along the line of sight (m).
    clearance : (float, float)
        Range of the horizontal gap between the cupboard and the person's box (m).
    tolerance : float
        A warning is logged when the hidden fraction reached differs from ``fraction`` by more.

    Returns
    -------
    Scene
        ``scene`` plus one object of class ``OCCLUDER`` named ``occluder_<person_id>``.
    """
    if not 0.0 <= fraction <= 1.0:
        raise InputError(f"occlude_person: fraction must lie in [0, 1], got {fraction}")
    sensor = DepthCamera() if sensor is None else sensor
    if mode == "auto":
        mode = "side" if isinstance(sensor, Laser2D) else "below"
    if mode not in ("below", "side"):
        raise InputError(f"occlude_person: mode must be 'auto', 'below' or 'side', got {mode!r}")
    sensor_pose = np.asarray(sensor_pose, dtype=np.float64)
    caster = RayCaster(scene)
    lo, hi = caster.person_box(person_id)
    idx, t_p, t_o = person_sight_counts(caster, sensor, sensor_pose, person_id)
    vis = np.flatnonzero(np.isfinite(t_p) & (t_p < t_o))
    if not len(vis):
        raise InputError(f"occlude_person: person {person_id} is not visible to the sensor, nothing to hide")
    origin, dirs = sensor.sight_rays(sensor_pose)
    ray_dirs = dirs[idx[vis]]
    t_body = t_p[vis]

    centre = (lo[:2] + hi[:2]) / 2
    to_person = centre - origin[:2]
    dist = float(np.linalg.norm(to_person))
    radius = float(np.linalg.norm(hi[:2] - lo[:2]) / 2)
    if dist < 1e-6:
        raise InputError("occlude_person: the sensor stands inside the person's box")
    ahead = to_person / dist
    side = np.array([-ahead[1], ahead[0]])
    yaw = math.atan2(ahead[1], ahead[0])
    gap = float(rng.uniform(*clearance))
    near = dist - radius - gap - depth  # near face of the cupboard, from the sensor
    if near < 0.15:
        gap = max(dist - radius - depth - 0.15, 0.02)
        near = dist - radius - gap - depth
    if near < 0.05:
        raise InputError(f"occlude_person: person {person_id} is too close to the sensor ({dist:.2f} m) for a cupboard")
    mid = near + depth / 2
    cup_xy = origin[:2] + ahead * mid
    half_seen = radius * (near + depth) / dist + 0.25  # half width covering the person's silhouette

    def hidden(mesh: Mesh) -> float:
        occ = RayCaster([SceneObject("occluder", ObjectClass.OCCLUDER, mesh)])
        return float(np.mean(occ.cast(origin, ray_dirs).t < t_body))

    if mode == "below":
        def make(p: float) -> Mesh:
            return _cupboard(cup_xy, yaw, 2 * half_seen, depth, 0.0, p)

        p_lo, p_hi = 0.0, max(float(hi[2]), float(origin[2])) * 3 + 1.0
    else:
        sign = 1.0 if rng.random() < 0.5 else -1.0
        top = max(float(hi[2]), float(origin[2])) + 0.5
        width = 2 * half_seen + 0.5

        def make(p: float) -> Mesh:
            # p: how far the cupboard's inner edge has advanced across the line of sight
            edge = sign * (half_seen - p)
            xy = cup_xy + side * (edge + sign * width / 2)
            return _cupboard(xy, yaw, width, depth, 0.0, top)

        p_lo, p_hi = 0.0, 2 * half_seen
    best_p, best_err, best_h = p_hi, math.inf, 1.0
    for _ in range(40):
        p = (p_lo + p_hi) / 2
        h = hidden(make(p))
        if abs(h - fraction) < best_err:
            best_p, best_err, best_h = p, abs(h - fraction), h
        if h < fraction:
            p_lo = p
        else:
            p_hi = p
        if p_hi - p_lo < 1e-4:
            break
    for p in (p_lo, p_hi):
        h = hidden(make(p))
        if abs(h - fraction) < best_err:
            best_p, best_err, best_h = p, abs(h - fraction), h
    if best_err > tolerance:
        log.warning("occlude_person: hid %.3f of person %d instead of %.3f", best_h, person_id, fraction)
    occluder = SceneObject(f"occluder_{person_id}", ObjectClass.OCCLUDER, make(best_p))
    log.debug("occluder for person %d: hides %.3f (asked %.3f)", person_id, best_h, fraction)
    return dataclasses.replace(scene, objects=[*scene.objects, occluder])
