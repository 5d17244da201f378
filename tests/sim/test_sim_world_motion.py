"""People and sensors in time: paths, gait advancing with distance, entering and leaving, sensor paths."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.motion import (
    PeopleTrack,
    SensorPath,
    Stander,
    Walker,
    crossing_walkers,
    free_floor_obstacles,
    random_path,
    random_walkers,
)
from lsn.sim.people import BodyShape, make_person, stride_length
from lsn.sim.rooms import apartment_route, make_apartment, make_scene
from lsn.sim.scene import ObjectClass as C

SHAPE = BodyShape(height=1.75)


def test_walker_moves_along_the_path_at_its_speed() -> None:
    w = Walker(0, SHAPE, np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]]), speed=1.0, start_time=2.0)
    assert w.length == pytest.approx(7.0) and w.end_time == pytest.approx(9.0)
    assert not w.state(1.9)[0]
    present, pos, yaw, _ = w.state(3.0)
    assert present and np.allclose(pos, [1.0, 0.0]) and yaw == pytest.approx(0.0)
    present, pos, yaw, _ = w.state(7.0)
    assert np.allclose(pos, [4.0, 1.0]) and yaw == pytest.approx(np.pi / 2)
    # the heading turns smoothly through the corner (at t = 6): halfway there, no jumps on the way
    assert w.state(6.0)[2] == pytest.approx(np.pi / 4)
    yaws = np.array([w.state(t)[2] for t in np.linspace(2.0, 8.9, 300)])
    assert np.abs(np.diff(yaws)).max() < 0.06
    assert not w.state(9.1)[0]  # left
    stay = Walker(0, SHAPE, w.waypoints, speed=1.0, end="stay")
    present, pos, yaw, phase = stay.state(100.0)
    assert present and np.allclose(pos, [4.0, 3.0]) and np.isnan(phase)


def test_gait_phase_advances_with_distance() -> None:
    w = Walker(0, SHAPE, np.array([[0.0, 0.0], [20.0, 0.0]]), speed=1.35)
    stride = stride_length(SHAPE, "walking") * w.gait_amplitude
    t_stride = stride / w.speed
    p0 = w.state(1.0)[3]
    assert w.state(1.0 + t_stride)[3] == pytest.approx(p0, abs=1e-9)
    assert w.state(1.0 + t_stride / 2)[3] == pytest.approx((p0 + 0.5) % 1.0, abs=1e-9)
    # a faster walker covers the same stride in less time but with longer strides
    fast = Walker(0, SHAPE, w.waypoints, speed=1.8)
    assert fast.gait_amplitude > w.gait_amplitude
    run = Walker(0, SHAPE, w.waypoints, speed=3.0, pose="running")
    assert stride_length(SHAPE, "running") * run.gait_amplitude > 1.5 * stride


def test_track_gives_people_in_their_windows() -> None:
    walker = Walker(0, SHAPE, np.array([[0.0, 0.0], [3.0, 0.0]]), speed=1.0, start_time=1.0)
    stander = Stander(1, BodyShape(1.6), (2.0, 2.0), 0.5, arms="crossed", start_time=0.0, end_time=10.0, sway=0.1)
    sitter = Stander(2, SHAPE, (0.0, 3.0), 0.0, pose="sitting", seat_height=0.45)
    track = PeopleTrack([walker, stander, sitter])
    objs, truths = track.at(0.5)
    assert [p.person_id for p in truths] == [1, 2]
    objs, truths = track.at(2.0)
    assert [p.person_id for p in truths] == [0, 1, 2]
    assert [p.pose for p in truths] == ["walking", "standing", "sitting"]
    assert np.allclose(truths[0].position, [1.0, 0.0, 0.0])
    assert {o.person_id for o in objs if o.cls == C.PERSON} == {0, 1, 2}
    # the walking body matches make_person at that phase
    _, pos, yaw, phase = walker.state(2.0)
    ref, _ = make_person(0, SHAPE, "walking", pos, yaw, phase=phase, gait_amplitude=walker.gait_amplitude)
    np.testing.assert_allclose([o for o in objs if o.person_id == 0][0].mesh.vertices, ref[0].mesh.vertices)
    # legs move between frames; the stander sways a little
    v1 = track.at(2.0)[0][0].mesh.vertices - [1.0, 0.0, 0.0]
    v2 = track.at(2.3)[0][0].mesh.vertices - [1.3, 0.0, 0.0]
    assert np.abs(v1 - v2).max() > 0.05
    assert track.at(0.0)[1][0].yaw != track.at(1.0)[1][0].yaw
    assert track.time_span == (0.0, 10.0)


def test_scene_at_adds_people_to_a_static_scene() -> None:
    base = make_scene("corridor_empty", np.random.default_rng(0))
    walkers = random_walkers(np.random.default_rng(1), base, 2, pose="running")
    track = PeopleTrack(walkers)
    s = track.scene_at(base, 1.0)
    assert len(s.people) == 2 and len(base.people) == 0
    assert len(s.objects) == len(base.objects) + 2
    with pytest.raises(InputError, match="unique"):
        PeopleTrack([walkers[0], walkers[0]])


def test_random_path_avoids_furniture() -> None:
    scene = make_scene("office_empty", np.random.default_rng(3))
    rects = free_floor_obstacles(scene)
    assert len(rects) >= 5
    path = random_path(np.random.default_rng(0), scene, 6, clearance=0.35)
    assert path.shape == (6, 2)
    for a, b in zip(path[:-1], path[1:]):
        assert np.linalg.norm(b - a) >= 1.0
        pts = a + np.linspace(0, 1, 50)[:, None] * (b - a)
        for lo, hi in rects:
            assert not np.any(np.all((pts > lo - 0.3) & (pts < hi + 0.3), axis=1))
    assert np.all(path >= scene.bounds_min[:2]) and np.all(path <= scene.bounds_max[:2])


def test_walkers_on_random_paths_stay_off_furniture() -> None:
    scene = make_scene("laboratory_empty", np.random.default_rng(5))
    track = PeopleTrack(random_walkers(np.random.default_rng(2), scene, 3))
    rects = free_floor_obstacles(scene)
    for t in np.linspace(0.0, 8.0, 9):
        for p in track.at(t)[1]:
            for lo, hi in rects:
                assert not (np.all(p.position[:2] > lo - 0.2) and np.all(p.position[:2] < hi + 0.2))


def test_crossing_walkers_enter_and_leave() -> None:
    lo, hi = np.array([0.0, 0.0]), np.array([6.0, 4.0])
    walkers = crossing_walkers(np.random.default_rng(4), lo, hi, 8, time_range=(0.0, 5.0), group_probability=0.5)
    assert len(walkers) == 8 and [w.person_id for w in walkers] == list(range(8))
    for w in walkers:
        start, end = w.waypoints[0], w.waypoints[-1]
        for p in (start, end):  # on the boundary 1 m outside the area
            outside = np.maximum(lo - p, p - hi)
            assert outside.max() == pytest.approx(1.0, abs=0.61)
        inside = w.waypoints[1]
        assert np.all(inside > lo) and np.all(inside < hi)
        assert not w.state(w.start_time - 0.1)[0] and not w.state(w.end_time + 0.1)[0]
    # companions start together, side by side 0.5-0.6 m from their nearest neighbour
    groups: dict[float, list[Walker]] = {}
    for w in walkers:
        groups.setdefault(w.start_time, []).append(w)
    assert any(len(m) > 1 for m in groups.values())
    for t0, members in groups.items():
        if len(members) == 1:
            continue
        xy = np.array([w.state(t0 + 0.5)[1] for w in members])
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        assert np.all(d.min(axis=1) > 0.49) and np.all(d.min(axis=1) < 0.61), d
    big = crossing_walkers(np.random.default_rng(0), lo, hi, 20, group_probability=1.0, max_group=5)
    sizes = {}
    for w in big:
        sizes[w.start_time] = sizes.get(w.start_time, 0) + 1
    assert max(sizes.values()) == 5 and min(sizes.values()) >= 2


def test_sensor_path_drives_turns_and_looks_around() -> None:
    sp = SensorPath(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), speed=0.5, turn_rate=1.0, height=1.1,
                    look_around=(1,), look_angle=np.radians(60))
    np.testing.assert_allclose(sp.pose2d(0.0), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(sp.pose2d(2.0), [1.0, 0.0, 0.0])
    # at the corner: turns 60 left, 120 right, 60 back (4 rad-seconds), then 90 deg left, then drives 4 s
    sweep_end = 4.0 + 4 * np.radians(60)
    assert sp.pose2d(4.0 + np.radians(60))[2] == pytest.approx(np.radians(60))
    assert sp.pose2d(sweep_end)[2] == pytest.approx(0.0, abs=1e-9)
    assert sp.end_time == pytest.approx(sweep_end + np.pi / 2 + 4.0)
    np.testing.assert_allclose(sp.pose2d(sp.end_time), [2.0, 2.0, np.pi / 2], atol=1e-9)
    m = sp.mount_pose(2.0)
    np.testing.assert_allclose(m, g.yaw_transform(0.0, (1.0, 0.0, 1.1)))
    assert len(sp.times(10.0)) == int(np.floor(sp.end_time * 10 + 1e-6)) + 1


def test_apartment_route_through_doors() -> None:
    scene, views = make_apartment(np.random.default_rng(1))
    order = ["hall", "living_room", "kitchen", "study", "bedroom"]
    route = apartment_route(scene, views, order)
    for room in order:
        assert np.any(np.all(np.isclose(route, views[room][:2]), axis=1)), room
    # the route never crosses furniture, walls (except through door openings) or people
    rects = free_floor_obstacles(scene)
    bodies = [o for o in scene.objects if o.cls == C.PERSON]
    for a, b in zip(route[:-1], route[1:]):
        pts = a + np.linspace(0, 1, int(np.linalg.norm(b - a) / 0.05) + 2)[:, None] * (b - a)
        for lo, hi in rects:
            assert not np.any(np.all((pts > lo + 1e-6) & (pts < hi - 1e-6), axis=1)), (a, b, lo, hi)
        for o in bodies:
            lo, hi = o.mesh.vertices[:, :2].min(0), o.mesh.vertices[:, :2].max(0)
            assert not np.any(np.all((pts > lo) & (pts < hi), axis=1))
    sp = SensorPath(route, look_around=tuple(range(len(route))))
    assert sp.end_time > 0
