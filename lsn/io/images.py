"""Grey-scale images and folders of labelled images (the voxel CNN's Human/NotHuman crops).

Images are read with Pillow (a dependency of matplotlib, so always installed with lsn), through
:func:`open_image`: an image of more than :data:`lsn.limits.MAX_PIXELS` pixels (a decompression
bomb: a small file that claims huge dimensions) is refused before its pixels are decoded.
"""

from __future__ import annotations

import contextlib
import os
import struct
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lsn.errors import DataFileError, InputError, LsnError
from lsn.limits import MAX_PIXELS

__all__ = ["list_labelled_images", "open_image", "read_gray_image", "read_image_list"]

PathLike = str | os.PathLike[str]
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff")
DEFAULT_CLASSES = ("NotHuman", "Human")


@contextlib.contextmanager
def open_image(path: PathLike, *, max_pixels: int = MAX_PIXELS) -> Iterator[Any]:
    """A Pillow image of ``path``, its pixels loaded, inside a block; any failure -> :class:`DataFileError`.

    Raises
    ------
    DataFileError
        Missing, a folder, not an image, truncated or corrupt, or more than ``max_pixels`` pixels
        (checked from the header, before the pixels are decoded). Errors raised inside the block
        are not converted.
    """
    from PIL import Image, UnidentifiedImageError

    p = Path(path)
    if p.is_dir():
        raise DataFileError(f"{p}: a folder, not an image file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # lsn's own bound is lower
            img = Image.open(p)
        try:
            w, h = img.size
            if w * h > max_pixels:
                raise DataFileError(
                    f"{p}: image of {w} x {h} pixels, more than lsn reads ({max_pixels:,} pixels); refused "
                    "(a decompression bomb?)"
                )
            img.load()
        except BaseException:
            img.close()
            raise
    except FileNotFoundError:
        raise DataFileError(f"{p}: no such image file") from None
    except LsnError:
        raise
    except UnidentifiedImageError as err:
        raise DataFileError(f"{p}: not an image Pillow can read ({err})") from err
    except Image.DecompressionBombError as err:
        raise DataFileError(f"{p}: image too large, refused (a decompression bomb? {err})") from err
    except (OSError, ValueError, SyntaxError, EOFError, MemoryError, TypeError, IndexError, struct.error) as err:
        raise DataFileError(f"{p}: cannot read the image, truncated or corrupt? ({type(err).__name__}: {err})") from err
    with img:
        yield img


def read_gray_image(path: PathLike) -> np.ndarray:
    """Read an image as grey levels.

    Parameters
    ----------
    path : str or PathLike
        Any image Pillow reads; colour images are converted to luminance (ITU-R 601).

    Returns
    -------
    ndarray of shape (h, w), float64 in [0, 1]
        8-bit images divided by 255, 16-bit by 65535.

    Raises
    ------
    DataFileError
        Missing, unreadable, truncated or corrupt file, or more than :data:`lsn.limits.MAX_PIXELS` pixels.
    """
    p = Path(path)
    with open_image(p) as img:
        try:
            if img.mode in ("I;16", "I;16B", "I;16L"):
                return np.asarray(img, dtype=np.float64) / 65535.0
            if img.mode != "L":
                img = img.convert("L")
            return np.asarray(img, dtype=np.float64) / 255.0
        except (OSError, ValueError) as err:
            raise DataFileError(f"{p}: cannot convert the image to grey levels ({err})") from err


def _check_classes(classes: Sequence[str]) -> None:
    if not classes or len(set(classes)) != len(classes):
        raise InputError(f"classes must be distinct folder names, got {list(classes)}")


def list_labelled_images(
    folder: PathLike, classes: Sequence[str] = DEFAULT_CLASSES, *, suffixes: Sequence[str] = IMAGE_SUFFIXES
) -> list[tuple[Path, int]]:
    """The images of a folder laid out one sub-folder per class, with their labels.

    Parameters
    ----------
    folder : str or PathLike
        Holds one sub-folder per class (``Human/``, ``NotHuman/``).
    classes : sequence of str
        The sub-folder names; an image's label is its class's index (default:
        NotHuman -> 0, Human -> 1).
    suffixes : sequence of str
        Image file suffixes to take (case-insensitive).

    Returns
    -------
    list of (Path, int)
        Sorted by class, then file name.

    Raises
    ------
    DataFileError
        The folder or a class sub-folder is missing.
    """
    _check_classes(classes)
    root = Path(folder)
    if not root.is_dir():
        raise DataFileError(f"{root}: no such folder")
    wanted = {s.lower() for s in suffixes}
    out: list[tuple[Path, int]] = []
    for label, name in enumerate(classes):
        sub = root / name
        if not sub.is_dir():
            have = sorted(p.name for p in root.iterdir() if p.is_dir())
            raise DataFileError(f"{root}: no class folder {name!r} (sub-folders: {have})")
        with os.scandir(sub) as entries:
            names = sorted(e.name for e in entries if e.is_file() and os.path.splitext(e.name)[1].lower() in wanted)
        out.extend((sub / n, label) for n in names)
    return out


def read_image_list(
    list_file: PathLike, classes: Sequence[str] = DEFAULT_CLASSES, *, root: PathLike | None = None
) -> list[tuple[Path, int]]:
    """A text file of ``Class/image.jpg`` lines (e.g. ``indoor_first_set.txt``) -> [(path, label)].

    Paths are relative to ``root`` (default: the list file's folder); the label is the
    index in ``classes`` of each line's first path component. Blank lines and lines
    starting with ``#`` are skipped.

    Raises
    ------
    DataFileError
        The list is missing, names an unknown class, or names files that do not exist.
    """
    _check_classes(classes)
    lf = Path(list_file)
    if not lf.is_file():
        raise DataFileError(f"{lf}: no such file")
    base = Path(root) if root is not None else lf.parent
    try:
        lines = lf.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise DataFileError(f"{lf}: cannot read as text ({err})") from err
    out: list[tuple[Path, int]] = []
    missing: list[str] = []
    for num, line in enumerate(lines, start=1):
        entry = line.strip()
        if not entry or entry.startswith("#"):
            continue
        cls = Path(entry).parts[0]
        if cls not in classes or len(Path(entry).parts) < 2:
            raise DataFileError(f"{lf}: line {num} {entry!r} is not in a class folder of {list(classes)}")
        path = base / entry
        if not path.is_file():
            missing.append(entry)
        out.append((path, classes.index(cls)))
    if missing:
        raise DataFileError(f"{lf}: {len(missing)} listed images do not exist under {base}, e.g. {missing[:3]}")
    return out
