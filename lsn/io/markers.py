"""A copy of a ROS 1 recording with people tracks added as ``visualization_msgs/MarkerArray`` (RViz, Foxglove).

Every message of the source bag is copied unchanged (raw bytes, with its connection's
stored definition, so bag-only types survive); one MarkerArray per tracked frame is
added on a new topic: per track a cylinder (1.7 m, a colour per id) and a text with its id,
after a DELETEALL, so tracks that ended disappear.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.io.bag import open_bag_file

__all__ = ["TrackFrame", "write_tracks_bag"]

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"

TrackFrame = tuple[float, str, Sequence[tuple[int, np.ndarray]]]
"""One frame of tracks: (stamp s, frame_id, [(track id, xy (2,)), ...])."""

_COLOURS = np.array([[0.12, 0.47, 0.71], [1.0, 0.5, 0.05], [0.17, 0.63, 0.17], [0.84, 0.15, 0.16],
                     [0.58, 0.4, 0.74], [0.55, 0.34, 0.29], [0.89, 0.47, 0.76], [0.5, 0.5, 0.5]])


def _marker_array(ts: object, stamp: float, frame_id: str, tracks: Sequence[tuple[int, np.ndarray]]) -> object:
    types = ts.types  # type: ignore[attr-defined]
    Marker, MarkerArray = types["visualization_msgs/msg/Marker"], types[MARKER_ARRAY]
    Header, Time, Duration = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"], \
        types["builtin_interfaces/msg/Duration"]
    Pose, Point, Quat = (types[f"geometry_msgs/msg/{t}"] for t in ("Pose", "Point", "Quaternion"))
    Vector3, Color = types["geometry_msgs/msg/Vector3"], types["std_msgs/msg/ColorRGBA"]
    ns = int(round(stamp * 1e9))
    header = Header(seq=0, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame_id)

    def marker(mid: int, kind: int, action: int, xyz: tuple[float, float, float], scale: tuple[float, float, float],
               rgba: tuple[float, float, float, float], text: str, name: str) -> object:
        return Marker(
            header=header, ns=name, id=mid, type=kind, action=action,
            pose=Pose(position=Point(x=xyz[0], y=xyz[1], z=xyz[2]), orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=Vector3(x=scale[0], y=scale[1], z=scale[2]), color=Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=Duration(sec=0, nanosec=0), frame_locked=False, points=[], colors=[], text=text,
            mesh_resource="", mesh_use_embedded_materials=False,
        )

    ms = [marker(0, 0, 3, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0, 0.0), "", "people")]  # DELETEALL
    for tid, xy in tracks:
        r, g, b = (float(c) for c in _COLOURS[int(tid) % len(_COLOURS)])
        x, y = float(xy[0]), float(xy[1])
        ms.append(marker(int(tid), 3, 0, (x, y, 0.85), (0.35, 0.35, 1.7), (r, g, b, 0.6), "", "people"))  # CYLINDER
        ms.append(marker(int(tid), 9, 0, (x, y, 1.9), (0.3, 0.3, 0.3), (1.0, 1.0, 1.0, 1.0), str(tid), "ids"))  # TEXT
    return MarkerArray(markers=ms)


def write_tracks_bag(src: str | os.PathLike[str], dst: str | os.PathLike[str], topic: str,
                     frames: Sequence[TrackFrame], *, overwrite: bool = False) -> Path:
    """Copy the ROS 1 bag ``src`` to ``dst`` with the tracks of ``frames`` on ``topic``.

    Parameters
    ----------
    src : path
        A ROS 1 bag (or a zip of one, see :func:`lsn.io.bag.open_bag_file`).
    dst : path
        The new bag (``*.bag``); written to a temporary file first, then renamed.
    topic : str
        The new topic; it must not exist in ``src``.
    frames : sequence of TrackFrame
        Each recorded at its stamp.

    Raises
    ------
    DataFileError
        ``src`` is not a ROS 1 bag, or ``dst`` exists (without ``overwrite``).
    InputError
        ``dst`` is not named ``*.bag``, or ``topic`` is already in ``src``.
    """
    from rosbags.rosbag1 import Reader, Writer
    from rosbags.typesys import Stores, get_typestore

    source = open_bag_file(src)
    dst = Path(dst)
    if source.suffix != ".bag" or source.is_dir():
        raise DataFileError(f"{src}: --out-bag copies ROS 1 bags only (this is a ROS 2 recording)")
    if dst.suffix != ".bag":
        raise InputError(f"{dst}: the copy must be named *.bag")
    if dst.exists() and not overwrite:
        raise DataFileError(f"{dst}: exists; pass overwrite to replace it")
    ts = get_typestore(Stores.ROS1_NOETIC)
    order = sorted(range(len(frames)), key=lambda i: frames[i][0])
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dst.stem}-", suffix=".bag", dir=dst.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()
    try:
        with Reader(source) as reader, Writer(tmp) as writer:
            if any(c.topic == topic for c in reader.connections):
                raise InputError(f"{src}: already has a topic {topic!r}; choose another for the tracks")
            conns = {}
            for c in reader.connections:
                conns[c.id] = writer.add_connection(
                    c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest,
                    callerid=getattr(c.ext, "callerid", None), latching=getattr(c.ext, "latching", None))
            out = writer.add_connection(topic, MARKER_ARRAY, typestore=ts)
            k = 0

            def flush(until_ns: int | None) -> None:
                nonlocal k
                while k < len(order):
                    stamp, frame_id, tracks = frames[order[k]]
                    t_ns = int(round(stamp * 1e9))
                    if until_ns is not None and t_ns > until_ns:
                        return
                    writer.write(out, t_ns, ts.serialize_ros1(_marker_array(ts, stamp, frame_id, tracks), MARKER_ARRAY))
                    k += 1

            for c, t_ns, raw in reader.messages():
                flush(int(t_ns))
                writer.write(conns[c.id], t_ns, raw)
            flush(None)
        os.replace(tmp, dst)
    except (InputError, DataFileError):
        raise
    except Exception as err:  # rosbags raises many types on a bad file
        raise DataFileError(f"{src}: cannot copy into {dst} ({type(err).__name__}: {err})") from err
    finally:
        if tmp.exists():
            tmp.unlink()
    return dst
