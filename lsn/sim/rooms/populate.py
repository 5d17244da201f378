"""People in furnished rooms: poses drawn per room kind, people on the free floor, groups, sitters on seats.

:func:`_populate` places seated people first (on the free seats of the rooms, or on a
chair brought for them), then groups and single people on the floor free of furniture,
of each other and of a robot's route.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lsn.errors import InputError
from lsn.sim.furniture import footprint, footprint_overlaps
from lsn.sim.people import (
    POSES,
    SITTING_ARMS,
    BodyShape,
    make_person,
    move_person,
    place_group,
    random_pose_kwargs,
    sample_body,
)
from lsn.sim.rooms.furnish import _simple
from lsn.sim.rooms.layout import _Layout
from lsn.sim.scene import PersonTruth, Scene, SceneObject

log = logging.getLogger(__name__)

_INDOOR_WEIGHTS = {"standing": 0.30, "walking": 0.20, "running": 0.04, "sitting": 0.30, "bending": 0.06,
                   "crouching": 0.04, "carrying": 0.06}
_PASSAGE_WEIGHTS = {"standing": 0.25, "walking": 0.42, "running": 0.10, "sitting": 0.08, "bending": 0.03,
                    "crouching": 0.02, "carrying": 0.10}
_OUTDOOR_WEIGHTS = {"standing": 0.25, "walking": 0.38, "running": 0.15, "sitting": 0.10, "bending": 0.03,
                    "crouching": 0.03, "carrying": 0.06}


def default_pose_weights(kind: str) -> dict[str, float]:
    """Probabilities of the poses of people drawn for a room kind (corridors and entrances: mostly walking)."""
    kind = kind.removesuffix("_empty")
    if kind in ("corridor", "entrance"):
        return dict(_PASSAGE_WEIGHTS)
    if kind == "outdoor":
        return dict(_OUTDOOR_WEIGHTS)
    return dict(_INDOOR_WEIGHTS)


@dataclass
class _Crowd:
    objects: list[SceneObject] = field(default_factory=list)
    truths: list[PersonTruth] = field(default_factory=list)
    rects: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


def _try_floor_person(layouts: list[_Layout], crowd: _Crowd, rng: np.random.Generator, pid: int, shape: BodyShape,
                      pose: str, tries: int = 150) -> bool:
    areas = np.array([lay.area() for lay in layouts])
    kw = random_pose_kwargs(pose, rng)
    objs0, truth0 = make_person(pid, shape, pose, (0.0, 0.0), 0.0, **kw)
    for _ in range(tries):
        lay = layouts[int(rng.choice(len(layouts), p=areas / areas.sum()))]
        xy = rng.uniform(lay.lo + 0.3, lay.hi - 0.3)
        objs, truth = move_person(objs0, truth0, xy, float(rng.uniform(-np.pi, np.pi)))
        lo, hi = footprint(objs)
        if np.any(lo < lay.lo) or np.any(hi > lay.hi):
            continue
        if (footprint_overlaps(lo, hi, lay.units, 0.05) or footprint_overlaps(lo, hi, crowd.rects, 0.1)
                or footprint_overlaps(lo, hi, lay.no_people, 0.05)):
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
            kw = random_pose_kwargs(pose, rng)
            if pose == "standing":
                kw["arms"] = "down"  # crossed, raised or akimbo arms would reach into a close neighbour
            objs, truth = make_person(pid, shape, pose, xy, yaw, **kw)
            lo, hi = footprint(objs)
            if (np.any(lo < lay.lo) or np.any(hi > lay.hi) or footprint_overlaps(lo, hi, lay.units, 0.05)
                    or footprint_overlaps(lo, hi, crowd.rects, 0.1)
                    or footprint_overlaps(lo, hi, lay.no_people, 0.05)):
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
        lo, hi = footprint(objs)
        others = [r for j, r in enumerate(lay.units) if j != unit]
        if (footprint_overlaps(lo, hi, crowd.rects, 0.05) or footprint_overlaps(lo, hi, others, 0.0)
                or footprint_overlaps(lo, hi, lay.no_people, 0.0)
                or np.any(lo < lay.lo) or np.any(hi > lay.hi)):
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


def _crowd_rects(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """Floor footprint of every person of a scene, 0.3 m wider on each side (room to stand and walk)."""
    out = []
    for p in scene.people:
        out.append((np.asarray(p.box_min[:2]) - 0.3, np.asarray(p.box_max[:2]) + 0.3))
    return out
