"""Readers and writers of sensor data: ROS bags, point clouds (PCD, PLY, npz), depth and grey images.

Everything converts at the boundary: scans become :class:`lsn.scan.LaserScan`, clouds
:class:`lsn.io.fields.Cloud` with (n, 3) float64 points; a bad file raises
:class:`lsn.errors.DataFileError` naming the file and the problem.
"""

from lsn.io.bag import (
    iter_pointclouds,
    iter_scans,
    list_topics,
    message_count,
    open_bag_file,
    read_labelled_scans,
    read_messages,
    read_person_tracks,
    read_pointclouds,
    read_pose_arrays,
    read_scans,
    read_scans_with_tracks,
    write_pointclouds,
    write_scans,
)
from lsn.io.fields import Cloud

__all__ = [
    "Cloud",
    "iter_pointclouds",
    "iter_scans",
    "list_topics",
    "message_count",
    "open_bag_file",
    "read_labelled_scans",
    "read_messages",
    "read_person_tracks",
    "read_pointclouds",
    "read_pose_arrays",
    "read_scans",
    "read_scans_with_tracks",
    "write_pointclouds",
    "write_scans",
]
