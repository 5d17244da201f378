"""One seeded random room of a kind: :func:`make_scene`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lsn.errors import InputError
from lsn.sim.rooms.furnish import _FURNISH, _add_clutter
from lsn.sim.rooms.layout import _floor_ceiling, _Layout, _room_shell
from lsn.sim.rooms.populate import _crowd_rects, _draw_poses, _populate
from lsn.sim.scene import Scene, SceneObject

ROOM_KINDS = ("office", "laboratory", "corridor", "living_room", "entrance", "outdoor")
"""Kinds of room :func:`make_scene` builds."""

SCENE_KINDS = ROOM_KINDS + tuple(f"{k}_empty" for k in ROOM_KINDS)
"""Every kind :func:`make_scene` accepts: a room kind, or the same with ``_empty`` (no people)."""

_ROOM_SIZES = {  # interior (x, y) ranges and ceiling height range
    "office": ((4.0, 7.0), (3.5, 6.0), (2.6, 3.0)),
    "laboratory": ((6.0, 10.0), (5.0, 8.0), (2.8, 3.3)),
    "corridor": ((10.0, 25.0), (1.8, 3.0), (2.5, 3.0)),
    "living_room": ((4.0, 6.5), (3.5, 6.0), (2.4, 2.8)),
    "entrance": ((8.0, 14.0), (6.0, 12.0), (3.0, 4.5)),
    "outdoor": ((14.0, 24.0), (14.0, 24.0), (3.0, 3.0)),
}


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
