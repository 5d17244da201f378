"""The exceptions lsn raises on bad input, bad files and misuse.

Every error lsn raises on purpose derives from :class:`LsnError`, so a caller can
catch them all; each also derives from the built-in exception a Python user would
expect (``ValueError`` for bad values, ``OSError`` for files).
"""

from __future__ import annotations


class LsnError(Exception):
    """Base class of every error lsn raises on purpose."""


class InputError(LsnError, ValueError):
    """An argument has the wrong shape, dtype, units or values (NaN, inf, empty)."""


class ConfigError(LsnError, ValueError):
    """A configuration or pipeline file is malformed or has unknown keys."""


class DataFileError(LsnError, OSError):
    """A data file (cloud, bag, image) is missing, truncated, corrupt or lacks what was asked.

    The message always names the file and the problem.
    """


class ModelFileError(LsnError, ValueError):
    """A saved model is corrupt, of another format or version, or does not match the config."""


class NotFittedError(LsnError, ValueError):
    """A detector or classifier was used before ``fit`` (or ``load``)."""


class OptionalDependencyError(LsnError, ImportError):
    """An optional extra (e.g. PyTorch for the voxel CNN) is needed but not installed."""
