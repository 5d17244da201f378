"""The static background of a fixed camera: :class:`lsn.background.StaticBackground` (its home since the laser
detector shares it), importable from here as before."""

from lsn.background import BackgroundConfig, StaticBackground

__all__ = ["BackgroundConfig", "StaticBackground"]
