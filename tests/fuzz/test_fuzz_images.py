"""Images (Pillow): decompression bombs (small files claiming huge dimensions), random and truncated bytes."""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from lsn.errors import DataFileError
from lsn.io.depth import read_depth_image
from lsn.io.images import read_gray_image


def png(width: int, height: int, *, bit_depth: int = 8, color: int = 0, idat: bytes | None = None) -> bytes:
    """A PNG of any claimed size whose pixel data is a few bytes (a decompression bomb when large)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color, 0, 0, 0)
    data = zlib.compress(bytes(64)) if idat is None else idat
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b"")


@pytest.mark.parametrize(("w", "h"), [(100_000, 100_000), (20_000, 20_000), (8_000, 8_000), (2**31 - 1, 1)])
def test_decompression_bombs_are_refused_before_decoding(tmp_path, w, h):
    for bit_depth, color in ((8, 0), (16, 0), (8, 2)):
        path = tmp_path / "bomb.png"
        path.write_bytes(png(w, h, bit_depth=bit_depth, color=color))
        assert path.stat().st_size < 200
        with pytest.raises(DataFileError, match="refused|too large"):
            read_gray_image(path)
        with pytest.raises(DataFileError, match="refused|too large|one channel"):
            read_depth_image(path)


@pytest.fixture(scope="module")
def valid_images() -> dict[str, bytes]:
    rng = np.random.default_rng(0)
    out = {}
    for name, arr in [("g.png", rng.integers(0, 255, (12, 9), dtype=np.uint8)),
                            ("d.png", rng.integers(0, 5000, (12, 9)).astype(np.uint16)),
                            ("c.jpg", rng.integers(0, 255, (12, 9, 3), dtype=np.uint8)),
                            ("t.tif", rng.normal(size=(12, 9)).astype(np.float32))]:
        buf = io.BytesIO()
        fmt = {"png": "PNG", "jpg": "JPEG", "tif": "TIFF"}[name.split(".")[1]]
        Image.fromarray(arr).save(buf, format=fmt)
        out[name] = buf.getvalue()
    return out


@given(st.data())
def test_random_truncated_and_flipped_images(tmp_path_factory, valid_images, data):
    name = data.draw(st.sampled_from(sorted(valid_images)))
    raw = bytearray(valid_images[name])
    how = data.draw(st.sampled_from(["truncate", "flip", "random", "png"]))
    if how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    elif how == "flip":
        for _ in range(data.draw(st.integers(1, 6))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    elif how == "random":
        raw = bytearray(data.draw(st.binary(max_size=300)))
    else:
        name = "p.png"
        raw = bytearray(png(data.draw(st.integers(0, 70_000)), data.draw(st.integers(0, 70_000)),
                            bit_depth=data.draw(st.sampled_from([1, 2, 4, 8, 16, 3])),
                            color=data.draw(st.sampled_from([0, 2, 3, 4, 6, 5])),
                            idat=data.draw(st.one_of(st.none(), st.binary(max_size=40)))))
    path = tmp_path_factory.mktemp("img") / name
    path.write_bytes(bytes(raw))
    img, _ = clean(read_gray_image, path)
    if img is not None:
        assert img.ndim == 2 and np.all((img >= 0) & (img <= 1))
    clean(read_depth_image, path)
