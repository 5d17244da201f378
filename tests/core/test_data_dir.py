import pytest

from lsn.data import cache_dir, data_dir, data_path
from lsn.errors import DataFileError


def test_data_dir_follows_the_setting(monkeypatch, tmp_path):
    monkeypatch.setenv("LSN_DATA_DIR", str(tmp_path))
    assert data_dir() == tmp_path
    (tmp_path / "a.txt").write_text("x")
    assert data_path("a.txt") == tmp_path / "a.txt"
    with pytest.raises(DataFileError, match="LSN_DATA_DIR"):
        data_path("missing.bag")


def test_cache_is_isolated_per_test_session(tmp_path_factory):
    # conftest points LSN_CACHE_DIR into the session's temporary folder.
    assert str(tmp_path_factory.getbasetemp()) in str(cache_dir())


def test_shared_data_is_found(real_data):
    assert (real_data / "README.md").exists()
