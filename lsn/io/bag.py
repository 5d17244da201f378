"""ROS bags (ROS 1 ``.bag``; ROS 2 folders, ``.db3`` and ``.mcap``) read without ROS, through ``rosbags``.

Messages are decoded with the type definitions stored in the bag itself, so types that
exist only there (``leg_tracker/Person`` of the benchmark bags) decode like standard ones;
a ROS 2 bag without stored definitions falls back to the standard ROS 2 types.

Message types are named as ``rosbags`` names them (``sensor_msgs/msg/LaserScan``); the
readers accept either that or the ROS 1 spelling (``sensor_msgs/LaserScan``).

Stamps are in seconds: the message header's stamp, or, where a message has no header or
its stamp is zero (unset, as in the leg bags' PoseArrays), the time the bag recorded it.

Every problem with a file (missing, not a bag, truncated, corrupt, no such topic, a topic
of another type than the reader decodes) raises :class:`~lsn.errors.DataFileError`
naming the file and the problem.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import shutil
import tempfile
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lsn.data import cache_dir
from lsn.errors import DataFileError, InputError, LsnError
from lsn.io.fields import Cloud, cloud_from_fields
from lsn.limits import MAX_JSON_DEPTH, MAX_RATIO, read_text, unpack_bound
from lsn.scan import LaserScan

__all__ = [
    "list_topics",
    "message_count",
    "open_bag_file",
    "read_labelled_scans",
    "read_messages",
    "read_person_tracks",
    "read_pointclouds",
    "iter_pointclouds",
    "read_pose_arrays",
    "read_scans",
    "iter_scans",
    "read_scans_with_tracks",
    "write_pointclouds",
    "write_scans",
]

log = logging.getLogger(__name__)

PathLike = str | os.PathLike[str]
StampSource = Literal["header", "record"]

_ROS1_MAGIC = b"#ROSBAG V2.0\n"
_ROS2_SUFFIXES = (".db3", ".mcap")
LASER_SCAN = "sensor_msgs/msg/LaserScan"
POSE_ARRAY = "geometry_msgs/msg/PoseArray"
POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"


def _norm_type(msgtype: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` -> ``pkg/msg/Type``."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return msgtype


# --------------------------------------------------------------------------------------
# Opening


def open_bag_file(path: PathLike) -> Path:
    """The path ``rosbags`` can open for ``path``; a zipped bag is unzipped once into the cache.

    Parameters
    ----------
    path : str or PathLike
        A ROS 1 ``.bag``, a ROS 2 folder (with ``metadata.yaml``), ``.db3`` or ``.mcap``,
        or a ``.zip`` holding one of them. A zip is extracted into
        ``lsn.data.cache_dir()/bags/`` (never beside the data, which may be read-only),
        keyed by the zip's name, size and modification time, and reused afterwards. The unzip is
        bounded (at most :data:`lsn.limits.MAX_RATIO` times the zip's size, 64 MiB always allowed, and
        :data:`MAX_UNZIP_BYTES`), goes to a temporary folder renamed when complete, and leaves
        nothing behind when it fails.

    Returns
    -------
    Path
        The bag file or ROS 2 folder.

    Raises
    ------
    DataFileError
        The path does not exist, is not a bag, or the zip is corrupt, unpacks to more than its
        bound, has unsafe member paths or holds no bag.
    """
    p = Path(path).expanduser()
    if not p.exists():
        raise DataFileError(f"{p}: no such bag file or folder")
    if p.is_file() and p.suffix.lower() == ".zip":
        return _unzip_bag(p)
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise DataFileError(f"{p}: a folder but not a ROS 2 bag (no metadata.yaml)")
        return p
    if p.suffix.lower() in _ROS2_SUFFIXES:
        return p
    try:
        with p.open("rb") as fh:
            head = fh.read(len(_ROS1_MAGIC))
    except OSError as err:
        raise DataFileError(f"{p}: cannot read ({err})") from err
    if head != _ROS1_MAGIC:
        raise DataFileError(
            f"{p}: not a ROS bag (a ROS 1 bag starts with '#ROSBAG V2.0', this file with {head[:13]!r})"
        )
    if p.suffix != ".bag":
        raise DataFileError(f"{p}: a ROS 1 bag, but rosbags opens ROS 1 bags only under a name ending in .bag")
    return p


MAX_UNZIP_BYTES = 16 << 30
"""Most bytes a zipped bag may unpack to (16 GiB); it must also stay within :func:`lsn.limits.unpack_bound` of the zip."""


def _unzip_bag(zpath: Path) -> Path:
    st = zpath.stat()
    key = hashlib.sha1(f"{zpath.resolve()}|{st.st_size}|{st.st_mtime_ns}".encode()).hexdigest()[:12]
    stem = zpath.name[: -len(".zip")]
    try:
        target = cache_dir() / "bags" / f"{stem}-{key}"
        if not target.is_dir():
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{stem}-", dir=target.parent))
            try:
                _extract(zpath, tmp, unpack_bound(st.st_size, MAX_UNZIP_BYTES))
                tmp.rename(target)
            except OSError as err:
                shutil.rmtree(tmp, ignore_errors=True)
                if not target.is_dir() or isinstance(err, LsnError):  # else another process finished first: use its copy
                    raise
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
            log.info("unzipped %s into %s", zpath, target)
    except LsnError:
        raise
    except OSError as err:
        raise DataFileError(f"{zpath}: cannot unzip into lsn's cache folder (LSN_CACHE_DIR): {err}") from err
    found = _find_bag(target)
    if found is None:
        raise DataFileError(f"{zpath}: the zip holds no ROS bag (.bag, .db3, .mcap or metadata.yaml)")
    return found


def _extract(zpath: Path, folder: Path, bound: int) -> None:
    """Unpack every member of ``zpath`` into ``folder``, at most ``bound`` bytes in all, counting what is written.

    The zip headers' sizes are checked first; the bytes are counted again while they are written
    (a member that unpacks to more than its header says is refused too).
    """
    try:
        with zipfile.ZipFile(zpath) as zf:
            members = zf.infolist()
            for m in members:
                parts = Path(m.filename).parts
                if Path(m.filename).is_absolute() or ".." in parts:
                    raise DataFileError(f"{zpath}: refusing zip member with unsafe path {m.filename!r}")
            total = sum(m.file_size for m in members)
            if total > bound:
                raise DataFileError(
                    f"{zpath}: would unpack to {total:,} bytes from {zpath.stat().st_size:,}, more than lsn's bound "
                    f"of {bound:,} (at most {MAX_RATIO} times the zip); refused"
                )
            written = 0
            for m in members:
                dest = folder / m.filename
                if m.is_dir():
                    dest.mkdir(parents=True, exist_ok=True)
                    continue
                dest.parent.mkdir(parents=True, exist_ok=True)
                with zf.open(m) as src, dest.open("wb") as out:
                    left = m.file_size
                    while chunk := src.read(1 << 20):
                        left -= len(chunk)
                        written += len(chunk)
                        if left < 0 or written > bound:
                            raise DataFileError(f"{zpath}: member {m.filename!r} unpacks to more than its header says; refused")
                        out.write(chunk)
    except LsnError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, ValueError, NotImplementedError,
            RuntimeError) as err:
        raise DataFileError(f"{zpath}: not a readable zip file, truncated or corrupt? ({type(err).__name__}: {err})") from err
    except OSError as err:
        raise DataFileError(f"{zpath}: cannot unzip ({err})") from err


def _find_bag(folder: Path) -> Path | None:
    for meta in sorted(folder.rglob("metadata.yaml")):
        return meta.parent
    for pattern in ("*.bag", "*.mcap", "*.db3"):
        for f in sorted(folder.rglob(pattern)):
            return f
    return None


@contextmanager
def _open_reader(path: PathLike) -> Iterator[tuple[Any, Path]]:
    """An open ``AnyReader`` and the path to name in messages; any failure -> DataFileError."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    src = Path(path).expanduser()  # errors name the file the caller gave, not its unzipped copy
    bag = open_bag_file(src)
    if bag.is_dir():
        _check_ros2_metadata(bag / "metadata.yaml", src)
        _check_ros2_file_compression(bag, src)
    _bound_ros2_decompression()
    try:
        reader = AnyReader([bag], default_typestore=get_typestore(Stores.LATEST))
        reader.open()
    except LsnError:
        raise
    except Exception as err:  # rosbags raises many types on a bad file; one clear error here
        raise DataFileError(
            f"{src}: cannot open as a ROS bag, truncated or corrupt? ({type(err).__name__}: {err})"
        ) from err
    try:
        _bound_ros1_chunks(reader, src)
        yield reader, src
    finally:
        reader.close()


_YAML_ALIAS = re.compile(r"(?:^|[\s\[{,:-])[&*][A-Za-z0-9_]")


def _check_ros2_metadata(meta: Path, src: Path) -> None:
    """Refuse a ROS 2 ``metadata.yaml`` that would take the YAML parser minutes or gigabytes.

    Its size is bounded (:data:`lsn.limits.MAX_JSON_BYTES`), its nesting too
    (:data:`lsn.limits.MAX_JSON_DEPTH` brackets or indentation levels: ruamel takes minutes on
    5,000 nested brackets), and anchors and aliases (``&a`` / ``*a``: a "billion laughs" file
    expands nine-fold per level) are refused; rosbag2 never writes them.
    """
    if not meta.is_file():
        return
    text = read_text(meta, what="ROS 2 bag metadata file")  # bounded size, UTF-8
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    indent = max((len(ln) - len(ln.lstrip(" ")) for ln in text.splitlines()), default=0)
    if deepest > MAX_JSON_DEPTH or indent > 4 * MAX_JSON_DEPTH:
        raise DataFileError(f"{src}: metadata.yaml is nested too deeply (more than {MAX_JSON_DEPTH} levels); refused")
    if _YAML_ALIAS.search(text):
        raise DataFileError(f"{src}: metadata.yaml uses YAML anchors or aliases (&name, *name), which rosbag2 never "
                            "writes; refused")


_COMPRESSION_MODE = re.compile(r"^\s*compression_mode:\s*['\"]?([A-Za-z]*)", re.M)


def _check_ros2_file_compression(bag: Path, src: Path) -> None:
    """Refuse a file-compressed ROS 2 bag whose storage files would unpack past :func:`lsn.limits.unpack_bound`.

    rosbags unpacks every ``.zstd`` storage file of such a bag into a temporary folder on open, whatever
    it holds; here each is first streamed through the decompressor, counting, nothing kept.
    """
    meta = bag / "metadata.yaml"
    m = _COMPRESSION_MODE.search(read_text(meta, what="ROS 2 bag metadata file")) if meta.is_file() else None
    if not m or m.group(1).lower() != "file":
        return
    zstd = _zstd()
    for path in sorted(bag.glob("*.zstd")):
        bound, size = unpack_bound(path.stat().st_size), 0
        try:
            with path.open("rb") as raw, zstd.open(raw, "rb") as f:
                while block := f.read(1 << 20):
                    size += len(block)
                    if size > bound:
                        raise DataFileError(f"{src}: {path.name} would unpack to more than {bound:,} bytes from "
                                            f"{path.stat().st_size:,} (lsn's bound, {MAX_RATIO} times); refused")
        except LsnError:
            raise
        except Exception as err:  # a damaged zstd stream
            raise DataFileError(f"{src}: {path.name} is not a readable zstd file ({type(err).__name__}: {err})") from err


def _zstd() -> Any:
    try:
        from compression import zstd  # Python >= 3.14
    except ImportError:
        from backports import zstd  # what rosbags uses before 3.14
    return zstd


def _bound_ros2_decompression() -> None:
    """Bound what rosbags unpacks from one ROS 2 message or MCAP chunk (zstd, lz4) to :func:`lsn.limits.unpack_bound`.

    rosbags unpacks a message of a message-compressed bag and an MCAP chunk in one call, whatever it
    holds: a few kB can claim gigabytes. Its module-level decompressors are replaced, once, by bounded
    ones that stop at the bound with a DataFileError and otherwise return the same bytes.
    """
    import lz4.frame
    from rosbags.rosbag2 import reader as ros2_reader
    from rosbags.rosbag2 import storage_mcap

    if getattr(ros2_reader, "_lsn_bounded", False):
        return
    zstd = _zstd()
    where = Path("ROS 2 bag")

    class _BoundedZstd:
        open = staticmethod(zstd.open)

        @staticmethod
        def decompress(data: bytes) -> bytes:
            return _bounded_decompressor(zstd.ZstdDecompressor, unpack_bound(len(data)), where, -1)(data)

    def chunk(make: Any) -> Any:
        def decompress(data: bytes, size: int) -> bytes:
            bound = min(unpack_bound(len(data)), int(size) + 1)  # rosbags then checks the declared size
            return _bounded_decompressor(make, bound, where, -1)(data)

        return decompress

    ros2_reader.zstd = _BoundedZstd  # the name rosbags' ROS 2 reader calls (message mode)
    storage_mcap.DECOMPRESSORS.update({"zstd": chunk(zstd.ZstdDecompressor), "lz4": chunk(lz4.frame.LZ4FrameDecompressor)})
    ros2_reader._lsn_bounded = True


def _bound_ros1_chunks(reader: Any, src: Path) -> None:
    """Make every compressed chunk of a ROS 1 bag unpack to at most :func:`lsn.limits.unpack_bound` of its size.

    rosbags unpacks a bz2 or lz4 chunk in one call, whatever it holds: a 200 kB chunk of
    bz2-packed zeros would take 4 GiB. The chunks' decompressors are replaced (on this reader
    only) by bounded ones that stop at the bound with a DataFileError.
    """
    import bz2

    import lz4.frame
    from rosbags.rosbag1 import Reader as Reader1

    kinds = {bz2.decompress: bz2.BZ2Decompressor, lz4.frame.decompress: lz4.frame.LZ4FrameDecompressor}
    for r in getattr(reader, "readers", ()):
        if not isinstance(r, Reader1):
            continue
        for pos, chunk in list(r.chunks.items()):
            make = kinds.get(chunk.decompressor)
            if make is not None:
                bound = unpack_bound(chunk.datasize)
                r.chunks[pos] = chunk._replace(decompressor=_bounded_decompressor(make, bound, src, pos))


def _bounded_decompressor(make: Any, bound: int, src: Path, pos: int) -> Any:
    what = f"the chunk at byte {pos}" if pos >= 0 else "a compressed message or chunk"

    def decompress(data: bytes) -> bytes:
        parts, size = [], 0
        while data:  # one stream after another, as bz2.decompress does
            d = make()
            part = d.decompress(data, max_length=bound - size + 1)
            size += len(part)
            if size > bound:
                raise DataFileError(f"{src}: {what} would unpack to more than {bound:,} bytes "
                                    f"from {len(data):,} (lsn's bound, {MAX_RATIO} times); refused")
            if not d.eof:
                raise DataFileError(f"{src}: {what} is truncated or corrupt")
            parts.append(part)
            data = d.unused_data
        return b"".join(parts)

    return decompress


def _topics_text(reader: Any) -> str:
    return ", ".join(f"{t} ({info.msgtype})" for t, info in sorted(reader.topics.items())) or "no topics"


def _connections(reader: Any, bag: Path, topic: str, accepted: Sequence[str] | None, what: str) -> list[Any]:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        raise DataFileError(f"{bag}: no topic {topic!r}; the bag has: {_topics_text(reader)}")
    if accepted is not None:
        ok = {_norm_type(t) for t in accepted}
        for c in conns:
            if _norm_type(c.msgtype) not in ok:
                raise DataFileError(
                    f"{bag}: topic {topic!r} holds {c.msgtype} messages; {what} reads {' or '.join(sorted(ok))}"
                )
    return conns


def _iter_raw(reader: Any, bag: Path, conns: list[Any]) -> Iterator[tuple[Any, int, Any]]:
    """(connection, record time ns, decoded message); read or decode failures -> DataFileError."""
    gen = reader.messages(connections=conns)
    index = 0
    while True:
        try:
            conn, t_ns, raw = next(gen)
        except StopIteration:
            return
        except LsnError:
            raise
        except Exception as err:
            raise DataFileError(
                f"{bag}: cannot read message {index} (truncated or corrupt bag? {type(err).__name__}: {err})"
            ) from err
        try:
            msg = reader.deserialize(raw, conn.msgtype)
        except Exception as err:
            raise DataFileError(
                f"{bag}: message {index} on {conn.topic} ({conn.msgtype}) cannot be decoded "
                f"({type(err).__name__}: {err})"
            ) from err
        index += 1
        yield conn, int(t_ns), msg


def _stamp(header: Any, t_ns: int) -> float:
    sec, nsec = int(header.stamp.sec), int(header.stamp.nanosec)
    if sec == 0 and nsec == 0:
        return t_ns * 1e-9
    return sec + nsec * 1e-9


# --------------------------------------------------------------------------------------
# Generic


def list_topics(path: PathLike) -> dict[str, str]:
    """Topic -> message type (``pkg/msg/Type``) of every topic in the bag."""
    with _open_reader(path) as (reader, _):
        return {t: str(info.msgtype) for t, info in sorted(reader.topics.items())}


def message_count(path: PathLike, topic: str) -> int:
    """Number of messages on ``topic``; DataFileError (listing the topics) when it is absent."""
    with _open_reader(path) as (reader, bag):
        topics = reader.topics
        if topic not in topics:
            raise DataFileError(f"{bag}: no topic {topic!r}; the bag has: {_topics_text(reader)}")
        return int(topics[topic].msgcount)


def read_messages(path: PathLike, topic: str) -> Iterator[tuple[float, Any]]:
    """Every message on ``topic``, decoded, with the time the bag recorded it (s), lazily.

    Works for any type whose definition the bag stores, e.g. ``leg_tracker/msg/Person``.
    The messages are ``rosbags`` dataclasses (fields as in the ``.msg`` definition).
    """
    with _open_reader(path) as (reader, bag):
        conns = _connections(reader, bag, topic, None, "read_messages")
        for _, t_ns, msg in _iter_raw(reader, bag, conns):
            yield t_ns * 1e-9, msg


# --------------------------------------------------------------------------------------
# LaserScan


def _scan_from_msg(msg: Any, t_ns: int, bag: Path, stamp: StampSource) -> LaserScan:
    try:  # a message built by hand may hold anything: strings, None, a header without a stamp
        ranges = np.asarray(msg.ranges, dtype=np.float64)
        inten = np.asarray(msg.intensities, dtype=np.float64)
        if inten.shape != ranges.shape:
            if inten.size:
                log.warning("%s: scan with %d intensities for %d ranges; intensities dropped", bag, inten.size,
                            ranges.size)
            inten = None
        return LaserScan(
            ranges=ranges,
            angle_min=float(msg.angle_min),
            angle_increment=float(msg.angle_increment),
            range_min=float(msg.range_min),
            range_max=float(msg.range_max),
            stamp=_stamp(msg.header, t_ns) if stamp == "header" else t_ns * 1e-9,
            frame_id=str(msg.header.frame_id),
            intensities=inten,
        )
    except (InputError, TypeError, ValueError, AttributeError) as err:
        raise DataFileError(f"{bag}: invalid LaserScan recorded at {t_ns * 1e-9:.6f} s ({err})") from err


def _check_stamp(stamp: str) -> None:
    if stamp not in ("header", "record"):
        raise InputError(f"stamp must be 'header' or 'record', got {stamp!r}")


def iter_scans(path: PathLike, topic: str, *, stamp: StampSource = "header") -> Iterator[LaserScan]:
    """The ``sensor_msgs/LaserScan`` messages of ``topic`` as :class:`~lsn.scan.LaserScan`, lazily.

    Parameters
    ----------
    path : str or PathLike
        The bag (see :func:`open_bag_file`).
    topic : str
        A LaserScan topic.
    stamp : {"header", "record"}
        ``"header"``: the scan header's stamp (the record time if it is zero);
        ``"record"``: the time the bag recorded the message (one clock for all topics).

    Yields
    ------
    LaserScan
        Raw ranges (float64) as recorded: no-return beams (inf, NaN, 0, out of limits)
        stay as they were, see :meth:`LaserScan.valid`. Empty intensities -> None.
    """
    _check_stamp(stamp)
    with _open_reader(path) as (reader, bag):
        conns = _connections(reader, bag, topic, (LASER_SCAN,), "read_scans")
        for _, t_ns, msg in _iter_raw(reader, bag, conns):
            yield _scan_from_msg(msg, t_ns, bag, stamp)


def read_scans(path: PathLike, topic: str, *, stamp: StampSource = "header") -> list[LaserScan]:
    """All scans of ``topic`` (see :func:`iter_scans`)."""
    return list(iter_scans(path, topic, stamp=stamp))


# --------------------------------------------------------------------------------------
# PoseArray, people


def _pose_xyz(pose: Any, dims: int) -> tuple[float, ...]:
    p = pose.position
    return (p.x, p.y, p.z)[:dims]


def _check_dims(dims: int) -> None:
    if dims not in (2, 3):
        raise InputError(f"dims must be 2 or 3, got {dims!r}")


def read_pose_arrays(path: PathLike, topic: str, *, dims: int = 2) -> list[tuple[float, np.ndarray]]:
    """``geometry_msgs/PoseArray`` messages as (stamp s, positions of shape (n, dims) float64).

    ``dims=2`` gives x, y (the leg bags' cluster positions, laser frame); ``dims=3`` adds z.
    An empty PoseArray gives shape (0, dims).
    """
    _check_dims(dims)
    out: list[tuple[float, np.ndarray]] = []
    with _open_reader(path) as (reader, bag):
        conns = _connections(reader, bag, topic, (POSE_ARRAY,), "read_pose_arrays")
        for _, t_ns, msg in _iter_raw(reader, bag, conns):
            xy = np.array([_pose_xyz(p, dims) for p in msg.poses], dtype=np.float64).reshape(-1, dims)
            out.append((_stamp(msg.header, t_ns), xy))
    return out


def read_labelled_scans(
    path: PathLike,
    scan_topic: str = "/training_scan",
    positions_topic: str = "/leg_cluster_positions",
    *,
    dims: int = 2,
) -> list[tuple[LaserScan, np.ndarray]]:
    """Scans paired one to one, in bag order, with a PoseArray of labelled positions.

    The layout of the ``leg_tracker`` training bags: each ``/training_scan`` comes with one
    ``/leg_cluster_positions`` holding the x, y of every leg cluster in it.

    Returns
    -------
    list of (LaserScan, ndarray of shape (n_legs, dims))

    Raises
    ------
    DataFileError
        When the topics hold different numbers of messages.
    """
    _check_dims(dims)
    scans: list[LaserScan] = []
    positions: list[np.ndarray] = []
    with _open_reader(path) as (reader, bag):
        sc = _connections(reader, bag, scan_topic, (LASER_SCAN,), "read_labelled_scans")
        pc = _connections(reader, bag, positions_topic, (POSE_ARRAY,), "read_labelled_scans")
        for conn, t_ns, msg in _iter_raw(reader, bag, sc + pc):
            if conn.topic == scan_topic:
                scans.append(_scan_from_msg(msg, t_ns, bag, "header"))
            else:
                positions.append(np.array([_pose_xyz(p, dims) for p in msg.poses], dtype=np.float64).reshape(-1, dims))
    if len(scans) != len(positions):
        raise DataFileError(
            f"{bag}: {len(scans)} messages on {scan_topic} but {len(positions)} on {positions_topic}; "
            "cannot pair them one to one"
        )
    return list(zip(scans, positions, strict=True))


def _people(msg: Any, conn: Any, bag: Path) -> list[tuple[int, np.ndarray]]:
    msgtype = _norm_type(conn.msgtype)
    if msgtype.endswith("/msg/Person"):
        persons = [msg]
    elif msgtype.endswith("/msg/PersonArray"):
        persons = list(msg.people)
    else:
        raise DataFileError(
            f"{bag}: topic {conn.topic!r} holds {conn.msgtype}; read_person_tracks reads "
            "leg_tracker/Person (geometry_msgs/Pose pose, uint32 id) or leg_tracker/PersonArray"
        )
    return [(int(p.id), np.array([p.pose.position.x, p.pose.position.y], dtype=np.float64)) for p in persons]


def read_person_tracks(path: PathLike, topic: str) -> list[tuple[float, int, np.ndarray]]:
    """Annotated people (``leg_tracker/Person`` or ``PersonArray``) as (record time s, id, xy (2,)).

    ``leg_tracker/Person`` has no header, so the stamp is the time the bag recorded the
    message (use :func:`read_scans_with_tracks` to attach people to their scans).
    """
    out: list[tuple[float, int, np.ndarray]] = []
    with _open_reader(path) as (reader, bag):
        conns = _connections(reader, bag, topic, None, "read_person_tracks")
        for conn, t_ns, msg in _iter_raw(reader, bag, conns):
            out.extend((t_ns * 1e-9, pid, xy) for pid, xy in _people(msg, conn, bag))
    return out


def read_scans_with_tracks(
    path: PathLike, scan_topic: str, track_topic: str
) -> list[tuple[LaserScan, list[tuple[int, np.ndarray]]]]:
    """Every scan with the annotated people that belong to it: [(scan, [(id, xy (2,)), ...]), ...].

    In the ``leg_tracker_benchmarks`` bags each ground-truth message is written after
    the scan it annotates, so a person message belongs to the latest scan before it in
    bag order. Person messages before the first scan are dropped (logged).
    """
    out: list[tuple[LaserScan, list[tuple[int, np.ndarray]]]] = []
    dropped = 0
    with _open_reader(path) as (reader, bag):
        sc = _connections(reader, bag, scan_topic, (LASER_SCAN,), "read_scans_with_tracks")
        tc = _connections(reader, bag, track_topic, None, "read_scans_with_tracks")
        for conn, t_ns, msg in _iter_raw(reader, bag, sc + tc):
            if conn.topic == scan_topic:
                out.append((_scan_from_msg(msg, t_ns, bag, "header"), []))
            elif out:
                out[-1][1].extend(_people(msg, conn, bag))
            else:
                dropped += 1
    if dropped:
        log.warning("%s: %d messages on %s before the first scan were dropped", bag, dropped, track_topic)
    return out


# --------------------------------------------------------------------------------------
# PointCloud2

# sensor_msgs/PointField datatypes
_PC2_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _cloud_from_pc2(msg: Any, bag: Path, organized: bool, keep_nan: bool) -> Cloud:
    try:  # a message built by hand may hold anything: strings, None, fields that are not PointFields
        return _cloud_from_pc2_fields(msg, bag, organized, keep_nan)
    except (TypeError, ValueError, AttributeError) as err:
        raise DataFileError(f"{bag}: invalid PointCloud2 ({type(err).__name__}: {err})") from err


def _cloud_from_pc2_fields(msg: Any, bag: Path, organized: bool, keep_nan: bool) -> Cloud:
    endian = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if int(f.datatype) not in _PC2_DTYPES:
            raise DataFileError(f"{bag}: PointCloud2 field {f.name!r} has unknown datatype {f.datatype}")
        base = np.dtype(endian + _PC2_DTYPES[int(f.datatype)])
        names.append(str(f.name))
        formats.append(base if int(f.count) <= 1 else (base, (int(f.count),)))
        offsets.append(int(f.offset))
    h, w, step, row_step = int(msg.height), int(msg.width), int(msg.point_step), int(msg.row_step)
    try:
        dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step})
    except (ValueError, TypeError) as err:
        raise DataFileError(f"{bag}: PointCloud2 fields do not fit point_step {step} ({err})") from err
    data = np.asarray(msg.data, dtype=np.uint8)
    if row_step < w * step or data.size < h * row_step:
        raise DataFileError(
            f"{bag}: PointCloud2 of {h}x{w} points, point_step {step}, row_step {row_step} "
            f"needs {h * row_step} bytes, has {data.size}"
        )
    rows = np.ascontiguousarray(data[: h * row_step].reshape(h, row_step)[:, : w * step])
    arr = rows.reshape(-1).view(dtype)
    columns = {name: arr[name] for name in names}
    return cloud_from_fields(columns, width=w, height=h, path=bag, organized=organized, keep_nan=keep_nan)


def iter_pointclouds(
    path: PathLike, topic: str, *, organized: bool = False, keep_nan: bool = False
) -> Iterator[tuple[float, Cloud]]:
    """``sensor_msgs/PointCloud2`` messages as (stamp s, :class:`~lsn.io.fields.Cloud`), lazily.

    Parameters
    ----------
    organized : bool
        Keep an organized cloud (height > 1) as (height, width, 3), NaN included.
    keep_nan : bool
        For an unorganized result, keep points with non-finite x, y or z.
    """
    with _open_reader(path) as (reader, bag):
        conns = _connections(reader, bag, topic, (POINT_CLOUD2,), "read_pointclouds")
        for _, t_ns, msg in _iter_raw(reader, bag, conns):
            yield _stamp(msg.header, t_ns), _cloud_from_pc2(msg, bag, organized, keep_nan)


def read_pointclouds(
    path: PathLike, topic: str, *, organized: bool = False, keep_nan: bool = False
) -> list[tuple[float, Cloud]]:
    """All PointCloud2 messages of ``topic`` (see :func:`iter_pointclouds`)."""
    return list(iter_pointclouds(path, topic, organized=organized, keep_nan=keep_nan))


# --------------------------------------------------------------------------------------
# Writers (tests, simulator)


def _write_ros1(
    path: Path, topic: str, msgtype: str, stamped: list[tuple[int, Any]], typestore: Any, overwrite: bool
) -> Path:
    from rosbags.rosbag1 import Writer

    if path.suffix != ".bag":
        raise InputError(f"{path}: a ROS 1 bag must be named *.bag")
    if path.exists() and not overwrite:
        raise DataFileError(f"{path}: exists; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".bag", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()
    try:
        with Writer(tmp) as writer:
            conn = writer.add_connection(topic, msgtype, typestore=typestore)
            for t_ns, msg in stamped:
                writer.write(conn, t_ns, typestore.serialize_ros1(msg, msgtype))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _header(typestore: Any, stamp: float, frame_id: str) -> tuple[Any, int]:
    Header = typestore.types["std_msgs/msg/Header"]
    Time = typestore.types["builtin_interfaces/msg/Time"]
    t_ns = int(round(stamp * 1e9))
    if t_ns < 0:
        raise InputError(f"stamp must be >= 0, got {stamp}")
    return Header(seq=0, stamp=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000), frame_id=frame_id), t_ns


def write_scans(path: PathLike, topic: str, scans: Sequence[LaserScan], *, overwrite: bool = False) -> Path:
    """Write scans as ``sensor_msgs/LaserScan`` into a new ROS 1 bag (``*.bag``).

    Ranges and intensities are stored as float32 (the message's type); the record time
    of each message is its stamp. Refuses to replace an existing file unless
    ``overwrite=True``; the bag is written to a temporary file first and then renamed.

    Returns
    -------
    Path
        ``path``.
    """
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    Msg = ts.types[LASER_SCAN]
    stamped = []
    for s in scans:
        header, t_ns = _header(ts, s.stamp, s.frame_id)
        inten = s.intensities if s.intensities is not None else np.zeros(0)
        stamped.append(
            (
                t_ns,
                Msg(
                    header=header,
                    angle_min=s.angle_min,
                    angle_max=s.angle_min + s.angle_increment * max(s.n_beams - 1, 0),
                    angle_increment=s.angle_increment,
                    time_increment=0.0,
                    scan_time=0.0,
                    range_min=s.range_min,
                    range_max=s.range_max,
                    ranges=np.asarray(s.ranges, dtype=np.float32),
                    intensities=np.asarray(inten, dtype=np.float32),
                ),
            )
        )
    return _write_ros1(Path(path), topic, LASER_SCAN, stamped, ts, overwrite)


def write_pointclouds(
    path: PathLike,
    topic: str,
    clouds: Sequence[tuple[float, np.ndarray]],
    *,
    frame_id: str = "camera",
    overwrite: bool = False,
) -> Path:
    """Write clouds as ``sensor_msgs/PointCloud2`` (x y z float32) into a new ROS 1 bag.

    Parameters
    ----------
    clouds : sequence of (stamp s, points)
        ``points`` of shape (n, 3) (unorganized, height 1) or (h, w, 3) (organized, NaN allowed).
    """
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    Msg = ts.types[POINT_CLOUD2]
    Field = ts.types["sensor_msgs/msg/PointField"]
    fields = [Field(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")]
    stamped = []
    for stamp, pts in clouds:
        pts = np.asarray(pts, dtype=np.float32)
        if pts.ndim not in (2, 3) or pts.shape[-1] != 3:
            raise InputError(f"points must have shape (n, 3) or (h, w, 3), got {pts.shape}")
        h, w = (1, pts.shape[0]) if pts.ndim == 2 else pts.shape[:2]
        header, t_ns = _header(ts, stamp, frame_id)
        data = np.ascontiguousarray(pts.astype("<f4")).reshape(-1).view(np.uint8)
        stamped.append(
            (
                t_ns,
                Msg(
                    header=header,
                    height=h,
                    width=w,
                    fields=fields,
                    is_bigendian=False,
                    point_step=12,
                    row_step=12 * w,
                    data=data,
                    is_dense=bool(np.isfinite(pts).all()),
                ),
            )
        )
    return _write_ros1(Path(path), topic, POINT_CLOUD2, stamped, ts, overwrite)
