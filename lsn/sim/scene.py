"""The simulated world: triangle meshes with an object class and a person id.

This module is the contract between the parts of the simulator: the world
builders (rooms, furniture, people) produce a :class:`Scene`; the sensor models
ray cast a :class:`Scene` and return frames whose every point carries the class
and person id of the surface it hit. The world frame is the floor frame: z up,
floor at z = 0, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from lsn.errors import InputError


class ObjectClass(IntEnum):
    """Class of a simulated surface; ``NONE`` (-1) is "no return"."""

    NONE = -1
    FLOOR = 0
    WALL = 1
    CEILING = 2
    TABLE = 3
    CHAIR = 4
    DESK = 5
    SOFA = 6
    SHELF = 7
    CUPBOARD = 8
    BOX = 9
    BIN = 10
    PLANT = 11
    PILLAR = 12
    DOOR_FRAME = 13
    COAT_STAND = 14
    PERSON = 15
    OCCLUDER = 16
    CARRIED = 17
    OTHER = 18


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: ``vertices`` (n_vertices, 3) float64 and ``triangles`` (n_triangles, 3) int32."""

    vertices: np.ndarray
    triangles: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=np.float64)
        t = np.asarray(self.triangles, dtype=np.int32)
        if v.ndim != 2 or v.shape[1] != 3:
            raise InputError(f"Mesh.vertices must have shape (n, 3), got {v.shape}")
        if t.ndim != 2 or t.shape[1] != 3:
            raise InputError(f"Mesh.triangles must have shape (n, 3), got {t.shape}")
        if t.size and (t.min() < 0 or t.max() >= len(v)):
            raise InputError("Mesh.triangles index vertices that do not exist")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "triangles", t)

    def transformed(self, transform: np.ndarray) -> Mesh:
        """This mesh moved by a 4x4 homogeneous ``transform``."""
        transform = np.asarray(transform, dtype=np.float64)
        v = self.vertices @ transform[:3, :3].T + transform[:3, 3]
        return Mesh(v, self.triangles)

    @staticmethod
    def concatenate(meshes: list[Mesh]) -> Mesh:
        """One mesh holding all of ``meshes``."""
        if not meshes:
            return Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32))
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        v = np.concatenate([m.vertices for m in meshes])
        t = np.concatenate([m.triangles + o for m, o in zip(meshes, offsets)])
        return Mesh(v, t)


@dataclass(frozen=True)
class SceneObject:
    """One thing in the world: its surface, class, and person id (-1 unless a person)."""

    name: str
    cls: ObjectClass
    mesh: Mesh
    person_id: int = -1


@dataclass(frozen=True)
class PersonTruth:
    """Ground truth of one person in one frame (world frame).

    Attributes
    ----------
    person_id : int
    pose : str
        One of "standing", "walking", "running", "sitting", "bending", "crouching", "carrying".
    position : ndarray of shape (3,)
        Centre of the body on the floor plane: (x, y, 0) below the torso.
    height : float
        Top of the head above the floor in this pose (m).
    standing_height : float
        The person's body height when standing (m).
    box_min, box_max : ndarray of shape (3,)
        Axis-aligned bounding box of the body mesh (carried objects excluded).
    yaw : float
        Facing direction (rad).
    """

    person_id: int
    pose: str
    position: np.ndarray
    height: float
    standing_height: float
    box_min: np.ndarray
    box_max: np.ndarray
    yaw: float = 0.0


@dataclass
class Scene:
    """A world at one instant: static structure and furniture plus the people in it."""

    kind: str
    objects: list[SceneObject] = field(default_factory=list)
    people: list[PersonTruth] = field(default_factory=list)
    bounds_min: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bounds_max: np.ndarray = field(default_factory=lambda: np.array([5.0, 5.0, 2.6]))

    def add(self, obj: SceneObject) -> None:
        """Add one object."""
        self.objects.append(obj)

    def add_person(self, objects: list[SceneObject], truth: PersonTruth) -> None:
        """Add a person: the meshes :func:`lsn.sim.people.make_person` made (and any carried along) and its truth."""
        self.objects.extend(objects)
        self.people.append(truth)

    def person(self, person_id: int) -> PersonTruth:
        """The ground truth of person ``person_id``."""
        for p in self.people:
            if p.person_id == person_id:
                return p
        raise KeyError(f"no person {person_id} in the scene")
