"""One room's floor while it is furnished: free-floor bookkeeping, placement samplers, walls, doors, floor.

A :class:`_Layout` keeps the rectangle of a room, its doors and the floor footprints of
the units placed so far; :func:`_try_place` puts a unit where it fits. Furniture pieces
are named ``uNN_kind`` (and ``uNN_kind/part``): everything sharing the ``uNN`` prefix is
one placement unit (:func:`unit_footprints`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from lsn.sim import furniture as fu
from lsn.sim import geometry as g
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject

# ----------------------------------------------------------------------------- layout bookkeeping


@dataclass
class _Door:
    centre: np.ndarray  # (2,) middle of the opening, on the wall's inner face
    inward: np.ndarray  # (2,) unit normal into the room
    width: float


@dataclass
class _Layout:
    """One room's free-floor bookkeeping while it is being furnished."""

    name: str
    lo: np.ndarray
    hi: np.ndarray
    height: float
    counter: list[int]
    doors: list[_Door] = field(default_factory=list)
    units: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    keepout: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    no_people: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # a robot's route
    objects: list[SceneObject] = field(default_factory=list)
    seats: list[tuple[fu.Seat, int]] = field(default_factory=list)  # a free seat and the index of its unit

    def next_name(self, kind: str) -> str:
        self.counter[0] += 1
        return f"u{self.counter[0]:02d}_{kind}"

    def area(self) -> float:
        return float(np.prod(self.hi - self.lo))

    def fits(self, lo: np.ndarray, hi: np.ndarray, margin: float, *, keepout: bool = True) -> bool:
        if np.any(lo < self.lo - 1e-9) or np.any(hi > self.hi + 1e-9):
            return False
        rects = self.units + (self.keepout if keepout else [])
        if not rects:
            return True
        r = np.array(rects)  # (n, 2 (lo, hi), 2 (x, y))
        apart = np.any(lo >= r[:, 1] + margin, axis=1) | np.any(hi <= r[:, 0] - margin, axis=1)
        return bool(apart.all())

    def add_door(self, door: _Door, depth: float = 1.0) -> None:
        self.doors.append(door)
        along = np.array([-door.inward[1], door.inward[0]])
        corners = [door.centre + s * (door.width / 2 + 0.1) * along + t * depth * door.inward
                   for s in (-1, 1) for t in (0, 1)]
        c = np.array(corners)
        self.keepout.append((c.min(axis=0), c.max(axis=0)))


Builder = Callable[[np.ndarray, float, str], tuple[list[SceneObject], list[fu.Seat]]]


def _try_place(lay: _Layout, rng: np.random.Generator, kind: str, build: Builder,
               sample: Callable[[], tuple[np.ndarray, float]], *, tries: int = 40, margin: float = 0.12) -> bool:
    """Build ``kind`` at sampled poses until one fits the free floor; register it as a unit.

    The item is built once per distinct yaw at the origin and moved to each candidate centre.
    """
    name = lay.next_name(kind)
    cache: dict[float, tuple[list[SceneObject], list[fu.Seat], np.ndarray, np.ndarray]] = {}
    for _ in range(tries):
        centre, yaw = sample()
        key = round(float(yaw), 9)
        if key not in cache:
            objs0, seats0 = build(np.zeros(2), float(yaw), name)
            cache[key] = (objs0, seats0, *fu.footprint(objs0))
        objs0, seats0, lo0, hi0 = cache[key]
        lo, hi = lo0 + centre, hi0 + centre
        if lay.fits(lo, hi, margin):
            shift = g.transform(translation=(centre[0], centre[1], 0.0))
            lay.seats += [(replace(s, position=s.position + centre), len(lay.units)) for s in seats0]
            lay.units.append((lo, hi))
            lay.objects += [SceneObject(o.name, o.cls, o.mesh.transformed(shift), o.person_id) for o in objs0]
            return True
    lay.counter[0] -= 1
    return False


_YAWS16 = tuple(float(a) for a in np.linspace(-np.pi, np.pi, 16, endpoint=False))


def _wall_sampler(lay: _Layout, rng: np.random.Generator, depth: float, width: float,
                  gap: float = 0.02, sides: Sequence[int] = (0, 1, 2, 3)) -> Callable[[], tuple[np.ndarray, float]]:
    """Poses of an item of ``depth`` (local x) x ``width`` (local y) standing against a wall, front to the room."""

    def sample() -> tuple[np.ndarray, float]:
        side = int(rng.choice(sides))
        lo, hi = lay.lo, lay.hi
        off = depth / 2 + gap
        if side in (0, 2):
            x = rng.uniform(lo[0] + width / 2, max(hi[0] - width / 2, lo[0] + width / 2 + 1e-6))
            y = lo[1] + off if side == 0 else hi[1] - off
            return np.array([x, y]), (np.pi / 2 if side == 0 else -np.pi / 2)
        y = rng.uniform(lo[1] + width / 2, max(hi[1] - width / 2, lo[1] + width / 2 + 1e-6))
        x = hi[0] - off if side == 1 else lo[0] + off
        return np.array([x, y]), (np.pi if side == 1 else 0.0)

    return sample


def _free_sampler(lay: _Layout, rng: np.random.Generator, *, inset: float = 0.3,
                  yaws: Sequence[float] | None = None) -> Callable[[], tuple[np.ndarray, float]]:
    def sample() -> tuple[np.ndarray, float]:
        c = rng.uniform(lay.lo + inset, np.maximum(lay.hi - inset, lay.lo + inset + 1e-6))
        yaw = float(rng.choice(yaws if yaws is not None else _YAWS16))
        return c, yaw

    return sample


def _only(objs: list[SceneObject]) -> tuple[list[SceneObject], list[fu.Seat]]:
    return objs, []


def _rot2(yaw: float) -> np.ndarray:
    return np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])


# ----------------------------------------------------------------------------- structure


def _wall_boxes(axis: int, fixed: float, span: tuple[float, float], inward: float, thickness: float, height: float,
                openings: list[tuple[float, float]], door_height: float) -> list[Mesh]:
    """Slabs of a wall along ``axis`` (0: along x, 1: along y) at ``fixed``, solid except at ``openings``."""
    a0, a1 = span
    cuts = sorted(openings)
    out = []
    z_lintel = door_height + 0.06
    pos = a0
    for s0, s1 in cuts + [(a1, a1)]:
        if s0 > pos + 1e-6:
            out.append((pos, s0, 0.0, height))
        if s1 > s0:
            out.append((s0, s1, z_lintel, height))
        pos = max(pos, s1)
    meshes = []
    t0, t1 = sorted((fixed, fixed - inward * thickness))
    for s0, s1, z0, z1 in out:
        if z1 - z0 < 1e-6 or s1 - s0 < 1e-6:
            continue
        if axis == 0:
            meshes.append(g.box((s0, t0, z0), (s1, t1, z1)))
        else:
            meshes.append(g.box((t0, s0, z0), (t1, s1, z1)))
    return meshes


def _room_shell(lay: _Layout, rng: np.random.Generator, *, door_sides: Sequence[int], thickness: float = 0.12,
                door_width: float = 0.9, n_doors: Sequence[int] | None = None, door_leaves: bool = True,
                prefix: str = "wall") -> list[SceneObject]:
    """Four walls around the layout's rectangle (outside it), with doors on ``door_sides`` (0 S, 1 E, 2 N, 3 W)."""
    objs: list[SceneObject] = []
    lo, hi = lay.lo, lay.hi
    walls = {0: (0, lo[1], (lo[0], hi[0]), 1.0), 2: (0, hi[1], (lo[0], hi[0]), -1.0),
             3: (1, lo[0], (lo[1], hi[1]), 1.0), 1: (1, hi[0], (lo[1], hi[1]), -1.0)}
    counts = list(n_doors) if n_doors is not None else [1] * len(door_sides)
    door_h = 2.05
    for side, (axis, fixed, span, inward) in walls.items():
        openings = []
        if side in door_sides:
            k = counts[list(door_sides).index(side)]
            length = span[1] - span[0]
            for j in range(k):
                lo_s = span[0] + length * j / k + 0.2
                hi_s = span[0] + length * (j + 1) / k - 0.2 - door_width
                if hi_s <= lo_s:
                    continue
                s0 = float(rng.uniform(lo_s, hi_s))
                openings.append((s0, s0 + door_width))
        meshes = _wall_boxes(axis, fixed, (span[0] - thickness, span[1] + thickness) if axis == 0 else span,
                             inward, thickness, lay.height, openings, door_h)
        if meshes:
            objs.append(SceneObject(f"{prefix}_{lay.name}_{side}", ObjectClass.WALL, Mesh.concatenate(meshes)))
        for j, (s0, s1) in enumerate(openings):
            mid = 0.5 * (s0 + s1)
            wall_mid = fixed - inward * thickness / 2
            centre = np.array([mid, wall_mid]) if axis == 0 else np.array([wall_mid, mid])
            inner = np.array([mid, fixed]) if axis == 0 else np.array([fixed, mid])
            normal = np.array([0.0, inward]) if axis == 0 else np.array([inward, 0.0])
            yaw = float(np.arctan2(normal[1], normal[0]))
            u = rng.random()
            leaf = None if not door_leaves or u < 0.3 else 0.0 if u < 0.55 else float(rng.uniform(0.3, 1.6))
            objs += fu.door_frame(centre, yaw, width=door_width - 0.12, height=door_h, depth=thickness + 0.04,
                                  jamb=0.06, leaf_angle=leaf, name=f"door_{lay.name}_{side}_{j}")
            lay.add_door(_Door(inner, normal, door_width))
    return objs


def _floor_ceiling(lo: np.ndarray, hi: np.ndarray, height: float | None, pad: float = 0.3) -> list[SceneObject]:
    out = [SceneObject("floor", ObjectClass.FLOOR, g.box((lo[0] - pad, lo[1] - pad, -0.05), (hi[0] + pad, hi[1] + pad, 0.0)))]
    if height is not None:
        out.append(SceneObject("ceiling", ObjectClass.CEILING,
                               g.box((lo[0] - pad, lo[1] - pad, height), (hi[0] + pad, hi[1] + pad, height + 0.05))))
    return out


def unit_footprints(scene: Scene) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Floor footprint (lo (2,), hi (2,)) of each furniture unit of a built scene (objects named ``uNN_...``)."""
    groups: dict[str, list[SceneObject]] = {}
    for obj in scene.objects:
        if obj.name.startswith("u") and obj.name[1:3].isdigit():
            groups.setdefault(obj.name.split("/")[0], []).append(obj)
    return {k: fu.footprint(v) for k, v in groups.items()}
