"""What every fuzz case checks: a result or an LsnError, nothing else (:func:`clean`).

Every call of :func:`clean` is one fuzz case; :data:`CASES` counts them per entry point (the
function called, e.g. ``lsn.io.cloud.read_cloud``) and outcome, for the summary that
``tests/fuzz/summary.py`` writes into ``results/hardening/``.
"""

from __future__ import annotations

import functools
import traceback
from collections import Counter
from collections.abc import Callable
from typing import Any

import pytest

from lsn.errors import LsnError

CASES: Counter[tuple[str, str]] = Counter()
"""(entry point, outcome) -> cases run in this session; outcome: 'result', 'LsnError', 'traceback', 'memory'."""


def entry_point(fn: Callable[..., Any]) -> str:
    """``module.qualname`` of what ``fn`` calls (a partial: its function; a bound method: its class's method)."""
    while isinstance(fn, functools.partial):
        fn = fn.func
    mod = getattr(fn, "__module__", None) or type(fn).__module__
    name = getattr(fn, "__qualname__", None) or type(fn).__qualname__
    return f"{mod}.{name}"


def clean(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, LsnError | None]:
    """``(result, None)`` or ``(None, error)`` for an :class:`LsnError`; any other exception fails the test.

    A MemoryError means an allocation above the fuzz suite's 1 GiB headroom.
    """
    where = entry_point(fn)
    try:
        result = fn(*args, **kwargs)
    except LsnError as exc:
        CASES[where, "LsnError"] += 1
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        return None, exc
    except MemoryError:
        CASES[where, "memory"] += 1
        pytest.fail(f"allocation above 1 GiB in {where}:\n{traceback.format_exc()}")
    except Exception:  # noqa: BLE001 - the point of the suite
        CASES[where, "traceback"] += 1
        pytest.fail(f"traceback instead of an LsnError from {where}:\n{traceback.format_exc()}")
    CASES[where, "result"] += 1
    return result, None
