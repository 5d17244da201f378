"""A furnished flat of five rooms with a robot viewpoint per room, and a drive through it (issue 3)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lsn.errors import InputError
from lsn.sim import furniture as fu
from lsn.sim.rooms.furnish import (
    _add_clutter,
    _furnish_bedroom,
    _furnish_kitchen,
    _furnish_living_room,
    _furnish_office,
    _simple,
)
from lsn.sim.rooms.layout import _Door, _floor_ceiling, _Layout, _room_shell, _wall_boxes
from lsn.sim.rooms.populate import _crowd_rects, _populate
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject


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
