"""lsn.io.cloud / pcd / ply: the shared Kinect clouds, round trips, and broken files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lsn.errors import DataFileError, InputError
from lsn.geometry import KINECT_V1
from lsn.io.cloud import load_npz_cloud, read_cloud, save_npz_cloud, write_cloud
from lsn.io.pcd import lzf_compress_literal, lzf_decompress, read_pcd, read_pcd_header, write_pcd

PCL = ("rgbd", "pcl")
# NaN pixels (nothing seen) per shared cloud, all 640x480
NAN_PIXELS = {
    "office1.pcd": 52744,
    "frame_20121214T142255.814212.pcd": 35625,
    "frame_20121214T142256.068683.pcd": 35805,
    "frame_20121214T142256.332395.pcd": 35872,
}


@pytest.fixture(scope="session")
def shared_clouds(real_file) -> dict[str, object]:
    return {name: read_cloud(real_file(*PCL, name), organized=True) for name in NAN_PIXELS}


# ------------------------------------------------------------------ the shared clouds


@pytest.mark.parametrize("name", sorted(NAN_PIXELS))
def test_shared_cloud_is_organized_640x480_with_nan(shared_clouds, name):
    c = shared_clouds[name]
    assert c.points.shape == (480, 640, 3) and c.points.dtype == np.float64
    assert (c.width, c.height) == (640, 480) and c.organized
    assert c.colors.shape == (480, 640, 3) and c.labels is None
    assert 0.0 <= c.colors.min() and c.colors.max() <= 1.0
    nan = np.isnan(c.points)
    assert np.array_equal(nan.any(-1), nan.all(-1))  # a pixel is seen in all of x, y, z or none
    assert int(nan.all(-1).sum()) == NAN_PIXELS[name]
    # camera frame: every seen pixel lies on its own ray through the Kinect intrinsics
    v, u = np.nonzero(c.valid())
    pu, pv, z = KINECT_V1.project(c.points[v, u])
    assert np.all(z > 0.4) and np.all(z < 10.0)
    assert np.abs(pu - u).max() < 0.51
    assert np.abs(pv - v).max() < 0.51


def test_shared_cloud_flat_and_keep_nan(real_file, shared_clouds):
    path = real_file(*PCL, "office1.pcd")
    flat = read_cloud(path)
    assert flat.points.shape == (640 * 480 - 52744, 3) and not flat.organized
    assert np.isfinite(flat.points).all()
    assert (flat.width, flat.height) == (640, 480)
    org = shared_clouds["office1.pcd"]
    np.testing.assert_array_equal(flat.points, org.points[org.valid()])
    np.testing.assert_array_equal(flat.colors, org.colors[org.valid()])
    every = read_cloud(path, keep_nan=True)
    assert every.points.shape == (307200, 3)
    np.testing.assert_array_equal(every.points, org.points.reshape(-1, 3))


def test_open3d_and_python_lzf_decoders_agree(real_file, shared_clouds):
    path = real_file(*PCL, "frame_20121214T142256.332395.pcd")
    ours = read_pcd(path, organized=True, use_open3d=False)
    fast = shared_clouds[path.name]
    np.testing.assert_array_equal(ours.points, fast.points)
    np.testing.assert_array_equal(ours.colors, fast.colors)


def test_pcd_header(real_file):
    h = read_pcd_header(real_file(*PCL, "frame_20121214T142255.814212.pcd"))
    assert h.fields == ("x", "y", "z", "rgba") and h.types == ("F", "F", "F", "U")
    assert (h.width, h.height, h.points, h.data) == (640, 480, 307200, "binary_compressed")


# ------------------------------------------------------------------ round trips


def _scene(organized: bool):
    rng = np.random.default_rng(7)
    shape = (4, 5) if organized else (20,)
    points = rng.normal(0.0, 3.0, (*shape, 3))
    points.reshape(-1, 3)[[2, 11]] = np.nan
    colors = rng.integers(0, 256, (*shape, 3)) / 255.0
    labels = rng.integers(-1, 4, shape)
    return points, colors, labels


@pytest.mark.parametrize("suffix", [".pcd", ".ply", ".npz"])
@pytest.mark.parametrize("binary", [True, False])
@pytest.mark.parametrize("organized", [True, False])
def test_write_then_read_with_labels(tmp_path, suffix, binary, organized):
    points, colors, labels = _scene(organized)
    path = write_cloud(tmp_path / f"c{suffix}", points, colors, labels, binary=binary)
    c = read_cloud(path, organized=True, keep_nan=True)
    assert c.points.shape == points.shape
    tol = 0.0 if suffix == ".npz" else 1e-6  # float32 in PCD/PLY
    np.testing.assert_allclose(c.points, points, rtol=tol, atol=tol)
    assert np.array_equal(np.isnan(c.points), np.isnan(points))
    np.testing.assert_allclose(c.colors, colors, atol=1e-12)
    np.testing.assert_array_equal(c.labels, labels)
    assert c.labels.dtype == np.int64
    # flat: NaN points dropped together with their colours and labels
    f = read_cloud(path)
    ok = np.isfinite(points).all(-1)
    assert f.points.shape == (int(ok.sum()), 3)
    np.testing.assert_array_equal(f.labels, labels[ok])
    np.testing.assert_allclose(f.colors, colors[ok], atol=1e-12)


def test_compressed_pcd_with_labels_round_trip(tmp_path):
    points, colors, labels = _scene(True)
    path = tmp_path / "c.pcd"
    write_pcd(path, points, colors, labels, compressed=True)
    assert read_pcd_header(path).data == "binary_compressed"
    c = read_cloud(path, organized=True)
    np.testing.assert_allclose(c.points, points, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(c.labels, labels)
    np.testing.assert_allclose(c.colors, colors, atol=1e-12)


def test_compressed_pcd_written_here_is_read_by_open3d(tmp_path):
    import open3d as o3d

    points, colors, _ = _scene(False)
    path = tmp_path / "o.pcd"
    write_pcd(path, points, colors, None, compressed=True)
    pc = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    np.testing.assert_allclose(np.asarray(pc.points), points, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(np.asarray(pc.colors), colors, atol=1e-12)
    # and our reader's Open3D path gives what the Python decoder gives
    a, b = read_pcd(path, keep_nan=True), read_pcd(path, keep_nan=True, use_open3d=False)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.colors, b.colors)


def _raw_pcd(path: Path, cols: list[tuple[str, str, int, np.ndarray]], data: str, width: int, height: int = 1) -> Path:
    """A PCD written field by field: (name, TYPE, SIZE, values of shape (n,) or (n, count))."""
    n = width * height
    counts = [1 if c[3].ndim == 1 else c[3].shape[1] for c in cols]
    head = (
        f"VERSION .7\nFIELDS {' '.join(c[0] for c in cols)}\nSIZE {' '.join(str(c[2]) for c in cols)}\n"
        f"TYPE {' '.join(c[1] for c in cols)}\nCOUNT {' '.join(map(str, counts))}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    ).encode()
    if data == "binary":
        body = b"".join(b"".join(c[3][i].tobytes() for c in cols) for i in range(n))
    else:
        flat = b"".join(c[3].tobytes() for c in cols)
        comp = lzf_compress_literal(flat)
        body = np.array([len(comp), len(flat)], dtype="<u4").tobytes() + comp
    path.write_bytes(head + body)
    return path


def _many_fields(n: int, rng: np.random.Generator) -> list[tuple[str, str, int, np.ndarray]]:
    f4 = [(a, "F", 4, rng.normal(size=n).astype("<f4")) for a in ("x", "y", "z", "intensity")]
    normals = [(a, "F", 4, rng.normal(size=n).astype("<f4")) for a in ("normal_x", "normal_y", "normal_z")]
    return [
        *f4,
        *normals,
        ("rgb", "U", 4, rng.integers(0, 2**24, n).astype("<u4")),
        ("label", "I", 4, rng.integers(-1, 5, n).astype("<i4")),
        ("curvature", "F", 8, rng.normal(size=n).astype("<f8")),
        ("ring", "U", 2, rng.integers(0, 64, n).astype("<u2")),
    ]


def test_compressed_pcd_many_fields_both_decoders_agree(tmp_path):
    rng = np.random.default_rng(5)
    cols = _many_fields(12, rng)
    path = _raw_pcd(tmp_path / "m.pcd", cols, "binary_compressed", width=4, height=3)
    fast = read_pcd(path, organized=True)
    slow = read_pcd(path, organized=True, use_open3d=False)
    by_name = {c[0]: c[3] for c in cols}
    for c in (fast, slow):
        assert c.points.shape == (3, 4, 3)
        np.testing.assert_array_equal(c.points[..., 0], by_name["x"].reshape(3, 4))
        np.testing.assert_array_equal(c.labels, by_name["label"].reshape(3, 4))
        assert set(c.fields) == {"intensity", "normal_x", "normal_y", "normal_z", "curvature", "ring"}
        for k, v in c.fields.items():
            assert v.dtype == by_name[k].dtype
            np.testing.assert_array_equal(v, by_name[k].reshape(3, 4))
        rgb = by_name["rgb"].reshape(3, 4)
        np.testing.assert_array_equal(np.rint(c.colors[..., 0] * 255), (rgb >> 16) & 255)
    np.testing.assert_array_equal(fast.colors, slow.colors)


@pytest.mark.parametrize("data", ["binary", "binary_compressed"])
def test_pcd_padding_and_multi_count_fields(tmp_path, data):
    rng = np.random.default_rng(6)
    n = 6
    cols = [
        *[(a, "F", 4, rng.normal(size=n).astype("<f4")) for a in ("x", "y", "z")],
        ("_", "U", 1, np.zeros((n, 4), dtype="u1")),
        ("histogram", "F", 4, rng.normal(size=(n, 5)).astype("<f4")),
        ("label", "U", 4, np.arange(n, dtype="<u4")),
    ]
    path = _raw_pcd(tmp_path / "p.pcd", cols, data, width=n)
    c = read_cloud(path)
    np.testing.assert_array_equal(c.points[:, 2], cols[2][3])
    np.testing.assert_array_equal(c.fields["histogram"], cols[4][3])
    np.testing.assert_array_equal(c.labels, np.arange(n))
    assert set(c.fields) == {"histogram"}


def test_lzf_back_references():
    # "abc" as a literal, then a 9-byte back reference to distance 3 (overlapping, extended length)
    stream = bytes([2]) + b"abc" + bytes([0xE0, 0x00, 0x02])
    assert lzf_decompress(stream, 12) == b"abcabcabcabc"
    # a short back reference: length field 1 -> 3 bytes, distance 2
    assert lzf_decompress(bytes([3]) + b"wxyz" + bytes([0x20, 0x01]), 7) == b"wxyzyzy"
    data = bytes(range(256)) * 3
    assert lzf_decompress(lzf_compress_literal(data), len(data)) == data
    with pytest.raises(ValueError, match="decompressed to 12 bytes, header says 13"):
        lzf_decompress(stream, 13)
    with pytest.raises(ValueError, match="back reference out of range"):
        lzf_decompress(bytes([0x20, 0x05]), 3)


def test_pcd_extra_fields_are_kept(tmp_path):
    path = tmp_path / "i.pcd"
    path.write_text(
        "VERSION .7\nFIELDS x y z intensity normal_x\nSIZE 4 4 4 4 4\nTYPE F F F F F\nCOUNT 1 1 1 1 1\n"
        "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3 0.5 1\n4 5 6 0.25 0\nnan nan nan 0 0\n"
    )
    c = read_cloud(path)
    np.testing.assert_array_equal(c.points, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(c.fields["intensity"], np.array([0.5, 0.25], dtype=np.float32))
    assert set(c.fields) == {"intensity", "normal_x"} and c.colors is None and c.labels is None


def test_ply_from_another_tool(tmp_path):
    # Open3D writes double coordinates and uchar colours, with a face element after the vertices
    import open3d as o3d

    points, colors, _ = _scene(False)
    ok = np.isfinite(points).all(-1)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[ok]))
    pc.colors = o3d.utility.Vector3dVector(colors[ok])
    path = tmp_path / "o3d.ply"
    assert o3d.io.write_point_cloud(str(path), pc, write_ascii=False)
    c = read_cloud(path)
    np.testing.assert_allclose(c.points, points[ok], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(c.colors, colors[ok], atol=1e-12)


def test_npz_extra_arrays(tmp_path):
    points, _, labels = _scene(False)
    path = save_npz_cloud(tmp_path / "s.npz", points=points, labels=labels, ranges=np.linalg.norm(points, axis=1))
    c = load_npz_cloud(path)
    np.testing.assert_array_equal(c.points, points)
    np.testing.assert_array_equal(c.labels, labels)
    np.testing.assert_array_equal(c.fields["ranges"], np.linalg.norm(points, axis=1))
    with pytest.raises(DataFileError, match="exists; pass overwrite=True"):
        save_npz_cloud(path, points=points)
    with pytest.raises(InputError, match="one entry per point"):
        save_npz_cloud(tmp_path / "t.npz", points=points, ranges=np.zeros(3))
    with pytest.raises(InputError, match="needs points"):
        save_npz_cloud(tmp_path / "t.npz", labels=labels)


# ------------------------------------------------------------------ errors

HEADER = "VERSION .7\nFIELDS {f}\nSIZE {s}\nTYPE {t}\nCOUNT {c}\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n"


def _pcd(tmp_path: Path, fields: str, body: str = "") -> Path:
    n = len(fields.split())
    path = tmp_path / "f.pcd"
    path.write_text(HEADER.format(f=fields, s=" ".join(["4"] * n), t=" ".join(["F"] * n), c=" ".join(["1"] * n)) + body)
    return path


def test_pcd_with_unexpected_fields(tmp_path):
    with pytest.raises(
        DataFileError, match=r"f\.pcd: point fields are \['x', 'y'\]; a cloud needs x, y and z \(missing z\)"
    ):
        read_cloud(_pcd(tmp_path, "x y", "1 2\n3 4\n"))
    with pytest.raises(DataFileError, match="missing x y z"):
        read_cloud(_pcd(tmp_path, "normal_x normal_y normal_z", "1 2 3\n4 5 6\n"))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            "VERSION .7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n0 0 0\n",
            "3 FIELDS but 2 SIZE",
        ),
        ("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nHEIGHT 1\nDATA ascii\n0 0 0\n", "TYPE Q SIZE 4"),
        ("VERSION .7\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n0 0 0\n", "no FIELDS line"),
        (
            "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n",
            "POINTS 3 != WIDTH 2",
        ),
        ("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH two\nHEIGHT 1\nDATA ascii\n", "WIDTH 'two'"),
        ("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA zip\n", "DATA 'zip'"),
        ("VERSION .7\nFIELDS x y z\nBANANA 1\n", "unknown line 'BANANA 1'"),
        ("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n", "no DATA line"),
    ],
)
def test_pcd_corrupt_header(tmp_path, text, match):
    path = tmp_path / "h.pcd"
    path.write_text(text)
    with pytest.raises(DataFileError, match=match) as err:
        read_cloud(path)
    assert str(path) in str(err.value)


def test_pcd_garbage_and_missing(tmp_path):
    junk = tmp_path / "junk.pcd"
    junk.write_bytes(bytes(range(256)) * 64)
    with pytest.raises(DataFileError, match=r"junk\.pcd: not a PCD file"):
        read_cloud(junk)
    with pytest.raises(DataFileError, match=r"none\.pcd: no such file"):
        read_cloud(tmp_path / "none.pcd")
    with pytest.raises(DataFileError, match=r"unsupported cloud file type '\.xyz'"):
        read_cloud(tmp_path / "a.xyz")
    with pytest.raises(DataFileError, match="corrupt ascii PCD data"):
        read_cloud(_pcd(tmp_path, "x y z", "1 2 3\n4 five 6\n"))
    with pytest.raises(DataFileError, match="truncated ascii PCD: 4 numbers for 2 points"):
        read_cloud(_pcd(tmp_path, "x y z", "1 2 3\n4\n"))


def test_truncated_shared_pcd(real_file, tmp_path):
    data = real_file(*PCL, "office1.pcd").read_bytes()
    path = tmp_path / "cut.pcd"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFileError, match=r"cut\.pcd: truncated binary_compressed PCD: \d+ bytes of compressed data"):
        read_cloud(path)
    path.write_bytes(data[:300])
    with pytest.raises(DataFileError, match=r"cut\.pcd: truncated binary_compressed PCD"):
        read_cloud(path)
    path.write_bytes(data[:100])
    with pytest.raises(DataFileError, match=r"cut\.pcd: corrupt or truncated PCD header"):
        read_cloud(path)


def test_corrupt_compressed_payload(real_file, tmp_path):
    data = bytearray(real_file(*PCL, "frame_20121214T142256.068683.pcd").read_bytes())
    start = data.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n") + 8
    rng = np.random.default_rng(1)
    data[start + 1000 : start + 1064] = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
    path = tmp_path / "bad.pcd"
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"bad\.pcd: corrupt binary_compressed PCD data"):
        read_cloud(path)


def test_truncated_binary_pcd_and_ply(tmp_path):
    points, colors, labels = _scene(False)
    for suffix, match in ((".pcd", "truncated binary PCD"), (".ply", "truncated binary PLY")):
        path = write_cloud(tmp_path / f"t{suffix}", points, colors, labels)
        data = path.read_bytes()
        path.write_bytes(data[:-10])
        with pytest.raises(DataFileError, match=match):
            read_cloud(path)
    path = write_cloud(tmp_path / "a.ply", points, colors, labels, binary=False)
    path.write_bytes(path.read_bytes()[:-40])
    with pytest.raises(DataFileError, match="truncated or corrupt ascii PLY"):
        read_cloud(path)


def test_bad_ply_files(tmp_path):
    path = tmp_path / "x.ply"
    path.write_bytes(b"not a ply")
    with pytest.raises(DataFileError, match=r"x\.ply: not a PLY file"):
        read_cloud(path)
    path.write_text(
        "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n"
    )
    with pytest.raises(DataFileError, match="without a vertex element"):
        read_cloud(path)
    path.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n")
    with pytest.raises(DataFileError, match=r"missing z"):
        read_cloud(path)
    path.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
    with pytest.raises(DataFileError, match="no end_header"):
        read_cloud(path)
    path.write_text("ply\nformat binary_middle_endian 1.0\nend_header\n")
    with pytest.raises(DataFileError, match="binary_middle_endian"):
        read_cloud(path)


def test_bad_npz_files(tmp_path):
    path = tmp_path / "p.npz"
    np.savez(path, points=np.array([object()], dtype=object))
    with pytest.raises(DataFileError, match=r"p\.npz: npz holds pickled objects"):
        read_cloud(path)
    np.savez(path, colors=np.zeros((2, 3)))
    with pytest.raises(DataFileError, match="without a 'points' array"):
        read_cloud(path)
    np.savez(path, points=np.zeros((2, 2)))
    with pytest.raises(DataFileError, match=r"shape \(n, 3\)"):
        read_cloud(path)
    good = write_cloud(tmp_path / "g.npz", np.zeros((50, 3)))
    good.write_bytes(good.read_bytes()[:100])
    with pytest.raises(DataFileError, match=r"g\.npz: not a readable npz file"):
        read_cloud(good)


@pytest.mark.parametrize("suffix", [".pcd", ".ply", ".npz"])
def test_write_refuses_to_overwrite(tmp_path, suffix):
    path = write_cloud(tmp_path / f"w{suffix}", np.zeros((3, 3)))
    before = path.read_bytes()
    with pytest.raises(DataFileError, match="exists; pass overwrite=True"):
        write_cloud(path, np.ones((4, 3)))
    assert path.read_bytes() == before
    write_cloud(path, np.ones((4, 3)), overwrite=True)
    assert read_cloud(path).points.shape == (4, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"w{suffix}"]  # no temporary left


def test_write_rejects_bad_arrays(tmp_path):
    with pytest.raises(InputError, match=r"shape \(n, 3\) or \(h, w, 3\)"):
        write_cloud(tmp_path / "a.pcd", np.zeros((3, 2)))
    with pytest.raises(InputError, match="colors must have the shape"):
        write_cloud(tmp_path / "a.pcd", np.zeros((3, 3)), colors=np.zeros((2, 3)))
    with pytest.raises(InputError, match=r"in \[0, 1\]"):
        write_cloud(tmp_path / "a.pcd", np.zeros((3, 3)), colors=np.full((3, 3), 2.0))
    with pytest.raises(InputError, match="labels must be integers"):
        write_cloud(tmp_path / "a.pcd", np.zeros((3, 3)), labels=np.zeros(3))
    with pytest.raises(InputError, match=r"labels must have shape \(3,\)"):
        write_cloud(tmp_path / "a.pcd", np.zeros((3, 3)), labels=np.zeros(4, dtype=int))
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("suffix", [".pcd", ".ply", ".npz"])
def test_empty_cloud_round_trip(tmp_path, suffix):
    path = write_cloud(tmp_path / f"e{suffix}", np.zeros((0, 3)), labels=np.zeros(0, dtype=int), binary=False)
    c = read_cloud(path)
    assert c.points.shape == (0, 3) and c.labels.shape == (0,)
    bare = tmp_path / "bare.pcd"  # an empty PCD whose DATA line has no newline
    bare.write_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 1\nDATA ascii")
    assert read_cloud(bare).points.shape == (0, 3)
