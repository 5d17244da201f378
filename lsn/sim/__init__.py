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

from lsn.sim.camera import (
    KINECT_V1,
    KINECT_V2,
    DepthCamera,
    DepthCameraConfig,
    DepthSensorRig,
    camera_pose_looking_at,
    render_multi,
    robot_camera_pose,
    room_corner_poses,
)
from lsn.sim.frames import CameraIntrinsics, LaserFrame, MultiDepthFrame, RGBDFrame
from lsn.sim.laser import BENCHMARK_SCANNER, LEG_TRACKER_SCANNER, SICK_LMS200, Laser2D, LaserConfig, laser_pose
from lsn.sim.occlusion import occlude_person
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import make_scene
from lsn.sim.scene import Mesh, ObjectClass, PersonTruth, Scene, SceneObject
from lsn.sim.sequence import SequenceConfig, render_sequence, write_sequence

__all__ = [
    "BENCHMARK_SCANNER",
    "KINECT_V1",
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
    "write_sequence",
]
