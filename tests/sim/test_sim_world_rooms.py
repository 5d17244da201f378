"""Random scenes: seeded, classes right, furniture disjoint, people on free floor or on seats."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import (
    ROOM_KINDS,
    SCENE_KINDS,
    add_person_behind_cupboard,
    cupboard_between,
    make_apartment,
    make_scene,
    unit_footprints,
)
from lsn.sim.scene import ObjectClass as C
from lsn.sim.scene import Scene

SEEDS = (0, 1, 2)


def _disjoint(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], margin: float = 0.0) -> bool:
    return bool(np.any(a[0] >= b[1] + margin) or np.any(a[1] <= b[0] - margin))


def _same(a: Scene, b: Scene) -> bool:
    if [o.name for o in a.objects] != [o.name for o in b.objects]:
        return False
    if any(x.cls != y.cls or not np.array_equal(x.mesh.vertices, y.mesh.vertices) for x, y in zip(a.objects, b.objects)):
        return False
    return [(p.pose, p.height, tuple(p.position)) for p in a.people] == [(p.pose, p.height, tuple(p.position))
                                                                          for p in b.people]


@pytest.fixture(scope="module")
def scenes() -> dict[tuple[str, int], Scene]:
    return {(k, s): make_scene(k, np.random.default_rng(s), n_people=4) for k in ROOM_KINDS for s in SEEDS}


def test_same_seed_same_scene_different_seed_different() -> None:
    for kind in ("office", "entrance"):
        a = make_scene(kind, np.random.default_rng(42))
        b = make_scene(kind, np.random.default_rng(42))
        c = make_scene(kind, np.random.default_rng(43))
        assert _same(a, b)
        assert not _same(a, c)


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_structure_and_classes(scenes, kind: str) -> None:
    for seed in SEEDS:
        scene = scenes[(kind, seed)]
        assert scene.kind == kind
        floor = [o for o in scene.objects if o.cls == C.FLOOR]
        assert len(floor) == 1 and floor[0].mesh.vertices[:, 2].max() == 0.0
        walls = [o for o in scene.objects if o.cls == C.WALL]
        ceiling = [o for o in scene.objects if o.cls == C.CEILING]
        if kind == "outdoor":
            assert not walls and not ceiling
        else:
            assert walls and len(ceiling) == 1
            assert ceiling[0].mesh.vertices[:, 2].min() == pytest.approx(scene.bounds_max[2])
            assert any(o.cls == C.DOOR_FRAME for o in scene.objects)
        assert np.all(scene.bounds_max > scene.bounds_min)
        for o in scene.objects:
            assert g.is_closed(o.mesh), o.name
            assert (o.cls == C.PERSON) == (o.person_id >= 0), o.name
        ids = sorted(p.person_id for p in scene.people)
        assert ids == list(range(len(ids)))
        body_ids = sorted(o.person_id for o in scene.objects if o.cls == C.PERSON)
        assert body_ids == ids
        n_furniture = len(unit_footprints(scene))
        assert n_furniture >= 3, (kind, seed)


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_furniture_units_disjoint_and_inside(scenes, kind: str) -> None:
    for seed in SEEDS:
        scene = scenes[(kind, seed)]
        units = list(unit_footprints(scene).items())
        lo_b, hi_b = scene.bounds_min[:2], scene.bounds_max[:2]
        for i, (name, fp) in enumerate(units):
            assert np.all(fp[0] >= lo_b - 1e-9) and np.all(fp[1] <= hi_b + 1e-9), name
            for other, fq in units[i + 1:]:
                assert _disjoint(fp, fq), (kind, seed, name, other)


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_people_on_free_floor_or_seated(scenes, kind: str) -> None:
    for seed in SEEDS:
        scene = scenes[(kind, seed)]
        assert len(scene.people) == 4, (kind, seed)
        units = unit_footprints(scene)
        bodies = {o.person_id: o for o in scene.objects if o.cls == C.PERSON}
        for p in scene.people:
            v = bodies[p.person_id].mesh.vertices
            np.testing.assert_allclose(p.box_min, v.min(axis=0))
            assert np.all(v[:, :2] >= scene.bounds_min[:2] - 1e-9) and np.all(v[:, :2] <= scene.bounds_max[:2] + 1e-9)
            assert v[:, 2].min() >= -1e-9  # nobody's feet below the floor
            if p.pose == "sitting":
                # sits on something of a unit: the hip point lies inside a seating unit's footprint
                assert any(np.all(p.position[:2] > lo) and np.all(p.position[:2] < hi) for lo, hi in units.values())
                assert 0.7 * p.standing_height < p.height < p.standing_height - 0.05  # lab stools are high
            else:
                assert v[:, 2].min() == pytest.approx(0.0, abs=0.06)  # on the floor (runners may be in flight)
                fp = (v[:, :2].min(axis=0), v[:, :2].max(axis=0))
                for name, fq in units.items():
                    assert _disjoint(fp, fq), (kind, seed, p.person_id, p.pose, name)


def test_empty_kinds_have_no_people() -> None:
    for kind in SCENE_KINDS:
        if not kind.endswith("_empty"):
            continue
        scene = make_scene(kind, np.random.default_rng(5))
        assert scene.kind == kind and scene.people == []
        assert not any(o.cls in (C.PERSON, C.CARRIED) for o in scene.objects)
        assert len(unit_footprints(scene)) >= 3
    with pytest.raises(InputError, match="no people"):
        make_scene("office_empty", np.random.default_rng(0), n_people=2)


def test_requested_poses_and_seats() -> None:
    poses = ["sitting", "sitting", "standing", "walking", "carrying"]
    scene = make_scene("office", np.random.default_rng(3), poses=poses)
    assert sorted(p.pose for p in scene.people) == sorted(poses)
    carried = [o for o in scene.objects if o.cls == C.CARRIED]
    assert len(carried) >= 1
    sitters = [p for p in scene.people if p.pose == "sitting"]
    chairs = [o for o in scene.objects if o.cls in (C.CHAIR, C.SOFA)]
    for p in sitters:
        # the seat surface lies under the sitter's hips
        near = [o for o in chairs if np.all(np.abs(o.mesh.vertices[:, :2].mean(axis=0) - p.position[:2]) < 0.35)]
        assert near, p


def test_every_sitter_has_a_seat_in_the_scene() -> None:
    # more sitters than the room has seats: chairs are brought for them, and they are in the scene
    for seed in range(3):
        scene = make_scene("corridor", np.random.default_rng(seed), poses=["sitting"] * 5)
        seats = [o for o in scene.objects if o.cls in (C.CHAIR, C.SOFA)]
        assert len(scene.people) == 5
        for p in scene.people:
            under = [o for o in seats if np.all(o.mesh.vertices[:, :2].min(0) < p.position[:2])
                     and np.all(o.mesh.vertices[:, :2].max(0) > p.position[:2])]
            assert under, (seed, p.person_id)
            top = max(o.mesh.vertices[:, 2].max() for o in under)
            assert top > 0.4


def test_groups_stand_close() -> None:
    for seed in range(3):
        scene = make_scene("entrance", np.random.default_rng(seed), poses=["standing"] * 2, group_probability=1.0)
        a, b = (p.position[:2] for p in scene.people)
        assert 0.4 - 1e-9 <= np.linalg.norm(a - b) <= 0.6 + 1e-9
        scene = make_scene("outdoor", np.random.default_rng(seed), poses=["walking"] * 4, group_probability=1.0)
        xy = np.array([p.position[:2] for p in scene.people])
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        assert np.sum((d.min(axis=1) >= 0.4 - 1e-9) & (d.min(axis=1) <= 0.6 + 1e-9)) >= 2


def test_clutter_is_added_last_on_free_floor() -> None:
    """Floor clutter comes on top of the same furniture and people, clear of both; 0 turns it off."""
    kinds: set[str] = set()
    for kind in ("office", "corridor", "laboratory"):
        plain = make_scene(kind, np.random.default_rng(11), n_people=3, clutter=0.0)
        full = make_scene(kind, np.random.default_rng(11), n_people=3)
        clutter = [o for o in full.objects if "_clutter_" in o.name.split("/")[0]]
        rest = Scene(full.kind, [o for o in full.objects if o not in clutter], full.people, full.bounds_min,
                     full.bounds_max)
        assert _same(plain, rest), kind
        assert not any("_clutter_" in o.name for o in plain.objects)
        # a few items per 10 m^2, each small: what a laser at 0.25 m sees as leg-sized clusters
        area = float(np.prod(full.bounds_max[:2] - full.bounds_min[:2]))
        units = unit_footprints(full)
        items = {k: fp for k, fp in units.items() if "_clutter_" in k}
        assert len(items) >= 0.1 * area, (kind, len(items), area)
        assert all(np.all(fp[1] - fp[0] < 1.5) for fp in items.values())
        kinds |= {k.split("_clutter_")[1] for k in items}
        for p in full.people:
            if p.pose == "sitting":
                continue
            for name, fp in items.items():
                assert _disjoint((p.box_min[:2], p.box_max[:2]), fp, 0.05), (kind, name)
    assert kinds >= {"chair", "stool", "bin", "bag", "box"}
    with pytest.raises(InputError, match="clutter"):
        make_scene("office", np.random.default_rng(0), clutter=-1.0)


def test_bad_kind() -> None:
    with pytest.raises(InputError, match="kind"):
        make_scene("castle", np.random.default_rng(0))
    with pytest.raises(InputError, match="poses"):
        make_scene("office", np.random.default_rng(0), poses=["dancing"])


def test_apartment() -> None:
    scene, views = make_apartment(np.random.default_rng(7), n_people=5, n_sitting=2)
    assert scene.kind == "apartment"
    assert set(views) == {"living_room", "kitchen", "hall", "bedroom", "study"}
    assert len(scene.people) == 5
    assert sum(p.pose == "sitting" for p in scene.people) == 2
    units = unit_footprints(scene)
    names = list(units)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert _disjoint(units[a], units[b]), (a, b)
    # walls are unions of slabs (door openings between): a view 0.3 m or more from every wall
    # surface lies in no slab thinner than 0.6 m (measured 0.67-0.83 m)
    walls = RayCaster([o for o in scene.objects if o.cls == C.WALL])
    for name, (x, y, yaw) in views.items():
        assert scene.bounds_min[0] < x < scene.bounds_max[0] and scene.bounds_min[1] < y < scene.bounds_max[1]
        for fp in units.values():
            assert not (np.all([x, y] > fp[0] - 0.2) and np.all([x, y] < fp[1] + 0.2)), name
        assert walls.distance(np.array([[x, y, 1.0]]))[0] > 0.3, name
        assert np.isfinite(yaw)
    assert len({round(v[0], 3) for v in views.values()}) >= 3


def test_cupboard_between_sits_between_without_touching() -> None:
    scene = make_scene("laboratory", np.random.default_rng(2), poses=["standing"])
    person = scene.people[0]
    sensor = person.position[:2] + np.array([3.0, 1.0])
    occ = cupboard_between(person, sensor, height=0.8)
    assert len(occ) == 1 and occ[0].cls == C.OCCLUDER
    v = occ[0].mesh.vertices
    assert v[:, 2].max() == pytest.approx(0.8)
    centre = v[:, :2].mean(axis=0)
    u = (sensor - person.position[:2]) / np.linalg.norm(sensor - person.position[:2])
    off = centre - person.position[:2]
    assert abs(off[0] * u[1] - off[1] * u[0]) < 0.05  # on the line of sight
    assert 0.3 < off @ u < 1.0
    body = [o for o in scene.objects if o.person_id == person.person_id][0].mesh.vertices
    # all of it between the body's front and the sensor along the line of sight (measured 0.37-0.85 m
    # from the person, the body reaching 0.25 m towards the sensor)
    along = (v[:, :2] - person.position[:2]) @ u
    body_front = ((body[:, :2] - person.position[:2]) @ u).max()
    assert body_front < along.min() and along.max() < np.linalg.norm(sensor - person.position[:2])
    # no body vertex inside the cupboard's oriented box
    local = (body[:, :2] - centre) @ np.array([[u[0], -u[1]], [u[1], u[0]]])
    inside = (np.abs(local[:, 0]) < 0.225) & (np.abs(local[:, 1]) < 0.5) & (body[:, 2] < 0.8)
    assert not inside.any()


def test_add_person_behind_cupboard() -> None:
    scene = make_scene("office_empty", np.random.default_rng(4), size=(7.0, 6.0))
    sensor = np.array([0.5, 3.0])
    truth = add_person_behind_cupboard(scene, np.random.default_rng(0), 0, sensor, 0.0, distance=(2.0, 4.0))
    assert scene.people == [truth]
    r = np.linalg.norm(truth.position[:2] - sensor)
    assert 2.0 <= r <= 4.0
    bearing = np.arctan2(*(truth.position[:2] - sensor)[::-1])
    assert abs(bearing) <= np.radians(25) + 1e-9
    occ = [o for o in scene.objects if o.cls == C.OCCLUDER]
    assert len(occ) == 1 and occ[0].mesh.vertices[:, 2].max() == pytest.approx(0.8)
    centre = occ[0].mesh.vertices[:, :2].mean(axis=0)
    assert np.linalg.norm(centre - sensor) < r
