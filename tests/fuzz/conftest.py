"""The fuzz suite: hostile inputs for every reader, model format, detector entry point and command.

Every case runs under a memory limit: the address space may grow by at most 1 GiB during a
test (``RLIMIT_AS``, Linux), so an allocation above 1 GiB fails the test with a MemoryError
instead of passing unnoticed. The outcome of every case is one of two: a result (checked where
a silent wrong result is possible) or an :class:`lsn.errors.LsnError`; anything else (a traceback)
fails.

Hypothesis runs with the ``lsn-ci`` profile (derandomized, so CI sees the same examples every
run; the whole suite in well under a minute); ``LSN_FUZZ_PROFILE=lsn-deep`` runs ten times as many
random examples.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
import sys
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "lsn-ci",
    derandomize=True,
    max_examples=25,
    deadline=None,
    database=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture,
                           HealthCheck.filter_too_much],
)
settings.register_profile("lsn-deep", parent=settings.get_profile("lsn-ci"), derandomize=False, max_examples=250)
settings.load_profile(os.environ.get("LSN_FUZZ_PROFILE", "lsn-ci"))

HEADROOM = 1 << 30
"""Address space (bytes) a fuzz test may add: no allocation of more than 1 GiB can succeed."""


@pytest.fixture(scope="session", autouse=True)
def _heavy_imports() -> None:
    """Import (map) the big libraries before any limit is set: mapping them is not an allocation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import open3d  # noqa: F401
    import PIL.Image  # noqa: F401
    import rosbags.highlevel  # noqa: F401
    import scipy.spatial  # noqa: F401
    import sklearn.ensemble  # noqa: F401
    import sklearn.tree  # noqa: F401

    with contextlib.suppress(ImportError):
        import torch

        torch.zeros(8) @ torch.zeros(8)  # torch's thread pool starts here, not inside a limit
    if sys.platform.startswith("linux"):  # one malloc arena per thread reserves 64 MiB of address space each
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL("libc.so.6").mallopt(-8, 2)  # M_ARENA_MAX = 2


PEAKS: dict[str, int] = {}
"""Test id -> growth of the resident set during the test (bytes, peak minus start; Linux)."""


def _status(key: str) -> int:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    raise OSError(f"no {key} in /proc/self/status")


def _vm_size() -> int:
    return _status("VmSize")


def _reset_peak() -> bool:
    """Reset the kernel's peak resident set (VmHWM) to the current one; False where that is not allowed."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


@pytest.fixture(autouse=True)
def memory_limit(request) -> Iterator[int]:
    """Limit the address space to its size now plus :data:`HEADROOM` during the test (Linux); record its peak."""
    if not sys.platform.startswith("linux"):
        yield 0
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _vm_size() + HEADROOM
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    peak_known = _reset_peak()
    rss = _status("VmRSS")
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield limit
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        if peak_known:
            PEAKS[request.node.nodeid] = max(0, _status("VmHWM") - rss)


def pytest_sessionfinish(session, exitstatus) -> None:
    """With ``LSN_FUZZ_SUMMARY=FILE``: write the cases per entry point, outcomes and memory peaks as JSON."""
    path = os.environ.get("LSN_FUZZ_SUMMARY")
    if not path:
        return
    import json

    from fuzz_support import CASES

    cases: dict[str, dict[str, int]] = {}
    for (where, outcome), n in sorted(CASES.items()):
        cases.setdefault(where, {})[outcome] = n
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    stats = {k: len(v) for k, v in (reporter.stats.items() if reporter else []) if k in ("passed", "failed", "error")}
    with open(path, "w", encoding="utf-8") as fh:
        json.dump({"exitstatus": int(exitstatus), "tests": stats, "headroom_bytes": HEADROOM, "cases": cases,
                   "peak_rss_growth_bytes": PEAKS,
                   "profile": {"name": os.environ.get("LSN_FUZZ_PROFILE", "lsn-ci"),
                               "max_examples": settings.default.max_examples,
                               "derandomize": settings.default.derandomize}}, fh, indent=1)
