"""The one JSON form of what a detector found in a frame (the ``--json`` lines of ``lsn detect``).

Every detector writes a frame the same way::

    {"frame_id": str, "stamp": float | null, "units": "m",
     "people": [{"position": [x, y, z], "floor_position": [x, y, z], "score": s, ...}, ...]}

``position`` is in the sensor frame of the input, ``floor_position`` in the floor frame
(x forward, y left, z up, floor at z = 0: ROS REP-103), both in metres; ``score`` lies in
[0, 1]. Each detector adds its own keys to a person (and the laser its legs beside
``people``): each detection's ``to_json()`` builds its person with :func:`person_json`, and
:func:`frame_json` puts a frame together. README.md "Output schema" lists the keys.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lsn.errors import InputError

#: Units of every length in the JSON form.
UNITS = "m"
#: Decimals that positions, sizes and scores are rounded to (0.1 mm).
DECIMALS = 4
#: The keys every frame holds, in this order.
FRAME_KEYS = ("frame_id", "stamp", "units", "people")
#: The keys every person holds, in this order.
PERSON_KEYS = ("position", "floor_position", "score")

__all__ = ["DECIMALS", "FRAME_KEYS", "PERSON_KEYS", "UNITS", "frame_json", "person_json", "vector_json"]


def vector_json(v: np.ndarray | Sequence[float], size: int = 3) -> list[float]:
    """A point as a JSON list of ``size`` floats rounded to :data:`DECIMALS`.

    Parameters
    ----------
    v : array of shape (size,)
    """
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (size,):
        raise InputError(f"expected {size} coordinates, got shape {np.shape(v)}")
    return [round(float(x), DECIMALS) for x in a]


def person_json(
    position: np.ndarray | Sequence[float],
    floor_position: np.ndarray | Sequence[float],
    score: float,
    **extras: Any,
) -> dict[str, Any]:
    """One person: ``{"position", "floor_position", "score", **extras}``.

    Parameters
    ----------
    position : array of shape (3,)
        Sensor frame (m).
    floor_position : array of shape (3,)
        Floor frame (m): x forward, y left, z up, floor at 0.
    score : float
        In [0, 1].
    **extras
        The detector's own keys (already JSON values), after the common ones.
    """
    s = float(score)
    if not 0.0 <= s <= 1.0:
        raise InputError(f"a person's score must lie in [0, 1], got {s}")
    return {"position": vector_json(position), "floor_position": vector_json(floor_position),
            "score": round(s, DECIMALS), **extras}


def frame_json(frame_id: str, stamp: float | None, people: Sequence[dict[str, Any]], **extras: Any) -> dict[str, Any]:
    """One frame: ``{"frame_id", "stamp", "units": "m", "people", **extras}``.

    Parameters
    ----------
    frame_id : str
        The recording's frame id: the ROS header's ``frame_id`` for a bag, the file name otherwise.
    stamp : float or None
        Time of the frame (s); None when the recording has none.
    people : sequence of dict
        :func:`person_json` dicts (each detection's ``to_json()``).
    **extras
        Frame-level keys of a detector (the laser's ``legs``), after the common ones.
    """
    clash = sorted(set(extras) & set(FRAME_KEYS))
    if clash:
        raise InputError(f"frame extras may not replace the common keys {clash}")
    return {"frame_id": str(frame_id), "stamp": None if stamp is None else float(stamp), "units": UNITS,
            "people": list(people), **extras}
