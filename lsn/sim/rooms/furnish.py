"""Furnishing per room kind: desk sets, dining sets, sofas, single pieces, and small floor clutter.

Each ``_furnish_<kind>`` fills a :class:`~lsn.sim.rooms.layout._Layout` with the units of
its room kind, drawing sizes from realistic ranges; :func:`_add_clutter` scatters the small
floor items of :data:`CLUTTER_KINDS` last, around people and a robot's route.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from lsn.errors import InputError
from lsn.sim import furniture as fu
from lsn.sim import geometry as g
from lsn.sim.rooms.layout import _YAWS16, Builder, _free_sampler, _Layout, _only, _rot2, _try_place, _wall_sampler
from lsn.sim.scene import Mesh, ObjectClass, SceneObject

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

