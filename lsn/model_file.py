"""The one safe model-file format of lsn: an ``.npz`` of numeric arrays plus JSON metadata.

A model file is an ``.npz`` archive read with ``allow_pickle=False`` (loading never runs
code). It holds the model's arrays (stored under ``a_<name>``) and one ``meta_json`` array of
UTF-8 JSON: the caller's metadata (config, feature layout, training info) plus ``format``,
``format_version``, ``lsn_version`` and the SHA-256 of every array (dtype, shape and bytes).

:func:`load_arrays` refuses, with :class:`~lsn.errors.ModelFileError`, a missing or
unreadable file, one without metadata, of another format or format version, written by
another lsn minor version, or whose arrays do not match their recorded checksums.

:func:`check_version` is the one version rule of every lsn model file, this format's and the
voxel CNN's (``.npz`` of tensors plus a ``.json``) alike: the file's ``format`` and
``format_version`` must be those the reader reads, and its ``lsn_version`` of the same minor
version as this lsn (0.1.x reads 0.1.y); anything else is refused, saying what the file is,
what this lsn reads, and how to retrain.

The metadata is bounded (:data:`lsn.limits.MAX_JSON_BYTES`, checked before it is unpacked, and
:data:`lsn.limits.MAX_JSON_DEPTH` levels), and so is the archive (:func:`lsn.npz.read_npz`).

A file of the first RGB-D layout (``metadata`` JSON, bare array names, one SHA-256 over a
fixed list of arrays) is refused with a message that says so. The archive itself is read by
:func:`lsn.npz.read_npz` (numeric arrays only, bounded in size).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from lsn import __version__
from lsn.errors import DataFileError, InputError, ModelFileError
from lsn.limits import MAX_JSON_BYTES, parse_json
from lsn.npz import read_npz

_META = "meta_json"
_PREFIX = "a_"
_RESERVED = ("format", "format_version", "lsn_version", "sha256")


def array_digests(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    """SHA-256 (hex) of each array's dtype, shape and bytes, by name."""
    out = {}
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h = hashlib.sha256()
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
        out[key] = h.hexdigest()
    return out


def save_arrays(
    path: str | Path,
    arrays: dict[str, np.ndarray],
    metadata: dict[str, Any],
    format: str,
    format_version: int,
    *,
    add_suffix: bool = True,
) -> Path:
    """Write numeric ``arrays`` and JSON-able ``metadata`` to one ``.npz`` model file.

    Parameters
    ----------
    path : str or Path
        Where to write; ``.npz`` is appended when missing and ``add_suffix`` is true.
    arrays : dict of str to ndarray
        Numeric arrays only (object arrays are refused with :class:`InputError`).
    metadata : dict
        JSON-able; must not use the keys ``format``, ``format_version``, ``lsn_version``, ``sha256``.
    format, format_version
        What the file holds; :func:`load_arrays` must be asked for the same.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    if add_suffix and path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    clash = [k for k in _RESERVED if k in metadata]
    if clash:
        raise InputError(f"model metadata may not set {', '.join(clash)} (written by lsn.model_file)")
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    for key, a in arrays.items():
        if a.dtype == object:
            raise InputError(f"model array {key!r} has dtype object; only numeric arrays can be saved")
    meta = dict(metadata)
    meta.update(format=format, format_version=format_version, lsn_version=__version__, sha256=array_digests(arrays))
    payload = {_PREFIX + k: v for k, v in arrays.items()}
    payload[_META] = np.frombuffer(json.dumps(meta, sort_keys=True).encode("utf-8"), dtype=np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:  # an open file: np.savez would append ".npz" to a name
        np.savez_compressed(fh, **payload)
    return path


def load_arrays(
    path: str | Path,
    format: str,
    format_version: int,
    *,
    retrain_hint: str = "",
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a model file of ``format`` / ``format_version``; never unpickles.

    Parameters
    ----------
    path : str or Path
    format, format_version
        The format this caller reads.
    retrain_hint : str
        Appended to the message refusing another lsn version or the older layout (e.g. the command to retrain).

    Returns
    -------
    arrays : dict of str to ndarray
    metadata : dict
        Everything recorded, including ``format``, ``format_version``, ``lsn_version``.

    Raises
    ------
    ModelFileError
        Missing, not an npz, without metadata, metadata too large or too deeply nested, of
        another format, format version or lsn version, or whose arrays do not match their
        recorded SHA-256 (tampered or corrupt).
    """
    path = Path(path)
    contents, meta = _read(path, retrain_hint)
    check_version(meta, path, format, format_version, retrain_hint=retrain_hint)
    arrays = {k[len(_PREFIX) :]: v for k, v in contents.items() if k.startswith(_PREFIX)}
    odd = sorted(k for k, v in arrays.items() if v.dtype.kind not in "biuf")
    if odd:
        raise ModelFileError(f"{path}: array(s) {', '.join(odd)} are not numeric; not an lsn model file")
    bad = _mismatched(arrays, meta)
    if bad is None:
        raise ModelFileError(f"{path}: the arrays do not match the list recorded in the metadata")
    if bad:
        raise ModelFileError(
            f"{path}: array(s) {', '.join(bad)} do not match their recorded checksum SHA-256 (corrupt or edited)"
        )
    return arrays, meta


def _mismatched(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> list[str] | None:
    """The arrays whose SHA-256 differs from the one recorded in ``meta`` (sorted; [] if none), or None when the
    recorded list of arrays is not this one."""
    expected = meta.get("sha256")
    if not isinstance(expected, dict) or set(expected) != set(arrays):
        return None
    got = array_digests(arrays)
    return sorted(k for k in arrays if got[k] != expected[k])  # (a non-string digest never equals)


def _read(path: Path, retrain_hint: str = "") -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The archive's arrays (``a_*``) and its metadata, bounded; no format or version check yet."""
    if path.is_dir():
        raise ModelFileError(f"{path}: a folder, not a model file")
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file")
    try:
        contents = read_npz(path, what="lsn model file", member_bytes={_META: MAX_JSON_BYTES + 128})
    except DataFileError as exc:
        raise ModelFileError(str(exc)) from exc
    hint = f"; {retrain_hint}" if retrain_hint else ""
    if _META not in contents:
        if "metadata" in contents:  # the layout of lsn's first RGB-D models, no longer read
            raise ModelFileError(f"{path}: a model of an older lsn layout (before per-array checksums){hint}")
        raise ModelFileError(f"{path}: no metadata ({_META}); not an lsn model file")
    raw = contents.pop(_META)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise ModelFileError(f"{path}: metadata must be a 1-d uint8 array of JSON, got {raw.dtype} {raw.shape}")
    meta = parse_json(raw.tobytes(), path, what="metadata", error=ModelFileError)
    if not isinstance(meta, dict):
        raise ModelFileError(f"{path}: metadata is not a JSON object")
    return contents, meta


def describe_model(path: str | Path) -> list[str]:
    """Lines describing an lsn model file (``lsn info``): format, versions, detector, size, training.

    Reads it as :func:`load_arrays` does (bounded, never unpickles) but checks neither the format
    nor the lsn version, so that a file another lsn wrote can be described; the last line says
    whether this lsn reads it. The checksums are checked.
    """
    path = Path(path)
    contents, meta = _read(path)
    arrays = {k[len(_PREFIX) :]: v for k, v in contents.items() if k.startswith(_PREFIX)}
    ok = _mismatched(arrays, meta) == []
    n_bytes = sum(int(v.nbytes) for v in arrays.values())
    lines = [
        f"{path}: lsn model file, format {meta.get('format')!r} version {meta.get('format_version')}, written by lsn "
        f"{meta.get('lsn_version')} (this lsn {__version__})",
        f"  detector: {meta.get('detector', '?')}; {len(arrays)} arrays, {n_bytes / 1e6:.2f} MB; checksums "
        + ("match" if ok else "DO NOT match (corrupt or edited)"),
    ]
    size = [f"{k} {meta[k]}" for k in ("n_trees", "n_features") if k in meta]
    if size:
        lines.append("  " + ", ".join(size))
    training = meta.get("training")
    if isinstance(training, dict) and training:
        shown = {k: v for k, v in training.items() if isinstance(v, (int, float, str, bool))}
        lines.append("  training: " + ", ".join(f"{k} {v}" for k, v in sorted(shown.items())[:12]))
    same_minor = _minor(meta.get("lsn_version")) == _minor(__version__)
    lines.append("  this lsn " + ("reads it" if same_minor and ok else "does not read it (retrain it with this lsn)"))
    return lines


def check_version(
    meta: dict[str, Any], path: str | Path, format: str, format_version: int, *, retrain_hint: str = ""
) -> None:
    """The one version rule of lsn's model files; raises unless ``meta`` is of a version this lsn reads.

    Parameters
    ----------
    meta : dict
        The file's metadata, with the ``format``, ``format_version`` and ``lsn_version`` it was written with.
    path : str or Path
        The file, for the message.
    format, format_version
        What this caller reads.
    retrain_hint : str
        Appended to the refusal of another version (e.g. the command that retrains the model).

    Raises
    ------
    ModelFileError
        Another ``format``; another ``format_version`` (the message gives the file's and the one
        this lsn reads); or written by another lsn minor version (``0.1.x`` reads ``0.1.y`` only).
    """
    hint = f"; {retrain_hint}" if retrain_hint else ""
    if meta.get("format") != format:
        raise ModelFileError(f"{path}: not a {format} model (format {meta.get('format')!r}, expected {format!r})")
    if meta.get("format_version") != format_version:
        raise ModelFileError(
            f"{path}: model format version {meta.get('format_version')!r}; this lsn reads version {format_version}{hint}"
        )
    if _minor(meta.get("lsn_version")) != _minor(__version__):
        raise ModelFileError(f"{path}: written by lsn {meta.get('lsn_version')}, this is lsn {__version__}{hint}")


def _minor(version: Any) -> tuple[str, ...]:
    return tuple(str(version).split(".")[:2])


__all__ = ["array_digests", "check_version", "load_arrays", "save_arrays"]
