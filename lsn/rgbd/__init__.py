"""The RGB-D people detector of the local-surface-normals paper (``SurfaceNormalDetector``)."""

from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import Detection, RGBDFrame, SurfaceNormalDetector

__all__ = ["Detection", "RGBDFrame", "SurfaceNormalConfig", "SurfaceNormalDetector"]
