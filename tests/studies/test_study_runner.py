"""StudyRunner: order, caching across runs, parallel backends (loky and a local dask cluster)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from lsn.errors import ConfigError
from lsn.studies import rgbd
from lsn.studies.runner import StudyRunner, add_arguments

CALLS: list[int] = []


def _square(k: int) -> int:
    CALLS.append(k)
    return k * k


def test_map_keeps_order_and_cache_skips_recomputation(tmp_path):
    CALLS.clear()
    runner = StudyRunner(jobs=1, cache=tmp_path / "cache", progress=False)
    with runner:
        assert runner.map(_square, [(k,) for k in (3, 1, 2)]) == [9, 1, 4]
    assert CALLS == [3, 1, 2]
    with StudyRunner(jobs=1, cache=tmp_path / "cache", progress=False) as again:
        assert again.map(_square, [(k,) for k in (1, 4)]) == [1, 16]
    assert CALLS == [3, 1, 2, 4]  # 1 came from the cache


def test_a_change_of_lsn_code_or_model_leaves_the_old_cache_behind(tmp_path, monkeypatch):
    """joblib.Memory keys on the function's own code: a new detector or model must not reuse it."""
    import lsn.studies.runner as runner_mod

    CALLS.clear()
    with StudyRunner(jobs=1, cache=tmp_path / "cache", progress=False) as runner:
        runner.map(_square, [(5,)])
    monkeypatch.setattr(runner_mod, "code_fingerprint", lambda: "another-version")
    with StudyRunner(jobs=1, cache=tmp_path / "cache", progress=False) as runner:
        assert runner.map(_square, [(5,)]) == [25]
    assert CALLS == [5, 5]


def test_no_cache_recomputes():
    CALLS.clear()
    with StudyRunner(jobs=1, cache=None, progress=True) as runner:
        runner.map(_square, [(2,)])
        runner.map(_square, [(2,)])
    assert CALLS == [2, 2]


@pytest.mark.slow
def test_loky_workers_give_the_sequential_answer():
    pts = [(np.array([[0.0, 0.0], [0.1, 0.0], [3.0, 0.0]]), 0.5), (np.array([[1.0, 1.0]]), 0.5)]
    with StudyRunner(jobs=2, backend="loky", progress=False) as runner:
        par = runner.map(rgbd.fuse_detections, pts, cache=False)
    seq = [rgbd.fuse_detections(*p) for p in pts]
    for (c1, n1), (c2, n2) in zip(par, seq):
        np.testing.assert_allclose(c1, c2)
        np.testing.assert_array_equal(n1, n2)


@pytest.mark.slow
def test_dask_backend_on_a_local_cluster():
    # needs the dask extra (pip install "lsn[dask]"); CI installs it
    with StudyRunner(jobs=2, backend="dask", progress=False) as runner:
        out = runner.map(rgbd.fuse_detections, [(np.array([[0.0, 0.0], [0.2, 0.0]]), 0.5)] * 3, cache=False)
    assert [int(n[0]) for _, n in out] == [2, 2, 2]


def test_arguments_and_bad_settings(tmp_path):
    args = add_arguments(argparse.ArgumentParser()).parse_args(["--jobs", "3", "--backend", "dask", "--cache",
                                                                str(tmp_path), "--no-progress"])
    r = StudyRunner.from_args(args)
    assert (r.jobs, r.backend, r.cache, r.progress) == (3, "dask", tmp_path, False)
    assert StudyRunner.from_args(add_arguments(argparse.ArgumentParser()).parse_args(["--no-cache"])).cache is None
    with pytest.raises(ConfigError, match="--jobs"):
        StudyRunner(jobs=0)
    with pytest.raises(ConfigError, match="--backend"):
        StudyRunner(backend="spark")
