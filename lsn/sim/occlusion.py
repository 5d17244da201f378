"""Occlusion on demand: a cupboard placed between a sensor and a person.

:func:`occlude_person` puts a box of class ``OCCLUDER`` on the floor between the
sensor and the person and searches its size so that a chosen fraction of the
person's visible lines of sight is hidden, either standing apart from the body or
against it (``clearance_from``). For a depth camera the cupboard rises
from the floor and its height is searched (it hides the body from below, as in
Fig. 3 of the local-surface-normals paper); for a 2D laser, whose scan plane a
cupboard either cuts or not, a full-height cupboard is slid in from the side.
Every candidate is verified by ray casting the sensor's own rays.

:func:`cupboard_between` builds the paper's fixed 80 cm cupboard on the line from a
person to the sensor, and :func:`add_person_behind_cupboard` puts a new person behind
one on free floor in the sensor's view (no ray casting: the cupboard's size is given).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Literal

import numpy as np

from lsn.errors import InputError
from lsn.sim import furniture as fu
from lsn.sim.camera import DepthCamera
from lsn.sim.laser import Laser2D
from lsn.sim.people import BodyShape, make_person, random_pose_kwargs, sample_body
from lsn.sim.raycast import RangeSensor, RayCaster, person_sight_counts
from lsn.sim.scene import Mesh, ObjectClass, PersonTruth, Scene, SceneObject

log = logging.getLogger(__name__)

__all__ = ["add_person_behind_cupboard", "cupboard_between", "hidden_fraction", "occlude_person"]

_BOX_TRIANGLES = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    dtype=np.int32,
)
_STRUCTURE = (ObjectClass.FLOOR, ObjectClass.CEILING)
_SHIN_HEIGHT = 0.3  # clearance_from="body": the feet and shins, which stick out, do not set the gap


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
    clearance_from: Literal["box", "body"] = "box",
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
        Range of the horizontal gap between the cupboard's back face and the person (m), measured
        as ``clearance_from`` says.
    clearance_from : {"box", "body"}
        "box": from the circle around the person's box (half its diagonal from its centre), so the
        cupboard stands apart from the body by at least ``clearance`` (no cluster holds both);
        "body": from the body part nearest the sensor above the shins (z >= 0.3 m), so that a
        clearance of 0-5 cm puts the cupboard against the person as in the paper's Fig. 3.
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
    if clearance_from not in ("box", "body"):
        raise InputError(f"occlude_person: clearance_from must be 'box' or 'body', got {clearance_from!r}")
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
    if clearance_from == "box":
        front = dist - radius  # the person's box circle, along the line of sight from the sensor
    else:
        v = np.concatenate([o.mesh.vertices for o in scene.objects if o.person_id == person_id])
        upper = v[v[:, 2] >= _SHIN_HEIGHT]
        front = float(np.min(((upper if len(upper) else v)[:, :2] - origin[:2]) @ ahead))
    gap = float(rng.uniform(*clearance))
    near = front - gap - depth  # near face of the cupboard, from the sensor
    if near < 0.15:
        gap = max(front - depth - 0.15, 0.02)
        near = front - gap - depth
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


def cupboard_between(
    person: PersonTruth,
    sensor_xy: np.ndarray | tuple[float, float],
    *,
    height: float = 0.8,
    width: float = 1.0,
    depth: float = 0.45,
    distance_from_person: float | None = None,
    cls: ObjectClass = ObjectClass.OCCLUDER,
    name: str = "occluder",
) -> list[SceneObject]:
    """A cupboard on the line from ``person`` to the sensor, its back to the person, its doors to the sensor.

    ``distance_from_person`` is from the person's floor position to the
    cupboard's back face; by default the body's extent towards the sensor
    (from its box) plus 8 cm, so that the cupboard never cuts the body.
    """
    s = np.asarray(sensor_xy, dtype=np.float64)[:2]
    p = np.asarray(person.position, dtype=np.float64)[:2]
    d = s - p
    dist = float(np.linalg.norm(d))
    if not dist > 0:
        raise InputError("cupboard_between: the sensor stands on the person's position")
    u = d / dist
    if distance_from_person is None:
        corners = np.array([[x, y] for x in (person.box_min[0], person.box_max[0])
                            for y in (person.box_min[1], person.box_max[1])])
        distance_from_person = float(np.max((corners - p) @ u)) + 0.08
    if distance_from_person + depth >= dist:
        raise InputError(f"cupboard_between: a {depth} m cupboard {distance_from_person:.2f} m from the person "
                         f"does not fit before the sensor {dist:.2f} m away")
    centre = p + (distance_from_person + depth / 2) * u
    return fu.cupboard(centre, float(np.arctan2(u[1], u[0])), width=width, depth=depth, height=height, cls=cls,
                       name=name)


def add_person_behind_cupboard(
    scene: Scene,
    rng: np.random.Generator,
    person_id: int,
    sensor_xy: np.ndarray | tuple[float, float],
    sensor_yaw: float,
    *,
    distance: tuple[float, float] = (1.5, 4.0),
    fov: float = np.radians(50.0),
    shape: BodyShape | None = None,
    pose: str = "standing",
    cupboard_height: float = 0.8,
    cupboard_width: float = 1.0,
    tries: int = 200,
) -> PersonTruth:
    """Put a person behind an 80 cm cupboard (class OCCLUDER) in view of a sensor; adds both to ``scene``.

    The person stands ``distance`` (m) from ``sensor_xy``, within ``fov`` (rad,
    full angle) around ``sensor_yaw``, roughly facing the sensor, on floor free of
    the scene's objects; the cupboard stands between them (:func:`cupboard_between`).
    Raises InputError when no free spot is found.
    """
    if any(p.person_id == person_id for p in scene.people):
        raise InputError(f"add_person_behind_cupboard: person {person_id} is already in the scene")
    if pose not in ("standing", "bending", "crouching", "walking", "carrying"):
        raise InputError(f"add_person_behind_cupboard: pose {pose!r} does not stand behind a cupboard")
    s = np.asarray(sensor_xy, dtype=np.float64)[:2]
    rects = [fu.footprint([o]) for o in scene.objects if o.cls not in _STRUCTURE]
    lo_b, hi_b = scene.bounds_min[:2], scene.bounds_max[:2]
    for _ in range(tries):
        body = shape if shape is not None else sample_body(rng)
        r = rng.uniform(*distance)
        bearing = sensor_yaw + rng.uniform(-fov / 2, fov / 2)
        xy = s + r * np.array([np.cos(bearing), np.sin(bearing)])
        yaw = float(np.arctan2(s[1] - xy[1], s[0] - xy[0]) + rng.normal(0.0, 0.5))
        objs, truth = make_person(person_id, body, pose, xy, yaw, **{k: v for k, v in random_pose_kwargs(pose, rng).items()
                                                                      if k != "arms"})
        occ = cupboard_between(truth, s, height=cupboard_height, width=cupboard_width,
                               name=f"occluder_person{person_id}")
        lo, hi = fu.footprint(objs + occ)
        if np.any(lo < lo_b) or np.any(hi > hi_b) or fu.footprint_overlaps(lo, hi, rects, 0.05):
            continue
        if np.linalg.norm(s - 0.5 * (lo + hi)) < 0.5:
            continue
        scene.add_person(objs + occ, truth)
        return truth
    raise InputError(f"add_person_behind_cupboard: no free floor {distance} m from the sensor within the field of view")
