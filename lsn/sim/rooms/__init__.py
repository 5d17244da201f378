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

The package, in the order a scene is built: :mod:`~lsn.sim.rooms.layout` (one room's
free floor, placement samplers, walls and doors), :mod:`~lsn.sim.rooms.furnish`
(furniture per room kind, floor clutter), :mod:`~lsn.sim.rooms.populate` (people on
the floor and on seats), :mod:`~lsn.sim.rooms.scene` (:func:`make_scene`),
:mod:`~lsn.sim.rooms.apartment` (:func:`make_apartment`, :func:`apartment_route`).
The occluders :func:`cupboard_between` and :func:`add_person_behind_cupboard` live in
:mod:`lsn.sim.occlusion`; they are importable from here as before.
"""

from __future__ import annotations

import importlib
from typing import Any

from lsn.sim.rooms.apartment import apartment_route, make_apartment
from lsn.sim.rooms.furnish import CLUTTER_KINDS
from lsn.sim.rooms.layout import unit_footprints
from lsn.sim.rooms.populate import default_pose_weights
from lsn.sim.rooms.scene import ROOM_KINDS, SCENE_KINDS, make_scene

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

# imported on first use: lsn.sim.occlusion ray casts (Open3D), which building a room does not need
_OCCLUSION = ("add_person_behind_cupboard", "cupboard_between")


def __getattr__(name: str) -> Any:
    if name not in _OCCLUSION:
        raise AttributeError(f"module 'lsn.sim.rooms' has no attribute {name!r}")
    value = getattr(importlib.import_module("lsn.sim.occlusion"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_OCCLUSION))
