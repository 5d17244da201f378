"""Ray casting a :class:`~lsn.sim.scene.Scene` with Open3D's ``RaycastingScene``.

One :class:`RayCaster` is built per scene instant (one BVH build, a few
milliseconds) and shared by every sensor that looks at that instant. Each
:class:`~lsn.sim.scene.SceneObject` is added as its own geometry, so a hit maps
back to the object, its class and its person id. Open3D objects stay inside this
module: callers pass and receive numpy arrays.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from lsn.errors import InputError
from lsn.geometry import validate_pose
from lsn.sim.scene import ObjectClass, Scene, SceneObject

log = logging.getLogger(__name__)

if int(o3d.t.geometry.RaycastingScene.INVALID_ID) != 2**32 - 1:  # the lookup below relies on it
    raise ImportError("lsn.sim.raycast expects Open3D's INVALID_ID to be 2**32 - 1")


@dataclass(frozen=True)
class Hits:
    """First hits of a batch of rays.

    Attributes
    ----------
    t : ndarray of shape (n_rays,), float64 (float32 on request)
        Ray parameter of the hit in units of the direction's length (inf: no hit).
    geometry : ndarray of shape (n_rays,), uint32
        Open3D geometry id of the hit plus one, 0 for no hit (see :attr:`obj`).
    cls : ndarray of shape (n_rays,), int32
        :class:`~lsn.sim.scene.ObjectClass` value of the object hit, -1 for no hit.
    person_id : ndarray of shape (n_rays,), int32
        Person id of the object hit, -1 for no hit or not a person.
    normals : ndarray of shape (n_rays, 3), float32
        Normal of the triangle hit (unit length, orientation as the triangle's winding).
    """

    t: np.ndarray
    geometry: np.ndarray
    cls: np.ndarray
    person_id: np.ndarray
    normals: np.ndarray
    _gid_to_obj: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        """Boolean mask of the rays that hit something, shape (n_rays,)."""
        return self.geometry != 0

    @property
    def obj(self) -> np.ndarray:
        """Index into the caster's objects of the object each ray hit, -1 for no hit, shape (n_rays,)."""
        return self._gid_to_obj[self.geometry]


def pack_rays(origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Rays as Open3D takes them: (n_rays, 6) float32 rows ``[ox, oy, oz, dx, dy, dz]``."""
    origins = np.asarray(origins, dtype=np.float64)
    directions = np.asarray(directions, dtype=np.float64)
    if directions.ndim != 2 or directions.shape[1] != 3:
        raise InputError(f"ray directions must have shape (n, 3), got {directions.shape}")
    rays = np.empty((directions.shape[0], 6), dtype=np.float32)
    rays[:, :3] = origins
    rays[:, 3:] = directions
    return rays


class RayCaster:
    """The objects of one scene instant in an Open3D ray-casting BVH.

    Parameters
    ----------
    objects : list of SceneObject or Scene
        What to cast against; objects with an empty mesh are skipped.
    nthreads : int
        Threads Open3D may use (0: all cores).
    """

    def __init__(self, objects: Scene | list[SceneObject], *, nthreads: int = 0) -> None:
        self.scene: Scene | None = objects if isinstance(objects, Scene) else None
        self.objects: list[SceneObject] = list(objects.objects if isinstance(objects, Scene) else objects)
        self.nthreads = int(nthreads)
        self._o3d = o3d.t.geometry.RaycastingScene()
        n = len(self.objects)
        # lookup tables indexed by geometry id; the extra last entry stands for "no hit"
        geometry_to_obj: list[int] = []
        for i, obj in enumerate(self.objects):
            if len(obj.mesh.triangles) == 0:
                continue
            gid = self._o3d.add_triangles(
                o3d.core.Tensor.from_numpy(np.ascontiguousarray(obj.mesh.vertices, dtype=np.float32)),
                o3d.core.Tensor.from_numpy(np.ascontiguousarray(obj.mesh.triangles, dtype=np.uint32)),
            )
            while len(geometry_to_obj) <= gid:
                geometry_to_obj.append(-1)
            geometry_to_obj[gid] = i
        # indexed by geometry id + 1 (uint32 arithmetic wraps INVALID_ID to 0, "no hit")
        self._gid_to_obj = np.array([-1, *geometry_to_obj], dtype=np.int64)
        self._gid_cls = np.array([int(ObjectClass.NONE)] + [int(self.objects[i].cls) for i in geometry_to_obj], np.int32)
        self._gid_pid = np.array([-1] + [int(self.objects[i].person_id) for i in geometry_to_obj], np.int32)
        self._alone: dict[int, RayCaster] = {}
        self._person_boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for o in self.objects:
            if o.person_id >= 0 and len(o.mesh.vertices):
                lo, hi = o.mesh.vertices.min(0), o.mesh.vertices.max(0)
                if o.person_id in self._person_boxes:
                    plo, phi = self._person_boxes[o.person_id]
                    lo, hi = np.minimum(lo, plo), np.maximum(hi, phi)
                self._person_boxes[o.person_id] = (lo, hi)
        log.debug("ray caster with %d objects", n)

    @property
    def person_ids(self) -> list[int]:
        """Ids of the people whose surfaces are in this caster, sorted."""
        return sorted(self._person_boxes)

    def person_box(self, person_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box (min, max), each shape (3,), of every surface of person ``person_id``."""
        try:
            return self._person_boxes[person_id]
        except KeyError:
            raise InputError(f"no person {person_id} in the scene (has {self.person_ids})") from None

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> Hits:
        """First hit of each ray ``origins[i] + t * directions[i]``, t >= 0.

        Parameters
        ----------
        origins : ndarray of shape (n_rays, 3) or (3,)
        directions : ndarray of shape (n_rays, 3)
            Need not be unit length; ``Hits.t`` is in units of their length.
        """
        directions = np.asarray(directions)
        if directions.shape[0] == 0:
            e = np.zeros(0)
            return Hits(e, e.astype(np.uint32), e.astype(np.int32), e.astype(np.int32), np.zeros((0, 3), np.float32),
                        self._gid_to_obj)
        return self.cast_packed(pack_rays(origins, directions))

    def cast_packed(self, rays: np.ndarray, *, float64: bool = True) -> Hits:
        """:meth:`cast` for rays already packed by :func:`pack_rays`, shape (n_rays, 6) float32.

        With ``float64=False`` ``Hits.t`` stays float32, as Open3D computes it.
        """
        out = self._o3d.cast_rays(o3d.core.Tensor.from_numpy(rays), nthreads=self.nthreads)
        g1 = out["geometry_ids"].numpy() + np.uint32(1)  # INVALID_ID + 1 wraps to 0
        t = out["t_hit"].numpy()  # inf where nothing was hit
        if float64:
            t = t.astype(np.float64)
        return Hits(t=t, geometry=g1, cls=self._gid_cls[g1], person_id=self._gid_pid[g1],
                    normals=out["primitive_normals"].numpy(), _gid_to_obj=self._gid_to_obj)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance of each point (n, 3) to the nearest surface, shape (n,)."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float32).reshape(-1, 3))
        return self._o3d.compute_distance(o3d.core.Tensor.from_numpy(pts), nthreads=self.nthreads).numpy().astype(
            np.float64
        )

    def alone(self, person_id: int) -> RayCaster:
        """A caster holding only the surfaces of person ``person_id`` (built once, cached)."""
        if person_id not in self._alone:
            self.person_box(person_id)
            self._alone[person_id] = RayCaster(
                [o for o in self.objects if o.person_id == person_id], nthreads=self.nthreads
            )
        return self._alone[person_id]

    def without(self, person_id: int) -> RayCaster:
        """A new caster holding every surface except those of person ``person_id``."""
        return RayCaster([o for o in self.objects if o.person_id != person_id], nthreads=self.nthreads)


def as_caster(scene: Scene | RayCaster) -> RayCaster:
    """``scene`` itself if it is a :class:`RayCaster`, else a caster built from it."""
    if isinstance(scene, RayCaster):
        return scene
    if isinstance(scene, Scene):
        return RayCaster(scene)
    raise InputError(f"expected a Scene or RayCaster, got {type(scene).__name__}")


def check_pose(pose: np.ndarray) -> np.ndarray:
    """A sensor -> world pose as a float64 4x4 array (:func:`lsn.geometry.validate_pose`: rigid, or InputError)."""
    return validate_pose(pose, "sensor pose")


class RangeSensor:
    """What every simulated range sensor tells the visibility and occlusion code.

    Subclasses define the rays of their line of sight (one per pixel or beam, the
    ray parameter being the sensor's range measure) and the range limits.
    """

    def sight_rays(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Origin (3,) and directions (n_rays, 3) in the world of the sensor's lines of sight at ``pose``."""
        raise NotImplementedError

    def in_range(self, t: np.ndarray) -> np.ndarray:
        """Which ray parameters ``t`` (n,) lie inside the sensor's range limits, bool (n,)."""
        raise NotImplementedError

    def roi(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> np.ndarray:
        """Indices of the sight rays that can meet the box ``box_min``..``box_max`` (all by default)."""
        return np.arange(self.sight_rays(pose)[1].shape[0])

    def select_in_roi(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
                      mask: np.ndarray) -> np.ndarray:
        """Indices of the sight rays in the box's region of interest where ``mask`` (n_rays,) is True."""
        idx = self.roi(pose, box_min, box_max)
        return idx[mask[idx]]

    def far_bound(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> float:
        """A ray parameter beyond which no sight ray is inside the box (its farthest corner's distance)."""
        corners = np.array(np.meshgrid(*zip(box_min, box_max), indexing="ij")).reshape(3, -1).T
        origin, dirs = self.sight_rays(pose)
        scale = float(np.min(np.linalg.norm(dirs, axis=1)))
        return float(np.max(np.linalg.norm(corners - origin, axis=1))) / scale


def person_sight_counts(
    caster: RayCaster,
    sensor: RangeSensor,
    pose: np.ndarray,
    person_id: int,
    *,
    occluders: RayCaster | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lines of sight onto the body of one person, alone and with the rest of the scene.

    Parameters
    ----------
    caster : RayCaster
        The whole scene.
    sensor, pose
        The sensor and its sensor->world pose.
    person_id : int
    occluders : RayCaster or None
        Everything but the person (built from ``caster`` when None).

    Returns
    -------
    idx : ndarray of shape (m,)
        Indices of the sight rays in the person's region of interest.
    t_person : ndarray of shape (m,)
        Ray parameter of the hit on the person's body when alone (inf: no body hit in range).
    t_other : ndarray of shape (m,)
        Ray parameter of the first hit on anything else (inf: none).
    """
    origin, dirs = sensor.sight_rays(pose)
    lo, hi = caster.person_box(person_id)
    idx = sensor.roi(pose, lo, hi)
    alone = caster.alone(person_id).cast(origin, dirs[idx])
    body = (alone.cls == int(ObjectClass.PERSON)) & sensor.in_range(alone.t)
    t_person = np.where(body, alone.t, np.inf)
    sel = np.flatnonzero(body)
    t_other = np.full(len(idx), np.inf)
    if len(sel):
        others = occluders if occluders is not None else caster.without(person_id)
        t_other[sel] = others.cast(origin, dirs[idx[sel]]).t
    return idx, t_person, t_other


def visible_fractions(
    caster: RayCaster, sensor: RangeSensor, pose: np.ndarray, person_id_seen: np.ndarray, class_seen: np.ndarray,
    t_seen: np.ndarray,
) -> dict[int, float]:
    """Fraction of each person's body the sensor sees, from a full render's first hits.

    Parameters
    ----------
    caster : RayCaster
    sensor, pose
    person_id_seen, class_seen, t_seen : ndarray of shape (n_rays,)
        Person id, class and ray parameter of the first hit of every sight ray in the full scene.

    Returns
    -------
    dict of int to float
        Per person id: sight rays whose first hit is that person's body within range, divided
        by the rays that hit the body when the person is alone (0.0 when that is none).
    """
    seen_body = (class_seen == int(ObjectClass.PERSON)) & sensor.in_range(t_seen)
    counts = np.bincount(person_id_seen[seen_body & (person_id_seen >= 0)])
    origin, dirs = sensor.sight_rays(pose)
    out: dict[int, float] = {}
    for k in caster.person_ids:
        seen = int(counts[k]) if k < len(counts) else 0
        lo, hi = caster.person_box(k)
        far = sensor.far_bound(pose, lo, hi)
        if far <= 0.0:  # behind the sensor
            out[k] = 0.0
            continue
        # rays that may meet the body behind something else: their first hit is not the person
        # and lies before the far side of the person's box (the others show the body or miss it)
        shows_k = seen_body & (person_id_seen == k)
        behind = sensor.select_in_roi(pose, lo, hi, ~shows_k & (t_seen < far))
        alone = caster.alone(k).cast(origin, dirs[behind])
        hidden = int(np.count_nonzero((alone.cls == int(ObjectClass.PERSON)) & sensor.in_range(alone.t)))
        out[k] = seen / (seen + hidden) if seen + hidden else 0.0
    return out
