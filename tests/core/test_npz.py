"""lsn.npz.read_npz: the one npz reader refuses pickles, non-arrays, lying headers, oversized and broken archives."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from lsn.errors import DataFileError
from lsn.npz import read_npz


def test_reads_the_arrays_by_name(tmp_path):
    path = tmp_path / "a.npz"
    np.savez_compressed(path, x=np.arange(6.0).reshape(2, 3), k=np.array([1, 2], dtype=np.int32))
    got = read_npz(path)
    assert list(got) == ["x", "k"]
    np.testing.assert_array_equal(got["x"], np.arange(6.0).reshape(2, 3))
    assert got["k"].dtype == np.int32


def test_refusals_name_the_file_and_the_problem(tmp_path):
    with pytest.raises(DataFileError, match=r"none\.npz: no such thing"):
        read_npz(tmp_path / "none.npz", what="thing")
    pick = tmp_path / "p.npz"
    np.savez(pick, o=np.array([{"a": 1}], dtype=object))
    with pytest.raises(DataFileError, match=r"p\.npz: npz holds pickled objects \(array 'o' of dtype object\)"):
        read_npz(pick)
    text = tmp_path / "t.npz"
    text.write_text("hello")
    with pytest.raises(DataFileError, match=r"t\.npz: not a readable model, truncated or corrupt\? \(BadZipFile"):
        read_npz(text, what="model")
    good = tmp_path / "g.npz"
    np.savez(good, x=np.zeros(1000))
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[:600])
    with pytest.raises(DataFileError, match=r"cut\.npz: not a readable file"):
        read_npz(cut)
    np.save(tmp_path / "plain.npy", np.zeros(3))  # an .npy, not an archive
    with pytest.raises(DataFileError, match="BadZipFile"):
        read_npz(tmp_path / "plain.npy")
    other = tmp_path / "o.npz"
    with zipfile.ZipFile(other, "w") as zf:
        zf.writestr("readme.txt", "not an array")
    with pytest.raises(DataFileError, match=r"member 'readme\.txt' is not an array"):
        read_npz(other)


def test_size_bound_is_checked_before_reading(tmp_path):
    path = tmp_path / "big.npz"
    np.savez_compressed(path, zeros=np.zeros(100_000))  # 800 kB unpacked, a few kB on disk
    assert path.stat().st_size < 10_000
    with pytest.raises(DataFileError, match=r"big\.npz: file would unpack to 800,128 bytes, more than the bound of 100,000"):
        read_npz(path, max_bytes=100_000)
    assert read_npz(path, max_bytes=1_000_000)["zeros"].shape == (100_000,)


def test_a_header_claiming_more_than_its_member_holds_is_refused(tmp_path):
    path = tmp_path / "lie.npz"
    arr = np.zeros(4)
    with zipfile.ZipFile(path, "w") as zf:
        with zf.open("x.npy", "w") as fh:
            np.lib.format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)})
            fh.write(arr.tobytes())
    with pytest.raises(DataFileError, match=r"array 'x' claims 8,000,000,000,000 bytes .* its member holds"):
        read_npz(path)
