"""Where the real recordings are: one setting, ``LSN_DATA_DIR``.

The shared recordings are never copied into the repository; by default lsn looks
for them in ``../shared/data`` beside the repository (the layout of the team's
machines and of CI). Derived files (an unzipped bag, extracted features) go to
:func:`cache_dir`, never beside the data, which may be read-only.
"""

from __future__ import annotations

import os
from pathlib import Path

from lsn.errors import DataFileError

_REPO_ROOT = Path(__file__).resolve().parent.parent


def data_dir() -> Path:
    """The folder of real recordings: ``$LSN_DATA_DIR`` or ``<repo>/../shared/data``."""
    env = os.environ.get("LSN_DATA_DIR")
    return Path(env).expanduser() if env else _REPO_ROOT.parent / "shared" / "data"


def data_path(*parts: str) -> Path:
    """Path of a file under :func:`data_dir`; raises :class:`DataFileError` when it is missing."""
    path = data_dir().joinpath(*parts)
    if not path.exists():
        raise DataFileError(
            f"{path}: not found. Set LSN_DATA_DIR to the folder of the shared recordings "
            f"(now {data_dir()})."
        )
    return path


def cache_dir() -> Path:
    """A writable folder for derived files: ``$LSN_CACHE_DIR`` or ``~/.cache/lsn``."""
    env = os.environ.get("LSN_CACHE_DIR")
    path = Path(env).expanduser() if env else Path.home() / ".cache" / "lsn"
    path.mkdir(parents=True, exist_ok=True)
    return path
