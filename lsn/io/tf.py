"""Coordinate frames of a recording: the ``/tf`` and ``/tf_static`` transforms of a ROS bag, without ROS.

A :class:`TransformBuffer` holds every ``parent -> child`` transform of the bag, in time;
:meth:`TransformBuffer.lookup` chains them (in either direction) to give the pose of one
frame in another at any stamp, interpolating between the recorded transforms (linear in
translation, spherical in rotation). Transforms from ``/tf_static`` hold at all times.

>>> tf = read_transforms("run.bag")
>>> pose = tf.lookup("odom", "base_laser_link", scan.stamp)   # (4, 4): laser -> odom
"""

from __future__ import annotations

import logging
import os
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lsn.errors import DataFileError
from lsn.io.bag import _iter_raw, _open_reader, _stamp

__all__ = ["TransformBuffer", "read_transforms"]

log = logging.getLogger(__name__)

TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TF_TOPICS = ("/tf", "/tf_static")


@dataclass
class _Edge:
    stamps: list[float] = field(default_factory=list)
    translations: list[tuple[float, float, float]] = field(default_factory=list)
    rotations: list[tuple[float, float, float, float]] = field(default_factory=list)  # x, y, z, w
    static: bool = False
    _arrays: tuple[np.ndarray, np.ndarray, Slerp | None] | None = None

    def add(self, stamp: float, t: tuple[float, float, float], q: tuple[float, float, float, float]) -> None:
        self.stamps.append(stamp)
        self.translations.append(t)
        self.rotations.append(q)
        self._arrays = None

    def _prepared(self) -> tuple[np.ndarray, np.ndarray, Slerp | None]:
        if self._arrays is None:
            st = np.asarray(self.stamps)
            order = np.argsort(st, kind="stable")
            st = st[order]
            keep = np.r_[True, np.diff(st) > 0]  # one transform per stamp (the first)
            st = st[keep]
            tr = np.asarray(self.translations)[order][keep]
            rot = Rotation.from_quat(np.asarray(self.rotations)[order][keep])
            self._arrays = (st, tr, Slerp(st, rot) if len(st) > 1 else None)
        return self._arrays

    def at(self, stamp: float) -> tuple[np.ndarray, bool]:
        """The parent <- child 4x4 at ``stamp`` and whether ``stamp`` lay outside the recorded span."""
        st, tr, slerp = self._prepared()
        out = np.eye(4)
        if self.static or slerp is None:
            out[:3, :3] = Rotation.from_quat(self.rotations[-1]).as_matrix()
            out[:3, 3] = self.translations[-1]
            return out, (not self.static) and abs(stamp - st[0]) > 0
        s = float(np.clip(stamp, st[0], st[-1]))
        out[:3, :3] = slerp([s]).as_matrix()[0]
        out[:3, 3] = [np.interp(s, st, tr[:, i]) for i in range(3)]
        return out, s != stamp


class TransformBuffer:
    """The transforms of a recording (see the module docstring).

    Attributes
    ----------
    extrapolated : int
        Lookups so far whose stamp lay outside a transform's recorded span (the nearest was used).
    """

    def __init__(self) -> None:
        self._edges: dict[tuple[str, str], _Edge] = {}
        self.extrapolated = 0

    @staticmethod
    def _name(frame: str) -> str:
        return frame.lstrip("/")

    def add(self, parent: str, child: str, stamp: float, translation: tuple[float, float, float],
            rotation: tuple[float, float, float, float], *, static: bool = False) -> None:
        """Record ``child`` in ``parent`` at ``stamp``: translation (m) and quaternion (x, y, z, w)."""
        key = (self._name(parent), self._name(child))
        edge = self._edges.setdefault(key, _Edge())
        edge.static = edge.static or static
        edge.add(float(stamp), tuple(map(float, translation)), tuple(map(float, rotation)))

    @property
    def frames(self) -> set[str]:
        """Every frame named by a transform."""
        return {f for key in self._edges for f in key}

    def _path(self, target: str, source: str) -> list[tuple[tuple[str, str], bool]]:
        """Edges from ``target`` to ``source``: (edge key, forward), forward when the edge goes parent -> child."""
        nbrs: dict[str, list[tuple[str, tuple[str, str], bool]]] = {}
        for p, c in self._edges:
            nbrs.setdefault(p, []).append((c, (p, c), True))
            nbrs.setdefault(c, []).append((p, (p, c), False))
        prev: dict[str, tuple[str, tuple[str, str], bool] | None] = {target: None}
        todo = deque([target])
        while todo:
            f = todo.popleft()
            if f == source:
                break
            for g, key, fwd in nbrs.get(f, []):
                if g not in prev:
                    prev[g] = (f, key, fwd)
                    todo.append(g)
        if source not in prev:
            known = ", ".join(sorted(self.frames)) or "none"
            raise DataFileError(f"no chain of transforms from {target!r} to {source!r}; the frames are: {known}")
        path = []
        f = source
        while prev[f] is not None:
            g, key, fwd = prev[f]  # type: ignore[misc]
            path.append((key, fwd))
            f = g
        return path[::-1]

    def lookup(self, target: str, source: str, stamp: float) -> np.ndarray:
        """Pose (4, 4) of frame ``source`` in frame ``target`` at ``stamp``: maps source points to target.

        Raises
        ------
        DataFileError
            No chain of transforms joins the two frames.
        """
        target, source = self._name(target), self._name(source)
        out = np.eye(4)
        if target == source:
            return out
        outside = False
        for key, fwd in self._path(target, source):
            m, off = self._edges[key].at(stamp)
            outside |= off
            out = out @ (m if fwd else np.linalg.inv(m))
        self.extrapolated += int(outside)
        return out


def read_transforms(path: str | os.PathLike[str]) -> TransformBuffer:
    """Every transform on the bag's ``/tf`` and ``/tf_static`` topics.

    Raises
    ------
    DataFileError
        The bag has neither topic (the error lists its topics).
    """
    buf = TransformBuffer()
    with _open_reader(path) as (reader, bag):
        conns = [c for c in reader.connections if c.topic in TF_TOPICS]
        if not conns:
            topics = ", ".join(sorted(reader.topics)) or "no topics"
            raise DataFileError(f"{bag}: no /tf or /tf_static topic, so no fixed frame; the bag has: {topics}")
        for conn, t_ns, msg in _iter_raw(reader, bag, conns):
            static = conn.topic == "/tf_static"
            for ts in msg.transforms:
                tr, q = ts.transform.translation, ts.transform.rotation
                buf.add(ts.header.frame_id, ts.child_frame_id, _stamp(ts.header, t_ns), (tr.x, tr.y, tr.z),
                        (q.x, q.y, q.z, q.w), static=static)
    log.info("%s: transforms between %s", path, ", ".join(sorted(buf.frames)))
    return buf
