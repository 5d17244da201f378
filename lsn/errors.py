"""The exceptions lsn raises on bad input, bad files and misuse.

Every error lsn raises on purpose derives from :class:`LsnError`, so a caller can
catch them all; each also derives from the built-in exception a Python user would
expect (``ValueError`` for bad values, ``OSError`` for files).
"""

from __future__ import annotations

import threading
from typing import Any


class LsnError(Exception):
    """Base class of every error lsn raises on purpose."""


class InputError(LsnError, ValueError):
    """An argument has the wrong shape, dtype, units or values (NaN, inf, empty)."""


class NoFloorError(InputError):
    """No floor was found in a cloud (none in view, or too little of it): give the floor plane or the pose."""


class ConfigError(LsnError, ValueError):
    """A configuration or pipeline file is malformed or has unknown keys."""


class DataFileError(LsnError, OSError):
    """A data file (cloud, bag, image) is missing, truncated, corrupt or lacks what was asked.

    The message always names the file and the problem.
    """


class ModelFileError(LsnError, ValueError):
    """A saved model is corrupt, of another format or version, or does not match the config."""


def _not_fitted_error() -> type[LsnError]:
    from sklearn.exceptions import NotFittedError as SklearnNotFittedError

    class NotFittedError(LsnError, SklearnNotFittedError):
        """A detector or classifier was used before ``fit`` (or ``load``).

        A :class:`sklearn.exceptions.NotFittedError` (so also a ``ValueError`` and an
        ``AttributeError``), as scikit-learn's tools expect of an estimator.
        """

    NotFittedError.__qualname__ = "NotFittedError"  # lsn.errors.NotFittedError: pickles and prints as such
    return NotFittedError


_lazy_lock = threading.Lock()


def __getattr__(name: str) -> Any:
    # NotFittedError derives from scikit-learn's, and importing scikit-learn takes about a
    # second: the class is made on first use, so that importing lsn.errors (the start of every
    # command) stays fast. Made once, under a lock: every `except NotFittedError` sees one class.
    if name != "NotFittedError":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    with _lazy_lock:
        if name not in globals():
            globals()[name] = _not_fitted_error()
    return globals()[name]


class OptionalDependencyError(LsnError, ImportError):
    """An optional extra (e.g. PyTorch for the voxel CNN) is needed but not installed."""


class OutputError(LsnError, OSError):
    """An output path cannot be written as asked.

    It exists and overwriting was not allowed, it is a folder where a file is written (or a
    file where a folder is), or it lies under a file or in a folder that cannot be written.
    The message names the path and the problem.
    """
