"""The tracker on hand-made scenes with known answers: crossings, clutter, birth, deletion, a moving sensor."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lsn.errors import InputError
from lsn.tracking import StaticMap, StaticMapConfig, Tracker, TrackerConfig
from lsn.tracking.people import Measurements, PeopleTracking, PeopleTrackingConfig

RATE = 10.0


def _run(tracker: Tracker, frames):  # frames: [(xy (k, 2), scores (k,) or None)]
    return [tracker.update(xy, sc, k / RATE) for k, (xy, sc) in enumerate(frames)]


def test_two_people_crossing_keep_their_ids():
    rng = np.random.default_rng(0)
    t = np.arange(60) / RATE  # 6 s; they meet at the origin at t = 3 s
    a = np.column_stack([-3 + t, -3 + t])  # walking north-east at 1.4 m/s
    b = np.column_stack([-3 + t, 3 - t])  # walking south-east
    frames = [(np.stack([a[k], b[k]]) + rng.normal(0, 0.03, (2, 2)), np.array([0.8, 0.8])) for k in range(len(t))]
    out = _run(Tracker(), frames)
    assert all(len(tr) == 2 for tr in out[5:])  # both confirmed after M of N frames and half a metre
    apart = [k for k in range(5, len(t)) if np.linalg.norm(a[k] - b[k]) > 0.5]  # not at the meeting point itself
    assert min(apart) < 28 and max(apart) > 32
    ids_a = {min(out[k], key=lambda x: np.linalg.norm(x.position - a[k])).id for k in apart}
    ids_b = {min(out[k], key=lambda x: np.linalg.norm(x.position - b[k])).id for k in apart}
    assert ids_a == {1} and ids_b == {2}
    last = {x.id: x for x in out[-1]}
    for tid, v in ((1, [1.0, 1.0]), (2, [1.0, -1.0])):  # velocities over the last two seconds
        mean_v = np.mean([x.velocity for tr in out[-20:] for x in tr if x.id == tid], axis=0)
        np.testing.assert_allclose(mean_v, v, atol=0.1)
    assert last[1].age == pytest.approx(5.9)


def test_a_static_object_never_becomes_a_confirmed_track():
    rng = np.random.default_rng(1)
    frames = [(np.array([[2.0, 1.0]]) + rng.normal(0, 0.03, (1, 2)), np.array([0.8])) for _ in range(200)]
    tracker = Tracker()
    assert all(tr == [] for tr in _run(tracker, frames))
    assert tracker.n_tracks == 1  # held as a tentative track all along, never reported
    # what scores very high is a person although it never moves (someone standing still)
    strong = [(xy, np.array([0.95])) for xy, _ in frames]
    out = _run(Tracker(), strong)
    assert out[-1] and out[-1][0].id == 1


def test_birth_after_m_of_n_frames():
    cfg = TrackerConfig(confirm_hits=3, confirm_window=5, min_travel=0.0)
    p = np.array([[1.0, 0.0]])
    seen = [True, False, True, False, True, True]
    tracker = Tracker(cfg)
    counts = [len(tracker.update(p if s else np.zeros((0, 2)), None, k / RATE)) for k, s in enumerate(seen)]
    assert counts == [0, 0, 0, 0, 1, 1]  # the third hit in five frames confirms
    # two hits in five frames: dropped once the window has passed
    tracker = Tracker(cfg)
    for k, s in enumerate([True, False, False, True, False, False]):
        assert tracker.update(p if s else np.zeros((0, 2)), None, k / RATE) == []
    assert tracker.n_tracks == 0


def test_coasting_is_reported_then_deleted_as_its_uncertainty_grows():
    cfg = TrackerConfig(min_travel=0.0, report_std=0.2, max_std=0.5)
    tracker = Tracker(cfg)
    for k in range(5):  # walking at 1 m/s
        tracks = tracker.update(np.array([[1.0 + 0.1 * k, 0.0]]), None, k / RATE)
    assert [t.id for t in tracks] == [1]
    reported, alive = [], []
    for k in range(7):
        reported.append(len(tracker.update(np.zeros((0, 2)), None, (5 + k) / RATE)))
        alive.append(tracker.n_tracks)
    # position std after 5 updates 0.08 m, then 0.13, 0.19, 0.27, 0.36, 0.45, 0.56 m while coasting
    assert reported == [1, 1, 0, 0, 0, 0, 0]  # reported while its std is <= report_std
    assert alive == [1, 1, 1, 1, 1, 0, 0]  # deleted once it exceeds max_std
    # a later detection starts a new track with the next id
    for k in range(12, 16):
        tracks = tracker.update(np.array([[3.0, 0.1 * k]]), None, k / RATE)
    assert [t.id for t in tracks] == [2]
    # the defaults: reported for 0.3 s of coasting, kept for 1.3 s
    tracker = Tracker(TrackerConfig(min_travel=0.0))
    for k in range(5):
        tracker.update(np.array([[1.0 + 0.1 * k, 0.0]]), None, k / RATE)
    counts = [(len(tracker.update(np.zeros((0, 2)), None, (5 + k) / RATE)), tracker.n_tracks) for k in range(15)]
    assert [c[0] for c in counts] == [1] * 3 + [0] * 12
    assert [c[1] for c in counts] == [1] * 13 + [0] * 2


def test_a_moving_sensor_with_odometry_keeps_a_still_person_still():
    # the robot drives along x at 0.5 m/s while turning; a person stands at (4, 1), a pole at (3, -1),
    # and another person walks north at 1 m/s from (2, -3)
    tracking = PeopleTracking(PeopleTrackingConfig(tracker=TrackerConfig(static_score=0.9)))
    rng = np.random.default_rng(2)
    for k in range(80):
        t = k / RATE
        x, y, yaw = 0.5 * t, 0.0, 0.3 * np.sin(t)
        R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        world = np.array([[4.0, 1.0], [3.0, -1.0], [2.0, -3.0 + t]])
        local = (world - [x, y]) @ R + rng.normal(0, 0.02, (3, 2))  # sensor frame: R' (p - t)
        tracks = tracking.step(Measurements(local, np.array([0.95, 0.7, 0.7])), t, np.array([x, y, yaw]))
    by_id = {tr.id: tr for tr in tracks}
    assert sorted(by_id) == [1, 2]  # the standing person (strong) and the walker; never the pole
    still = min(by_id.values(), key=lambda tr: np.linalg.norm(tr.fixed_position - [4.0, 1.0]))
    np.testing.assert_allclose(still.fixed_position, [4.0, 1.0], atol=0.05)
    np.testing.assert_allclose(still.velocity, [0.0, 0.0], atol=0.1)
    np.testing.assert_allclose(still.position, (still.fixed_position - [x, y]) @ R, atol=1e-9)
    walker = [tr for tr in by_id.values() if tr is not still][0]
    np.testing.assert_allclose(walker.velocity, [0.0, 1.0], atol=0.15)
    # without odometry the pole moves in the sensor frame, and becomes a (false) track
    plain = PeopleTracking()
    for k in range(80):
        t = k / RATE
        x, yaw = 0.5 * t, 0.3 * np.sin(t)
        R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        tracks = plain.step(Measurements((np.array([[3.0, -1.0]]) - [x, 0.0]) @ R, np.array([0.7])), t)
    assert len(tracks) == 1


def test_static_map_marks_what_stays_and_forgets_it():
    smap = StaticMap(StaticMapConfig(min_seconds=1.0, max_gap=0.5))
    pole = np.array([[2.0, 0.0], [2.02, 0.01], [1.98, -0.01]])
    person = np.array([[0.0, 1.0], [0.05, 1.0]])
    walkway = np.array([[-2.0, 0.0]])  # crossed every 0.6 s, never occupied for long
    probe = np.array([[2.0, 0.0], [2.1, 0.05], [0.0, 1.0], [5.0, 5.0], [-2.0, 0.0]])
    for k in range(10):  # 0.9 s: not yet static
        smap.add(np.concatenate([pole, person] + ([walkway] if k % 6 == 0 else [])), k / RATE,
                 people=np.array([[0.0, 1.0]]))
    assert smap.is_static(probe).tolist() == [False] * 5
    for k in range(10, 13):  # someone walks in front of the pole for 0.3 s: the run goes on
        smap.add(person, k / RATE, people=np.array([[0.0, 1.0]]))
    for k in range(13, 40):
        smap.add(np.concatenate([pole, person] + ([walkway] if k % 6 == 0 else [])), k / RATE,
                 people=np.array([[0.0, 1.0]]))
    # the pole (and a detection within query_radius of it) is static; the tracked person, empty floor and the
    # walkway are not
    assert smap.is_static(probe).tolist() == [True, True, False, False, False]
    # and what stood where, whoever it was: the pole and the tracked person since the first frame (0.3 s of gap
    # in front of the pole is no break), nothing on the empty floor, the walkway only since its last crossing
    static, since = smap.query(probe)
    assert static.tolist() == smap.is_static(probe).tolist()
    assert since.tolist() == [0.0, 0.0, 0.0, np.inf, 3.6]
    for k in range(40, 46):  # the pole is gone for 0.6 s > max_gap: free again
        smap.add(np.zeros((0, 2)), k / RATE)
    assert not smap.is_static(np.array([[2.0, 0.0]]))[0]
    smap.add(pole, 4.6)  # back: it must stand for min_seconds again
    assert not smap.is_static(np.array([[2.0, 0.0]]))[0]


def test_static_map_keeps_clutter_from_starting_tracks_even_when_it_jitters():
    # chair legs: the detector pairs them differently from scan to scan, so the "person" jumps by 0.3 m
    legs = np.array([[2.0, 0.0], [2.4, 0.0], [2.0, 0.4], [2.4, 0.4]])
    rng = np.random.default_rng(3)
    tracking = PeopleTracking()
    plain = PeopleTracking(PeopleTrackingConfig(use_static_map=False, tracker=TrackerConfig(min_travel=0.2)))
    n_map = n_plain = 0
    for k in range(200):
        pair = rng.permutation(4)[:2]
        xy = legs[pair].mean(axis=0, keepdims=True)
        m = Measurements(xy, np.array([0.7]), points=legs + rng.normal(0, 0.01, (4, 2)))
        n_map += len(tracking.step(m, k / RATE))
        n_plain += len(plain.step(m, k / RATE))
    assert n_map == 0
    assert n_plain > 0  # with a low travel threshold and no map, the jitter confirms a false track


def test_bad_input_is_refused():
    tracker = Tracker()
    with pytest.raises(InputError, match="2 detections but 1 scores"):
        tracker.update(np.zeros((2, 2)), np.ones(1), 0.0)
    with pytest.raises(InputError, match="finite"):
        tracker.update(np.array([[np.nan, 0.0]]), None, 0.0)
    with pytest.raises(InputError, match="sensor_pose"):
        tracker.update(np.zeros((1, 2)), None, 0.0, sensor_pose=np.eye(2))
    with pytest.raises(InputError, match="confirm_hits"):
        TrackerConfig(confirm_hits=6, confirm_window=5)
    with pytest.raises(InputError, match="min_points"):
        StaticMapConfig(min_points=0)


def _row_with_a_ghost(config: TrackerConfig | None = None) -> tuple[list[tuple[np.ndarray, list]], int]:
    """Four people walking north side by side 0.6 m apart at 5 Hz; a ghost detection 0.25 m west of the first one in
    frames 8-9 (a tentative track), and a fifth person joining the row's east end in frame 10, as the ghost vanishes.
    Returns each frame's people and tracks, and the track-frames (from frame 6) on another person than the track's own."""
    tracker = Tracker(config)
    out = []
    for k in range(20):
        y = 1.2 * k / 5.0
        xs = [0.0, 0.6, 1.2, 1.8] + ([2.4] if k >= 10 else [])
        people = np.column_stack([xs, np.full(len(xs), y)])
        z = np.vstack([people, [[-0.25, y]]]) if k in (8, 9) else people
        out.append((people, tracker.update(z, None, k / 5.0)))
    owner: dict[int, int] = {}
    wrong = 0
    for people, tracks in out[6:]:
        for t in tracks:
            who = int(np.argmin(np.linalg.norm(people - t.position, axis=1)))
            wrong += owner.setdefault(t.id, who) != who
    return out, wrong


def test_a_row_of_people_keeps_its_ids_when_a_ghost_track_beside_it_loses_its_detection():
    # The assignment may leave a track unmatched: matching as many tracks as possible, the ghost's tentative track took
    # the first person's detection, each track of the row its neighbour's, and the last one the newcomer's (40 of the
    # track-frames on another person); now every track stays on its person and the newcomer gets a track of its own
    out, wrong = _row_with_a_ghost()
    assert wrong == 0
    first = {t.id for t in out[7][1]}
    assert len(first) == 4
    last = out[-1][1]
    assert len(last) == 5 and first < {t.id for t in last}
    for people, tracks in out[14:]:
        assert sorted(np.round([t.position[0] for t in tracks], 1)) == pytest.approx(people[:, 0], abs=0.1)


def test_weak_detections_alone_do_not_keep_a_track_alive():
    # a person walks east at 1 m/s, detected strongly, and vanishes at 2 s where a weak, still detection (a wall
    # corner the detector scores 0.3) goes on: the track takes it but dies max_weak_time later
    def run(cfg):
        tracker = Tracker(cfg)
        alive = []
        for k in range(60):
            t = k / RATE
            xy, sc = (np.array([[1.0 + t, 0.0]]), np.array([0.8])) if t < 2.0 else (np.array([[3.0, 0.0]]), np.array([0.3]))
            tracks = tracker.update(xy, sc, t)
            alive.append(bool(tracks))
        return alive
    alive = run(TrackerConfig(max_weak_time=1.5))
    assert alive.index(True) == 6  # confirmed once it has travelled 0.5 m
    assert all(alive[6:35])  # continued by the weak detection after 2 s
    assert not any(alive[35:])  # deleted 1.5 s after the last strong detection (1.9 s), and never reborn
    assert all(run(TrackerConfig(max_weak_time=10.0))[6:])  # with a long allowance the weak detection keeps it


def test_weak_detections_continue_a_confirmed_track_but_confirm_none():
    # a walker east at 1 m/s, detected strongly (0.8) in the first frame only and weakly (0.3: one leg, or legs
    # merged) after it: nobody is confirmed, though the weak detections travel the 0.5 m and fill 3 of 5 frames.
    # Detected strongly for 1 s first, the same weak detections carry his track on (max_weak_time 2 s).
    def run(strong_until):
        tracker = Tracker()
        out = []
        for k in range(30):
            t = k / RATE
            out.append(tracker.update(np.array([[1.0 + t, 0.0]]), np.array([0.8 if t < strong_until else 0.3]), t))
        return out
    assert not any(run(0.05))
    carried = run(1.0)
    assert [bool(tr) for tr in carried[:7]] == [False] * 6 + [True]  # confirmed after 0.5 m of strong detections
    assert all(len(tr) == 1 and tr[0].id == 1 for tr in carried[10:])  # and weak ones keep him for the next 2 s
    np.testing.assert_allclose(carried[-1][0].position, [3.9, 0.0], atol=0.05)


def test_a_track_does_not_settle_on_weak_static_clutter_its_person_walked_past():
    # a chair 0.5 m beside a walker's path, scored 0.2 in every frame (a weak person: two of its legs), its legs in the
    # static map from the start; the walker (0.8) goes east at 1 m/s and is not seen after 2.5 s, beside the chair.
    # His confirmed track coasts and dies; it never takes the chair's weak detections (which would hold it there
    # for max_weak_time), and the chair starts no track of its own
    legs = np.array([[2.8, 0.5], [3.2, 0.5], [3.2, 0.9], [2.8, 0.9]])
    chair = legs[:2].mean(axis=0)  # the "person" of its two front legs, the static map asked at those legs
    tracking = PeopleTracking()
    on_chair, walker = [], []
    for k in range(60):
        t = k / RATE
        xy, sc, probes = [chair], [0.2], [legs[:2]]
        if t < 2.5:
            xy.append([0.5 + t, 0.0])
            sc.append(0.8)
            probes.append([[0.5 + t, 0.0], [np.nan, np.nan]])
        m = Measurements(np.array(xy), np.array(sc), probes=np.array(probes, dtype=float), points=legs)
        tracks = tracking.step(m, t)
        on_chair.append(any(np.hypot(*(tr.position - chair)) < 0.3 for tr in tracks))
        walker.append(bool(tracks) and t < 2.5)
    assert any(walker)  # he was tracked
    assert not any(on_chair)


def test_a_coasting_track_is_not_drawn_onto_clutter_from_afar():
    # a coat stand 1.2 m beside a walker's path, which the detector takes for a person (0.7) in every frame, its
    # points in the static map; the walker (0.9) goes east at 1 m/s and is not seen after 2.6 s. His track coasts,
    # its gate growing; it must not jump onto the stand (1.2 m from where he was last seen) and live on there
    stand = np.array([3.0, 1.2])
    tracking = PeopleTracking()
    on_stand = []
    for k in range(50):
        t = k / RATE
        xy, sc = [stand], [0.7]
        if t < 2.6:
            xy.append([0.5 + t, 0.0])
            sc.append(0.9)
        m = Measurements(np.array(xy), np.array(sc), points=stand + np.zeros((20, 2)))
        on_stand.append(any(np.hypot(*(tr.position - stand)) < 0.3 for tr in tracking.step(m, t)))
    assert not any(on_stand)
    assert tracking.tracker_.n_tracks <= 1  # the stand's own tentative track, starved by the map


@pytest.mark.parametrize("gate", [{"gate_speed": float("inf")}, {"gate_distance": float("inf")},
                                  {"gate_mahalanobis": float("nan")}, {"gate_speed": -1.0}])
def test_gates_must_be_finite(gate):
    with pytest.raises(InputError, match="finite gates"):
        TrackerConfig(**gate)


def test_each_sensor_has_its_default_and_the_rgbd_one_confirms_a_walker_sooner():
    rgbd, laser = PeopleTrackingConfig.for_sensor("rgbd"), PeopleTrackingConfig.for_sensor("laser")
    assert laser == PeopleTrackingConfig()
    voxel = PeopleTrackingConfig.for_sensor("voxel")
    assert rgbd.tracker.min_travel == voxel.tracker.min_travel == 0.3
    # heights: the voxel rig's are steady (0.03 m), an RGB-D camera's cut-off tops are not used
    assert (voxel.tracker.height_noise, rgbd.tracker.height_noise) == (0.03, 0.0)
    assert dataclasses.replace(rgbd.tracker, height_noise=0.03, reid_speed=0.0) == voxel.tracker
    assert (rgbd.tracker.reid_speed, voxel.tracker.reid_speed, laser.tracker.reid_speed) == (1.0, 0.0, 0.0)
    with pytest.raises(InputError, match="unknown sensor 'sonar'"):
        PeopleTrackingConfig.for_sensor("sonar")
    rng = np.random.default_rng(4)
    walker = [(np.array([[1.0 + 0.1 * k, 0.5]]) + rng.normal(0, 0.05, (1, 2)), np.array([0.8])) for k in range(30)]
    # a monitor the detector scores 0.8, its centroid wandering 5 cm (sd) about its place, for 20 s
    still = [(np.array([[2.0, -1.0]]) + rng.normal(0, 0.05, (1, 2)), np.array([0.8])) for _ in range(200)]

    def first_confirmed(cfg, frames):
        out = _run(Tracker(cfg.tracker), frames)
        return next((k for k, tr in enumerate(out) if tr), None)

    assert first_confirmed(rgbd, walker) < first_confirmed(laser, walker)  # at 1 m/s, a frame earlier
    assert first_confirmed(rgbd, walker) <= 4
    assert first_confirmed(rgbd, still) is None  # its jitter wanders 0.18 m at most: no 0.3 m of travel


def test_voxel_default_ignores_strewn_mixed_pixels_but_learns_a_pole():
    # a ceiling rig's mixed pixels: 2 points to a cell over the free floor beside a bench, the same spots every
    # frame; a coat stand fills its cell with 40 points. A person walks onto the strewn floor at 0.3 m/s.
    rng = np.random.default_rng(5)
    strewn = np.repeat(np.stack(np.meshgrid(np.arange(2.05, 3.0, 0.1), np.arange(-0.45, 0.5, 0.1)), -1).reshape(-1, 2), 2,
                       axis=0)
    pole = np.full((40, 2), [4.0, 1.0]) + rng.normal(0, 0.01, (40, 2))
    voxel = PeopleTrackingConfig.for_sensor("voxel")
    assert voxel.static_map.min_points == 5
    one_point = PeopleTrackingConfig(tracker=voxel.tracker)  # the map as it was: one point makes a cell occupied
    found = {}
    for name, cfg in (("voxel", voxel), ("one point", one_point)):
        tracking = PeopleTracking(cfg)
        n_pole = 0
        for k in range(100):  # 10 s at 10 Hz: the person enters at 3 s and walks 1 m, then stands
            t = k / RATE
            xy = [[4.0, 1.0]]
            if t >= 3.0:
                xy.append([2.0 + 0.3 * min(t - 3.0, 3.3), 0.0])
            xy = np.array(xy) + rng.normal(0, 0.03, (len(xy), 2))
            tracks = tracking.step(Measurements(xy, np.full(len(xy), 0.8), points=np.concatenate([strewn, pole])), t)
            n_pole += sum(np.hypot(*(tr.position - [4.0, 1.0])) < 0.5 for tr in tracks)
        found[name] = any(np.hypot(*(tr.position - xy[-1])) < 0.3 for tr in tracks)
        assert n_pole == 0, name
    assert found == {"voxel": True, "one point": False}


def _walk_with_a_break(cfg, gap, after, heights=None):
    """A walker east at 1 m/s from (1, 0), detected until 2 s, then none for ``gap`` s, then ``after(t)`` (t: s since
    he was detected again); ``heights``: the detections' heights before and after the break. Returns the reported ids
    per frame."""
    tracker = Tracker(cfg)
    ids = []
    for k in range(70):
        t = k / RATE
        h = None
        if t < 2.0 - 1e-9:
            xy = np.array([[1.0 + t, 0.0]])
            h = None if heights is None else np.array([heights[0]])
        elif t < 2.0 + gap - 1e-9:
            xy = np.zeros((0, 2))
        else:
            xy = after(t - 2.0 - gap)[None]
            h = None if heights is None else np.array([heights[1]])
        ids.append([tr.id for tr in tracker.update(xy, None, t, height=h)])
    return ids


def test_a_person_missed_for_a_moment_or_whose_detection_jumps_keeps_the_id():
    # 1.5 s unseen (the track is deleted after 1.3 s); he turned round meanwhile and comes back 0.6 m behind where he
    # was last seen (2.9, 0), walking west: the new track takes the lost one's id once confirmed
    back = lambda s: np.array([2.3 - s, 0.0])  # noqa: E731
    ids = _walk_with_a_break(TrackerConfig(), 1.5, back)
    assert {i for f in ids for i in f} == {1}
    assert ids[-1] == [1]
    without = _walk_with_a_break(TrackerConfig(reid_time=0.0), 1.5, back)
    assert without[-1] == [2]  # before: a new id, one identity switch
    # seen 2.5 s later, beyond reid_time (2 s): someone else as far as the tracker can tell
    assert _walk_with_a_break(TrackerConfig(), 2.5, back)[-1] == [2]
    # and 1.5 m away: someone else too
    assert _walk_with_a_break(TrackerConfig(), 1.5, lambda s: np.array([1.4 - s, 0.0]))[-1] == [2]
    # no gap, but the detection jumps 0.8 m sideways (half the body hidden by a neighbour), outside the gates: a new
    # track starts there while the old one coasts (reported 0.3 s more); once confirmed, after 0.5 m, it carries id 1
    # and the coasting one is deleted
    side = lambda s: np.array([3.0 + s, 0.8])  # noqa: E731
    ids = _walk_with_a_break(TrackerConfig(), 0.0, side)
    assert all(f == [1] for f in ids[6:23] + ids[26:])
    without = _walk_with_a_break(TrackerConfig(reid_time=0.0), 0.0, side)
    assert without[26:] == [[2]] * 44


def test_reidentification_settings_are_checked():
    with pytest.raises(InputError, match="reid_time"):
        TrackerConfig(reid_time=-1.0)
    with pytest.raises(InputError, match="reid_distance"):
        TrackerConfig(reid_distance=0.0)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6), st.floats(0.0, 0.6), st.floats(0.0, 3.0), st.booleans())
def test_ids_stay_unique_and_new_ids_count_up_through_misses_and_jumps(seed, n, p_miss, clutter, weak):
    # walkers who cross, are missed, jump and come back, with clutter: whatever re-identification hands back, no two
    # reported tracks share an id, a new id is the next one, and the tracker's memory stays bounded; with ``weak``,
    # a third of the detections score below birth_score and a tenth lie on static clutter
    rng = np.random.default_rng(seed)
    start = rng.uniform(-3, 3, (n, 2))
    vel = rng.normal(0, 1.0, (n, 2))
    tracker = Tracker(TrackerConfig(min_travel=0.3))
    seen_max = 0
    for k in range(80):
        t = k / RATE
        xy = start + vel * t
        xy = xy[rng.random(n) >= p_miss]
        jump = rng.random(len(xy)) < 0.05
        xy[jump] += rng.normal(0, 0.8, (int(jump.sum()), 2))  # a detection drawn off its person
        extra = rng.uniform(-4, 4, (rng.poisson(clutter), 2))
        z = np.concatenate([xy, extra]) + rng.normal(0, 0.03, (len(xy) + len(extra), 2))
        scores = rng.uniform(0.5, 1.0, len(z))
        static = None
        if weak:
            scores[rng.random(len(z)) < 1 / 3] = rng.uniform(0.1, 0.5)
            static = rng.random(len(z)) < 0.1
        ids = [tr.id for tr in tracker.update(z, scores, t, static=static)]
        assert len(ids) == len(set(ids))
        for i in sorted(set(ids) - set(range(1, seen_max + 1))):
            assert i == seen_max + 1  # a new id is the next one: nothing is handed out twice or skipped
            seen_max = i
        assert tracker.n_tracks <= 20 * (n + 4) and len(tracker._lost[0]) <= seen_max


def _side_by_side(seed, height, cfg=None):
    """A (1.60 m) walks east along y = 0, B (1.85 m) beside him along y = 0.35, both at 1 m/s for 10 s, detected with
    0.1 m of position noise (and 0.02 m of height noise, when ``height``): how often the track on A's lane changes id,
    and the last frame's tracks."""
    rng = np.random.default_rng(seed)
    tracker = Tracker(cfg)
    swaps, on_a, out = 0, None, []
    for k in range(100):
        t = k / RATE
        z = np.array([[t, 0.0], [t, 0.35]]) + rng.normal(0, 0.1, (2, 2))
        h = np.array([1.60, 1.85]) + rng.normal(0, 0.02, 2)  # (drawn either way: the same positions)
        out = tracker.update(z, np.array([0.9, 0.9]), t, height=h if height else None)
        if len(out) == 2:
            now = min(out, key=lambda x: abs(x.fixed_position[1])).id
            swaps += on_a is not None and now != on_a
            on_a = now
    return swaps, out


def test_heights_tell_apart_two_people_walking_side_by_side():
    # 0.35 m apart with 0.1 m noise, the tracks of two walkers side by side take each other's person now and then; of
    # different heights they never do
    plain = [_side_by_side(seed, False)[0] for seed in range(8)]
    assert sum(plain) >= 4 and sum(s > 0 for s in plain) >= 3
    assert [_side_by_side(seed, True)[0] for seed in range(8)] == [0] * 8
    swaps, last = _side_by_side(0, True)
    heights = {tr.id: tr.height for tr in last}
    assert sorted(heights.values()) == [pytest.approx(1.60, abs=0.02), pytest.approx(1.85, abs=0.02)]
    assert last[0].to_json()["height"] == pytest.approx(heights[last[0].id], abs=1e-4)
    assert np.isnan(_side_by_side(0, False)[1][0].height) and "height" not in _side_by_side(0, False)[1][0].to_json()
    # height_noise = 0 turns them off: the same swaps as without heights
    assert [_side_by_side(seed, True, TrackerConfig(height_noise=0.0))[0] for seed in range(8)] == plain


def test_a_person_seen_again_standing_still_gets_the_id_back_without_travel():
    # the walker is unseen for 1.6 s (his track deleted) and seen again 0.7 m on, standing still: the track that
    # takes up his id needs its 3 of 5 hits alone, not the 0.5 m of travel his old track had shown; someone new
    # there (no re-identification) waits for the 3 s of high score
    ids = _walk_with_a_break(TrackerConfig(), 1.6, lambda s: np.array([3.6, 0.0]))
    assert ids[36:38] == [[], []] and all(x == [1] for x in ids[38:])  # seen again at frame 36
    without = _walk_with_a_break(TrackerConfig(reid_time=0.0), 1.6, lambda s: np.array([3.6, 0.0]))
    assert all(x == [] for x in without[36:66]) and without[-1] == [2]


def test_someone_who_walked_on_while_out_of_view_is_re_identified_with_reid_speed():
    # unseen for 1.6 s and seen again 1.5 m further on (he walked on at about 1 m/s): beyond reid_distance (1 m) of
    # where he was last seen, so a new person -- unless the distance grows 1 m/s with the time he was lost
    on = lambda s: np.array([4.4 + s, 0.0])  # noqa: E731 - last seen at (2.9, 0)
    assert _walk_with_a_break(TrackerConfig(), 1.6, on)[-1] == [2]
    assert _walk_with_a_break(TrackerConfig(reid_speed=1.0), 1.6, on)[-1] == [1]
    assert _walk_with_a_break(TrackerConfig(reid_speed=1.0), 1.6, lambda s: np.array([6.0 + s, 0.0]))[-1] == [2]
    with pytest.raises(InputError, match="reid_speed"):
        TrackerConfig(reid_speed=-1.0)


def test_reidentification_needs_the_same_height():
    # the walker of test_a_person_missed... (1.70 m) comes back after 1.5 s, 0.6 m behind: his id again; someone
    # 1.95 m tall there is someone else; a detection of unknown height (NaN) is not refused
    back = lambda s: np.array([2.3 - s, 0.0])  # noqa: E731
    assert _walk_with_a_break(TrackerConfig(), 1.5, back, heights=(1.70, 1.72))[-1] == [1]
    assert _walk_with_a_break(TrackerConfig(), 1.5, back, heights=(1.70, 1.95))[-1] == [2]
    assert _walk_with_a_break(TrackerConfig(), 1.5, back, heights=(1.70, np.nan))[-1] == [1]


def test_bad_heights_are_refused():
    tracker = Tracker()
    with pytest.raises(InputError, match="1 heights"):
        tracker.update(np.zeros((2, 2)), None, 0.0, height=np.ones(1))
    with pytest.raises(InputError, match="heights must be finite or NaN"):
        tracker.update(np.zeros((1, 2)), None, 0.0, height=np.array([np.inf]))
    with pytest.raises(InputError, match="height_noise"):
        TrackerConfig(height_noise=-0.1)


WALL = np.column_stack([np.full(60, 5.0), np.linspace(-3.0, 3.0, 60)])  # what a still scanner sees all along


def _stand_frames(stand_from: float, until: float, weak: float, chair: np.ndarray | None = None):
    """A walker going east at 1 m/s from (0.5, 0) (person score 0.8), who stops at (2.5, 0) at 2 s and is seen
    only by one leg from ``stand_from`` s (score ``weak``); his points at his position; with a ``chair`` there from
    the start (person score 0.2, its points)."""
    rng = np.random.default_rng(3)
    for k in range(int(until * RATE)):
        t = k / RATE
        me = np.array([0.5 + min(t, 2.0), 0.0])
        xy, sc, pts = [me], [0.8 if t < stand_from else weak], [me + rng.normal(0, 0.03, (6, 2)), WALL]
        if chair is not None:
            xy.append(chair)
            sc.append(0.2)
            pts.append(chair + rng.normal(0, 0.03, (6, 2)))
        yield Measurements(np.array(xy), np.array(sc), points=np.concatenate(pts)), t


def test_a_person_who_walked_up_and_stands_seen_by_one_leg_stays_tracked():
    # he walks 2 m, stops, and from 3 s on the detector sees one leg only (person score 0.25, below birth_score) for
    # 15 s. Off static clutter and there only since he came, those detections keep his track, one id throughout;
    # without a static map beside the tracker (a moving robot without odometry) nothing says who came when, and
    # the track dies max_weak_time after the last strong detection, as before
    tracking = PeopleTracking()
    ids = [[tr.id for tr in tracking.step(m, t)] for m, t in _stand_frames(3.0, 18.0, 0.25)]
    assert ids[-1] == [1] and all(i == [1] for i in ids[20:])
    blind = PeopleTracking(dataclasses.replace(PeopleTrackingConfig(), use_static_map=False))
    last_seen = max(t for m, t in _stand_frames(3.0, 18.0, 0.25) if blind.step(m, t))
    assert 3.0 + blind.cfg.tracker.max_weak_time - 0.2 <= last_seen <= 3.0 + blind.cfg.tracker.max_weak_time + 0.2


def test_a_track_drawn_onto_a_chair_does_not_live_on_its_weak_detections():
    # the walker stops 0.25 m from a chair that stood there from the start (person score 0.2 in every frame) and
    # vanishes at 3 s; his track takes the chair's detections (0.25 m away) once the chair is no longer static
    # (its points lie near the confirmed track, so the map stops learning them). The chair was there long
    # before the track stopped, so its weak detections do not keep the track: it dies as a coasting one would
    chair = np.array([2.75, 0.0])

    def run(margin: float) -> list[bool]:
        tracker = dataclasses.replace(PeopleTrackingConfig().tracker, still_margin=margin)
        tracking = PeopleTracking(dataclasses.replace(PeopleTrackingConfig(), tracker=tracker))
        out = []
        for m, t in _stand_frames(3.0, 15.0, 0.8, chair):
            if t >= 3.0:  # he is gone: only the chair (and the wall) is left
                m = Measurements(m.xy[1:], m.scores[1:], points=m.points[6:])
            out.append(bool(tracking.step(m, t)))
        return out

    tracked = run(PeopleTrackingConfig().tracker.still_margin)
    assert tracked[25] and not any(tracked[int(6.0 * RATE):])
    # with any arrival accepted the track would stay on the chair for good: the rule is what stops it
    assert all(run(1e4)[int(6.0 * RATE):])


def test_bad_arrival_times_and_still_settings_are_refused():
    tracker = Tracker()
    with pytest.raises(InputError, match="1 present_since"):
        tracker.update(np.zeros((2, 2)), None, 0.0, present_since=np.zeros(1))
    with pytest.raises(InputError, match="present_since must not be NaN"):
        tracker.update(np.zeros((1, 2)), None, 0.0, present_since=np.array([np.nan]))
    assert tracker.update(np.zeros((1, 2)), None, 0.0, present_since=np.array([np.inf])) == []  # nothing there
    for bad in ({"still_radius": 0.0}, {"still_margin": -1.0}, {"still_radius": float("nan")}):
        with pytest.raises(InputError, match="still_radius"):
            TrackerConfig(**bad)


def test_a_walker_seen_only_weakly_is_tracked_when_the_map_says_he_just_arrived():
    # a walker going east at 0.5 m/s seen by one leg in every frame (person score 0.35, below birth_score), his
    # points where he is, and a post seen as weakly in every frame from the start, before a wall: with a static map
    # the walker's points are new wherever he is, so once the map knows the scanner stands still (2 s: the wall's
    # points are old) his detections start and confirm a track; the post's stood there since the first frame and
    # start nothing; without a map (nothing says what is new) nobody is tracked
    post = np.array([2.0, 1.5])
    rng = np.random.default_rng(5)

    def run(config: PeopleTrackingConfig, drive: float = 0.0) -> list[list[np.ndarray]]:
        tracking = PeopleTracking(config)
        out = []
        for k in range(60):
            t = k / RATE
            me = np.array([0.5 + 0.5 * t, 0.0])
            world = np.concatenate([post + rng.normal(0, 0.02, (6, 2)), WALL]) - [drive * t, 0.0]
            pts = np.concatenate([me + rng.normal(0, 0.03, (6, 2)), world])
            m = Measurements(np.array([me, post - [drive * t, 0.0]]), np.array([0.35, 0.35]), points=pts)
            out.append([tr.position for tr in tracking.step(m, t)])
        return out

    with_map = run(PeopleTrackingConfig())
    assert not any(with_map[:20])  # the map does not know yet that the scanner stands still
    assert all(len(f) == 1 and abs(f[0][1]) < 0.3 for f in with_map[35:])  # the walker, nobody on the post
    assert not any(run(dataclasses.replace(PeopleTrackingConfig(), use_static_map=False)))
    # a scanner driving at 0.5 m/s with no fixed frame given: everything looks new in the map, which therefore
    # says nothing about arrivals (StaticMap.still_share_), and the weak walker and post start nothing
    assert not any(run(PeopleTrackingConfig(), drive=0.5))
    off = dataclasses.replace(PeopleTrackingConfig().tracker, fresh_birth_score=1.0)
    assert not any(run(dataclasses.replace(PeopleTrackingConfig(), tracker=off)))
    with pytest.raises(InputError, match="fresh_birth_score"):
        TrackerConfig(fresh_birth_score=1.5)


def test_a_standing_person_stays_tracked_when_a_passer_by_drags_the_track_off_for_a_moment():
    # a walker stops at (2.5, 0) at 2 s and from 3 s is seen by one leg only (0.25), there since he came (1.9 s);
    # for 0.4 s at 6 s his detection is a loose one 0.8 m aside (a pair of his leg and a passer-by's, noise 0.3 m,
    # fresh), which drags his track off; then he is seen where he stands again. A moment away does not end his
    # stay (still_hold), so his leg keeps the track: one id to the end; without the hold the track would have
    # "stopped" at 6.4 s, after his leg arrived, and died
    def run(hold: float) -> list[list[int]]:
        tracker = Tracker(dataclasses.replace(TrackerConfig(), still_hold=hold))
        out = []
        for k in range(150):
            t = k / RATE
            me = np.array([0.5 + min(t, 2.0), 0.0])
            if 6.0 <= t < 6.4 - 1e-9:
                xy, sc, since, noise = me + [0.0, 0.8], 0.8, t, 0.3
            else:
                xy, sc, since, noise = me, (0.8 if t < 3.0 else 0.25), min(t, 1.9), 0.15
            out.append([tr.id for tr in tracker.update(xy[None], np.array([sc]), t, static=np.zeros(1, dtype=bool),
                                                       present_since=np.array([since]), noise=np.array([noise]))])
        return out

    assert all(i == [1] for i in run(TrackerConfig().still_hold)[25:])
    assert run(0.0)[-1] == []


def test_still_share_counts_only_cells_with_a_run_of_their_own():
    # a sensor driving at 1 m/s sees, each frame, clumps of 5 points in cells it never saw before and single
    # points beside them; with min_points = 3 the single points' cells never start a run. Nothing here is old, so
    # the map must not say the sensor stands still (a cell without a run is no cell occupied for min_seconds)
    smap = StaticMap(StaticMapConfig(min_points=3))
    rng = np.random.default_rng(2)
    for k in range(40):
        t = k / RATE
        clumps = rng.uniform(-3, 3, (4, 2)) - [t, 0.0]
        pts = np.concatenate([np.repeat(clumps, 5, axis=0) + rng.normal(0, 0.005, (20, 2)),
                              rng.uniform(-3, 3, (40, 2)) - [t, 0.0]])
        smap.add(pts, t)
    assert smap.still_share_ < 0.2
    # a still one: the same clumps every frame
    still = StaticMap(StaticMapConfig(min_points=3))
    for k in range(40):
        still.add(np.repeat(clumps, 5, axis=0), k / RATE)
    assert still.still_share_ == 1.0
