"""What every fuzz case checks: a result or an LsnError, nothing else (:func:`clean`)."""

from __future__ import annotations

import traceback
from collections.abc import Callable
from typing import Any

import pytest

from lsn.errors import LsnError


def clean(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, LsnError | None]:
    """``(result, None)`` or ``(None, error)`` for an :class:`LsnError`; any other exception fails the test.

    A MemoryError means an allocation above the fuzz suite's 1 GiB headroom.
    """
    try:
        return fn(*args, **kwargs), None
    except LsnError as exc:
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        return None, exc
    except MemoryError:
        pytest.fail(f"allocation above 1 GiB in {getattr(fn, '__name__', fn)}:\n{traceback.format_exc()}")
    except Exception:  # noqa: BLE001 - the point of the suite
        pytest.fail(f"traceback instead of an LsnError from {getattr(fn, '__name__', fn)}:\n{traceback.format_exc()}")
