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


# ------------------------------------------------------------------ one version rule for every detector's model


def _rewrite_npz_meta(src, dst, **changes):
    with np.load(src, allow_pickle=False) as z:
        contents = {k: z[k] for k in z.files}
    meta = json.loads(contents["meta_json"].tobytes())
    meta.update(changes)
    contents["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(dst, "wb") as fh:
        np.savez_compressed(fh, **contents)
    return dst


def _voxel_copy(dst, **changes):
    import shutil

    from lsn.voxel.detector import DEFAULT_MODEL

    npz = dst.with_suffix(".npz")
    shutil.copyfile(DEFAULT_MODEL, npz)
    meta = json.loads(DEFAULT_MODEL.with_suffix(".json").read_text())
    meta.update(changes)
    npz.with_suffix(".json").write_text(json.dumps(meta))
    return npz


def _detectors():
    from lsn.laser.detector import DEFAULT_MODEL as LASER
    from lsn.laser.detector import LaserLegDetector
    from lsn.rgbd.detector import DEFAULT_MODEL as RGBD
    from lsn.rgbd.detector import SurfaceNormalDetector

    out = {
        "rgbd": (SurfaceNormalDetector.load, lambda dst, **ch: _rewrite_npz_meta(RGBD, dst, **ch), RGBD),
        "laser": (LaserLegDetector.load, lambda dst, **ch: _rewrite_npz_meta(LASER, dst, **ch), LASER),
    }
    try:
        import torch  # noqa: F401
    except ImportError:
        return out
    from lsn.voxel.detector import DEFAULT_MODEL as VOXEL
    from lsn.voxel.detector import VoxelCnnDetector

    out["voxel"] = (VoxelCnnDetector.load, _voxel_copy, VOXEL)
    return out


def test_the_shipped_models_record_what_the_rule_reads():
    from lsn.laser.classifiers import FORMAT_VERSION as LASER_VERSION
    from lsn.rgbd.forest import FORMAT_VERSION as RGBD_VERSION
    from lsn.voxel.cnn import MODEL_FORMAT_VERSION as VOXEL_VERSION

    detectors = _detectors()
    want = {"rgbd": RGBD_VERSION, "laser": LASER_VERSION, "voxel": VOXEL_VERSION}
    for kind, (load, _, shipped) in detectors.items():
        if kind == "voxel":
            meta = json.loads(shipped.with_suffix(".json").read_text())
        else:
            with np.load(shipped, allow_pickle=False) as z:
                meta = json.loads(z["meta_json"].tobytes())
        assert meta["format_version"] == want[kind] and meta["lsn_version"].split(".")[:2] == __version__.split(".")[:2]
        load(shipped)


def test_every_detector_refuses_a_model_of_another_format_or_lsn_version(tmp_path):
    detectors = _detectors()
    assert {"rgbd", "laser"} <= set(detectors)
    for kind, (load, copy, _) in detectors.items():
        newer = copy(tmp_path / f"{kind}_v99.npz", format_version=99)
        with pytest.raises(ModelFileError, match=r"model format version 99; this lsn reads version \d+; retrain with `lsn train"):
            load(newer)
        minor = ".".join(__version__.split(".")[:1] + [str(int(__version__.split(".")[1]) + 1), "0"])
        other = copy(tmp_path / f"{kind}_lsn.npz", lsn_version=minor)
        with pytest.raises(ModelFileError, match=rf"written by lsn {minor}, this is lsn {__version__}; retrain"):
            load(other)
        # a patch release of this lsn still reads it
        patch = ".".join(__version__.split(".")[:2] + ["99"])
        load(copy(tmp_path / f"{kind}_patch.npz", lsn_version=patch))


def test_check_version_is_the_rule():
    from lsn.model_file import check_version

    meta = {"format": "f", "format_version": 2, "lsn_version": __version__}
    check_version(meta, "m.npz", "f", 2)
    with pytest.raises(ModelFileError, match=r"m\.npz: not a g model \(format 'f', expected 'g'\)"):
        check_version(meta, "m.npz", "g", 2)
    with pytest.raises(ModelFileError, match=r"m\.npz: model format version 2; this lsn reads version 3; do this"):
        check_version(meta, "m.npz", "f", 3, retrain_hint="do this")
    with pytest.raises(ModelFileError, match="written by lsn None"):
        check_version({"format": "f", "format_version": 2}, "m.npz", "f", 2)


def test_lsn_info_describes_a_model_file_and_says_when_it_is_edited_or_of_another_version(tmp_path, capsys):
    from lsn.cli import main
    from lsn.model_file import describe_model

    arrays = {"w": np.arange(6, dtype=np.float64)}
    path = save_arrays(tmp_path / "m", arrays, {"detector": "Toy", "n_trees": 3, "training": {"seed": 7}}, "fmt-a", 4)
    lines = describe_model(path)
    assert "format 'fmt-a' version 4" in lines[0] and f"written by lsn {__version__}" in lines[0]
    assert "detector: Toy" in lines[1] and "checksums match" in lines[1]
    assert "n_trees 3" in lines[2] and "seed 7" in lines[3] and lines[-1].endswith("reads it")
    # an array edited after writing, and a file of another lsn minor version
    with np.load(path, allow_pickle=False) as z:
        contents = {k: z[k] for k in z.files}
    contents["a_w"] = contents["a_w"] + 1
    np.savez(tmp_path / "edited.npz", **contents)
    edited = describe_model(tmp_path / "edited.npz")
    assert "DO NOT match" in edited[1] and "does not read it" in edited[-1]
    meta = json.loads(contents["meta_json"].tobytes())
    meta["lsn_version"] = "9.9.0"
    contents["a_w"] = arrays["w"]
    contents["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "other.npz", **contents)
    other = describe_model(tmp_path / "other.npz")
    assert "written by lsn 9.9.0" in other[0] and "does not read it" in other[-1]
    # through the command, beside a cloud .npz, which stays a cloud
    np.savez(tmp_path / "cloud.npz", points=np.zeros((4, 3)))
    assert main(["info", str(path), str(tmp_path / "cloud.npz")]) == 0
    out = capsys.readouterr().out
    assert "lsn model file" in out and "point cloud" in out
