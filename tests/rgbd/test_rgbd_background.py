"""The static background model: what never moved in front of a fixed camera, and the detections on it."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from lsn.background import BackgroundConfig, StaticBackground
from lsn.errors import InputError, NotFittedError
from lsn.geometry import CameraIntrinsics
from lsn.sim import furniture
from lsn.sim.camera import KINECT_V1, DepthCamera, robot_camera_pose
from lsn.sim.geometry import box
from lsn.sim.people import make_person, sample_body
from lsn.sim.scene import ObjectClass, Scene, SceneObject

# a quarter-resolution Kinect (160 x 120) keeps the renders fast; noise and dropouts as the Kinect's
SMALL = dataclasses.replace(KINECT_V1, colors=False, intrinsics=CameraIntrinsics(160, 120, 131.25, 131.25, 79.5, 59.5))
POSE = robot_camera_pose(0.0, 0.0, 0.0, height=2.4, tilt=math.radians(27))  # the elevated lab camera of issue 12
TOWER_XY = np.array([3.0, -0.6])  # a PC tower on a cabinet: the static false positive
WALK_END = np.array([3.2, 0.7])  # where the walker stops and stands still


@dataclass
class Candidate:
    """A stand-in for a detection: what StaticBackground.filter reads."""

    floor_position: np.ndarray
    score: float


def _room() -> Scene:
    scene = Scene(kind="lab")
    scene.add(SceneObject("floor", ObjectClass.FLOOR, box((-1.0, -4.0, -0.05), (7.0, 4.0, 0.0))))
    scene.add(SceneObject("wall", ObjectClass.WALL, box((6.0, -4.0, 0.0), (6.1, 4.0, 2.6))))
    for o in furniture.cupboard(TOWER_XY, 0.0, width=0.5, depth=0.45, height=0.7):
        scene.add(o)
    for o in furniture.pc_tower(np.array([TOWER_XY[0], TOWER_XY[1], 0.7]), 0.0):
        scene.add(o)
    return scene


def _frames(n: int, seed: int = 0, *, arrive: int = 8, stander: bool = False) -> list[np.ndarray]:
    """A fixed camera's clouds: a walker comes in from the side from frame ``arrive`` and stops at WALK_END;
    with ``stander``, a second person stands still at (2.6, 0) from the first frame on."""
    rng = np.random.default_rng(seed)
    cam = DepthCamera(SMALL)
    body, body2 = sample_body(rng), sample_body(rng)
    out = []
    for k in range(n):
        scene = _room()
        if k >= arrive:
            xy = WALK_END + np.array([0.0, max(0.0, 2.0 - 0.5 * (k - arrive))])  # 0.5 m a frame, then still
            objs, truth = make_person(0, body, "standing", xy, -math.pi / 2)
            for o in objs:
                scene.add(o)
            scene.people.append(truth)
        if stander:
            objs, truth = make_person(1, body2, "standing", np.array([2.6, 0.0]), math.pi)
            for o in objs:
                scene.add(o)
            scene.people.append(truth)
        out.append(cam.render(scene, POSE, rng, visibility=False).points)
    return out


@pytest.fixture(scope="module")
def walk_in() -> list[np.ndarray]:
    return _frames(26)


def test_what_never_moved_is_static_and_a_person_who_walked_in_is_not(walk_in):
    bg = StaticBackground()
    for cloud in walk_in[:5]:
        bg.update(cloud, POSE)
    assert not bg.is_static(TOWER_XY[None]).any()  # 5 frames: nothing is established yet
    for cloud in walk_in[5:]:
        bg.update(cloud, POSE)
    # the walker stopped at frame 12 and has stood still for 14 frames, more than min_frames = 10;
    # the camera saw the floor and the wall behind that spot before, so it is not what never moved
    tower, person = bg.is_static(np.array([TOWER_XY, WALK_END]))
    assert tower
    assert not person


def test_filter_drops_a_static_candidate_unless_it_scores_high(walk_in):
    bg = StaticBackground()
    for cloud in walk_in:
        bg.update(cloud, POSE)
    cands = [Candidate(np.array([*TOWER_XY, 1.0]), 0.8), Candidate(np.array([*TOWER_XY, 1.0]), 0.98),
             Candidate(np.array([*WALK_END, 0.9]), 0.7)]
    kept = bg.filter(cands)
    assert kept == cands[1:]
    assert bg.n_suppressed_ == 1


def test_a_person_still_from_the_first_frame_is_static():
    frames = _frames(14, seed=1, arrive=99, stander=True)
    bg = StaticBackground()
    for cloud in frames:
        bg.update(cloud, POSE)
    assert bg.is_static(np.array([[2.6, 0.0]]))[0]  # never moved: kept only with a score >= keep_score


def test_the_model_restarts_when_the_camera_moves_or_turns(walk_in):
    bg = StaticBackground()
    for cloud in walk_in[:12]:
        bg.update(cloud, POSE)
    assert bg.is_static(TOWER_XY[None])[0]
    moved = POSE.copy()
    moved[2, 3] += 0.3  # raised by 30 cm: a new pose
    bg.update(walk_in[12], moved)
    assert bg.n_resets_ == 1 and bg.n_frames_ == 1
    assert not bg.is_static(TOWER_XY[None])[0]
    # turned about the vertical with the same pose given (a floor tracker sees the same plane): the
    # floor reads as before, but the tower now stands where the floor was established, nearer than
    # it: not static (a turn can cost suppression, never a person)
    bg = StaticBackground()
    for cloud in walk_in[:12]:
        bg.update(cloud, POSE)
    rng = np.random.default_rng(5)
    turn = robot_camera_pose(0.0, 0.0, 0.25, height=2.4, tilt=math.radians(27))
    turned = DepthCamera(SMALL).render(_room(), turn, rng, visibility=False).points
    bg.update(turned, POSE)
    seen_at = POSE @ np.linalg.inv(turn)  # where the tower appears in the pose the model was given
    tower_now = (seen_at @ np.array([*TOWER_XY, 0.0, 1.0]))[:2]
    assert not bg.is_static(tower_now[None])[0]
    # everything nearer at once (someone right in front of the lens) hides the surfaces: no restart
    bg.update(walk_in[12] * 0.5, POSE)
    assert bg.n_resets_ == 0 and bg.n_frames_ == 14
    # everything farther at once (another view): the static surfaces are gone, the model starts again
    bg.update(walk_in[12] * 1.5, POSE)
    assert bg.n_resets_ == 1 and bg.n_frames_ == 1


def test_an_unorganised_cloud_is_tracked_by_point_index_and_its_shape_must_stay(walk_in):
    bg = StaticBackground()
    for cloud in walk_in[:12]:
        bg.update(cloud.reshape(-1, 3), POSE)
    assert bg.is_static(TOWER_XY[None])[0]
    bg.update(walk_in[12].reshape(-1, 3)[:-7], POSE)  # another point count: pixels no longer correspond
    assert bg.n_resets_ == 1
    with pytest.raises(InputError, match=r"\(h, w, 3\) or \(n, 3\)"):
        bg.update(np.zeros((4, 2)), POSE)


def test_not_updated_and_bad_settings_are_refused():
    with pytest.raises(NotFittedError):
        StaticBackground().is_static(np.zeros((1, 2)))
    with pytest.raises(InputError, match="min_static_share"):
        BackgroundConfig(min_static_share=1.5)
    with pytest.raises(InputError, match="min_frames"):
        BackgroundConfig(min_frames=0)


def test_detect_with_a_background_drops_people_who_never_moved(analytic_frames, analytic_detector):
    frame = analytic_frames[0]  # three people (cylinders) standing still in every frame
    plain = analytic_detector.detect(frame.points, pose=frame.pose)
    assert len(plain) >= 2
    bg = StaticBackground()
    runs = [analytic_detector.detect(frame.points, pose=frame.pose, background=bg) for _ in range(12)]
    assert bg.n_frames_ == 12
    # before min_frames = 10 nothing is static: every person reported
    assert all(len(r) == len(plain) for r in runs[:9])
    # from then on the same cloud is all static: only a person scoring >= keep_score stays
    assert [d.score for d in runs[-1]] == [d.score for d in plain if d.score >= bg.config.keep_score]
    assert bg.n_suppressed_ >= len(plain) - len(runs[-1])


def test_a_primed_background_judges_a_recordings_first_frames_as_its_later_ones(analytic_frames, analytic_detector):
    # the same still scene (three standing cylinders) for 12 frames, read from a file: shown its first 10 frames
    # first, the background drops from frame 0 what the live model drops only from frame 10 (test above)
    frame = analytic_frames[0]
    plain = analytic_detector.detect(frame.points, pose=frame.pose)
    later = [d.score for d in plain if d.score >= StaticBackground().config.keep_score]
    bg = analytic_detector.prime_background(StaticBackground(), (frame.points for _ in range(100)), pose=frame.pose)
    assert bg.n_frames_ == bg.config.min_frames  # it took the first min_frames clouds only
    runs = [analytic_detector.detect(frame.points, pose=frame.pose, background=bg) for _ in range(3)]
    assert all([d.score for d in r] == later for r in runs) and len(later) < len(plain)
    # the floor found in each primed frame (a tracker of its own), as lsn detect rgbd DIR --floor auto runs
    auto = analytic_detector.prime_background(StaticBackground(), [frame.points] * 10, auto_floor=True)
    assert auto.n_frames_ == 10
    with pytest.raises(InputError, match="exactly one of"):
        analytic_detector.prime_background(StaticBackground(), [frame.points], pose=frame.pose, auto_floor=True)


def test_the_old_import_path_gives_the_shared_background():
    # the model moved to lsn.background when the laser detector began to use it; code written against
    # lsn.rgbd.background keeps working with the same classes
    import lsn.background
    import lsn.rgbd.background

    assert lsn.rgbd.background.StaticBackground is lsn.background.StaticBackground
    assert lsn.rgbd.background.BackgroundConfig is lsn.background.BackgroundConfig
