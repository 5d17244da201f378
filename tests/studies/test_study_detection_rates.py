"""experiments/detection_rates.py --quick: Table 1's six cases, the occluded case really hidden, redraw."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.sim.camera import DepthCamera, robot_camera_pose
from lsn.sim.occlusion import cupboard_between
from lsn.sim.people import BodyShape, make_person
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject
from lsn.studies import experiment, rgbd
from lsn.studies.experiment import read_csv

ONE_PERSON_CASES = ("standing", "sitting", "occluded", "not_moving", "running")


@pytest.mark.slow
def test_quick_detection_rates(tmp_path):
    out = tmp_path / "detection_rates"
    assert experiment.run("detection_rates", ["--quick", "--out", str(out), "--no-progress", "--no-cache"]) == 0
    rows = {r["case"]: r for r in read_csv(out / "table1.csv")}
    assert list(rows) == ["standing", "sitting", "occluded", "not_moving", "walking", "running"]
    assert all(int(r["frames"]) == 3 for r in rows.values())
    assert float(rows["standing"]["paper_pct"]) == 87.29
    # the occluded case hides at least 30 % of the body, as the paper's test asks
    assert float(rows["occluded"]["mean_hidden_pct"]) >= 30.0
    # the truth, known from the scenes: in five cases the subject is alone in the room and a frame
    # counts only when it is in sight, so each counted frame holds exactly one person; the quick
    # walking case (seed 0) draws a group whose members are in sight 5 times in its 3 frames
    subjects = {r["case"]: r for r in read_csv(out / "subjects.csv")}
    assert len(subjects) == 6
    for case in ONE_PERSON_CASES:
        assert int(subjects[case]["max_people_in_frame"]) == 1, case
        assert int(rows[case]["people"]) == int(rows[case]["frames"]) == 3, case
    assert int(rows["walking"]["people"]) == 5 and int(subjects["walking"]["max_people_in_frame"]) == 2
    # the shipped model on these known scenes: measured 20 of 20 people found, no false positive;
    # at most one miss per case and one false positive in all 18 frames
    for case, r in rows.items():
        assert int(r["detected"]) >= int(r["people"]) - 1, case
    assert sum(float(r["fp_per_frame"]) * int(r["frames"]) for r in rows.values()) <= 1.0
    assert float(rows["standing"]["detection_rate_pct"]) >= 2 / 3 * 100
    assert rows["walking"]["environments"] == "entrance"
    assert experiment.plot(out) == [out / "table1.png"]


@pytest.mark.slow
def test_composite_cases_stand_the_subject_on_the_real_free_floor():
    # the office cloud's free floor is a 1.6 x 1.0 m patch 3.1-4.8 m in front of its camera
    bg, free = rgbd._background_room("office")
    for case in ("standing", "occluded"):
        r = rgbd.detection_case(case, 0, 2, 0, background="office", sensor="realistic")
        assert r["environment"] == "office:office1.pcd"
        assert r["frames"] == 2 and r["people"] == 2 and r["max_people_in_frame"] == 1
        assert r["detected"] + sum(r[f"miss_{k}"] for k in rgbd.MISS_CAUSES) == r["people"]
    assert len(free) > 100 and np.all(np.linalg.norm(free - bg.pose[:2, 3], axis=1) > 3.0)


@pytest.mark.slow
def test_a_person_behind_a_tall_cupboard_is_missed_for_little_in_sight():
    # a 1.75 m person 3 m away behind a 1.5 m cupboard: only head and shoulders show, one or two
    # 25 cm layers, fewer clusters than the three a person needs
    objs, truth = make_person(0, BodyShape(height=1.75), "standing", (3.0, 0.0), np.pi, phase=0.3)
    scene = Scene("test", objects=list(objs), people=[truth], bounds_min=np.array([-1.0, -3.0, 0.0]),
                  bounds_max=np.array([6.0, 3.0, 2.6]))
    scene.add(SceneObject("floor", ObjectClass.FLOOR, Mesh(
        np.array([[-1.0, -3.0, 0.0], [6.0, -3.0, 0.0], [6.0, 3.0, 0.0], [-1.0, 3.0, 0.0]]),
        np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32))))
    for o in cupboard_between(truth, (0.0, 0.0), height=1.5):
        scene.add(o)
    frame = DepthCamera().render(scene, robot_camera_pose(0.0, 0.0, 0.0, height=1.2), np.random.default_rng(0))
    detector = rgbd._fitted_detector()
    assert detector.detect(frame.points, pose=frame.pose) == []
    assert rgbd.miss_causes(detector, frame, [0]) == ["little_in_sight"]
