"""lsn: finding people in the data of range sensors.

Three detectors (RGB-D local surface normals, 2D laser legs, voxel-space CNN),
a range-sensor simulator with ground truth, and the readers for real recordings.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lsn")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

__all__ = ["__version__"]
