"""Seeded random scenes: offices, laboratories, corridors, living rooms, building entrances, outdoor areas.

:func:`make_scene` builds one room of a kind (walls with door openings and door
frames, floor at z = 0, an optional ceiling), furnishes it without overlaps with
the furniture of :mod:`lsn.sim.furniture`, and puts people on the free floor
(sitting people on the chairs, sofas and benches of the room, or on a chair
placed for them). Every ``*_empty`` kind is the same room without people: the
negatives for training. :func:`make_apartment` builds a flat of five rooms with a
named viewpoint per room for a robot's search (issue 3).

Furniture pieces are named ``uNN_kind`` (and ``uNN_kind/part``): everything
sharing the ``uNN`` prefix is one placement unit (a desk with its chair, a
table with its chairs), and the floor footprints of different units never
overlap. ``Scene.bounds_min``/``bounds_max`` are the walkable interior (the
outdoor area for "outdoor") from the floor to the ceiling.

The same seed gives the same scene; all randomness comes from the ``rng`` passed in.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from lsn.errors import InputError
from lsn.sim import furniture as fu
from lsn.sim import geometry as g
from lsn.sim.people import POSES, SITTING_ARMS, BodyShape, make_person, move_person, place_group, sample_body
from lsn.sim.scene import Mesh, ObjectClass, PersonTruth, Scene, SceneObject

log = logging.getLogger(__name__)

__all__ = [
    "CLUTTER_KINDS",
    "ROOM_KINDS",
    "SCENE_KINDS",
    "add_person_behind_cupboard",
    "apartment_route",
    "cupboard_between",
    "default_pose_weights",
    "make_apartment",
    "make_scene",
    "unit_footprints",
]

ROOM_KINDS = ("office", "laboratory", "corridor", "living_room", "entrance", "outdoor")
"""Kinds of room :func:`make_scene` builds."""

SCENE_KINDS = ROOM_KINDS + tuple(f"{k}_empty" for k in ROOM_KINDS)
"""Every kind :func:`make_scene` accepts: a room kind, or the same with ``_empty`` (no people)."""

_INDOOR_WEIGHTS = {"standing": 0.30, "walking": 0.20, "running": 0.04, "sitting": 0.30, "bending": 0.06,
                   "crouching": 0.04, "carrying": 0.06}
_PASSAGE_WEIGHTS = {"standing": 0.25, "walking": 0.42, "running": 0.10, "sitting": 0.08, "bending": 0.03,
                    "crouching": 0.02, "carrying": 0.10}
_OUTDOOR_WEIGHTS = {"standing": 0.25, "walking": 0.38, "running": 0.15, "sitting": 0.10, "bending": 0.03,
                    "crouching": 0.03, "carrying": 0.06}
_STRUCTURE = (ObjectClass.FLOOR, ObjectClass.CEILING)


def default_pose_weights(kind: str) -> dict[str, float]:
    """Probabilities of the poses of people drawn for a room kind (corridors and entrances: mostly walking)."""
    kind = kind.removesuffix("_empty")
    if kind in ("corridor", "entrance"):
        return dict(_PASSAGE_WEIGHTS)
    if kind == "outdoor":
        return dict(_OUTDOOR_WEIGHTS)
    return dict(_INDOOR_WEIGHTS)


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


# ----------------------------------------------------------------------------- furniture groups


def _desk_set(rng: np.random.Generator, *, monitors: int | None = None) -> tuple[Builder, float, float]:
    """A desk with an office chair at its knee space; returns the builder and its (depth, width) for wall placing."""
    width = float(rng.uniform(1.2, 1.8))
    depth = float(rng.uniform(0.7, 0.85))
    pedestal = rng.choice(["left", "right", "none"])
    ped = None if pedestal == "none" else str(pedestal)
    sides = str(rng.choice(["panels", "legs"]))
    n_mon = int(rng.integers(0, 3)) if monitors is None else monitors
    seat_h = float(rng.uniform(0.43, 0.50))
    chair_style = "office" if rng.random() < 0.8 else "four_legs"
    pull = float(rng.uniform(0.28, 0.45))
    arms = bool(rng.random() < 0.5)

    def build(centre: np.ndarray, yaw: float, name: str) -> tuple[list[SceneObject], list[fu.Seat]]:
        objs = fu.desk(centre, yaw, width=width, depth=depth, pedestal=ped, sides=sides, monitors=n_mon,
                       name=f"{name}/desk")
        knee_y = 0.0 if ped is None else (-0.22 if ped == "right" else 0.22)
        local = np.array([depth / 2 + pull, knee_y])
        cc = centre + _rot2(yaw) @ local
        cyaw = yaw + np.pi + float(rng.normal(0.0, 0.15))
        objs += fu.chair(cc, cyaw, style=chair_style, seat_height=seat_h, armrests=arms, name=f"{name}/chair")
        return objs, [replace(fu.chair_seat(cc, cyaw, seat_height=seat_h, style=chair_style), table_height=0.74)]

    return build, depth, width


def _dining_set(rng: np.random.Generator, *, low: bool = False) -> Builder:
    """A table with 2-6 chairs around it facing it (``low``: a coffee table, no chairs)."""
    if low:
        w, d, h = float(rng.uniform(0.8, 1.2)), float(rng.uniform(0.5, 0.7)), float(rng.uniform(0.4, 0.48))
    else:
        w, d, h = float(rng.uniform(1.2, 1.9)), float(rng.uniform(0.75, 0.95)), float(rng.uniform(0.72, 0.76))
    round_legs = bool(rng.random() < 0.4)
    n_side = 0 if low else int(rng.integers(1, 4)) if w > 1.5 else int(rng.integers(1, 3))
    ends = (not low) and rng.random() < 0.3
    seat_h = float(rng.uniform(0.43, 0.47))
    style = "four_legs" if rng.random() < 0.85 else "office"
    pulls = rng.uniform(0.25, 0.45, size=16)
    present = rng.random(16) < 0.85
    jit = rng.normal(0.0, 0.12, size=16)

    def build(centre: np.ndarray, yaw: float, name: str) -> tuple[list[SceneObject], list[fu.Seat]]:
        objs = fu.table(centre, yaw, width=w, depth=d, height=h, round_legs=round_legs, apron=not low,
                        name=f"{name}/table")
        seats: list[fu.Seat] = []
        spots = []
        for side in (-1, 1):
            for k in range(n_side):
                y = ((k + 0.5) / n_side - 0.5) * (w - 0.3)
                spots.append((np.array([side * d / 2, y]), np.array([side, 0.0])))
        if ends:
            for side in (-1, 1):
                spots.append((np.array([0.0, side * w / 2]), np.array([0.0, side])))
        r = _rot2(yaw)
        for k, (edge, out) in enumerate(spots):
            if not present[k]:
                continue
            local = edge + out * pulls[k]
            cc = centre + r @ local
            cyaw = float(np.arctan2(*(r @ -out)[::-1])) + jit[k]
            objs += fu.chair(cc, cyaw, style=style, seat_height=seat_h, name=f"{name}/chair{k}")
            seats.append(replace(fu.chair_seat(cc, cyaw, seat_height=seat_h, style=style),
                                 table_height=None if low else h))
        return objs, seats

    return build


def _sofa_builder(rng: np.random.Generator, width: float) -> tuple[Builder, float]:
    depth = float(rng.uniform(0.82, 0.95))
    seat_h = float(rng.uniform(0.40, 0.46))
    back_h = float(rng.uniform(0.75, 0.92))

    def build(centre: np.ndarray, yaw: float, name: str) -> tuple[list[SceneObject], list[fu.Seat]]:
        objs = fu.sofa(centre, yaw, width=width, depth=depth, seat_height=seat_h, back_height=back_h, name=name)
        return objs, fu.sofa_seats(centre, yaw, width=width, depth=depth, seat_height=seat_h)

    return build, depth


def _simple(kind: str, rng: np.random.Generator, lay: _Layout, against_wall: bool = True) -> bool:
    """Place one piece of ``kind`` (sizes drawn from realistic ranges), against a wall or free-standing."""
    if kind == "shelf":
        w, d, h = rng.uniform(0.6, 1.2), rng.uniform(0.3, 0.42), rng.uniform(1.4, 2.1)
        back = bool(rng.random() < 0.8)
        n = int(np.clip(round(h / 0.36), 3, 7))
        seed = int(rng.integers(1 << 31))
        build = lambda c, y, nm: _only(fu.shelf(c, y, width=w, depth=d, height=h, n_shelves=n, back=back,  # noqa: E731
                                                rng=np.random.default_rng(seed), name=nm))
        return _try_place(lay, rng, kind, build, _wall_sampler(lay, rng, d, w))
    if kind in ("cupboard", "wardrobe", "counter"):
        if kind == "cupboard":
            w, d, h = rng.uniform(0.6, 1.6), rng.uniform(0.4, 0.6), rng.uniform(0.75, 0.85)
        elif kind == "wardrobe":
            w, d, h = rng.uniform(0.8, 2.0), rng.uniform(0.55, 0.65), rng.uniform(1.8, 2.2)
        else:
            w, d, h = rng.uniform(1.2, 3.0), 0.6, rng.uniform(0.88, 0.92)
        build = lambda c, y, nm: _only(fu.cupboard(c, y, width=w, depth=d, height=h, name=nm))  # noqa: E731
        return _try_place(lay, rng, kind, build, _wall_sampler(lay, rng, d, w))
    if kind == "boxes":
        seed = int(rng.integers(1 << 31))
        n = int(rng.integers(1, 5))
        build = lambda c, y, nm: _only(fu.boxes(c, y, np.random.default_rng(seed), n=n, name=nm))  # noqa: E731
        sampler = _wall_sampler(lay, rng, 0.6, 1.0) if against_wall else _free_sampler(lay, rng)
        return _try_place(lay, rng, kind, build, sampler)
    if kind == "bin":
        bk = str(rng.choice(["round", "square"]))
        r, h = rng.uniform(0.12, 0.2), rng.uniform(0.3, 0.5)
        build = lambda c, y, nm: _only(fu.bin_(c, kind=bk, radius=r, height=h, name=nm))  # noqa: E731
        sampler = _wall_sampler(lay, rng, 2 * r, 2 * r) if against_wall else _free_sampler(lay, rng)
        return _try_place(lay, rng, kind, build, sampler, margin=0.05)
    if kind == "plant":
        tall = rng.random() < 0.5
        h = rng.uniform(1.3, 1.9) if tall else rng.uniform(0.5, 1.1)
        pr = rng.uniform(0.12, 0.22)
        fr = rng.uniform(0.25, 0.4) if tall else rng.uniform(0.18, 0.3)
        seed = int(rng.integers(1 << 31))
        build = lambda c, y, nm: _only(fu.plant(c, np.random.default_rng(seed), height=h, pot_radius=pr,  # noqa: E731
                                                pot_height=min(0.4, 0.25 * h), foliage_radius=fr, name=nm))
        sampler = _wall_sampler(lay, rng, 2 * fr, 2 * fr, gap=0.05) if against_wall else _free_sampler(lay, rng)
        return _try_place(lay, rng, kind, build, sampler)
    if kind == "coat_stand":
        h = rng.uniform(1.7, 1.9)
        coat, hat = bool(rng.random() < 0.6), bool(rng.random() < 0.25)
        build = lambda c, y, nm: _only(fu.coat_stand(c, y, height=h, coat=coat, hat=hat, name=nm))  # noqa: E731
        # coat stands stand near the door
        if lay.doors and rng.random() < 0.7:
            door = lay.doors[int(rng.integers(len(lay.doors)))]
            along = np.array([-door.inward[1], door.inward[0]])

            def sampler() -> tuple[np.ndarray, float]:
                side = rng.choice([-1.0, 1.0])
                c = door.centre + side * (door.width / 2 + rng.uniform(0.45, 1.0)) * along + 0.35 * door.inward
                return c, float(rng.choice(_YAWS16))

            if _try_place(lay, rng, kind, build, sampler, tries=15):
                return True
        return _try_place(lay, rng, kind, build, _wall_sampler(lay, rng, 0.6, 0.6, gap=0.05))
    if kind == "whiteboard":
        w = rng.uniform(1.2, 1.8)
        build = lambda c, y, nm: _only(fu.whiteboard(c, y, width=w, name=nm))  # noqa: E731
        return _try_place(lay, rng, kind, build, _wall_sampler(lay, rng, 0.6, w + 0.1, gap=0.1) if against_wall
                          else _free_sampler(lay, rng))
    if kind == "chair":
        style = str(rng.choice(["four_legs", "office", "stool"]))
        sh = float(rng.uniform(0.43, 0.5)) if style != "stool" else float(rng.uniform(0.45, 0.65))

        def build_chair(c: np.ndarray, y: float, nm: str) -> tuple[list[SceneObject], list[fu.Seat]]:
            return fu.chair(c, y, style=style, seat_height=sh, name=nm), [fu.chair_seat(c, y, seat_height=sh, style=style)]

        return _try_place(lay, rng, kind, build_chair, _free_sampler(lay, rng))
    if kind == "pillar":
        size = rng.uniform(0.3, 0.6)
        rnd = bool(rng.random() < 0.5)
        build = lambda c, y, nm: _only(fu.pillar(c, size=size, height=lay.height, round_=rnd, name=nm))  # noqa: E731
        return _try_place(lay, rng, kind, build, _free_sampler(lay, rng, inset=1.0))
    if kind == "bench":
        ln = rng.uniform(1.2, 2.0)
        back = bool(rng.random() < 0.6)

        def build_bench(c: np.ndarray, y: float, nm: str) -> tuple[list[SceneObject], list[fu.Seat]]:
            return (fu.bench(c, y, length=ln, backrest=back, name=nm),
                    fu.bench_seats(c, y, length=ln))

        sampler = _wall_sampler(lay, rng, 0.5, ln) if against_wall else _free_sampler(lay, rng, inset=0.8)
        return _try_place(lay, rng, kind, build_bench, sampler)
    if kind == "armchair":
        build, d = _sofa_builder(rng, float(rng.uniform(0.8, 1.0)))
        sampler = _wall_sampler(lay, rng, d, 1.0) if against_wall else _free_sampler(lay, rng, inset=0.7)
        return _try_place(lay, rng, kind, build, sampler)
    raise InputError(f"unknown furniture kind {kind!r}")


# ----------------------------------------------------------------------------- floor clutter

CLUTTER_KINDS = ("bin", "box", "bag", "plant_pot", "chair", "stool", "side_table", "floor_lamp", "radiator")
"""Small floor-level items :func:`make_scene` scatters over the free floor (``clutter`` scales how many)."""

_CLUTTER_WEIGHTS = {"bin": 0.14, "box": 0.10, "bag": 0.14, "plant_pot": 0.10, "chair": 0.18, "stool": 0.10,
                    "side_table": 0.10, "floor_lamp": 0.06, "radiator": 0.04}
_CLUTTER_PER_M2 = {"office": 0.80, "laboratory": 0.70, "corridor": 0.50, "living_room": 0.80, "entrance": 0.50,
                   "outdoor": 0.0, "kitchen": 0.60, "bedroom": 0.60, "hall": 0.40}
# a laser at 0.2-0.4 m sees a real room as many small clusters (the shared negative_2.bag: 31 per scan, median
# 0.24 m wide, 9 points); the furnished rooms alone gave 14, 0.51 m, 18 points; these densities give
# 21, 0.30 m, 11 points, keeping walkways open (results/sim_realism)


def _clutter_item(kind: str, rng: np.random.Generator, lay: _Layout) -> tuple[Builder, Callable[[], tuple[np.ndarray, float]], float]:
    """Builder, pose sampler and margin of one clutter item of ``kind``."""
    # mostly along the walls; a free-standing item keeps 0.7 m from everything so that walkways stay open
    wall = bool(rng.random() < 0.75)
    m = 0.0 if wall else 0.7
    base = float(rng.uniform(0.0, np.pi / 2))  # free-standing: any heading, but at most four builds per item
    free = _free_sampler(lay, rng, yaws=[base + k * np.pi / 2 for k in range(4)])
    if kind == "bin":
        bk = str(rng.choice(["round", "square"]))
        r, h = float(rng.uniform(0.1, 0.18)), float(rng.uniform(0.25, 0.45))
        build = lambda c, y, nm: _only(fu.bin_(c, kind=bk, radius=r, height=h, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, 2 * r, 2 * r) if wall else free, max(0.05, m)
    if kind == "box":
        seed = int(rng.integers(1 << 31))
        build = lambda c, y, nm: _only(fu.boxes(c, y, np.random.default_rng(seed), n=1, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, 0.6, 0.6) if wall else free, max(0.05, m)
    if kind == "bag":
        w, d, h = float(rng.uniform(0.25, 0.4)), float(rng.uniform(0.12, 0.22)), float(rng.uniform(0.25, 0.45))
        build = lambda c, y, nm: _only(fu.bag(c, y, width=w, depth=d, height=h, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, d, w) if wall else free, max(0.05, m)
    if kind == "plant_pot":
        h, pr = float(rng.uniform(0.45, 0.9)), float(rng.uniform(0.1, 0.17))
        fr = float(rng.uniform(0.12, min(0.22, h - 0.3)))
        seed = int(rng.integers(1 << 31))
        build = lambda c, y, nm: _only(fu.plant(c, np.random.default_rng(seed), height=h, pot_radius=pr,  # noqa: E731
                                                pot_height=min(0.3, 0.4 * h), foliage_radius=fr, name=nm))
        return build, _wall_sampler(lay, rng, 2 * fr, 2 * fr, gap=0.05) if wall else free, max(0.05, m)
    if kind in ("chair", "stool"):
        style = "stool" if kind == "stool" else str(rng.choice(["four_legs", "four_legs", "office"]))
        sh = float(rng.uniform(0.43, 0.5)) if style != "stool" else float(rng.uniform(0.45, 0.7))
        build = lambda c, y, nm: _only(fu.chair(c, y, style=style, seat_height=sh, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, 0.5, 0.5, gap=0.1) if wall else free, max(0.1, m)
    if kind == "side_table":
        w, h = float(rng.uniform(0.4, 0.7)), float(rng.uniform(0.45, 0.75))
        leg = float(rng.uniform(0.025, 0.045))
        rnd = bool(rng.random() < 0.5)
        build = lambda c, y, nm: _only(fu.table(c, y, width=w, depth=w, height=h, leg=leg, round_legs=rnd,  # noqa: E731
                                                apron=False, name=nm))
        return build, _wall_sampler(lay, rng, w, w) if wall else free, max(0.08, m)
    if kind == "floor_lamp":
        h = float(rng.uniform(1.4, 1.8))
        build = lambda c, y, nm: _only(fu.floor_lamp(c, height=h, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, 0.4, 0.4, gap=0.05), 0.05
    if kind == "radiator":
        w, h = float(rng.uniform(0.5, 1.4)), float(rng.uniform(0.3, 0.7))
        build = lambda c, y, nm: _only(fu.radiator(c, y, width=w, height=h, name=nm))  # noqa: E731
        return build, _wall_sampler(lay, rng, 0.1, w, gap=0.04), 0.05
    raise InputError(f"unknown clutter kind {kind!r}")


def _add_clutter(lay: _Layout, rng: np.random.Generator, density: float,
                 avoid: Sequence[tuple[np.ndarray, np.ndarray]] = ()) -> None:
    """Scatter about ``density`` x the room kind's share of small items over the free floor of ``lay``.

    Items go where they fit: clear of the furniture, of the door approaches, of ``avoid``
    (people, a robot's route) and inside the room.
    """
    n = int(rng.poisson(density * _CLUTTER_PER_M2.get(lay.name, 0.4) * lay.area()))
    if n == 0:
        return
    kinds = list(_CLUTTER_WEIGHTS)
    p = np.array([_CLUTTER_WEIGHTS[k] for k in kinds])
    n_keepout = len(lay.keepout)
    lay.keepout += list(avoid)
    try:
        for kind in rng.choice(kinds, size=min(n, 80), p=p / p.sum()):
            build, sampler, margin = _clutter_item(str(kind), rng, lay)
            _try_place(lay, rng, f"clutter_{kind}", build, sampler, tries=15, margin=margin)
    finally:
        del lay.keepout[n_keepout:]


# ----------------------------------------------------------------------------- furnishing per room kind


def _furnish_office(lay: _Layout, rng: np.random.Generator) -> None:
    n_desks = int(rng.integers(1, 5))
    for _ in range(n_desks):
        build, d, w = _desk_set(rng)
        if rng.random() < 0.75:
            _try_place(lay, rng, "desk", build, _wall_sampler(lay, rng, d, w))
        else:
            _try_place(lay, rng, "desk", build, _free_sampler(lay, rng, inset=1.0, yaws=[0, np.pi / 2, np.pi, -np.pi / 2]))
    if rng.random() < 0.35:
        _try_place(lay, rng, "meeting", _dining_set(rng), _free_sampler(lay, rng, inset=1.0, yaws=[0.0, np.pi / 2]))
    for kind, p in (("shelf", 0.8), ("shelf", 0.4), ("cupboard", 0.7), ("cupboard", 0.3), ("bin", 0.8),
                    ("plant", 0.5), ("coat_stand", 0.4), ("boxes", 0.3), ("whiteboard", 0.2), ("armchair", 0.1)):
        if rng.random() < p:
            _simple(kind, rng, lay)


def _furnish_laboratory(lay: _Layout, rng: np.random.Generator) -> None:
    for _ in range(int(rng.integers(2, 5))):
        w, d = float(rng.uniform(1.4, 2.4)), float(rng.uniform(0.7, 0.9))
        n_stools = int(rng.integers(0, 3))
        seat_h = float(rng.uniform(0.55, 0.62))
        stuff_seed = int(rng.integers(1 << 31))

        def build(c: np.ndarray, y: float, nm: str, w=w, d=d, n_stools=n_stools, seat_h=seat_h,
                  stuff_seed=stuff_seed) -> tuple[list[SceneObject], list[fu.Seat]]:
            objs = fu.table(c, y, width=w, depth=d, height=0.9, leg=0.05, apron=False, name=f"{nm}/bench")
            r2 = _rot2(y)
            srng = np.random.default_rng(stuff_seed)
            for k in range(int(srng.integers(1, 4))):
                size = srng.uniform([0.2, 0.2, 0.1], [0.5, 0.5, 0.45])
                # on the back half, clear of the forearms of whoever sits at the front
                local = np.array([srng.uniform(-d / 2 + size[0] / 2, max(-size[0] / 2, -d / 2 + size[0] / 2)),
                                  srng.uniform(-w / 2 + size[1] / 2, w / 2 - size[1] / 2)])
                xy = c + r2 @ local
                objs.append(SceneObject(f"{nm}/equipment{k}", ObjectClass.OTHER,
                                        g.oriented_box((xy[0], xy[1], 0.9 + size[2] / 2), size, y)))
            seats = []
            for k in range(n_stools):
                local = np.array([d / 2 + 0.4, ((k + 0.5) / n_stools - 0.5) * (w - 0.4)])
                sc = c + r2 @ local
                objs += fu.chair(sc, y + np.pi, style="stool", seat_height=seat_h, name=f"{nm}/stool{k}")
                seats.append(replace(fu.chair_seat(sc, y + np.pi, seat_height=seat_h, style="stool"), table_height=0.9))
            return objs, seats

        if rng.random() < 0.5:
            _try_place(lay, rng, "workbench", build, _wall_sampler(lay, rng, d, w))
        else:
            _try_place(lay, rng, "workbench", build, _free_sampler(lay, rng, inset=1.0, yaws=[0.0, np.pi / 2, np.pi]))
    if rng.random() < 0.6:
        build, d, w = _desk_set(rng)
        _try_place(lay, rng, "desk", build, _wall_sampler(lay, rng, d, w))
    for kind, p in (("shelf", 0.9), ("shelf", 0.6), ("shelf", 0.3), ("cupboard", 0.6), ("wardrobe", 0.3),
                    ("boxes", 0.7), ("boxes", 0.4), ("bin", 0.7), ("chair", 0.4), ("coat_stand", 0.3),
                    ("whiteboard", 0.3), ("plant", 0.2), ("pillar", 0.2)):
        if rng.random() < p:
            _simple(kind, rng, lay, against_wall=kind not in ("chair", "boxes") or rng.random() < 0.5)


def _furnish_corridor(lay: _Layout, rng: np.random.Generator) -> None:
    length = float(np.max(lay.hi - lay.lo))
    for _ in range(int(length // 4)):
        kind = str(rng.choice(["bin", "plant", "bench", "cupboard", "coat_stand", "chair", "boxes", "shelf"],
                              p=[0.2, 0.2, 0.15, 0.15, 0.1, 0.08, 0.07, 0.05]))
        _simple(kind, rng, lay)
    if rng.random() < 0.2:
        _simple("pillar", rng, lay)


def _furnish_living_room(lay: _Layout, rng: np.random.Generator) -> None:
    build, d = _sofa_builder(rng, float(rng.uniform(1.6, 2.4)))
    _try_place(lay, rng, "sofa", build, _wall_sampler(lay, rng, d, 2.4))
    if rng.random() < 0.7:
        _try_place(lay, rng, "coffee_table", _dining_set(rng, low=True), _free_sampler(lay, rng, inset=0.8))
    for _ in range(int(rng.integers(0, 3))):
        _simple("armchair", rng, lay, against_wall=rng.random() < 0.4)
    if rng.random() < 0.6:
        _try_place(lay, rng, "dining", _dining_set(rng), _free_sampler(lay, rng, inset=0.9, yaws=[0.0, np.pi / 2]))
    if rng.random() < 0.7:
        w = float(rng.uniform(1.2, 2.0))

        def tv(c: np.ndarray, y: float, nm: str) -> tuple[list[SceneObject], list[fu.Seat]]:
            objs = fu.cupboard(c, y, width=w, depth=0.45, height=0.5, name=f"{nm}/sideboard")
            foot = np.array([c[0], c[1], 0.5]) - 0.05 * np.array([np.cos(y), np.sin(y), 0.0])
            objs += fu.monitor(foot, y, width=1.1, height=0.62, name=f"{nm}/tv")
            return objs, []

        _try_place(lay, rng, "tv", tv, _wall_sampler(lay, rng, 0.45, w))
    for kind, p in (("shelf", 0.7), ("cupboard", 0.6), ("plant", 0.7), ("plant", 0.4), ("bin", 0.3),
                    ("boxes", 0.2), ("coat_stand", 0.25), ("wardrobe", 0.2)):
        if rng.random() < p:
            _simple(kind, rng, lay)


def _furnish_entrance(lay: _Layout, rng: np.random.Generator) -> None:
    size = lay.hi - lay.lo
    # a grid of pillars holding the hall
    if rng.random() < 0.8:
        nx, ny = max(1, int(size[0] // 4.5)), max(1, int(size[1] // 4.5))
        ps = float(rng.uniform(0.35, 0.6))
        rnd = bool(rng.random() < 0.5)
        for i in range(nx):
            for j in range(ny):
                c = lay.lo + size * np.array([(i + 1) / (nx + 1), (j + 1) / (ny + 1)]) + rng.normal(0.0, 0.1, 2)
                build = lambda cc, y, nm: _only(fu.pillar(cc, size=ps, height=lay.height, round_=rnd, name=nm))  # noqa: E731
                _try_place(lay, rng, "pillar", build, lambda c=c: (c, 0.0), tries=1, margin=0.05)
    if rng.random() < 0.6:
        w = float(rng.uniform(1.8, 3.0))

        def reception(c: np.ndarray, y: float, nm: str) -> tuple[list[SceneObject], list[fu.Seat]]:
            objs = fu.cupboard(c, y, width=w, depth=0.6, height=1.1, plinth=0.0, cls=ObjectClass.DESK, name=f"{nm}/counter")
            back = c - 0.8 * np.array([np.cos(y), np.sin(y)])
            objs += fu.chair(back, y, style="office", seat_height=0.5, name=f"{nm}/chair")
            return objs, [fu.chair_seat(back, y, seat_height=0.5, style="office")]

        _try_place(lay, rng, "reception", reception, _free_sampler(lay, rng, inset=1.5, yaws=[0.0, np.pi / 2, np.pi]))
    for kind, p in (("bench", 0.8), ("bench", 0.5), ("plant", 0.9), ("plant", 0.6), ("bin", 0.8), ("bin", 0.4),
                    ("whiteboard", 0.4), ("coat_stand", 0.3), ("armchair", 0.3), ("boxes", 0.2), ("cupboard", 0.3)):
        if rng.random() < p:
            _simple(kind, rng, lay, against_wall=rng.random() < 0.6)


def _furnish_outdoor(lay: _Layout, rng: np.random.Generator) -> None:
    for _ in range(int(rng.integers(2, 7))):
        seed = int(rng.integers(1 << 31))
        h, tr, cr = rng.uniform(3.5, 8.0), rng.uniform(0.1, 0.3), rng.uniform(1.0, 2.5)
        build = lambda c, y, nm, seed=seed, h=h, tr=tr, cr=cr: _only(fu.tree(  # noqa: E731
            c, np.random.default_rng(seed), height=h, trunk_radius=tr, crown_radius=cr, name=nm))
        _try_place(lay, rng, "tree", build, _free_sampler(lay, rng, inset=1.0), margin=0.5)
    for _ in range(int(rng.integers(1, 5))):
        build = lambda c, y, nm: _only(fu.lamp_post(c, height=float(rng.uniform(3.5, 5.0)), name=nm))  # noqa: E731
        _try_place(lay, rng, "lamp_post", build, _free_sampler(lay, rng, inset=1.0))
    if rng.random() < 0.6:
        # a row of bollards
        n = int(rng.integers(3, 8))
        start = rng.uniform(lay.lo + 2, lay.hi - 2)
        yaw = rng.uniform(-np.pi, np.pi)
        step = rng.uniform(1.2, 2.0) * np.array([np.cos(yaw), np.sin(yaw)])
        r, h = float(rng.uniform(0.07, 0.13)), float(rng.uniform(0.6, 1.0))
        for k in range(n):
            c = start + k * step
            build = lambda cc, y, nm: _only(fu.bollard(cc, radius=r, height=h, name=nm))  # noqa: E731
            _try_place(lay, rng, "bollard", build, lambda c=c: (c, 0.0), tries=1, margin=0.05)
    for _ in range(int(rng.integers(1, 4))):
        _simple("bench", rng, lay, against_wall=False)
    for _ in range(int(rng.integers(1, 4))):
        r, h = float(rng.uniform(0.2, 0.3)), float(rng.uniform(0.8, 1.0))
        build = lambda c, y, nm, r=r, h=h: _only(fu.bin_(c, kind="tall", radius=r, height=h, name=nm))  # noqa: E731
        _try_place(lay, rng, "bin", build, _free_sampler(lay, rng, inset=1.0))
    for _ in range(int(rng.integers(0, 3))):
        w, d = float(rng.uniform(1.0, 3.0)), float(rng.uniform(0.6, 1.2))
        build = lambda c, y, nm, w=w, d=d: _only(fu.cupboard(c, y, width=w, depth=d, height=0.5, plinth=0.0,  # noqa: E731
                                                             cls=ObjectClass.PLANT, name=nm))
        _try_place(lay, rng, "planter", build, _free_sampler(lay, rng, inset=1.0))


_FURNISH = {"office": _furnish_office, "laboratory": _furnish_laboratory, "corridor": _furnish_corridor,
            "living_room": _furnish_living_room, "entrance": _furnish_entrance, "outdoor": _furnish_outdoor}


def _furnish_kitchen(lay: _Layout, rng: np.random.Generator) -> None:
    _simple("counter", rng, lay)
    if rng.random() < 0.7:
        w = float(rng.uniform(0.6, 0.75))
        build = lambda c, y, nm: _only(fu.cupboard(c, y, width=w, depth=0.65, height=1.8, plinth=0.02, name=nm))  # noqa: E731
        _try_place(lay, rng, "fridge", build, _wall_sampler(lay, rng, 0.65, w))
    _try_place(lay, rng, "dining", _dining_set(rng), _free_sampler(lay, rng, inset=0.8, yaws=[0.0, np.pi / 2]))
    for kind, p in (("bin", 0.8), ("plant", 0.3), ("boxes", 0.2), ("chair", 0.2)):
        if rng.random() < p:
            _simple(kind, rng, lay)


def _furnish_bedroom(lay: _Layout, rng: np.random.Generator) -> None:
    w = float(rng.choice([0.9, 1.4, 1.6, 1.8]))

    def bed(c: np.ndarray, y: float, nm: str) -> tuple[list[SceneObject], list[fu.Seat]]:
        frame = g.oriented_box((0.0, 0.0, 0.25), (2.05, w, 0.5), 0.0)
        head = g.box((-1.05, -w / 2, 0.0), (-0.98, w / 2, 1.0))
        mesh = Mesh.concatenate([frame, head]).transformed(g.yaw_transform(y, c))
        # one sits on the edge of the bed, legs over its side
        seats = [fu.Seat(c + _rot2(y) @ np.array([0.3, -w / 2 + 0.15]), y - np.pi / 2, 0.5)]
        return [SceneObject(nm, ObjectClass.OTHER, mesh)], seats

    _try_place(lay, rng, "bed", bed, _wall_sampler(lay, rng, 2.1, w))
    for kind, p in (("wardrobe", 0.9), ("cupboard", 0.6), ("chair", 0.5), ("plant", 0.4), ("boxes", 0.3),
                    ("shelf", 0.4), ("coat_stand", 0.2)):
        if rng.random() < p:
            _simple(kind, rng, lay)


_ROOM_SIZES = {  # interior (x, y) ranges and ceiling height range
    "office": ((4.0, 7.0), (3.5, 6.0), (2.6, 3.0)),
    "laboratory": ((6.0, 10.0), (5.0, 8.0), (2.8, 3.3)),
    "corridor": ((10.0, 25.0), (1.8, 3.0), (2.5, 3.0)),
    "living_room": ((4.0, 6.5), (3.5, 6.0), (2.4, 2.8)),
    "entrance": ((8.0, 14.0), (6.0, 12.0), (3.0, 4.5)),
    "outdoor": ((14.0, 24.0), (14.0, 24.0), (3.0, 3.0)),
}


# ----------------------------------------------------------------------------- people


def _aabb2(objs: list[SceneObject]) -> tuple[np.ndarray, np.ndarray]:
    return fu.footprint(objs)


def _overlaps(lo: np.ndarray, hi: np.ndarray, rects: list[tuple[np.ndarray, np.ndarray]], margin: float) -> bool:
    return any(not (np.any(lo >= r_hi + margin) or np.any(hi <= r_lo - margin)) for r_lo, r_hi in rects)


@dataclass
class _Crowd:
    objects: list[SceneObject] = field(default_factory=list)
    truths: list[PersonTruth] = field(default_factory=list)
    rects: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


def _person_kwargs(pose: str, rng: np.random.Generator) -> dict:
    kw: dict = {"rng": rng}
    if pose == "standing":
        kw["arms"] = str(rng.choice(["down", "down", "crossed", "hips", "raised", "phone"]))
    if pose in ("walking", "running", "carrying"):
        kw["phase"] = float(rng.random())
        kw["gait_amplitude"] = float(rng.uniform(0.75, 1.1)) if pose != "carrying" else float(rng.uniform(0.0, 0.8))
    if pose == "bending":
        kw["bend"] = float(np.radians(rng.uniform(40, 90)))
    if pose == "carrying":
        kw["carried_size"] = tuple(rng.uniform([0.25, 0.35, 0.2], [0.45, 0.45, 0.45]))
    return kw


def _try_floor_person(layouts: list[_Layout], crowd: _Crowd, rng: np.random.Generator, pid: int, shape: BodyShape,
                      pose: str, tries: int = 150) -> bool:
    areas = np.array([lay.area() for lay in layouts])
    kw = _person_kwargs(pose, rng)
    objs0, truth0 = make_person(pid, shape, pose, (0.0, 0.0), 0.0, **kw)
    for _ in range(tries):
        lay = layouts[int(rng.choice(len(layouts), p=areas / areas.sum()))]
        xy = rng.uniform(lay.lo + 0.3, lay.hi - 0.3)
        objs, truth = move_person(objs0, truth0, xy, float(rng.uniform(-np.pi, np.pi)))
        lo, hi = _aabb2(objs)
        if np.any(lo < lay.lo) or np.any(hi > lay.hi):
            continue
        if (_overlaps(lo, hi, lay.units, 0.05) or _overlaps(lo, hi, crowd.rects, 0.1)
                or _overlaps(lo, hi, lay.no_people, 0.05)):
            continue
        crowd.objects += objs
        crowd.truths.append(truth)
        crowd.rects.append((lo, hi))
        return True
    return False


def _try_group(layouts: list[_Layout], crowd: _Crowd, rng: np.random.Generator, pids: list[int],
               shapes: list[BodyShape], pose: str, tries: int = 80) -> bool:
    areas = np.array([lay.area() for lay in layouts])
    n = len(pids)
    for _ in range(tries):
        lay = layouts[int(rng.choice(len(layouts), p=areas / areas.sum()))]
        centre = rng.uniform(lay.lo + 0.8, np.maximum(lay.hi - 0.8, lay.lo + 0.8 + 1e-6))
        if pose == "standing":
            members = place_group(rng, n, centre, (0.4, 0.6))
        else:
            # walking side by side, all facing the way they go, far enough apart for swinging arms
            facing = float(rng.uniform(-np.pi, np.pi))
            members = [(xy, facing) for xy, _ in place_group(rng, n, centre, (0.5, 0.6), arrangement="line",
                                                               yaw=facing)]
        built = []
        ok = True
        for pid, shape, (xy, yaw) in zip(pids, shapes, members):
            kw = _person_kwargs(pose, rng)
            if pose == "standing":
                kw["arms"] = "down"  # crossed, raised or akimbo arms would reach into a close neighbour
            objs, truth = make_person(pid, shape, pose, xy, yaw, **kw)
            lo, hi = _aabb2(objs)
            if (np.any(lo < lay.lo) or np.any(hi > lay.hi) or _overlaps(lo, hi, lay.units, 0.05)
                    or _overlaps(lo, hi, crowd.rects, 0.1) or _overlaps(lo, hi, lay.no_people, 0.05)):
                ok = False
                break
            built.append((objs, truth, lo, hi))
        if ok:
            for objs, truth, lo, hi in built:
                crowd.objects += objs
                crowd.truths.append(truth)
                crowd.rects.append((lo, hi))
            return True
    return False


def _seat_person(layouts: list[_Layout], crowd: _Crowd, rng: np.random.Generator, pid: int, shape: BodyShape) -> bool:
    free = [(lay, entry) for lay in layouts for entry in lay.seats]
    order = rng.permutation(len(free))
    for k in order:
        lay, entry = free[int(k)]
        seat, unit = entry
        if seat.table_height is not None and 0.2 <= seat.table_height - seat.height <= 0.34:
            arms = str(rng.choice(SITTING_ARMS, p=[0.3, 0.5, 0.1, 0.1]))  # forearms may rest on the table
        else:
            arms = str(rng.choice(SITTING_ARMS, p=[0.6, 0.0, 0.2, 0.2]))
        # a fuller body sits further forward, clear of the backrest
        forward = 0.07 * shape.build * np.array([np.cos(seat.yaw), np.sin(seat.yaw)])
        objs, truth = make_person(pid, shape, "sitting", seat.position + forward, seat.yaw, seat_height=seat.height,
                                  arms=arms, rng=rng)
        lo, hi = _aabb2(objs)
        others = [r for j, r in enumerate(lay.units) if j != unit]
        if (_overlaps(lo, hi, crowd.rects, 0.05) or _overlaps(lo, hi, others, 0.0)
                or _overlaps(lo, hi, lay.no_people, 0.0) or np.any(lo < lay.lo) or np.any(hi > lay.hi)):
            continue
        lay.seats = [e for e in lay.seats if e is not entry]
        crowd.objects += objs
        crowd.truths.append(truth)
        crowd.rects.append((lo, hi))
        return True
    # no free seat: bring a chair onto the free floor
    for _ in range(3):
        lay = layouts[int(rng.integers(len(layouts)))]
        if _simple("chair", rng, lay, against_wall=False):
            return _seat_person([lay], crowd, rng, pid, shape) if lay.seats else False
    return False


def _populate(layouts: list[_Layout], rng: np.random.Generator, poses: list[str], group_probability: float,
              *, first_id: int = 0) -> _Crowd:
    crowd = _Crowd()
    # seated people first, so that standing people do not block the seats
    order = sorted(range(len(poses)), key=lambda i: poses[i] != "sitting")
    i = 0
    pid = first_id
    while i < len(order):
        pose = poses[order[i]]
        same = 1
        while i + same < len(order) and poses[order[i + same]] == pose and same < 5:
            same += 1
        if pose in ("standing", "walking") and same >= 2 and rng.random() < group_probability:
            n = int(rng.integers(2, same + 1))
            ids = list(range(pid, pid + n))
            shapes = [sample_body(rng) for _ in ids]
            if _try_group(layouts, crowd, rng, ids, shapes, pose):
                i += n
                pid += n
                continue
        shape = sample_body(rng)
        if pose == "sitting":
            ok = _seat_person(layouts, crowd, rng, pid, shape)
        else:
            ok = _try_floor_person(layouts, crowd, rng, pid, shape, pose)
            if not ok and pose != "standing":
                ok = _try_floor_person(layouts, crowd, rng, pid, shape, "standing")
        if not ok:
            log.warning("no free floor for person %d (%s); the scene has one person fewer", pid, pose)
        else:
            pid += 1
        i += 1
    return crowd


def _draw_poses(kind: str, rng: np.random.Generator, n_people: int | None, poses: Sequence[str] | None,
                pose_weights: dict[str, float] | None) -> list[str]:
    if poses is not None:
        bad = [p for p in poses if p not in POSES]
        if bad:
            raise InputError(f"poses must be among {POSES}, got {bad}")
        if n_people is not None and n_people != len(poses):
            raise InputError(f"n_people={n_people} disagrees with the {len(poses)} poses given")
        return list(poses)
    if n_people is None:
        hi = {"entrance": 6, "outdoor": 5, "laboratory": 5}.get(kind, 4)
        n_people = int(rng.integers(1, hi))
    if n_people < 0 or n_people > 30:
        raise InputError(f"n_people must be 0-30, got {n_people}")
    weights = default_pose_weights(kind) if pose_weights is None else dict(pose_weights)
    bad = [p for p in weights if p not in POSES]
    if bad or not weights or min(weights.values()) < 0 or sum(weights.values()) <= 0:
        raise InputError(f"pose_weights must map poses among {POSES} to non-negative weights, got {pose_weights}")
    names = list(weights)
    p = np.array([weights[k] for k in names], dtype=np.float64)
    return [str(x) for x in rng.choice(names, size=n_people, p=p / p.sum())]


# ----------------------------------------------------------------------------- public API


def make_scene(
    kind: str,
    rng: np.random.Generator,
    *,
    n_people: int | None = None,
    poses: Sequence[str] | None = None,
    pose_weights: dict[str, float] | None = None,
    size: tuple[float, float] | None = None,
    ceiling: bool = True,
    group_probability: float | None = None,
    clutter: float = 1.0,
) -> Scene:
    """A seeded random room of ``kind`` with furniture, floor clutter and people.

    Parameters
    ----------
    kind : str
        One of :data:`SCENE_KINDS`; ``"<room>_empty"`` builds the room without people.
    rng : numpy.random.Generator
        All randomness (the same state gives the same scene).
    n_people : int or None
        Number of people (default 1-3, more at an entrance or outdoors; 0 for an empty kind).
    poses : sequence of str or None
        The pose of each person, in order (overrides ``n_people``'s random draw).
    pose_weights : dict or None
        Probabilities of the poses drawn when ``poses`` is None (default :func:`default_pose_weights`).
    size : (float, float) or None
        Interior floor size (m, along x and y); default drawn per kind.
    ceiling : bool
        Add a ceiling (indoor kinds).
    group_probability : float or None
        Chance that two or more people of the same standing/walking pose form a
        group 0.4-0.6 m apart (default 0.5 at an entrance or outdoors, 0.25 else).
    clutter : float
        How much small floor clutter (:data:`CLUTTER_KINDS`: bins, boxes, bags, plant pots,
        chairs, stools, side tables, floor lamps, radiators) to scatter, as a multiple of the
        room kind's default density (0.4-0.8 items per m^2 tried, three in four along the walls; what fits stays; 0: none, outdoors none). It is
        placed last, around the people, so the furniture and the people are those of
        ``clutter=0`` for the same seed.

    Returns
    -------
    Scene
        Objects, people (ids 0, 1, ...), and the interior as bounds. Fewer people
        than asked only when the floor is full (logged as a warning).
    """
    if kind not in SCENE_KINDS:
        raise InputError(f"scene kind must be one of {SCENE_KINDS}, got {kind!r}")
    empty = kind.endswith("_empty")
    room = kind.removesuffix("_empty")
    if empty and (n_people or poses):
        raise InputError(f"an {kind!r} scene has no people; got n_people={n_people}, poses={poses}")
    if not 0.0 <= clutter <= 5.0:
        raise InputError(f"clutter must be 0-5 (a multiple of the default density), got {clutter}")
    (xr, yr, hr) = _ROOM_SIZES[room]
    if size is not None:
        sx, sy = float(size[0]), float(size[1])
        if not (1.5 <= sx <= 60 and 1.5 <= sy <= 60):
            raise InputError(f"size must be 1.5-60 m on each side, got {size}")
    else:
        sx, sy = float(rng.uniform(*xr)), float(rng.uniform(*yr))
    height = float(rng.uniform(*hr))
    lay = _Layout(room, np.zeros(2), np.array([sx, sy]), height, [0])
    objects: list[SceneObject] = []
    outdoor = room == "outdoor"
    if not outdoor:
        if room == "corridor":
            n_long = max(1, int(sx // 4))
            objects += _room_shell(lay, rng, door_sides=(0, 2, 1, 3), n_doors=(n_long, n_long, 1, 1))
        elif room == "entrance":
            objects += _room_shell(lay, rng, door_sides=(0, 2), n_doors=(int(rng.integers(2, 4)), 1), door_width=1.6)
        else:
            sides = [int(s) for s in rng.choice(4, size=int(rng.integers(1, 3)), replace=False)]
            objects += _room_shell(lay, rng, door_sides=sides)
    _FURNISH[room](lay, rng)
    objects += lay.objects
    objects = _floor_ceiling(lay.lo - (10.0 if outdoor else 0.0), lay.hi + (10.0 if outdoor else 0.0),
                             height if (ceiling and not outdoor) else None) + objects
    scene = Scene(kind=kind, objects=objects, bounds_min=np.array([0.0, 0.0, 0.0]),
                  bounds_max=np.array([sx, sy, height]))
    if not empty:
        pose_list = _draw_poses(room, rng, n_people, poses, pose_weights)
        gp = (0.5 if room in ("entrance", "outdoor") else 0.25) if group_probability is None else group_probability
        n_before = len(lay.objects)
        crowd = _populate([lay], rng, pose_list, gp)
        scene.objects += lay.objects[n_before:]  # chairs brought for sitters
        scene.objects += crowd.objects
        scene.people += crowd.truths
    if clutter > 0:
        n_before = len(lay.objects)
        _add_clutter(lay, rng, clutter, _crowd_rects(scene) + lay.no_people)
        scene.objects += lay.objects[n_before:]
    return scene


def _crowd_rects(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """Floor footprint of every person of a scene, 0.3 m wider on each side (room to stand and walk)."""
    out = []
    for p in scene.people:
        out.append((np.asarray(p.box_min[:2]) - 0.3, np.asarray(p.box_max[:2]) + 0.3))
    return out


def make_apartment(
    rng: np.random.Generator,
    *,
    n_people: int = 5,
    n_sitting: int = 2,
    ceiling: bool = True,
    clutter: float = 1.0,
) -> tuple[Scene, dict[str, np.ndarray]]:
    """A furnished flat (living room, kitchen, hall, bedroom, study) for the search scenario of issue 3.

    Like the paper's "Who is who?" test: ``n_people`` people spread over the
    rooms, ``n_sitting`` of them seated (on sofas, chairs, the bed), the others standing;
    ``clutter`` scales the small floor items of every room as in :func:`make_scene`.

    Returns
    -------
    scene : Scene
        Kind "apartment"; bounds are the whole flat.
    room_poses : dict of str to ndarray of shape (3,)
        Per room a robot viewpoint (x, y, yaw): 0.7 m inside its door, looking
        at the room's centre. Keys: "living_room", "kitchen", "hall", "bedroom", "study".
    """
    if not 0 <= n_sitting <= n_people <= 12:
        raise InputError(f"make_apartment: need 0 <= n_sitting <= n_people <= 12, got {n_sitting}, {n_people}")
    if not 0.0 <= clutter <= 5.0:
        raise InputError(f"make_apartment: clutter must be 0-5 (a multiple of the default density), got {clutter}")
    sx = float(rng.uniform(0.9, 1.15))
    sy = float(rng.uniform(0.9, 1.15))
    x_hall0, x_hall1, x_end = 6.0 * sx, 6.0 * sx + 1.5, 6.0 * sx + 1.5 + 3.8 * sx
    y_mid, y_end = 5.0 * sy, 8.0 * sy
    y_split = 4.0 * sy
    height = float(rng.uniform(2.4, 2.7))
    t = 0.1  # inner walls
    counter = [0]
    rooms = {
        "living_room": _Layout("living_room", np.array([0.0, 0.0]), np.array([x_hall0 - t / 2, y_mid - t / 2]), height, counter),
        "kitchen": _Layout("kitchen", np.array([0.0, y_mid + t / 2]), np.array([x_hall0 - t / 2, y_end]), height, counter),
        "hall": _Layout("hall", np.array([x_hall0 + t / 2, 0.0]), np.array([x_hall1 - t / 2, y_end]), height, counter),
        "study": _Layout("study", np.array([x_hall1 + t / 2, 0.0]), np.array([x_end, y_split - t / 2]), height, counter),
        "bedroom": _Layout("bedroom", np.array([x_hall1 + t / 2, y_split + t / 2]), np.array([x_end, y_end]), height,
                           counter),
    }
    objects: list[SceneObject] = []
    door_w = 0.9
    door_h = 2.05
    hall_doors: dict[str, _Door] = {}

    def inner_wall(name: str, axis: int, fixed: float, span: tuple[float, float], door_at: list[float],
                   sides: tuple[str, str]) -> None:
        openings = [(s - door_w / 2, s + door_w / 2) for s in door_at]
        meshes = _wall_boxes(axis, fixed + t / 2, span, 1.0, t, height, openings, door_h)
        objects.append(SceneObject(f"wall_{name}", ObjectClass.WALL, Mesh.concatenate(meshes)))
        for j, s in enumerate(door_at):
            centre = np.array([s, fixed]) if axis == 0 else np.array([fixed, s])
            normal = np.array([0.0, 1.0]) if axis == 0 else np.array([1.0, 0.0])
            leaf = float(rng.uniform(1.35, 1.6)) if rng.random() < 0.6 else None  # wide open: the route passes
            objects.extend(fu.door_frame(centre, float(np.arctan2(normal[1], normal[0])), width=door_w - 0.12,
                                         height=door_h, depth=t + 0.04, leaf_angle=leaf, name=f"door_{name}_{j}"))
            # negative side room gets the door with inward -normal, positive side with +normal
            rooms[sides[0]].add_door(_Door(centre - normal * t / 2, -normal, door_w))
            rooms[sides[1]].add_door(_Door(centre + normal * t / 2, normal, door_w))
            if "hall" in sides:
                room = sides[0] if sides[1] == "hall" else sides[1]
                hall_doors[room] = rooms[room].doors[-1]

    def rnd(a: float, b: float) -> float:
        return float(rng.uniform(a + 0.3 + door_w / 2, b - 0.3 - door_w / 2))

    inner_wall("living_kitchen", 0, y_mid, (0.0, x_hall0 - t / 2), [rnd(0.0, x_hall0)], ("living_room", "kitchen"))
    inner_wall("living_hall", 1, x_hall0, (0.0, y_mid - t / 2), [rnd(0.0, y_mid)], ("living_room", "hall"))
    inner_wall("kitchen_hall", 1, x_hall0, (y_mid - t / 2, y_end), [rnd(y_mid, y_end)], ("kitchen", "hall"))
    inner_wall("hall_study", 1, x_hall1, (0.0, y_split - t / 2), [rnd(0.0, y_split)], ("hall", "study"))
    inner_wall("hall_bedroom", 1, x_hall1, (y_split - t / 2, y_end), [rnd(y_split, y_end)], ("hall", "bedroom"))
    inner_wall("study_bedroom", 0, y_split, (x_hall1 + t / 2, x_end), [], ("study", "bedroom"))
    outer = _Layout("apartment", np.array([0.0, 0.0]), np.array([x_end, y_end]), height, [0])
    entrance = _Layout("entrance", np.array([x_hall0 + t / 2, 0.0]), np.array([x_hall1 - t / 2, y_end]), height, [0])
    # the outer shell: four walls around the flat, the front door at the south end of the hall
    for obj in _room_shell(entrance, rng, door_sides=(0,), door_width=door_w, prefix="front"):
        if obj.cls == ObjectClass.DOOR_FRAME:
            objects.append(obj)
    front_door = entrance.doors[0]
    rooms["hall"].add_door(front_door)
    s0 = float(front_door.centre[0]) - door_w / 2
    shell = [
        _wall_boxes(0, 0.0, (-0.12, x_end + 0.12), 1.0, 0.12, height, [(s0, s0 + door_w)], door_h),
        _wall_boxes(0, y_end, (-0.12, x_end + 0.12), -1.0, 0.12, height, [], door_h),
        _wall_boxes(1, 0.0, (0.0, y_end), 1.0, 0.12, height, [], door_h),
        _wall_boxes(1, x_end, (0.0, y_end), -1.0, 0.12, height, [], door_h),
    ]
    objects.append(SceneObject("wall_outer", ObjectClass.WALL, Mesh.concatenate([m for ms in shell for m in ms])))
    # keep the robot's route free: the hall's centre strip and the floor inside every door
    hall = rooms["hall"]
    hall_x = 0.5 * (hall.lo[0] + hall.hi[0])
    strip = (np.array([hall_x - 0.3, hall.lo[1]]), np.array([hall_x + 0.3, hall.hi[1]]))
    hall.keepout.append(strip)
    for lay in rooms.values():
        lay.no_people += lay.keepout
    _furnish_living_room(rooms["living_room"], rng)
    _furnish_kitchen(rooms["kitchen"], rng)
    _furnish_bedroom(rooms["bedroom"], rng)
    _furnish_office(rooms["study"], rng)
    for kind, p in (("plant", 0.5), ("bin", 0.3)):
        if rng.random() < p:
            _simple(kind, rng, hall)
    for lay in rooms.values():
        objects += lay.objects
    objects = _floor_ceiling(outer.lo, outer.hi, height if ceiling else None) + objects
    scene = Scene(kind="apartment", objects=objects, bounds_min=np.array([0.0, 0.0, 0.0]),
                  bounds_max=np.array([x_end, y_end, height]))
    poses = ["sitting"] * n_sitting + ["standing"] * (n_people - n_sitting)
    n_before = {name: len(lay.objects) for name, lay in rooms.items()}
    crowd = _populate(list(rooms.values()), rng, poses, 0.0)
    for name, lay in rooms.items():
        scene.objects += lay.objects[n_before[name]:]  # chairs brought for sitters
    scene.objects += crowd.objects
    scene.people += crowd.truths
    if clutter > 0:
        people = _crowd_rects(scene)
        for lay in rooms.values():
            n_before_clutter = len(lay.objects)
            _add_clutter(lay, rng, clutter, people + lay.no_people)
            scene.objects += lay.objects[n_before_clutter:]
    views: dict[str, np.ndarray] = {}
    for name, lay in rooms.items():
        door = front_door if name == "hall" else hall_doors[name]
        p = door.centre + 0.7 * door.inward
        c = np.array([hall_x, y_end * 0.75]) if name == "hall" else 0.5 * (lay.lo + lay.hi)
        views[name] = np.array([p[0], p[1], float(np.arctan2(c[1] - p[1], c[0] - p[0]))])
    return scene, views


_HALL_DOORS = {"living_room": "door_living_hall_0", "kitchen": "door_kitchen_hall_0", "study": "door_hall_study_0",
               "bedroom": "door_hall_bedroom_0"}


def apartment_route(scene: Scene, views: dict[str, np.ndarray], order: Sequence[str]) -> np.ndarray:
    """Waypoints (k, 2) of a drive through the rooms of :func:`make_apartment` in ``order``, via the hall.

    Between two rooms the route leaves by the room's door to the hall, runs
    along the hall's centre line (kept free of furniture and people) and enters
    the next room by its door; it stops at each room's viewpoint. The
    viewpoints lie at the waypoints where a room's name appears in ``order``.
    """
    if scene.kind != "apartment":
        raise InputError(f"apartment_route needs a scene of make_apartment, got kind {scene.kind!r}")
    bad = [r for r in order if r not in views]
    if bad or not order:
        raise InputError(f"apartment_route: unknown rooms {bad}; known: {sorted(views)}")
    doors = {o.name: fu.footprint([o]) for o in scene.objects if o.cls == ObjectClass.DOOR_FRAME}
    centre = {room: 0.5 * (doors[name][0] + doors[name][1]) for room, name in _HALL_DOORS.items()}
    hall_x = 0.5 * (centre["living_room"][0] + centre["study"][0])
    pts: list[np.ndarray] = [views[order[0]][:2]]
    for a, b in zip(order[:-1], order[1:]):
        if a == b:
            continue
        if a != "hall":
            pts += [centre[a], np.array([hall_x, centre[a][1]])]
        if b != "hall":
            pts += [np.array([hall_x, centre[b][1]]), centre[b]]
        pts.append(views[b][:2])
    out = [pts[0]]
    for p in pts[1:]:
        if np.linalg.norm(p - out[-1]) > 1e-6:
            out.append(p)
    return np.array(out)


def unit_footprints(scene: Scene) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Floor footprint (lo (2,), hi (2,)) of each furniture unit of a built scene (objects named ``uNN_...``)."""
    groups: dict[str, list[SceneObject]] = {}
    for obj in scene.objects:
        if obj.name.startswith("u") and obj.name[1:3].isdigit():
            groups.setdefault(obj.name.split("/")[0], []).append(obj)
    return {k: fu.footprint(v) for k, v in groups.items()}


# ----------------------------------------------------------------------------- occluders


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
        objs, truth = make_person(person_id, body, pose, xy, yaw, **{k: v for k, v in _person_kwargs(pose, rng).items()
                                                                      if k != "arms"})
        occ = cupboard_between(truth, s, height=cupboard_height, width=cupboard_width,
                               name=f"occluder_person{person_id}")
        lo, hi = fu.footprint(objs + occ)
        if np.any(lo < lo_b) or np.any(hi > hi_b) or _overlaps(lo, hi, rects, 0.05):
            continue
        if np.linalg.norm(s - 0.5 * (lo + hi)) < 0.5:
            continue
        scene.objects += objs + occ
        scene.people.append(truth)
        return truth
    raise InputError(f"add_person_behind_cupboard: no free floor {distance} m from the sensor within the field of view")
