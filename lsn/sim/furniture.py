"""Furniture and fittings that fool people detectors, in realistic sizes.

Every builder takes the floor point of the item's centre ``center`` (x, y) and a
``yaw`` (rad) and returns a list of :class:`SceneObject` named ``name`` (parts
of another class, such as a monitor on a desk, are named ``name/part``). The
item's local frame has x pointing to its front (where a person sits or stands
to use it: the seat of a chair, the open side of a shelf, the knee space of a
desk), y to its left, z up from the floor.

Seating furniture has a companion that says where a sitter goes: a
:class:`Seat` gives the floor point below the sitter's hip centre, the facing
direction and the seat surface height, as :func:`lsn.sim.people.make_person`
wants them for ``pose="sitting"``.

Sizes are taken from common catalogue furniture (EN 1335 office chairs, EN 527
desks): seats 0.42-0.48 m high, tables and desks 0.72-0.76 m, chair and table
legs 2.5-5 cm thick, the 80 cm low cupboard of the RGB-D paper's occlusion test.
Small floor clutter (bags, radiators, floor lamps, bins, single boxes) is what a
laser at 0.2-0.4 m mostly sees of a real room besides walls and furniture legs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.scene import Mesh, ObjectClass, SceneObject

__all__ = [
    "Seat",
    "bag",
    "bench",
    "bench_seats",
    "bin_",
    "bollard",
    "boxes",
    "chair",
    "chair_seat",
    "coat_stand",
    "cupboard",
    "desk",
    "door_frame",
    "floor_lamp",
    "footprint",
    "footprint_overlaps",
    "lamp_post",
    "monitor",
    "pc_tower",
    "pillar",
    "plant",
    "radiator",
    "shelf",
    "sofa",
    "sofa_seats",
    "table",
    "tree",
    "whiteboard",
]


@dataclass(frozen=True)
class Seat:
    """Where a sitter goes: floor point (2,) below the hip centre, facing ``yaw`` (rad), seat surface ``height`` (m).

    ``table_height`` is the top of the desk or table in front of the seat (None: no table);
    the sitter may rest the forearms on it.
    """

    position: np.ndarray
    yaw: float
    height: float
    table_height: float | None = None


def _place(center: np.ndarray | tuple[float, float], yaw: float) -> np.ndarray:
    c = np.asarray(center, dtype=np.float64)
    if c.shape not in ((2,), (3,)) or not np.all(np.isfinite(c)):
        raise InputError(f"furniture center must be a finite (x, y), got {center!r}")
    return g.yaw_transform(yaw, (c[0], c[1], 0.0))


def _obj(name: str, cls: ObjectClass, parts: list[Mesh], pose: np.ndarray) -> SceneObject:
    return SceneObject(name, cls, Mesh.concatenate(parts).transformed(pose))


def _positive(**values: float) -> None:
    for key, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"furniture {key} must be > 0, got {value}")


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> Mesh:
    return g.box(np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64))


def footprint(objects: list[SceneObject]) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned floor footprint ``(lo (2,), hi (2,))`` of a list of objects."""
    if not objects:
        raise InputError("footprint of no objects")
    v = np.concatenate([o.mesh.vertices for o in objects])
    return v[:, :2].min(axis=0), v[:, :2].max(axis=0)


def footprint_overlaps(lo: np.ndarray, hi: np.ndarray, rects: list[tuple[np.ndarray, np.ndarray]],
                       margin: float) -> bool:
    """Whether the footprint ``lo`` (2,) .. ``hi`` (2,) comes within ``margin`` of any ``(lo, hi)`` of ``rects``."""
    return any(not (np.any(lo >= r_hi + margin) or np.any(hi <= r_lo - margin)) for r_lo, r_hi in rects)


def _legs(width: float, depth: float, height: float, leg: float, inset: float, round_legs: bool) -> list[Mesh]:
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            x = sx * (depth / 2 - inset - leg / 2)
            y = sy * (width / 2 - inset - leg / 2)
            if round_legs:
                out.append(g.cylinder(np.array([x, y, 0.0]), np.array([x, y, height]), leg / 2, segments=8))
            else:
                out.append(_box((x - leg / 2, y - leg / 2, 0.0), (x + leg / 2, y + leg / 2, height)))
    return out


# ----------------------------------------------------------------------------- tables, desks


def table(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 1.4, depth: float = 0.8,
          height: float = 0.74, top: float = 0.03, leg: float = 0.05, round_legs: bool = False, apron: bool = True,
          name: str = "table") -> list[SceneObject]:
    """A table: top of ``width`` (along y) x ``depth`` (along x) at ``height``, four legs of ``leg`` thickness."""
    _positive(width=width, depth=depth, height=height, top=top, leg=leg)
    parts = [_box((-depth / 2, -width / 2, height - top), (depth / 2, width / 2, height))]
    parts += _legs(width, depth, height - top, leg, 0.04, round_legs)
    if apron:
        a = 0.07
        z0, z1 = height - top - a, height - top
        xi, yi = depth / 2 - 0.04 - leg / 2, width / 2 - 0.04 - leg / 2
        parts += [_box((-xi, -yi - 0.01, z0), (xi, -yi + 0.01, z1)), _box((-xi, yi - 0.01, z0), (xi, yi + 0.01, z1)),
                  _box((-xi - 0.01, -yi, z0), (-xi + 0.01, yi, z1)), _box((xi - 0.01, -yi, z0), (xi + 0.01, yi, z1))]
    return [_obj(name, ObjectClass.TABLE, parts, _place(center, yaw))]


def monitor(center: np.ndarray | tuple[float, float, float], yaw: float = 0.0, *, width: float = 0.55,
            height: float = 0.33, name: str = "monitor") -> list[SceneObject]:
    """A flat screen on a stand standing at ``center`` (x, y, z of its foot), screen facing +x (class OTHER)."""
    _positive(width=width, height=height)
    c = np.asarray(center, dtype=np.float64)
    if c.shape != (3,):
        raise InputError(f"monitor center must be (x, y, z), got {center!r}")
    parts = [_box((-0.1, -0.12, 0.0), (0.1, 0.12, 0.015)), _box((-0.06, -0.03, 0.0), (-0.03, 0.03, 0.14)),
             _box((-0.05, -width / 2, 0.10), (-0.02, width / 2, 0.10 + height))]
    return [SceneObject(name, ObjectClass.OTHER, Mesh.concatenate(parts).transformed(g.yaw_transform(yaw, c)))]


def pc_tower(center: np.ndarray | tuple[float, float, float], yaw: float = 0.0, *, width: float = 0.19, depth: float = 0.44,
             height: float = 0.43, name: str = "pc_tower") -> list[SceneObject]:
    """A desktop PC tower standing at ``center`` (x, y, z of its base: on the floor or on a desk), front to +x (class OTHER).

    On a 0.74 m desk its top is at 1.1-1.2 m, as high as a person's chest: with a monitor beside
    it, the static false positive of an elevated camera looking over a lab's desks.
    """
    _positive(width=width, depth=depth, height=height)
    c = np.asarray(center, dtype=np.float64)
    if c.shape != (3,):
        raise InputError(f"pc_tower center must be (x, y, z), got {center!r}")
    body = _box((-depth / 2, -width / 2, 0.01), (depth / 2, width / 2, height))
    feet = _box((-depth / 2 + 0.03, -width / 2 + 0.01, 0.0), (depth / 2 - 0.03, width / 2 - 0.01, 0.01))
    return [SceneObject(name, ObjectClass.OTHER, Mesh.concatenate([body, feet]).transformed(g.yaw_transform(yaw, c)))]


def desk(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 1.6, depth: float = 0.8,
         height: float = 0.74, pedestal: str | None = "right", sides: str = "panels", monitors: int = 1,
         name: str = "desk") -> list[SceneObject]:
    """An office desk; the user sits on its +x side.

    ``pedestal`` ("left", "right" or None) is a drawer unit under one end, seen
    from the user; ``sides`` are "panels" (slab ends and a modesty panel at the
    back) or "legs"; ``monitors`` (0-2) screens and a keyboard stand on it (class OTHER).
    """
    _positive(width=width, depth=depth, height=height)
    if pedestal not in ("left", "right", None) or sides not in ("panels", "legs") or not 0 <= monitors <= 2:
        raise InputError(f"desk: pedestal must be left/right/None, sides panels/legs, monitors 0-2; got "
                         f"{pedestal!r}, {sides!r}, {monitors}")
    t = 0.025
    parts = [_box((-depth / 2, -width / 2, height - t), (depth / 2, width / 2, height))]
    if sides == "panels":
        parts += [_box((-depth / 2 + 0.02, -width / 2, 0.0), (depth / 2 - 0.02, -width / 2 + t, height - t)),
                  _box((-depth / 2 + 0.02, width / 2 - t, 0.0), (depth / 2 - 0.02, width / 2, height - t)),
                  _box((-depth / 2 + 0.05, -width / 2 + t, 0.30), (-depth / 2 + 0.07, width / 2 - t, height - t))]
    else:
        parts += _legs(width, depth, height - t, 0.05, 0.03, False)
    if pedestal is not None:
        # the user faces -x, so their right hand is towards +y
        sy = 1.0 if pedestal == "right" else -1.0
        y0, y1 = sorted((sy * (width / 2 - 0.03), sy * (width / 2 - 0.45)))
        parts.append(_box((-depth / 2 + 0.04, y0, 0.02), (depth / 2 - 0.04, y1, height - t)))
    pose = _place(center, yaw)
    out = [_obj(name, ObjectClass.DESK, parts, pose)]
    for k in range(monitors):
        y = 0.0 if monitors == 1 else (k - 0.5) * 0.58
        foot = pose @ np.array([-depth / 2 + 0.2, y, height, 1.0])
        out += monitor(foot[:3], yaw, name=f"{name}/monitor{k}")
    kb = _box((0.05, -0.22, height), (0.20, 0.22, height + 0.025))
    out.append(_obj(f"{name}/keyboard", ObjectClass.OTHER, [kb], pose))
    return out


# ----------------------------------------------------------------------------- seating


def chair(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, style: str = "four_legs",
          seat_height: float = 0.45, width: float = 0.44, depth: float = 0.44, back_height: float = 0.42,
          armrests: bool = False, name: str = "chair") -> list[SceneObject]:
    """A chair whose sitter faces +x.

    ``style``: "four_legs" (wooden or tube chair), "office" (five-star base, gas
    column, tilted backrest) or "stool" (round seat on four splayed legs, no back).
    """
    _positive(seat_height=seat_height, width=width, depth=depth, back_height=back_height)
    if style not in ("four_legs", "office", "stool"):
        raise InputError(f"chair style must be four_legs, office or stool, got {style!r}")
    parts: list[Mesh] = []
    if style == "four_legs":
        s = 0.03
        parts.append(_box((-depth / 2, -width / 2, seat_height - s), (depth / 2, width / 2, seat_height)))
        parts += _legs(width, depth, seat_height - s, 0.03, 0.01, False)
        # rear legs continue up into the backrest posts
        for sy in (-1, 1):
            y = sy * (width / 2 - 0.025)
            parts.append(_box((-depth / 2 + 0.01, y - 0.015, seat_height), (-depth / 2 + 0.04, y + 0.015,
                                                                           seat_height + back_height)))
        parts.append(_box((-depth / 2 + 0.01, -width / 2 + 0.01, seat_height + back_height - 0.2),
                          (-depth / 2 + 0.04, width / 2 - 0.01, seat_height + back_height)))
    elif style == "office":
        col_top = seat_height - 0.07
        for k in range(5):
            a = 2 * np.pi * k / 5
            tip = np.array([0.32 * np.cos(a), 0.32 * np.sin(a), 0.07])
            parts.append(g.capsule(np.array([0.0, 0.0, 0.08]), tip, 0.022, segments=6, cap_rings=1))
            parts.append(g.sphere(tip - np.array([0.0, 0.0, 0.035]), 0.03, segments=6, rings=3))
        parts.append(g.cylinder(np.array([0.0, 0.0, 0.06]), np.array([0.0, 0.0, col_top]), 0.028, segments=10))
        parts.append(g.superellipsoid(np.array([0.0, 0.0, seat_height - 0.04]), (depth / 2 + 0.02, width / 2 + 0.03, 0.04),
                                      exponent=0.4, vertical_exponent=0.5, segments=16, rings=5))
        rb = g.rot_y(np.radians(-10))
        back_c = np.array([-depth / 2 - 0.02, 0.0, seat_height + 0.05 + back_height / 2])
        parts.append(g.superellipsoid(back_c, (0.035, width / 2, back_height / 2 + 0.04), rb, exponent=0.4,
                                      vertical_exponent=0.5, segments=16, rings=5))
        parts.append(_box((-depth / 2 - 0.04, -0.03, seat_height - 0.06), (-depth / 2 + 0.02, 0.03, seat_height + 0.1)))
        if armrests:
            for sy in (-1, 1):
                y = sy * (width / 2 + 0.05)
                parts.append(_box((-0.05, y - 0.015, seat_height - 0.05), (-0.01, y + 0.015, seat_height + 0.2)))
                parts.append(_box((-0.2, y - 0.04, seat_height + 0.2), (0.12, y + 0.04, seat_height + 0.23)))
    else:
        r = 0.5 * min(width, depth)
        parts.append(g.cylinder(np.array([0.0, 0.0, seat_height - 0.05]), np.array([0.0, 0.0, seat_height]), r,
                                segments=14))
        for k in range(4):
            a = 2 * np.pi * (k + 0.5) / 4
            top = np.array([0.7 * r * np.cos(a), 0.7 * r * np.sin(a), seat_height - 0.05])
            foot = np.array([1.2 * r * np.cos(a), 1.2 * r * np.sin(a), 0.015])
            parts.append(g.capsule(foot, top, 0.014, segments=6, cap_rings=1))
    if armrests and style == "four_legs":
        for sy in (-1, 1):
            y = sy * (width / 2 - 0.02)
            parts.append(_box((depth / 2 - 0.05, y - 0.015, seat_height), (depth / 2 - 0.02, y + 0.015, seat_height + 0.22)))
            parts.append(_box((-depth / 2, y - 0.025, seat_height + 0.22), (depth / 2, y + 0.025, seat_height + 0.25)))
    return [_obj(name, ObjectClass.CHAIR, parts, _place(center, yaw))]


def chair_seat(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, seat_height: float = 0.45,
               depth: float = 0.44, style: str = "four_legs") -> Seat:
    """Where the sitter of :func:`chair` with the same arguments goes: hips 13.5 cm in front of the backrest.

    An average pelvis then just touches the backrest; :func:`lsn.sim.rooms.make_scene` moves heavier
    sitters forward.
    """
    c = np.asarray(center, dtype=np.float64)[:2]
    backrest_front = -depth / 2 + (-0.005 if style == "office" else 0.04)
    offset = 0.0 if style == "stool" else backrest_front + 0.135
    return Seat(c + offset * np.array([np.cos(yaw), np.sin(yaw)]), float(yaw), float(seat_height))


def sofa(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 2.0, depth: float = 0.9,
         seat_height: float = 0.43, back_height: float = 0.85, arm_height: float = 0.62, arm_width: float = 0.2,
         name: str = "sofa") -> list[SceneObject]:
    """An upholstered sofa (an armchair when ``width`` is about 0.9 m) whose sitters face +x."""
    _positive(width=width, depth=depth, seat_height=seat_height, back_height=back_height, arm_height=arm_height)
    if width < 2 * arm_width + 0.4:
        raise InputError(f"sofa: width {width} leaves no seat between arms of {arm_width}")
    foot = 0.08
    back_t = 0.22
    yi = width / 2 - arm_width
    parts = [
        _box((-depth / 2, -width / 2, foot), (depth / 2, width / 2, seat_height - 0.12)),  # base
        _box((-depth / 2 + back_t, -yi, seat_height - 0.12), (depth / 2, yi, seat_height)),  # cushions
        _box((-depth / 2, -yi, seat_height - 0.12), (-depth / 2 + back_t, yi, back_height)),  # back
        _box((-depth / 2, -width / 2, seat_height - 0.12), (depth / 2, -yi, arm_height)),  # arms
        _box((-depth / 2, yi, seat_height - 0.12), (depth / 2, width / 2, arm_height)),
    ]
    for sx in (-1, 1):
        for sy in (-1, 1):
            p = np.array([sx * (depth / 2 - 0.06), sy * (width / 2 - 0.06), 0.0])
            parts.append(g.cylinder(p, p + np.array([0.0, 0.0, foot]), 0.025, segments=8))
    return [_obj(name, ObjectClass.SOFA, parts, _place(center, yaw))]


def sofa_seats(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 2.0, depth: float = 0.9,
               seat_height: float = 0.43, arm_width: float = 0.2) -> list[Seat]:
    """The sitting places of :func:`sofa` with the same arguments: one per 0.6 m of seat width."""
    c = np.asarray(center, dtype=np.float64)[:2]
    inner = width - 2 * arm_width
    n = max(1, int(inner // 0.6))
    fwd = np.array([np.cos(yaw), np.sin(yaw)])
    left = np.array([-np.sin(yaw), np.cos(yaw)])
    x = -depth / 2 + 0.22 + 0.135
    return [Seat(c + x * fwd + ((k + 0.5) / n - 0.5) * inner * left, float(yaw), float(seat_height)) for k in range(n)]


def bench(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, length: float = 1.8, depth: float = 0.45,
          seat_height: float = 0.45, backrest: bool = True, name: str = "bench") -> list[SceneObject]:
    """A slatted park or hall bench (class CHAIR) on two leg frames; sitters face +x."""
    _positive(length=length, depth=depth, seat_height=seat_height)
    parts = []
    for k in range(4):
        x0 = -depth / 2 + k * depth / 4 + 0.01
        parts.append(_box((x0, -length / 2, seat_height - 0.04), (x0 + depth / 4 - 0.02, length / 2, seat_height)))
    for sy in (-1, 1):
        y = sy * (length / 2 - 0.15)
        parts.append(_box((-depth / 2 + 0.03, y - 0.03, 0.0), (-depth / 2 + 0.08, y + 0.03, seat_height - 0.04)))
        parts.append(_box((depth / 2 - 0.08, y - 0.03, 0.0), (depth / 2 - 0.03, y + 0.03, seat_height - 0.04)))
        if backrest:
            parts.append(_box((-depth / 2, y - 0.03, seat_height), (-depth / 2 + 0.04, y + 0.03, seat_height + 0.42)))
    if backrest:
        for z in (seat_height + 0.18, seat_height + 0.32):
            parts.append(_box((-depth / 2 - 0.03, -length / 2, z), (-depth / 2, length / 2, z + 0.1)))
    return [_obj(name, ObjectClass.CHAIR, parts, _place(center, yaw))]


def bench_seats(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, length: float = 1.8,
                depth: float = 0.45, seat_height: float = 0.45) -> list[Seat]:
    """The sitting places of :func:`bench` with the same arguments, 0.6 m apart."""
    c = np.asarray(center, dtype=np.float64)[:2]
    n = max(1, int(length // 0.6))
    fwd = np.array([np.cos(yaw), np.sin(yaw)])
    left = np.array([-np.sin(yaw), np.cos(yaw)])
    x = -depth / 2 + 0.13
    return [Seat(c + x * fwd + ((k + 0.5) / n - 0.5) * length * left, float(yaw), float(seat_height)) for k in range(n)]


# ----------------------------------------------------------------------------- storage


def shelf(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 0.9, depth: float = 0.35,
          height: float = 1.9, n_shelves: int = 5, back: bool = True, books: bool = True,
          rng: np.random.Generator | None = None, name: str = "shelf") -> list[SceneObject]:
    """A book shelf open to +x, with ``n_shelves`` boards and (``books``) rows of books of random widths."""
    _positive(width=width, depth=depth, height=height)
    if not 1 <= n_shelves <= 10:
        raise InputError(f"shelf: n_shelves must be 1-10, got {n_shelves}")
    t = 0.02
    parts = [_box((-depth / 2, -width / 2, 0.0), (depth / 2, -width / 2 + t, height)),
             _box((-depth / 2, width / 2 - t, 0.0), (depth / 2, width / 2, height))]
    levels = np.linspace(0.05, height - t, n_shelves + 1)
    for z in levels:
        parts.append(_box((-depth / 2, -width / 2 + t, z), (depth / 2, width / 2 - t, z + t)))
    if back:
        parts.append(_box((-depth / 2, -width / 2 + t, 0.0), (-depth / 2 + 0.01, width / 2 - t, height)))
    parts.append(_box((-depth / 2 + 0.02, -width / 2 + t, 0.0), (depth / 2 - 0.02, width / 2 - t, 0.05)))
    if books:
        r = rng if rng is not None else np.random.default_rng(0)
        gap = levels[1] - levels[0]
        for z in levels[:-1]:
            y = -width / 2 + t
            while True:
                w = r.uniform(0.02, 0.06)
                if y + w > width / 2 - t or r.random() < 0.04:
                    break
                if r.random() < 0.85:
                    h = min(r.uniform(0.16, 0.30), gap - t - 0.02)
                    d = min(r.uniform(0.14, 0.24), depth - 0.03)
                    parts.append(_box((-depth / 2 + 0.012, y, z + t), (-depth / 2 + 0.012 + d, y + w, z + t + h)))
                y += w
    return [_obj(name, ObjectClass.SHELF, parts, _place(center, yaw))]


def cupboard(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 1.0, depth: float = 0.45,
             height: float = 0.8, plinth: float = 0.08, cls: ObjectClass = ObjectClass.CUPBOARD,
             name: str = "cupboard") -> list[SceneObject]:
    """A closed cupboard with doors to +x (80 cm: the occluder of the RGB-D paper; 1.9 m: a wardrobe)."""
    _positive(width=width, depth=depth, height=height)
    if not 0 <= plinth < height - 0.1:
        raise InputError(f"cupboard: plinth must be 0 .. height - 0.1, got {plinth}")
    parts = [_box((-depth / 2, -width / 2, max(plinth, 0.0)), (depth / 2, width / 2, height - 0.02)),
             _box((-depth / 2, -width / 2 - 0.005, height - 0.02), (depth / 2 + 0.01, width / 2 + 0.005, height))]
    if plinth > 0:
        parts.append(_box((-depth / 2 + 0.02, -width / 2 + 0.02, 0.0), (depth / 2 - 0.04, width / 2 - 0.02, plinth)))
    n_doors = max(1, int(round(width / 0.5)))
    for k in range(n_doors):
        y = -width / 2 + (k + 0.5) * width / n_doors + (0.2 if k % 2 == 0 else -0.2) * width / n_doors
        zc = min(height - 0.12, plinth + 0.6)
        parts.append(_box((depth / 2, y - 0.01, zc - 0.06), (depth / 2 + 0.025, y + 0.01, zc + 0.06)))
    return [_obj(name, cls, parts, _place(center, yaw))]


def boxes(center: np.ndarray | tuple[float, float], yaw: float, rng: np.random.Generator, *, n: int = 2,
          name: str = "boxes") -> list[SceneObject]:
    """A stack or row of ``n`` (1-4) cardboard boxes of 0.25-0.6 m."""
    if not 1 <= n <= 4:
        raise InputError(f"boxes: n must be 1-4, got {n}")
    parts = []
    z = 0.0
    size = rng.uniform([0.3, 0.3, 0.25], [0.6, 0.6, 0.5])
    y = 0.0
    for _ in range(n):
        if z > 0 and (z > 1.1 or rng.random() < 0.4):  # next box beside the stack
            y += size[1] / 2 + 0.02
            z = 0.0
            size = rng.uniform([0.3, 0.3, 0.25], [0.6, 0.6, 0.5])
            y += size[1] / 2
        dx = rng.uniform(-0.03, 0.03)
        parts.append(g.oriented_box((dx, y, z + size[2] / 2), size, rng.uniform(-0.15, 0.15)))
        z += size[2]
        size = size * rng.uniform(0.75, 1.0, 3)
    return [_obj(name, ObjectClass.BOX, parts, _place(center, yaw))]


def bin_(center: np.ndarray | tuple[float, float], *, kind: str = "round", radius: float = 0.15,
         height: float = 0.35, name: str = "bin") -> list[SceneObject]:
    """A waste bin: "round" (slightly tapered), "square", or "tall" (outdoor litter bin on a post, ~0.9 m)."""
    _positive(radius=radius, height=height)
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    if kind == "round":
        parts = [g.frustum(p0, p0 + [0.0, 0.0, height], 0.85 * radius, radius, segments=16)]
    elif kind == "square":
        parts = [g.box(p0 - [radius, radius, 0.0], p0 + [radius, radius, height])]
    elif kind == "tall":
        parts = [g.cylinder(p0, p0 + [0.0, 0.0, height - 0.55], 0.04, segments=8),
                 g.cylinder(p0 + [0.0, 0.0, height - 0.6], p0 + [0.0, 0.0, height], radius, segments=16)]
    else:
        raise InputError(f"bin kind must be round, square or tall, got {kind!r}")
    return [SceneObject(name, ObjectClass.BIN, Mesh.concatenate(parts))]


def bag(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 0.32, depth: float = 0.16,
        height: float = 0.40, name: str = "bag") -> list[SceneObject]:
    """A bag or backpack standing on the floor: a rounded block ``width`` (y) x ``depth`` (x) x ``height`` (class OTHER)."""
    _positive(width=width, depth=depth, height=height)
    body = g.superellipsoid(np.array([0.0, 0.0, height / 2]), (depth / 2, width / 2, height / 2), exponent=0.5,
                            vertical_exponent=0.45, segments=12, rings=6)
    return [_obj(name, ObjectClass.OTHER, [body], _place(center, yaw))]


def radiator(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 1.0, height: float = 0.6,
             depth: float = 0.1, clearance: float = 0.12, name: str = "radiator") -> list[SceneObject]:
    """A panel radiator on two feet, its back to a wall behind it (local -x), ``clearance`` m above the floor."""
    _positive(width=width, height=height, depth=depth, clearance=clearance)
    parts = [_box((-depth / 2, -width / 2, clearance), (depth / 2, width / 2, clearance + height))]
    for sy in (-1, 1):
        y = sy * (width / 2 - 0.1)
        parts.append(_box((-depth / 2, y - 0.02, 0.0), (-depth / 2 + 0.04, y + 0.02, clearance + 0.01)))
    return [_obj(name, ObjectClass.OTHER, parts, _place(center, yaw))]


def floor_lamp(center: np.ndarray | tuple[float, float], *, height: float = 1.6, pole_radius: float = 0.015,
               base_radius: float = 0.15, name: str = "floor_lamp") -> list[SceneObject]:
    """A standard lamp: a flat round base, a thin pole and a shade on top (class OTHER)."""
    _positive(height=height, pole_radius=pole_radius, base_radius=base_radius)
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    parts = [g.cylinder(p0, p0 + [0.0, 0.0, 0.03], base_radius, segments=14),
             g.cylinder(p0 + [0.0, 0.0, 0.02], p0 + [0.0, 0.0, height - 0.25], pole_radius, segments=8),
             g.frustum(p0 + [0.0, 0.0, height - 0.27], p0 + [0.0, 0.0, height], 0.2, 0.13, segments=14)]
    return [SceneObject(name, ObjectClass.OTHER, Mesh.concatenate(parts))]


# ----------------------------------------------------------------------------- plants, structure


def _blob(center: np.ndarray, radii: np.ndarray, rng: np.random.Generator, roughness: float) -> Mesh:
    """An ellipsoid whose surface is pushed in and out by smooth random lobes: foliage."""
    m = g.ellipsoid(center, radii, segments=14, rings=8)
    d = m.vertices - center
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    scale = np.ones(len(u))
    for _ in range(5):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        scale += roughness * rng.uniform(-1, 1) * np.exp(3.0 * (u @ k - 1.0))
    scale += 0.3 * roughness * rng.uniform(-1, 1, len(u))
    return Mesh(center + d * np.clip(scale, 0.5, 1.6)[:, None], m.triangles)


def plant(center: np.ndarray | tuple[float, float], rng: np.random.Generator, *, height: float = 1.2,
          pot_radius: float = 0.16, pot_height: float = 0.3, foliage_radius: float = 0.3,
          name: str = "plant") -> list[SceneObject]:
    """A potted plant: pot, stem and one or more foliage blobs; tall ones (1.5-1.9 m) are person-sized."""
    _positive(height=height, pot_radius=pot_radius, pot_height=pot_height, foliage_radius=foliage_radius)
    if height < pot_height + foliage_radius:
        raise InputError(f"plant: height {height} must exceed pot_height + foliage_radius")
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    parts = [g.frustum(p0, p0 + [0.0, 0.0, pot_height], 0.75 * pot_radius, pot_radius, segments=14)]
    top = p0 + [0.0, 0.0, height - foliage_radius]
    parts.append(g.cylinder(p0 + [0.0, 0.0, pot_height - 0.02], top, 0.015, segments=6))
    n_blobs = 1 if height < 1.0 else int(rng.integers(1, 4))
    for k in range(n_blobs):
        z = height - foliage_radius * (1.0 + 1.3 * k)
        if z - foliage_radius * 0.7 < pot_height:
            break
        off = np.append(rng.normal(0.0, 0.08, 2), 0.0) if k else np.zeros(3)
        r = foliage_radius * rng.uniform(0.8, 1.1)
        parts.append(_blob(p0 + [0.0, 0.0, z] + off, np.array([r, r * rng.uniform(0.8, 1.0), r * 0.9]), rng, 0.25))
    return [SceneObject(name, ObjectClass.PLANT, Mesh.concatenate(parts))]


def tree(center: np.ndarray | tuple[float, float], rng: np.random.Generator, *, height: float = 5.0,
         trunk_radius: float = 0.15, crown_radius: float = 1.5, name: str = "tree") -> list[SceneObject]:
    """A tree: a slightly tapered trunk and a crown starting above 2.2 m (class PLANT)."""
    _positive(height=height, trunk_radius=trunk_radius, crown_radius=crown_radius)
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    crown_z = max(height - crown_radius, 2.2 + 0.8 * crown_radius)
    parts = [g.frustum(p0, p0 + [0.0, 0.0, crown_z], trunk_radius * 1.15, trunk_radius * 0.7, segments=12),
             _blob(p0 + [0.0, 0.0, crown_z + 0.3 * crown_radius], np.full(3, crown_radius) * [1.0, 1.0, 0.8], rng, 0.2)]
    return [SceneObject(name, ObjectClass.PLANT, Mesh.concatenate(parts))]


def pillar(center: np.ndarray | tuple[float, float], *, size: float = 0.4, height: float = 2.6, round_: bool = False,
           name: str = "pillar") -> list[SceneObject]:
    """A floor-to-ceiling pillar: square of side ``size`` or round of diameter ``size``."""
    _positive(size=size, height=height)
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    if round_:
        mesh = g.cylinder(p0, p0 + [0.0, 0.0, height], size / 2, segments=20)
    else:
        mesh = g.box(p0 - [size / 2, size / 2, 0.0], p0 + [size / 2, size / 2, height])
    return [SceneObject(name, ObjectClass.PILLAR, mesh)]


def lamp_post(center: np.ndarray | tuple[float, float], *, height: float = 4.0, radius: float = 0.07,
              name: str = "lamp_post") -> list[SceneObject]:
    """A street lamp: a thin pole on a wider foot, a lamp head (class PILLAR)."""
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    parts = [g.cylinder(p0, p0 + [0.0, 0.0, 0.5], radius * 1.6, segments=12),
             g.frustum(p0 + [0.0, 0.0, 0.5], p0 + [0.0, 0.0, height], radius, radius * 0.7, segments=10),
             g.box(p0 + [-0.1, -0.25, height], p0 + [0.1, 0.25, height + 0.12])]
    return [SceneObject(name, ObjectClass.PILLAR, Mesh.concatenate(parts))]


def bollard(center: np.ndarray | tuple[float, float], *, radius: float = 0.1, height: float = 0.9,
            name: str = "bollard") -> list[SceneObject]:
    """A street bollard, leg-sized at laser height (class PILLAR)."""
    c = np.asarray(center, dtype=np.float64)
    p0 = np.array([c[0], c[1], 0.0])
    parts = [g.cylinder(p0, p0 + [0.0, 0.0, height - 0.05], radius, segments=14),
             g.frustum(p0 + [0.0, 0.0, height - 0.05], p0 + [0.0, 0.0, height], radius, radius * 0.6, segments=14)]
    return [SceneObject(name, ObjectClass.PILLAR, Mesh.concatenate(parts))]


def door_frame(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 0.9, height: float = 2.05,
               depth: float = 0.16, jamb: float = 0.06, leaf_angle: float | None = None,
               name: str = "door") -> list[SceneObject]:
    """A door frame across the local y axis (the opening is ``width`` wide, passage along x).

    ``leaf_angle`` (rad) sets a door leaf hinged on the -y jamb: 0 is closed, larger opens it into +x;
    None leaves no leaf.
    """
    _positive(width=width, height=height, depth=depth, jamb=jamb)
    w2 = width / 2
    parts = [_box((-depth / 2, -w2 - jamb, 0.0), (depth / 2, -w2, height + jamb)),
             _box((-depth / 2, w2, 0.0), (depth / 2, w2 + jamb, height + jamb)),
             _box((-depth / 2, -w2, height), (depth / 2, w2, height + jamb))]
    if leaf_angle is not None:
        # hinged at the -y jamb in the middle of the frame: 0 closes the opening, pi/2 stands it against the jamb
        leaf = _box((-0.02, 0.005, 0.01), (0.02, width - 0.005, height - 0.01))
        hinge = g.transform(g.rot_z(-leaf_angle), (0.0, -w2, 0.0))
        parts.append(leaf.transformed(hinge))
    return [_obj(name, ObjectClass.DOOR_FRAME, parts, _place(center, yaw))]


def coat_stand(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, height: float = 1.8, coat: bool = False,
               hat: bool = False, name: str = "coat_stand") -> list[SceneObject]:
    """A coat stand: tripod foot, a 4-5 cm pole, hooks at the top; optionally a long coat (and a hat) hung on it.

    A coat on a stand is the classic person-like false positive: about
    shoulder-wide, 1.0-1.1 m long, hanging from 1.7 m. It is its own object
    ``name/coat`` of class COAT_STAND.
    """
    _positive(height=height)
    parts = []
    for k in range(3):
        a = 2 * np.pi * k / 3
        parts.append(g.capsule(np.array([0.0, 0.0, 0.12]), np.array([0.28 * np.cos(a), 0.28 * np.sin(a), 0.02]), 0.018,
                               segments=6, cap_rings=1))
    parts.append(g.cylinder(np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, height]), 0.022, segments=10))
    parts.append(g.sphere(np.array([0.0, 0.0, height]), 0.035, segments=8, rings=4))
    for k in range(6):
        a = 2 * np.pi * k / 6
        z = height - (0.08 if k % 2 else 0.2)
        parts.append(g.capsule(np.array([0.0, 0.0, z]), np.array([0.14 * np.cos(a), 0.14 * np.sin(a), z + 0.08]), 0.01,
                               segments=6, cap_rings=1))
    pose = _place(center, yaw)
    out = [_obj(name, ObjectClass.COAT_STAND, parts, pose)]
    if coat:
        top = height - 0.12
        cparts = [
            g.superellipsoid(np.array([0.12, 0.0, top - 0.08]), (0.1, 0.21, 0.09), exponent=0.6, segments=14, rings=5),
            g.elliptic_frustum(np.array([0.12, 0.0, top - 0.1]), np.array([0.12, 0.0, top - 1.05]), (0.21, 0.1),
                               (0.26, 0.13), np.array([0.0, 1.0, 0.0]), segments=16),
        ]
        for sy in (-1, 1):
            cparts.append(g.capsule(np.array([0.12, sy * 0.2, top - 0.12]), np.array([0.14, sy * 0.23, top - 0.65]),
                                    0.055, 0.045, segments=8, cap_rings=2))
        out.append(_obj(f"{name}/coat", ObjectClass.COAT_STAND, cparts, pose))
    if hat:
        out.append(_obj(f"{name}/hat", ObjectClass.COAT_STAND,
                        [g.ellipsoid(np.array([-0.1, 0.0, height - 0.02]), (0.13, 0.12, 0.07), segments=12, rings=5)],
                        pose))
    return out


def whiteboard(center: np.ndarray | tuple[float, float], yaw: float = 0.0, *, width: float = 1.5,
               name: str = "whiteboard") -> list[SceneObject]:
    """A mobile whiteboard (class OTHER): two wheeled feet, two posts, a board from 0.9 to 2.0 m facing +x."""
    _positive(width=width)
    w2 = width / 2
    parts = []
    for sy in (-1, 1):
        y = sy * (w2 + 0.03)
        parts.append(_box((-0.3, y - 0.025, 0.05), (0.3, y + 0.025, 0.09)))
        for x in (-0.27, 0.27):
            parts.append(g.sphere(np.array([x, y, 0.028]), 0.028, segments=8, rings=4))
        parts.append(_box((-0.02, y - 0.02, 0.09), (0.02, y + 0.02, 1.9)))
    parts.append(_box((-0.015, -w2, 0.85), (0.015, w2, 1.85)))
    return [_obj(name, ObjectClass.OTHER, parts, _place(center, yaw))]
