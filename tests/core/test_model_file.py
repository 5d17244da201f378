"""lsn.model_file: round trip, exact names, refused metadata keys, formats kept apart, edits caught."""

import json

import numpy as np
import pytest

from lsn import __version__
from lsn.errors import InputError, ModelFileError
from lsn.model_file import load_arrays, save_arrays


def test_round_trip_and_refusals(tmp_path):
    arrays = {"w": np.arange(6, dtype=np.float64).reshape(2, 3), "k": np.array([1, 2, 3], dtype=np.int64)}
    path = save_arrays(tmp_path / "m", arrays, {"note": "x"}, "fmt-a", 4)
    assert path.name == "m.npz"
    got, meta = load_arrays(path, "fmt-a", 4)
    assert sorted(got) == ["k", "w"] and meta["note"] == "x" and meta["lsn_version"] == __version__
    np.testing.assert_array_equal(got["w"], arrays["w"])
    exact = save_arrays(tmp_path / "exact.model", arrays, {}, "fmt-a", 4, add_suffix=False)
    assert exact.name == "exact.model" and exact.is_file()
    with pytest.raises(ModelFileError, match="format 'fmt-a', expected 'fmt-b'"):
        load_arrays(path, "fmt-b", 4)
    with pytest.raises(ModelFileError, match="format version 4"):
        load_arrays(path, "fmt-a", 5)
    with pytest.raises(InputError, match="sha256"):
        save_arrays(tmp_path / "bad", arrays, {"sha256": "0"}, "fmt-a", 4)
    with pytest.raises(InputError, match="dtype object"):
        save_arrays(tmp_path / "obj", {"o": np.array([{}], dtype=object)}, {}, "fmt-a", 4)
    # an array added, or one dropped, after writing no longer matches the recorded list
    with np.load(path, allow_pickle=False) as z:
        contents = {k: z[k] for k in z.files}
    np.savez(tmp_path / "extra.npz", a_extra=np.zeros(1), **contents)
    with pytest.raises(ModelFileError, match="list recorded"):
        load_arrays(tmp_path / "extra.npz", "fmt-a", 4)
    meta = json.loads(contents["meta_json"].tobytes())
    del contents["a_k"]
    contents["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "fewer.npz", **contents)
    with pytest.raises(ModelFileError, match="list recorded"):
        load_arrays(tmp_path / "fewer.npz", "fmt-a", 4)
