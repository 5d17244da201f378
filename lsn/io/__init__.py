"""Readers and writers of sensor data: ROS bags, point clouds (PCD, PLY, npz), depth and grey images.

Everything converts at the boundary: scans become :class:`lsn.scan.LaserScan`, clouds a
:class:`Cloud` with float64 points ((n, 3), or (h, w, 3) organized); a bad file raises
:class:`lsn.errors.DataFileError` naming the file and the problem.

>>> from lsn import io
>>> pairs = io.read_labelled_scans(data_path("laser", "leg_tracker", "positive_1_extracted.bag"))
>>> cloud = io.read_cloud(data_path("rgbd", "pcl", "office1.pcd"), organized=True)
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
from lsn.io.cloud import load_npz_cloud, read_cloud, save_npz_cloud, write_cloud
from lsn.io.depth import depth_to_cloud, read_depth_image
from lsn.io.fields import Cloud
from lsn.io.images import list_labelled_images, read_gray_image, read_image_list

__all__ = [
    "Cloud",
    "depth_to_cloud",
    "iter_pointclouds",
    "iter_scans",
    "list_labelled_images",
    "list_topics",
    "load_npz_cloud",
    "message_count",
    "open_bag_file",
    "read_cloud",
    "read_depth_image",
    "read_gray_image",
    "read_image_list",
    "read_labelled_scans",
    "read_messages",
    "read_person_tracks",
    "read_pointclouds",
    "read_pose_arrays",
    "read_scans",
    "read_scans_with_tracks",
    "save_npz_cloud",
    "write_cloud",
    "write_pointclouds",
    "write_scans",
]
