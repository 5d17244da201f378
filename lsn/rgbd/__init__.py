"""The RGB-D people detector of the local-surface-normals paper (``SurfaceNormalDetector``)."""

from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import Detection, RGBDFrame, SurfaceNormalDetector
from lsn.rgbd.floor import FloorTracker

__all__ = ["Detection", "FloorTracker", "RGBDFrame", "SurfaceNormalConfig", "SurfaceNormalDetector"]
