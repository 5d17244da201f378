"""Shared test fixtures.

Real-data tests read ``../shared/data`` (or ``$LSN_DATA_DIR``). They skip with a
reason when it is absent (a user's fresh clone) and fail when
``LSN_REQUIRE_REAL_DATA=1`` (CI), so that they can never silently stop running.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from lsn.data import data_dir


def _require(path: Path) -> Path:
    if path.exists():
        return path
    msg = f"real recordings not found at {path} (set LSN_DATA_DIR)"
    if os.environ.get("LSN_REQUIRE_REAL_DATA") == "1":
        pytest.fail(msg + "; LSN_REQUIRE_REAL_DATA=1 forbids skipping")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def real_data() -> Path:
    """The folder of shared real recordings; skips or fails (CI) when it is absent."""
    return _require(data_dir())


@pytest.fixture(scope="session")
def real_file():
    """``real_file("laser", "leg_tracker", "x.bag")`` -> path; skips or fails when absent."""

    def get(*parts: str) -> Path:
        return _require(data_dir().joinpath(*parts))

    return get


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path_factory, monkeypatch):
    """Derived files of a test go to a per-session temporary cache, never to ~/.cache."""
    monkeypatch.setenv("LSN_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "lsn-cache"))
