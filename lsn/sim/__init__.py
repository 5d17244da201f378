"""The range-sensor simulator: scenes with people, sensors that ray cast them, ground truth per point.

World: :mod:`lsn.sim.scene` (the contract), :mod:`lsn.sim.geometry`, :mod:`lsn.sim.people`,
:mod:`lsn.sim.furniture`, :mod:`lsn.sim.rooms`, :mod:`lsn.sim.motion`.
Sensors: :mod:`lsn.sim.camera` (Kinect v1 / v2 depth cameras, wall-sensor rigs),
:mod:`lsn.sim.laser` (2D scanners), :mod:`lsn.sim.raycast` (Open3D ray casting),
:mod:`lsn.sim.frames` (what sensors return), :mod:`lsn.sim.occlusion` (a cupboard on demand),
:mod:`lsn.sim.sequence` (sequences written to folders, ``lsn simulate``).

>>> rng = np.random.default_rng(0)
>>> scene = make_scene("office", rng, n_people=3)
>>> frame = DepthCamera(KINECT_V1).render(scene, robot_camera_pose(0.5, 2.0, 0.0), rng)
>>> frame.points.shape, frame.person_id.shape, frame.visible_fraction
"""

from __future__ import annotations

import importlib
from typing import Any

# name -> module; imported on first use, so that ``import lsn.sim.scene`` stays light
_EXPORTS = {
    **dict.fromkeys(
        ("KINECT_V1", "KINECT_V1_LITERATURE", "KINECT_V2", "DepthCamera", "DepthCameraConfig", "DepthSensorRig", "camera_pose_looking_at",
         "render_multi", "robot_camera_pose", "room_corner_poses"),
        "lsn.sim.camera",
    ),
    "CameraIntrinsics": "lsn.geometry",
    **dict.fromkeys(("LaserFrame", "MultiDepthFrame", "RGBDFrame"), "lsn.sim.frames"),
    **dict.fromkeys(
        ("BENCHMARK_SCANNER", "LEG_TRACKER_SCANNER", "SICK_LMS200", "Laser2D", "LaserConfig", "laser_pose"),
        "lsn.sim.laser",
    ),
    "occlude_person": "lsn.sim.occlusion",
    "RayCaster": "lsn.sim.raycast",
    "make_scene": "lsn.sim.rooms",
    **dict.fromkeys(("Mesh", "ObjectClass", "PersonTruth", "Scene", "SceneObject"), "lsn.sim.scene"),
    **dict.fromkeys(("SequenceConfig", "render_sequence", "sensor_start", "write_sequence"), "lsn.sim.sequence"),
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'lsn.sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = [
    "BENCHMARK_SCANNER",
    "KINECT_V1",
    "KINECT_V1_LITERATURE",
    "KINECT_V2",
    "LEG_TRACKER_SCANNER",
    "SICK_LMS200",
    "CameraIntrinsics",
    "DepthCamera",
    "DepthCameraConfig",
    "DepthSensorRig",
    "Laser2D",
    "LaserConfig",
    "LaserFrame",
    "Mesh",
    "MultiDepthFrame",
    "ObjectClass",
    "PersonTruth",
    "RGBDFrame",
    "RayCaster",
    "Scene",
    "SceneObject",
    "SequenceConfig",
    "camera_pose_looking_at",
    "laser_pose",
    "make_scene",
    "occlude_person",
    "render_multi",
    "render_sequence",
    "robot_camera_pose",
    "room_corner_poses",
    "sensor_start",
    "write_sequence",
]
