"""The occluders live in lsn.sim.occlusion; lsn.sim.rooms, now a package, still offers every name it had."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import lsn.sim.occlusion as occlusion
import lsn.sim.rooms as rooms
from lsn.sim.camera import DepthCamera, robot_camera_pose
from lsn.sim.occlusion import add_person_behind_cupboard, cupboard_between, hidden_fraction, occlude_person
from lsn.sim.people import BodyShape, make_person
from lsn.sim.scene import ObjectClass as C
from lsn.sim.scene import Scene

# the __all__ of lsn/sim/rooms.py before it became a package
OLD_ROOMS_API = (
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
)


def test_rooms_still_provides_every_name_of_its_old_api() -> None:
    assert sorted(rooms.__all__) == sorted(OLD_ROOMS_API)
    names: dict = {}
    exec("from lsn.sim.rooms import *", names)  # a star import resolves every name of __all__
    assert set(OLD_ROOMS_API) <= set(names)
    assert set(OLD_ROOMS_API) <= set(dir(rooms))
    assert rooms.SCENE_KINDS == rooms.ROOM_KINDS + tuple(f"{k}_empty" for k in rooms.ROOM_KINDS)
    with pytest.raises(AttributeError):
        rooms.no_such_name  # noqa: B018


def test_the_occluders_are_those_of_lsn_sim_occlusion() -> None:
    assert rooms.cupboard_between is cupboard_between is occlusion.cupboard_between
    assert rooms.add_person_behind_cupboard is add_person_behind_cupboard is occlusion.add_person_behind_cupboard


def test_an_80_cm_cupboard_hides_the_lower_body_from_a_robot_kinect() -> None:
    scene = rooms.make_scene("office_empty", np.random.default_rng(4), size=(7.0, 6.0))
    truth = add_person_behind_cupboard(scene, np.random.default_rng(0), 0, (0.5, 3.0), 0.0, distance=(2.0, 4.0))
    occ = [o for o in scene.objects if o.cls == C.OCCLUDER]
    assert [o.name for o in occ] == ["occluder_person0"]
    # the cupboard of the scene is the one cupboard_between builds for that person and sensor
    again = cupboard_between(truth, (0.5, 3.0), height=0.8, name="occluder_person0")
    assert np.array_equal(again[0].mesh.vertices, occ[0].mesh.vertices)
    # seen from a Kinect at 1.1 m at the sensor spot, it hides a third to three fifths of the person
    without = dataclasses.replace(scene, objects=[o for o in scene.objects if o.cls != C.OCCLUDER])
    hidden = hidden_fraction(without, 0, DepthCamera(), robot_camera_pose(0.5, 3.0, 0.0), occ[0].mesh)
    assert 0.33 < hidden < 0.6


@pytest.mark.parametrize("setup", ["apart", "contact"])
def test_occlude_person_stands_the_cupboard_apart_or_against_the_body(setup: str) -> None:
    # one person 3 m in front of a robot Kinect at the origin, facing it
    objs, truth = make_person(0, BodyShape(height=1.75), "standing", (3.0, 0.0), np.pi, phase=0.3)
    scene = Scene("test", objects=list(objs), people=[truth], bounds_min=np.array([-1.0, -3.0, 0.0]),
                  bounds_max=np.array([6.0, 3.0, 2.6]))
    pose = robot_camera_pose(0.0, 0.0, 0.0, height=1.2)
    kw = {"clearance": (0.0, 0.05), "clearance_from": "body"} if setup == "contact" else {}
    cupboard = occlude_person(scene, 0, pose, 0.5, np.random.default_rng(1), **kw).objects[-1]
    body = np.concatenate([o.mesh.vertices for o in objs])
    front = body[body[:, 2] >= 0.3, 0].min()  # the body's nearest point to the camera above the shins (x)
    gap = front - cupboard.mesh.vertices[:, 0].max()  # to the cupboard's back face
    if setup == "contact":
        assert 0.0 <= gap <= 0.05 + 1e-9
    else:  # 25-60 cm from the circle around the person's box: well clear of the body
        assert gap >= 0.25
    assert hidden_fraction(scene, 0, DepthCamera(), pose, cupboard.mesh) == pytest.approx(0.5, abs=0.03)


def _modules_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_building_rooms_needs_no_ray_caster_and_occlusion_needs_no_rooms() -> None:
    after_rooms = _modules_after("import lsn.sim.rooms")
    assert "lsn.sim.rooms.scene" in after_rooms
    assert "open3d" not in after_rooms and "lsn.sim.occlusion" not in after_rooms
    after_occlusion = _modules_after("import lsn.sim.occlusion")
    assert "open3d" in after_occlusion
    assert not any(m.startswith("lsn.sim.rooms") for m in after_occlusion)  # no import cycle
