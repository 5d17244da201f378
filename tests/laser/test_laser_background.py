"""A still scanner's static background: leg-like clutter that never moved is no person, a walker stays one."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from lsn.background import BackgroundConfig, StaticBackground
from lsn.errors import InputError
from lsn.io.bag import write_scans
from lsn.laser.detector import SCAN_BACKGROUND, LaserLegDetector, scan_cloud
from lsn.scan import LaserScan
from lsn.sim.analytic_laser import Scene2D, cast

RATE = 10.0  # scans a second
POSTS = np.array([[2.0, -1.0, 0.06], [2.0, -0.8, 0.06]])  # two leg-sized posts 0.2 m apart: a person to one scan
WALL = [[4.0, -3.0, 4.0, 3.0]]
STAND = np.array([2.0, 0.8])  # where the walker stops


def _walker(t: float, arrive: float) -> np.ndarray:
    """The walker's two legs at time ``t``: none before ``arrive``, then in from y = 2.6 m at 0.6 m/s to STAND."""
    y = STAND[1] + max(0.0, 1.8 - 0.6 * (t - arrive))
    swing = 0.12 * np.sin(6.0 * t) if y > STAND[1] else 0.0
    return np.array([[STAND[0] + swing, y - 0.1, 0.06], [STAND[0] - swing, y + 0.1, 0.06]])


def _scans(seconds: float, arrive: float = 15.0, turn_deg: float = 0.0, seed: int = 0,
           posts: np.ndarray = POSTS, walls: list[list[float]] = WALL) -> list[LaserScan]:
    """A still scanner (or one turning ``turn_deg`` a scan) seeing the posts from the first scan and the walker from
    ``arrive`` on, who then stands still at STAND to the end."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(int(seconds * RATE)):
        t = k / RATE
        circles = posts if t < arrive else np.vstack([posts, _walker(t, arrive)])
        scene = Scene2D(circles=circles.copy(), segments=np.array(walls, dtype=np.float64))
        if turn_deg:
            a = np.radians(turn_deg * k)
            rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
            scene = Scene2D(circles=np.column_stack([circles[:, :2] @ rot.T, circles[:, 2]]),
                            segments=np.column_stack([np.array(WALL)[:, :2] @ rot.T, np.array(WALL)[:, 2:] @ rot.T]))
        scan, _ = cast(scene, noise=0.004, rng=rng, stamp=t)
        out.append(scan)
    return out


def _near(det, xy: np.ndarray, radius: float = 0.35) -> int:
    """People of detection ``det`` within ``radius`` of ``xy``."""
    return int(np.count_nonzero(np.hypot(*(det.people.positions - xy).T) <= radius)) if len(det.people) else 0


def _walker_people(det) -> int:
    """People of detection ``det`` on the walker's side of the scan (y > 0; the posts stand at y < -0.7)."""
    return int(np.count_nonzero(det.people.positions[:, 1] > 0)) if len(det.people) else 0


@pytest.fixture(scope="module")
def detector() -> LaserLegDetector:
    return LaserLegDetector.default()


@pytest.fixture(scope="module")
def still() -> list[LaserScan]:
    return _scans(40.0)


def test_posts_that_never_moved_are_no_person_and_the_walker_stays_one_however_long_he_stands(detector, still):
    plain = detector.detect_batch(still)
    posts = POSTS[:, :2].mean(axis=0)
    assert sum(_near(d, posts) for d in plain) >= 0.9 * len(still)  # without it: a false person in nearly every scan
    bg = detector.prime_background(detector.static_background(), still)
    seen = detector.detect_batch(still, background=bg)
    assert sum(_near(d, posts) for d in seen) == 0  # primed: not even in the first 5 s
    # the walker (y > 0): in every scan the plain detector found him in, he is found, also 20 s after he stopped;
    # and while the scanner stands still, in the scans where he scores 0.3-0.5 too (stepping legs merged)
    gained = 0
    for d0, d in zip(plain, seen):
        assert _walker_people(d) >= _walker_people(d0)
        gained += _walker_people(d) > _walker_people(d0)
    assert 1 <= gained <= 0.05 * len(still)
    assert all(s >= 0.3 for d in seen for s in d.people.scores)
    standing = [d for d in seen[int(20 * RATE):]]
    assert sum(_near(d, STAND) for d in standing) >= 0.9 * len(standing)
    assert bg.n_suppressed_ >= 0.9 * len(still) and bg.n_resets_ == 0 and bg.still_
    # legs are left as they are: only people are judged
    for d0, d in zip(plain, seen):
        assert all(np.any(np.all(np.isclose(d.legs, leg), axis=1)) for leg in d0.legs)


def test_a_person_who_stops_just_in_front_of_a_cabinet_stays_a_person(detector):
    """Someone who stops 0.15 m in front of a cabinet that has stood there for 40 s stays a person: the beams at his
    legs saw the cabinet before he came."""
    walls = WALL + [[STAND[0] + 0.15, STAND[1] - 0.6, STAND[0] + 0.15, STAND[1] + 0.6]]
    scans = _scans(40.0, walls=walls)
    plain = detector.detect_batch(scans)
    seen = detector.detect_batch(scans, background=detector.prime_background(detector.static_background(), scans))
    standing = range(int(20 * RATE), len(scans))  # he stands still from 18 s on
    found = [_near(plain[k], STAND, 0.2) for k in standing]
    assert sum(found) >= 0.5 * len(standing)
    assert all(_near(seen[k], STAND, 0.2) >= f for k, f in zip(standing, found))


def test_a_live_background_learns_the_posts_in_5_s_and_a_turning_scanner_gets_no_suppression(detector, still):
    posts = POSTS[:, :2].mean(axis=0)
    live = detector.detect_batch(still, background=detector.static_background())
    first = [k for k, d in enumerate(live) if _near(d, posts) == 0]
    assert 5 * RATE <= first[0] <= 7 * RATE  # reported for the first 5 s (and 50 scans), then not
    assert sum(_near(d, posts) for d in live[int(7 * RATE):]) == 0
    # a scanner turning 0.5 deg a scan sees the posts on other beams every scan: nothing is static
    turning = _scans(25.0, arrive=100.0, turn_deg=0.5)
    bg = detector.prime_background(detector.static_background(), turning)
    assert [len(d.people) for d in detector.detect_batch(turning, background=bg)] == \
        [len(d.people) for d in detector.detect_batch(turning)]


def test_a_person_standing_in_front_of_a_robot_that_stopped_is_kept_for_5_s_and_50_scans(detector):
    """What min_seconds is for: 40 Hz scans of someone standing still from the first scan (a robot that stopped
    behind the person it follows) -- ten scans were a quarter of a second."""
    rng = np.random.default_rng(3)
    scene = Scene2D(circles=np.array([[1.5, -0.1, 0.06], [1.5, 0.1, 0.06]]), segments=np.array(WALL, dtype=np.float64))
    scans = [cast(scene, noise=0.004, rng=rng, stamp=k / 40.0)[0] for k in range(280)]  # 7 s
    out = detector.detect_batch(scans, background=detector.static_background())
    found = [len(d.people) for d in out]
    assert all(found[: 200])  # kept through the first 5 s (200 scans)
    assert not any(found[int(5.2 * 40):])  # then it is static, as a chair would be
    frames_only = StaticBackground(dataclasses.replace(SCAN_BACKGROUND, min_frames=10, max_count=50, min_seconds=0.0))
    assert not any(len(d.people) for d in detector.detect_batch(scans, background=frames_only)[20:])


def test_min_seconds_needs_stamps_and_counts_from_when_the_surface_was_first_seen():
    bg = StaticBackground(BackgroundConfig(min_frames=2, max_count=5, min_seconds=1.0, height=(0.0, 1.0)))
    cloud = np.column_stack([np.arange(2.0, 12.0), np.zeros(10), np.zeros(10)])  # ten surfaces 1 m apart
    with pytest.raises(InputError, match="stamp"):
        bg.update(cloud, np.eye(4))
    with pytest.raises(InputError, match="stamp"):
        bg.update(cloud, np.eye(4), float("nan"))
    with pytest.raises(InputError, match="min_seconds"):
        BackgroundConfig(min_seconds=-1.0)
    with pytest.raises(InputError, match="still_min_score"):
        BackgroundConfig(still_min_score=1.5)
    here = np.array([[2.0, 0.0]])
    for t in (0.0, 0.5, 0.9):
        bg.update(cloud, np.eye(4), t)
        assert not bg.is_static(here)[0]  # three frames, but less than 1 s
    assert not bg.still_
    bg.update(cloud, np.eye(4), 1.0)
    assert bg.is_static(here)[0] and bg.still_  # every point on a static surface
    far = cloud.copy()
    far[0, 0] = 2.5  # the first beam now reads farther: its surface is new and its time starts again
    bg.update(far, np.eye(4), 1.1)
    bg.update(far, np.eye(4), 1.5)
    assert not bg.is_static(np.array([[2.5, 0.0]]))[0]
    assert bg.is_static(np.array([[3.0, 0.0]]))[0]  # the others' time goes on
    bg.update(far, np.eye(4), 0.2)  # a stamp before the last one counts as the last one
    bg.update(far, np.eye(4), 2.1)
    assert bg.is_static(np.array([[2.5, 0.0]]))[0]


def test_scan_cloud_keeps_every_beam_with_nan_for_no_return():
    scan = LaserScan(ranges=np.array([1.0, np.inf, 0.0, 2.0]), angle_min=0.0, angle_increment=np.pi / 2)
    c = scan_cloud(scan)
    assert c.shape == (4, 3) and np.isnan(c[1]).all() and np.isnan(c[2]).all()
    np.testing.assert_allclose(c[[0, 3]], [[1.0, 0.0, 0.0], [0.0, -2.0, 0.0]], atol=1e-12)


def test_detect_laser_drops_the_posts_of_a_recording_unless_told_to_keep_them(still, tmp_path, monkeypatch, capsys):
    from lsn.cli import main

    bag = write_scans(tmp_path / "still.bag", "/scan", still)
    posts = POSTS[:, :2].mean(axis=0)

    scores: list[float] = []

    def people(*extra: str) -> list[np.ndarray]:
        monkeypatch.setattr("sys.argv", ["lsn", "detect", "laser", str(bag), "--json", *extra])
        assert main() == 0
        frames = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        assert len(frames) == len(still)
        scores[:] = [p["score"] for f in frames for p in f["people"]]
        return [np.array([p["position"][:2] for p in f["people"]]).reshape(-1, 2) for f in frames]

    def on_posts(frames: list[np.ndarray]) -> int:
        return sum(int(np.count_nonzero(np.hypot(*(xy - posts).T) <= 0.35)) for xy in frames)

    assert on_posts(people()) == 0
    assert min(scores) >= 0.3 and any(sc < 0.5 for sc in scores)  # a still scanner's threshold
    assert on_posts(people("--threshold", "0.5")) == 0 and min(scores) >= 0.5  # one asked for holds
    assert on_posts(people("--keep-static")) >= 0.9 * len(still) and min(scores) >= 0.5
    live = on_posts(people("--no-lookahead"))
    assert 5 * RATE <= live <= 7 * RATE
    monkeypatch.setattr("sys.argv", ["lsn", "detect", "laser", str(bag)])
    assert main() == 0
    assert "static background: dropped" in capsys.readouterr().out.splitlines()[-1]
