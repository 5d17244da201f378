"""People over time: a multi-person tracker for any detector's output, on the floor plane.

* :mod:`lsn.tracking.kalman` -- the constant-velocity Kalman filter, batched over tracks;
* :mod:`lsn.tracking.tracker` -- :class:`~lsn.tracking.tracker.Tracker`: gated Hungarian association in two
  rounds, M-of-N birth, deletion after misses, stable ids, velocities;
* :mod:`lsn.tracking.static` -- :class:`~lsn.tracking.static.StaticMap`, the occupancy map of non-person points
  that keeps static clutter (a coat stand, a chair's legs) from becoming a person;
* :mod:`lsn.tracking.people` -- the three detectors' outputs as tracker input (floor-plane positions, scores,
  the points the static map learns from).

>>> tracker = Tracker()
>>> for stamp, xy, scores in frames:           # xy (k, 2) detections in the sensor frame
...     tracks = tracker.update(xy, scores, stamp, sensor_pose=odom)   # odom: sensor -> fixed frame

or, with a detector's output and the static map beside the tracker (:class:`PeopleTracking`):

>>> tracking = PeopleTracking(PeopleTrackingConfig.for_sensor("laser"))   # a still scanner
>>> for scan in scans:
...     tracks = tracking.step_laser(detector.detect(scan), scan)
"""

from lsn.tracking.people import Measurements, PeopleTracking, PeopleTrackingConfig
from lsn.tracking.static import StaticMap, StaticMapConfig
from lsn.tracking.tracker import Track, Tracker, TrackerConfig, pose_2d

__all__ = ["Measurements", "PeopleTracking", "PeopleTrackingConfig", "StaticMap", "StaticMapConfig", "Track", "Tracker",
           "TrackerConfig", "pose_2d"]
