"""Where the commands write: every ``--out`` / ``--plot`` / ``--out-bag`` path is checked here first.

:func:`check_file` and :func:`check_folder` run before a command does any work (training,
simulation, detection), so a bad output path is reported at once, in one line, never after
minutes of work and never as a traceback. Neither replaces anything: an existing file or a
non-empty folder is refused unless the command was given ``--overwrite``.
"""

from __future__ import annotations

import os
from pathlib import Path

from lsn.errors import OutputError


def _writable_parent(path: Path, option: str) -> None:
    """The nearest existing folder above ``path`` is a folder that can be written (missing ones are made later)."""
    parent = path.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"{option} {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: the folder {parent} cannot be written")


def check_file(path: Path, *, overwrite: bool, option: str = "--out") -> Path:
    """Refuse (:class:`~lsn.errors.OutputError`) to write the file ``path`` unless it can be written as asked.

    Refused: an existing folder; an existing file without ``overwrite``; a place under a file or
    in a folder that cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: a folder; give a file name")
    if path.exists() or path.is_symlink():
        if not overwrite:
            raise OutputError(f"{option} {path}: exists; pass --overwrite to replace it")
        if not os.access(path, os.W_OK):
            raise OutputError(f"{option} {path}: exists and cannot be written")
    _writable_parent(path, option)
    return path


def check_folder(path: Path, *, overwrite: bool, option: str = "--out") -> Path:
    """Refuse (:class:`~lsn.errors.OutputError`) to write into the folder ``path`` unless it can be written as asked.

    Refused: an existing file; a non-empty folder without ``overwrite``; a folder that cannot be
    written; a place under a file.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path}: a file, not a folder")
    if path.is_dir():
        if not overwrite and any(path.iterdir()):
            raise OutputError(f"{option} {path}: a folder that is not empty; pass --overwrite to write into it")
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{option} {path}: the folder cannot be written")
        return path
    _writable_parent(path, option)
    return path


__all__ = ["check_file", "check_folder"]
