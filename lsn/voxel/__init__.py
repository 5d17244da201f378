"""The voxel-space CNN people detector (Dybedal et al.): multi-sensor merge, cluster flattening, a small CNN.

Everything here imports without PyTorch; the CNN's entry points raise
:class:`lsn.errors.OptionalDependencyError` with the install command when it is missing.
"""

from lsn.voxel.clustering import (
    Cluster,
    ClusterConfig,
    candidate_clusters,
    candidate_mask,
    cluster_voxels,
    is_candidate,
)
from lsn.voxel.cnn import PRESETS, CnnConfig, TrainConfig, VoxelImageClassifier
from lsn.voxel.detector import VoxelCnnDetector, VoxelDetection, VoxelDetectorConfig
from lsn.voxel.flatten import flatten_box, flatten_cluster
from lsn.voxel.merge import MergeConfig, VoxelCloud, merge_clouds

__all__ = [
    "PRESETS", "Cluster", "ClusterConfig", "CnnConfig", "MergeConfig", "TrainConfig", "VoxelCloud",
    "VoxelCnnDetector", "VoxelDetection", "VoxelDetectorConfig", "VoxelImageClassifier",
    "candidate_clusters", "candidate_mask", "cluster_voxels", "flatten_box", "flatten_cluster", "is_candidate", "merge_clouds",
]
